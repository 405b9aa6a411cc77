//! The leaf trainer: dataset → normalisation, split, Levenberg-Marquardt
//! fit → [`rrf_core::model::Leaf`].

use std::borrow::Cow;
use std::collections::HashMap;
use std::time::Instant;

use rand::Rng;
use rand::seq::SliceRandom;
use rrf_core::{
    EvalOptions, Layout,
    data::{Dataset, RelativeL2},
    model::{InputMask, Leaf, MinMax, Mlp, OutputEncoding},
};

use super::{Initialisation, MlpProblem, Network, Samples};
use crate::error::{Result, TrainError};
use crate::{LevenbergMarquardt, Report, Termination};

/// Samples per weight below which [`TrainWarning::FewSamples`] is raised
/// (DESIGN §1: 8–10× as many samples as weights).
pub const SAMPLES_PER_WEIGHT: usize = 8;

/// Distinct lights below which [`Holdout::Lights`] falls back to random
/// samples ([`TrainWarning::FewLights`]): with fewer, a held-out light
/// leaves too few to train on, or the validation measures one light only.
pub const MIN_HOLDOUT_LIGHTS: usize = 4;

/// Iterations each network of a fit still gets once the deadline
/// ([`MlpTrainer::with_deadline`]) has passed: a leaf must have weights
/// better than their random start, and the build fits a few pending nodes
/// after the deadline.
pub const ITERATIONS_PAST_DEADLINE: usize = 3;

/// How the validation samples of a fit are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Holdout {
    /// Samples drawn at random.
    Samples,
    /// Whole light positions (the configurations of extraction, or the
    /// light positions of a foreign sample file, grouped by their exact
    /// coordinates): every sample of a light falls on the same side, so
    /// early stopping, and the stop rule of the partition, measure the error
    /// on lights the fit has not seen (the first problem of issue 20: with
    /// random samples, a model of 18 lights looked 5 % good and was 43 %
    /// wrong on new lights). Falls back to [`Holdout::Samples`] with fewer
    /// than [`MIN_HOLDOUT_LIGHTS`] lights.
    Lights,
    /// [`Holdout::Lights`] where each light has at least
    /// [`AUTO_SAMPLES_PER_LIGHT`] samples on average (a few lights, each
    /// seen at many points: per-pixel images from a user's renderer), where
    /// random rows would put every light on both sides; [`Holdout::Samples`]
    /// where lights are many and each has a handful of samples (the main
    /// job's design: about 2 per light in a leaf), where random rows are
    /// mostly new lights already and measured better on the held-out
    /// renders of seeds 1–3 (`docs/experiments.md`).
    #[default]
    Auto,
}

/// Samples per distinct light from which [`Holdout::Auto`] holds whole
/// lights out: per-pixel data has hundreds per light in a leaf, the main
/// job's design about 2.
pub const AUTO_SAMPLES_PER_LIGHT: usize = 16;

/// Whether a fit is repeated on all its samples, validation ones included,
/// once early stopping has chosen its length.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Refit {
    /// Where the validation held whole lights out (a few lights: 18 lights
    /// with 6 held out leave the network 12 to learn the light dependence
    /// from). Each network is fitted again from its initial weights on every
    /// sample for the iterations the validation chose; the validation error
    /// reported is the first fit's, the estimate on lights it had not seen
    /// (`docs/experiments.md`, "Refits and inner held-out lights").
    #[default]
    Lights,
    /// Never: the validation samples stay out of the kept weights.
    Never,
    /// After every fit with validation samples.
    Always,
}

/// Something a user should know about a fit that is not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainWarning {
    /// [`Holdout::Lights`] was asked for but the samples have fewer than
    /// [`MIN_HOLDOUT_LIGHTS`] distinct light positions (and more than one,
    /// whose light columns would be constant and dropped): validation samples
    /// were drawn at random, so the validation error does not measure new
    /// lights.
    FewLights {
        /// Distinct light positions in the dataset.
        lights: usize,
    },
    /// The deadline passed during the fit: the weights are the best found
    /// before it (or after [`ITERATIONS_PAST_DEADLINE`] iterations).
    DeadlineReached,
    /// Fewer than [`SAMPLES_PER_WEIGHT`] samples per weight: the network
    /// may over-fit.
    FewSamples {
        /// Samples in the dataset.
        samples: usize,
        /// Weights and biases of the network.
        weights: usize,
    },
}

/// Trains the network of one RRF leaf with Levenberg-Marquardt.
///
/// Inputs and outputs are normalised to `[−1, 1]` per column (MATLAB
/// `mapminmax`, fitted on the whole dataset), constant input columns are
/// dropped (DESIGN §5) and so are the columns the trainer is told to ignore
/// ([`MlpTrainer::with_ignored_inputs`]), the samples are split at random into training and
/// validation sets (70/30 by default), and the network (default 20, 10 tanh
/// hidden units, 3 linear outputs) is fitted from random initial weights by
/// [`LevenbergMarquardt::minimize_streaming`] with early stopping on the
/// validation cost. With restarts, the best of several initial draws (by
/// validation cost, or training cost without validation) is kept. Where the
/// validation held whole lights out, the kept networks are then fitted again
/// on every sample for the iterations early stopping chose ([`Refit`]).
///
/// ```
/// use rand::SeedableRng;
/// use rrf_core::{Layout, glam::Vec3, data::{Dataset, Sample}};
/// use rrf_train::{LevenbergMarquardt, mlp::MlpTrainer};
///
/// let mut data = Dataset::new(Layout::new(1)?, false);
/// for i in 0..400 {
///     let t = i as f32 / 400.0;
///     let x_p = Vec3::new(t, (7.0 * t).sin(), 0.0);
///     let rgb = Vec3::splat(0.5 + 0.4 * (3.0 * t).sin() * x_p.y);
///     data.push(&Sample { object: 0, x_p, v: Vec3::Z, l: Vec3::Y, n: Vec3::Y, a: vec![0.5], rgb, var: None })?;
/// }
/// let trainer = MlpTrainer::new()
///     .with_hidden(&[6])
///     .with_solver(LevenbergMarquardt::new().with_max_iterations(100));
/// let fit = trainer.train(&data, &mut rand::rngs::StdRng::seed_from_u64(1))?;
/// assert_eq!(fit.leaf.mask().len(), 2); // only px and py vary
/// assert!(fit.validation_error.unwrap() < 0.05);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MlpTrainer {
    hidden: Vec<usize>,
    solver: LevenbergMarquardt,
    validation_fraction: f64,
    weight_decay: f64,
    restarts: usize,
    ensemble: usize,
    init: Initialisation,
    block_samples: usize,
    ignored_inputs: Vec<usize>,
    holdout: Holdout,
    refit: Refit,
    output_encoding: OutputEncoding,
    deadline: Option<Instant>,
}

impl Default for MlpTrainer {
    fn default() -> Self {
        Self::new()
    }
}

/// A trained leaf and how it was obtained.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainedLeaf {
    /// The runtime leaf: mask, normalisations and the f32 network.
    pub leaf: Leaf,
    /// The f64 parameters the leaf's network was rounded from.
    pub parameters: Vec<f64>,
    /// The initial parameters of the kept restart (to reproduce the fit, or
    /// to start another solver from the same point); with an ensemble, the
    /// members' kept initial parameters merged as their fits are (a solver
    /// started there would also move the zero blocks: each member is
    /// reproduced from its own part, see `member_parameters`).
    pub initial_parameters: Vec<f64>,
    /// The f64 network shape (inputs = kept columns; with an ensemble, the
    /// merged shape).
    pub network: Network,
    /// The solver's report of the kept fit (of the first member, with an
    /// ensemble).
    pub report: Report,
    /// The solver's report of each ensemble member's kept fit, in order
    /// (one, equal to `report`, without an ensemble).
    pub member_reports: Vec<Report>,
    /// Each member's fitted parameters, in the shape of one member (the
    /// leaf's inputs, the trainer's hidden widths, 3 outputs).
    pub member_parameters: Vec<Vec<f64>>,
    /// Relative L2 error (DESIGN §3) of the leaf on its training samples.
    pub train_error: f64,
    /// Relative L2 error on the validation samples, if any; after a refit
    /// ([`Refit`]), that of the first fit, which had not seen them.
    pub validation_error: Option<f64>,
    /// The solver's report of each member's refit on all samples, in order;
    /// empty when the fit was not repeated ([`Refit`]).
    pub refit_reports: Vec<Report>,
    /// The relative L2 error a perfect model would show on the training
    /// samples because of the targets' own noise, `√(Σ var / Σ ‖y‖²)`, when
    /// the samples carry variances ([`noise_floor`]).
    pub train_noise: Option<f64>,
    /// The same on the validation samples.
    pub validation_noise: Option<f64>,
    /// Distinct light positions among the validation samples (with
    /// [`Holdout::Lights`], none of them is among the training samples').
    pub validation_lights: usize,
    /// Dataset indices of the training samples (of the first fit: a refit
    /// fits the kept weights on every sample).
    pub train_indices: Vec<usize>,
    /// Dataset indices of the validation samples.
    pub validation_indices: Vec<usize>,
    /// The final training cost of each restart, in order (member by member
    /// with an ensemble).
    pub restart_costs: Vec<f64>,
    /// Warnings.
    pub warnings: Vec<TrainWarning>,
}

impl MlpTrainer {
    /// Hidden layers 20 and 10, [`LevenbergMarquardt::new`] without its
    /// fallback (for networks, [`with_restarts`](Self::with_restarts) is the
    /// way to try again), 30 % validation, no weight decay, one start,
    /// uniform initial weights, blocks of [`super::DEFAULT_BLOCK_SAMPLES`]
    /// samples.
    #[must_use]
    pub fn new() -> Self {
        Self {
            hidden: Mlp::DEFAULT_HIDDEN.to_vec(),
            solver: LevenbergMarquardt::new().with_fallback(None),
            validation_fraction: 0.3,
            weight_decay: 0.0,
            restarts: 1,
            ensemble: 1,
            init: Initialisation::Uniform,
            block_samples: super::DEFAULT_BLOCK_SAMPLES,
            ignored_inputs: Vec::new(),
            holdout: Holdout::default(),
            refit: Refit::default(),
            output_encoding: OutputEncoding::Linear,
            deadline: None,
        }
    }

    /// How validation samples are chosen (default [`Holdout::Auto`]).
    #[must_use]
    pub fn holdout(&self) -> Holdout {
        self.holdout
    }

    /// Chooses how validation samples are held out.
    #[must_use]
    pub fn with_holdout(mut self, holdout: Holdout) -> Self {
        self.holdout = holdout;
        self
    }

    /// When a fit is repeated on all its samples (default [`Refit::Lights`]).
    #[must_use]
    pub fn with_refit(mut self, refit: Refit) -> Self {
        self.refit = refit;
        self
    }

    /// When a fit is repeated on all its samples.
    #[must_use]
    pub fn refit(&self) -> Refit {
        self.refit
    }

    /// A wall-clock deadline for the fit (default none): every network's
    /// solver stops by it, keeping its best weights so far; once it has
    /// passed, each network still gets [`ITERATIONS_PAST_DEADLINE`]
    /// iterations. The fit then warns [`TrainWarning::DeadlineReached`].
    #[must_use]
    pub fn with_deadline(mut self, deadline: Option<Instant>) -> Self {
        self.deadline = deadline;
        self
    }

    /// The deadline, if any.
    #[must_use]
    pub fn deadline(&self) -> Option<Instant> {
        self.deadline
    }

    /// The hidden layer widths of one network.
    #[must_use]
    pub fn hidden(&self) -> &[usize] {
        &self.hidden
    }

    /// The solver.
    #[must_use]
    pub fn solver(&self) -> &LevenbergMarquardt {
        &self.solver
    }

    /// Networks averaged per leaf.
    #[must_use]
    pub fn ensemble(&self) -> usize {
        self.ensemble
    }

    /// The number of weights of the network [`MlpTrainer::train`] would fit
    /// to `dataset` (its constant and ignored input columns left out), the
    /// fewest samples it trains on; 0 when the columns cannot be read
    /// (training then reports why).
    #[must_use]
    pub fn weights_for(&self, dataset: &Dataset) -> usize {
        let columns = dataset.input_columns();
        MinMax::fit_inputs(&columns)
            .ok()
            .and_then(|fitted| without_ignored(fitted, &self.ignored_inputs).ok())
            .map_or(0, |(mask, _)| Mlp::parameter_count(mask.len(), &self.hidden, 3))
    }

    /// The raw input columns left out of every network's input.
    #[must_use]
    pub fn ignored_inputs(&self) -> &[usize] {
        &self.ignored_inputs
    }

    /// Hidden layer widths.
    #[must_use]
    pub fn with_hidden(mut self, hidden: &[usize]) -> Self {
        self.hidden = hidden.to_vec();
        self
    }

    /// The solver (schedule, limits, `max_fail`, goal on the normalised
    /// cost).
    #[must_use]
    pub fn with_solver(mut self, solver: LevenbergMarquardt) -> Self {
        self.solver = solver;
        self
    }

    /// Fraction of samples held out for validation, in `[0, 1)`; 0 turns
    /// early stopping off.
    #[must_use]
    pub fn with_validation_fraction(mut self, fraction: f64) -> Self {
        self.validation_fraction = fraction;
        self
    }

    /// L2 weight decay on the normalised cost (≥ 0).
    #[must_use]
    pub fn with_weight_decay(mut self, decay: f64) -> Self {
        self.weight_decay = decay;
        self
    }

    /// Number of initial draws to try (≥ 1).
    #[must_use]
    pub fn with_restarts(mut self, restarts: usize) -> Self {
        self.restarts = restarts;
        self
    }

    /// Networks averaged per leaf (≥ 1): each is fitted from its own initial
    /// draws (the best of [`with_restarts`](Self::with_restarts) each) on
    /// the same training and validation split, and the leaf holds their
    /// mean as one network `ensemble` times as wide
    /// ([`Network::average`]), whose errors the fit reports. Against noisy
    /// targets the mean varies less than any member; it costs `ensemble`
    /// times the training and about `ensemble²` times the evaluation of the
    /// layers between hidden layers (their merged weights are
    /// block-diagonal), `ensemble` times the others.
    #[must_use]
    pub fn with_ensemble(mut self, members: usize) -> Self {
        self.ensemble = members;
        self
    }

    /// Initial weights.
    #[must_use]
    pub fn with_initialisation(mut self, init: Initialisation) -> Self {
        self.init = init;
        self
    }

    /// Samples per accumulation block (≥ 1).
    #[must_use]
    pub fn with_block_samples(mut self, block: usize) -> Self {
        self.block_samples = block;
        self
    }

    /// Raw input columns (layout order) that the networks must not read,
    /// left out of every leaf's [`InputMask`] as constant columns are. For a
    /// scene of Lambertian materials the radiance leaving a point does not
    /// depend on the view direction, so leaving out `v`
    /// ([`rrf_core::Layout::VIEW`] and the next two columns) removes three
    /// inputs that could only be over-fitted.
    #[must_use]
    pub fn with_ignored_inputs(mut self, columns: impl IntoIterator<Item = usize>) -> Self {
        self.ignored_inputs = columns.into_iter().collect();
        self.ignored_inputs.sort_unstable();
        self.ignored_inputs.dedup();
        self
    }

    pub(crate) fn validate(&self) -> Result<()> {
        let bad = |parameter, value: String, reason| Err(TrainError::InvalidParameter { parameter, value, reason });
        if !(0.0..1.0).contains(&self.validation_fraction) {
            return bad("validation_fraction", self.validation_fraction.to_string(), "must be in [0, 1)");
        }
        if self.restarts == 0 {
            return bad("restarts", "0".into(), "must be at least 1");
        }
        if self.ensemble == 0 {
            return bad("ensemble", "0".into(), "must be at least 1");
        }
        if self.ensemble > rrf_core::MAX_WIDTH {
            return bad("ensemble", self.ensemble.to_string(), "must be at most rrf_core::MAX_WIDTH");
        }
        if let Some(&h) =
            self.hidden.iter().find(|&&h| h.checked_mul(self.ensemble).is_none_or(|w| w > rrf_core::MAX_WIDTH))
        {
            return bad(
                "ensemble",
                format!("{} members of a {h}-unit layer", self.ensemble),
                "the merged layer would be wider than rrf_core::MAX_WIDTH",
            );
        }
        self.solver.validate()
    }

    /// Fits the networks to the targets encoded by `encoding` (default
    /// [`OutputEncoding::Linear`]; the leaf decodes them, so its outputs
    /// are radiance either way). The roots need targets `>= 0`.
    #[must_use]
    pub fn with_output_encoding(mut self, encoding: OutputEncoding) -> Self {
        self.output_encoding = encoding;
        self
    }

    /// The encoding the networks are fitted in.
    #[must_use]
    pub fn output_encoding(&self) -> OutputEncoding {
        self.output_encoding
    }

    /// Trains a leaf on `dataset`, drawing the split and the initial
    /// weights from `rng`.
    ///
    /// # Errors
    /// [`TrainError::TooFewSamples`] when the dataset has fewer samples
    /// than the network has weights; [`TrainError::UnencodableTarget`] for a
    /// target the output encoding cannot represent;
    /// [`TrainError::InvalidParameter`] for an
    /// invalid configuration; [`TrainError::Core`] if the trained weights
    /// cannot form a runtime network (beyond f32 or `rrf-core`'s activation
    /// bound).
    pub fn train<R: Rng + ?Sized>(&self, dataset: &Dataset, rng: &mut R) -> Result<TrainedLeaf> {
        self.validate()?;
        if dataset.is_empty() {
            let weights = Mlp::parameter_count(dataset.layout().dim(), &self.hidden, 3);
            return Err(TrainError::TooFewSamples { samples: 0, weights });
        }
        let columns = dataset.input_columns();
        if let Some(&k) = self.ignored_inputs.iter().find(|&&k| k >= columns.len()) {
            return Err(TrainError::InvalidParameter {
                parameter: "ignored_inputs",
                value: k.to_string(),
                reason: "past the last raw input column",
            });
        }
        let (mask, input_norm) = without_ignored(MinMax::fit_inputs(&columns)?, &self.ignored_inputs)?;
        let encoded = encoded_targets(dataset, self.output_encoding)?;
        let targets: Vec<&[f32]> = encoded.iter().map(|c| c.as_ref()).collect();
        let output_norm = MinMax::fit(&targets)?;
        let net = Network::new(mask.len(), &self.hidden, 3)?;
        let weights = net.parameter_count();
        let n = dataset.len();
        if n < weights {
            return Err(TrainError::TooFewSamples { samples: n, weights });
        }
        let mut warnings = Vec::new();
        if n < SAMPLES_PER_WEIGHT * weights {
            warnings.push(TrainWarning::FewSamples { samples: n, weights });
        }

        let n_val = ((self.validation_fraction * n as f64).round() as usize).min(n - 1);
        let lights = light_groups(dataset);
        let by_light = n_val > 0
            && match self.holdout {
                Holdout::Lights => true,
                Holdout::Samples => false,
                Holdout::Auto => n >= AUTO_SAMPLES_PER_LIGHT * lights.count,
            };
        // One light: the light columns are constant and dropped, so there is nothing to generalise over.
        if by_light && (2..MIN_HOLDOUT_LIGHTS).contains(&lights.count) {
            warnings.push(TrainWarning::FewLights { lights: lights.count });
        }
        let (mut train_indices, mut validation_indices) = if by_light && lights.count >= MIN_HOLDOUT_LIGHTS {
            split_by_group(&lights.group, lights.count, &lights.inner, n_val, rng)
        } else {
            let mut order: Vec<usize> = (0..n).collect();
            order.shuffle(rng);
            let (val_idx, train_idx) = order.split_at(n_val);
            (train_idx.to_vec(), val_idx.to_vec())
        };
        train_indices.sort_unstable();
        validation_indices.sort_unstable();
        let validation_lights = distinct(&lights.group, &validation_indices);
        let light_count = lights.count;
        // One id per sample: not kept through the fits.
        drop(lights);

        let samples =
            |idx: &[usize]| normalised(dataset, &targets, &mask, &input_norm, &output_norm, idx.iter().copied());
        let validation = (!validation_indices.is_empty()).then(|| samples(&validation_indices)).transpose()?;
        let mut problem = MlpProblem::new(net.clone(), samples(&train_indices)?, validation)?
            .with_weight_decay(self.weight_decay)?
            .with_block_samples(self.block_samples)?;

        let mut restart_costs = Vec::new();
        let mut members = Vec::with_capacity(self.ensemble);
        for _ in 0..self.ensemble {
            let mut best: Option<(Vec<f64>, Report, Vec<f64>)> = None;
            for _ in 0..self.restarts {
                let initial = self.init.draw(&net, rng);
                let solver = self.solver_now();
                let (params, report) = solver.minimize_streaming(&mut problem, &initial)?;
                restart_costs.push(report.cost);
                let score = |r: &Report| r.validation_cost.unwrap_or(r.cost);
                if best.as_ref().is_none_or(|(_, b, _)| score(&report) < score(b)) {
                    best = Some((params, report, initial));
                }
            }
            members.push(best.expect("at least one restart"));
        }
        let merged = |members: &[(Vec<f64>, Report, Vec<f64>)]| -> Result<(Network, Vec<f64>, Leaf)> {
            // One member averages to itself (same shape, same parameters).
            let fitted: Vec<&[f64]> = members.iter().map(|m| m.0.as_slice()).collect();
            let (network, parameters) = net.average(&fitted)?;
            let mlp = Mlp::from_f64_parameters(network.n_in(), network.hidden(), 3, &parameters)?;
            let leaf = Leaf::new(mask.clone(), input_norm.clone(), output_norm.clone(), mlp)?
                .with_output_encoding(self.output_encoding)?;
            Ok((network, parameters, leaf))
        };
        let (mut network, mut parameters, mut leaf) = merged(&members)?;
        let validation_error =
            (!validation_indices.is_empty()).then(|| leaf_error(&leaf, dataset, &validation_indices)).transpose()?;
        let refit = !validation_indices.is_empty()
            && match self.refit {
                Refit::Lights => by_light && light_count >= MIN_HOLDOUT_LIGHTS,
                Refit::Never => false,
                Refit::Always => true,
            };
        let mut refit_reports = Vec::new();
        // The fits are done: the refit's copy of all the samples replaces this one.
        drop(problem);
        if refit {
            let all = normalised(dataset, &targets, &mask, &input_norm, &output_norm, 0..n)?;
            let mut whole = MlpProblem::new(net.clone(), all, None)?
                .with_weight_decay(self.weight_decay)?
                .with_block_samples(self.block_samples)?;
            for member in &mut members {
                // The iterations early stopping kept (all of them when it did not stop the fit).
                let kept = match member.1.termination {
                    Termination::ValidationStop { best_iteration } => best_iteration,
                    _ => member.1.iterations,
                };
                let solver = self.solver_now();
                let iterations = kept.max(1).min(solver.max_iterations());
                let (params, report) =
                    solver.with_max_iterations(iterations).minimize_streaming(&mut whole, &member.2)?;
                member.0 = params;
                refit_reports.push(report);
            }
            (network, parameters, leaf) = merged(&members)?;
        }
        let initial: Vec<&[f64]> = members.iter().map(|m| m.2.as_slice()).collect();
        let initial_parameters = net.average(&initial)?.1;
        let (member_parameters, member_reports): (Vec<Vec<f64>>, Vec<Report>) =
            members.into_iter().map(|m| (m.0, m.1)).unzip();
        let report = member_reports[0].clone();
        let train_error = leaf_error(&leaf, dataset, &train_indices)?;
        if self.deadline.is_some_and(|d| Instant::now() >= d) {
            warnings.push(TrainWarning::DeadlineReached);
        }
        Ok(TrainedLeaf {
            leaf,
            parameters,
            initial_parameters,
            network,
            report,
            member_reports,
            member_parameters,
            train_error,
            validation_error,
            refit_reports,
            train_noise: noise_floor(dataset, &train_indices),
            validation_noise: (!validation_indices.is_empty())
                .then(|| noise_floor(dataset, &validation_indices))
                .flatten(),
            validation_lights,
            train_indices,
            validation_indices,
            restart_costs,
            warnings,
        })
    }
}

impl MlpTrainer {
    /// The solver for a fit starting now: limited to the time left before
    /// the deadline, or to [`ITERATIONS_PAST_DEADLINE`] iterations past it.
    fn solver_now(&self) -> LevenbergMarquardt {
        let Some(deadline) = self.deadline else { return self.solver.clone() };
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            let iterations = self.solver.max_iterations().min(ITERATIONS_PAST_DEADLINE);
            self.solver.clone().with_max_iterations(iterations)
        } else {
            let budget = self.solver.time_budget().map_or(left, |b| b.min(left));
            self.solver.clone().with_time_budget(budget)
        }
    }
}

/// Each sample's light position as a group id (in order of first
/// appearance), and the number of groups.
struct LightGroups {
    group: Vec<u32>,
    count: usize,
    /// Per group, whether its light lies strictly inside the box of all the
    /// groups' lights in every coordinate that varies.
    inner: Vec<bool>,
}

/// Each sample's light position as a group id, in order of first
/// appearance (samples of one light share an id), and the number of lights.
#[must_use]
pub fn light_ids(dataset: &Dataset) -> (Vec<u32>, usize) {
    let g = light_groups(dataset);
    (g.group, g.count)
}

/// Distinct light ids among the samples `idx`.
#[must_use]
pub fn distinct_lights(ids: &[u32], idx: &[usize]) -> usize {
    distinct(ids, idx)
}

fn light_groups(dataset: &Dataset) -> LightGroups {
    let cols: Vec<&[f32]> = (Layout::LIGHT..Layout::LIGHT + 3).filter_map(|k| dataset.input(k)).collect();
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    let group = (0..dataset.len())
        .map(|i| {
            let key = [0, 1, 2].map(|c| cols.get(c).map_or(0, |col| col[i].to_bits()));
            let next = ids.len() as u32;
            *ids.entry(key).or_insert(next)
        })
        .collect();
    let mut positions = vec![[0.0f32; 3]; ids.len()];
    for (key, &g) in &ids {
        positions[g as usize] = key.map(f32::from_bits);
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in &positions {
        for c in 0..3 {
            lo[c] = lo[c].min(p[c]);
            hi[c] = hi[c].max(p[c]);
        }
    }
    let inner = positions.iter().map(|p| (0..3).all(|c| lo[c] == hi[c] || (lo[c] < p[c] && p[c] < hi[c]))).collect();
    LightGroups { group, count: ids.len(), inner }
}

/// Distinct groups among the samples `idx`.
fn distinct(group: &[u32], idx: &[usize]) -> usize {
    let mut g: Vec<u32> = idx.iter().map(|&i| group[i]).collect();
    g.sort_unstable();
    g.dedup();
    g.len()
}

/// Training and validation indices with whole groups held out: groups in a
/// random order, those `inner` first, join the validation set until it has
/// at least `n_val` samples, leaving at least one group to train on.
///
/// Inner groups first because a model is evaluated on lights inside the
/// region it was trained on: a held-out light at a corner of the others'
/// box measures extrapolation, whose error rises from the first iterations
/// and stopped the few-light fits after 3 of them (`docs/experiments.md`).
fn split_by_group<R: Rng + ?Sized>(
    group: &[u32],
    count: usize,
    inner: &[bool],
    n_val: usize,
    rng: &mut R,
) -> (Vec<usize>, Vec<usize>) {
    let mut sizes = vec![0usize; count];
    for &g in group {
        sizes[g as usize] += 1;
    }
    let mut order: Vec<usize> = (0..count).collect();
    order.shuffle(rng);
    order.sort_by_key(|&g| !inner[g]);
    let mut held = vec![false; count];
    let mut taken = 0;
    for &g in &order[..count - 1] {
        if taken >= n_val {
            break;
        }
        held[g] = true;
        taken += sizes[g];
    }
    (0..group.len()).partition(|&i| !held[group[i] as usize])
}

/// The relative L2 error that a perfect model would show against the
/// targets at `idx` because of their estimator noise: `√(Σᵢ (var_r + var_g +
/// var_b) / Σᵢ ‖yᵢ‖²)`, the expected ‖noise‖ over ‖y‖ (the variances are
/// those of each target's mean, as extraction records them). `None` when the
/// dataset carries no variances or the targets are all zero.
#[must_use]
pub fn noise_floor(dataset: &Dataset, idx: &[usize]) -> Option<f64> {
    if !dataset.has_variance() {
        return None;
    }
    let (mut var, mut sq) = (0.0f64, 0.0f64);
    for &i in idx {
        let v = dataset.variance_rgb(i)?.as_dvec3();
        let y = dataset.target_rgb(i)?.as_dvec3();
        var += v.x + v.y + v.z;
        sq += y.length_squared();
    }
    (sq > 0.0).then(|| (var / sq).sqrt())
}

/// `fitted` (the mask of non-constant columns and their normalisation)
/// without the columns `ignored`.
fn without_ignored((mask, norm): (InputMask, MinMax), ignored: &[usize]) -> Result<(InputMask, MinMax)> {
    if ignored.is_empty() {
        return Ok((mask, norm));
    }
    let (mut kept, mut xoffset, mut gain) = (Vec::new(), Vec::new(), Vec::new());
    for (c, k) in mask.kept().enumerate() {
        if ignored.binary_search(&k).is_err() {
            kept.push(k);
            xoffset.push(norm.xoffset()[c]);
            gain.push(norm.gain()[c]);
        }
    }
    Ok((InputMask::new(mask.dim(), kept)?, MinMax::new(xoffset, gain)?))
}

/// The dataset's target columns in `encoding` (borrowed when linear).
///
/// # Errors
/// [`TrainError::UnencodableTarget`] naming the first target the encoding
/// cannot represent.
pub(crate) fn encoded_targets(dataset: &Dataset, encoding: OutputEncoding) -> Result<Vec<Cow<'_, [f32]>>> {
    let mut columns = Vec::with_capacity(3);
    for (c, column) in (0..3).filter_map(|c| dataset.target(c)).enumerate() {
        columns.push(match encoding {
            OutputEncoding::Linear => Cow::Borrowed(column),
            _ => {
                let mut out = Vec::with_capacity(column.len());
                for (sample, &value) in column.iter().enumerate() {
                    let column = ["r", "g", "b"][c];
                    out.push(encoding.encode(value).ok_or(TrainError::UnencodableTarget { sample, column, value })?);
                }
                Cow::Owned(out)
            }
        });
    }
    Ok(columns)
}

/// The samples at `idx`, inputs masked and normalised exactly as the
/// runtime leaf does it (f32 `mapminmax`, then widened), the (encoded)
/// `targets` normalised.
fn normalised(
    dataset: &Dataset,
    targets: &[&[f32]],
    mask: &InputMask,
    input: &MinMax,
    output: &MinMax,
    idx: impl ExactSizeIterator<Item = usize>,
) -> Result<Samples> {
    let kept: Vec<usize> = mask.kept().collect();
    let mut x = Vec::with_capacity(idx.len() * kept.len());
    let mut y = Vec::with_capacity(idx.len() * 3);
    let cols: Vec<&[f32]> = kept.iter().filter_map(|&k| dataset.input(k)).collect();
    for i in idx {
        for (c, col) in cols.iter().enumerate() {
            x.push(input.apply(c, col[i]).unwrap_or(0.0));
        }
        for (c, col) in targets.iter().enumerate() {
            y.push(output.apply(c, col[i]).unwrap_or(0.0));
        }
    }
    // Kept as f32, which they are: half the memory of f64 (10⁷ samples in one leaf).
    Samples::from_f32(x, y, kept.len(), 3)
}

/// Relative L2 error of the runtime leaf on the samples at `idx`, evaluated
/// with [`EvalOptions::reference`] (the same bits on every CPU), so that the
/// stop rules, and so the tree, do not depend on the training machine.
fn leaf_error(leaf: &Leaf, dataset: &Dataset, idx: &[usize]) -> Result<f64> {
    let cols = dataset.input_columns();
    let mut raw = vec![0.0f32; cols.len()];
    let mut acc = RelativeL2::default();
    for &i in idx {
        for (r, c) in raw.iter_mut().zip(&cols) {
            *r = c[i];
        }
        let predicted = leaf.eval_raw(EvalOptions::reference(), &raw)?;
        let reference = dataset.target_rgb(i).unwrap_or_default();
        acc.add(predicted, reference);
    }
    Ok(acc.value())
}

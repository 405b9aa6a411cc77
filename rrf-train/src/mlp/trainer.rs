//! The leaf trainer: dataset → normalisation, split, Levenberg-Marquardt
//! fit → [`rrf_core::model::Leaf`].

use rand::Rng;
use rand::seq::SliceRandom;
use rrf_core::{
    EvalOptions,
    data::{Dataset, RelativeL2},
    model::{InputMask, Leaf, MinMax, Mlp},
};

use super::{Initialisation, MlpProblem, Network, Samples};
use crate::error::{Result, TrainError};
use crate::{LevenbergMarquardt, Report};

/// Samples per weight below which [`TrainWarning::FewSamples`] is raised
/// (DESIGN §1: 8–10× as many samples as weights).
pub const SAMPLES_PER_WEIGHT: usize = 8;

/// Something a user should know about a fit that is not an error.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainWarning {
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
/// validation cost, or training cost without validation) is kept.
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
    /// Relative L2 error on the validation samples, if any.
    pub validation_error: Option<f64>,
    /// Dataset indices of the training samples.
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
        }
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

    fn validate(&self) -> Result<()> {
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

    /// Trains a leaf on `dataset`, drawing the split and the initial
    /// weights from `rng`.
    ///
    /// # Errors
    /// [`TrainError::TooFewSamples`] when the dataset has fewer samples
    /// than the network has weights; [`TrainError::InvalidParameter`] for an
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
        let targets: Vec<&[f32]> = (0..3).filter_map(|c| dataset.target(c)).collect();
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

        let mut order: Vec<usize> = (0..n).collect();
        order.shuffle(rng);
        let n_val = ((self.validation_fraction * n as f64).round() as usize).min(n - 1);
        let (val_idx, train_idx) = order.split_at(n_val);
        let (mut train_indices, mut validation_indices) = (train_idx.to_vec(), val_idx.to_vec());
        train_indices.sort_unstable();
        validation_indices.sort_unstable();

        let samples = |idx: &[usize]| normalised(dataset, &mask, &input_norm, &output_norm, idx);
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
                let (params, report) = self.solver.minimize_streaming(&mut problem, &initial)?;
                restart_costs.push(report.cost);
                let score = |r: &Report| r.validation_cost.unwrap_or(r.cost);
                if best.as_ref().is_none_or(|(_, b, _)| score(&report) < score(b)) {
                    best = Some((params, report, initial));
                }
            }
            members.push(best.expect("at least one restart"));
        }
        // One member averages to itself (same shape, same parameters).
        let fitted: Vec<&[f64]> = members.iter().map(|m| m.0.as_slice()).collect();
        let initial: Vec<&[f64]> = members.iter().map(|m| m.2.as_slice()).collect();
        let (network, parameters) = net.average(&fitted)?;
        let initial_parameters = net.average(&initial)?.1;
        let (member_parameters, member_reports): (Vec<Vec<f64>>, Vec<Report>) =
            members.into_iter().map(|m| (m.0, m.1)).unzip();
        let report = member_reports[0].clone();
        let mlp = Mlp::from_f64_parameters(network.n_in(), network.hidden(), 3, &parameters)?;
        let leaf = Leaf::new(mask, input_norm, output_norm, mlp)?;
        let train_error = leaf_error(&leaf, dataset, &train_indices)?;
        let validation_error =
            (!validation_indices.is_empty()).then(|| leaf_error(&leaf, dataset, &validation_indices)).transpose()?;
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
            train_indices,
            validation_indices,
            restart_costs,
            warnings,
        })
    }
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

/// The samples at `idx`, inputs masked and normalised exactly as the
/// runtime leaf does it (f32 `mapminmax`, then widened), targets normalised.
fn normalised(dataset: &Dataset, mask: &InputMask, input: &MinMax, output: &MinMax, idx: &[usize]) -> Result<Samples> {
    let kept: Vec<usize> = mask.kept().collect();
    let mut x = Vec::with_capacity(idx.len() * kept.len());
    let mut y = Vec::with_capacity(idx.len() * 3);
    let cols: Vec<&[f32]> = kept.iter().filter_map(|&k| dataset.input(k)).collect();
    let targets: Vec<&[f32]> = (0..3).filter_map(|c| dataset.target(c)).collect();
    for &i in idx {
        for (c, col) in cols.iter().enumerate() {
            x.push(f64::from(input.apply(c, col[i]).unwrap_or(0.0)));
        }
        for (c, col) in targets.iter().enumerate() {
            y.push(f64::from(output.apply(c, col[i]).unwrap_or(0.0)));
        }
    }
    Samples::new(x, y, kept.len(), 3)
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

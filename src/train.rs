//! Partitioned training: one kd-tree of leaf networks per object, each leaf
//! fitted by Levenberg-Marquardt, split where its errors exceed 5 %
//! (Ren et al. 2013 §5; seed report §4.1; DESIGN §1).

use std::io::{self, Write};
use std::path::Path;
use std::time::{Duration, Instant};

use rand::SeedableRng;
use rand::rngs::StdRng;
use rrf_core::{Aabb, CoreError, Dataset, Leaf, Mlp, Rrf, SceneRrf};
use rrf_kdtree::{BuildConfig, BuildError, FitOutcome, Fitter, StopReason};
use rrf_train::mlp::{MlpTrainer, TrainWarning};
use rrf_train::{LevenbergMarquardt, Termination, TraceEntry, TrainError};

/// Everything a partitioned training run can be told.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// A leaf stops splitting when its training and validation relative
    /// errors are both below this (default 0.05).
    pub error_threshold: f64,
    /// Deepest split level (default 8).
    pub max_depth: usize,
    /// The fewest samples a leaf may have; `None` (default) means
    /// `samples_per_weight` × the weights of a leaf network that reads every
    /// input.
    pub min_samples: Option<usize>,
    /// Nodes with more samples than this are split without being fitted
    /// (default `None`: every node is fitted, as the method describes). With
    /// targets too noisy for large nodes to reach `error_threshold`, their
    /// fits are wasted time and the model is the same without them
    /// ([`rrf_kdtree::BuildConfig::max_leaf_samples`]).
    pub max_leaf_samples: Option<usize>,
    /// Samples per network weight for the default minimum (default 10, the
    /// seed report's 8–10× rule).
    pub samples_per_weight: usize,
    /// Raw input dimensions the kd-tree may split (default the surface
    /// position, `[0, 1, 2]`; add 6..9 to split on the light position).
    pub split_dims: Vec<usize>,
    /// Raw input columns the model must not depend on (default none). For a
    /// scene of Lambertian materials the radiance leaving a point does not
    /// depend on the view direction, so `[3, 4, 5]` (`v`) removes three
    /// inputs that could only be over-fitted. Ignored columns are dropped
    /// from every leaf's input mask, like constant ones.
    pub ignore_columns: Vec<usize>,
    /// Hidden layer widths of every leaf network (default 20, 10).
    pub hidden: Vec<usize>,
    /// The Levenberg-Marquardt solver of each leaf (schedule, iteration and
    /// time limits, `max_fail`).
    pub solver: LevenbergMarquardt,
    /// Fraction of each leaf's samples held out for validation (default 0.3).
    pub validation_fraction: f64,
    /// L2 weight decay (default 0).
    pub weight_decay: f64,
    /// Initial weight draws per leaf, best kept (default 1).
    pub restarts: usize,
    /// Networks fitted per leaf and averaged into one wider network
    /// ([`MlpTrainer::with_ensemble`]; default 1). The minimum leaf size
    /// stays [`samples_per_weight`](Self::samples_per_weight) times one
    /// member's weights: every member fits the leaf's samples.
    pub ensemble: usize,
    /// Time for the whole run; once spent, nodes stop splitting and keep
    /// their fits (default none). A run that hits it is not reproducible.
    pub time_budget: Option<Duration>,
    /// Seed of every random choice (splits of samples, initial weights).
    pub seed: u64,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            error_threshold: 0.05,
            max_depth: 8,
            min_samples: None,
            max_leaf_samples: None,
            samples_per_weight: 10,
            split_dims: vec![0, 1, 2],
            ignore_columns: Vec::new(),
            hidden: Mlp::DEFAULT_HIDDEN.to_vec(),
            solver: LevenbergMarquardt::new().with_fallback(None),
            validation_fraction: 0.3,
            weight_decay: 0.0,
            restarts: 1,
            ensemble: 1,
            time_budget: None,
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// The fewest samples a leaf may have for raw inputs of `dim` columns:
    /// `min_samples`, or `samples_per_weight` × the weights of a leaf network
    /// that reads every input.
    #[must_use]
    pub fn leaf_min_samples(&self, dim: usize) -> usize {
        self.min_samples.unwrap_or_else(|| self.samples_per_weight * Mlp::parameter_count(dim, &self.hidden, 3))
    }
}

/// Why partitioned training failed. Poor fits are not errors: they are in
/// the [`TrainReport`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum PipelineError {
    /// The dataset or the model is invalid.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The configuration is invalid, or a leaf could not be trained at all.
    #[error(transparent)]
    Train(#[from] TrainError),
    /// The kd-tree build of an object failed.
    #[error("object {object}: {source}")]
    Build {
        /// The object id.
        object: u32,
        /// What failed.
        #[source]
        source: BuildError<TrainError>,
    },
    /// Rendering failed.
    #[error(transparent)]
    Scene(#[from] rrf_scene::SceneError),
    /// A configuration value is out of range.
    #[error("{parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
}

/// One leaf of the trained model.
#[derive(Debug, Clone, PartialEq)]
pub struct LeafRow {
    /// Object id.
    pub object: u32,
    /// Index of the leaf in its object's tree.
    pub leaf: usize,
    /// Number of splits above it.
    pub depth: usize,
    /// Its box in raw input space (the object's bounding box cut by the
    /// splits above it).
    pub bounds: Aabb,
    /// Samples it was trained and validated on.
    pub samples: usize,
    /// Relative L2 error on its training samples.
    pub train_error: f64,
    /// Relative L2 error on its validation samples (the training error when
    /// the validation fraction is 0).
    pub validation_error: f64,
    /// Levenberg-Marquardt iterations (accepted steps; of the first network
    /// with an ensemble).
    pub iterations: usize,
    /// How the solver stopped (the first network with an ensemble).
    pub termination: Termination,
    /// Why the leaf was not split further.
    pub stop: StopReason,
    /// Seconds spent fitting it.
    pub seconds: f64,
    /// Trainer warnings (too few samples per weight).
    pub warnings: Vec<TrainWarning>,
    /// The solver's error-against-time trace of the leaf's fit (costs on
    /// the normalised outputs; of the first network with an ensemble).
    pub trace: Vec<TraceEntry>,
    /// Samples held out for validation in the fit.
    pub validation_samples: usize,
}

/// What a partitioned training run did: every leaf, and the totals.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainReport {
    /// Every leaf, by object then leaf index.
    pub leaves: Vec<LeafRow>,
    /// Samples in the dataset.
    pub samples: usize,
    /// Objects (trees).
    pub objects: usize,
    /// Network weights in the model.
    pub weights: usize,
    /// Size of the model file in bytes.
    pub model_bytes: usize,
    /// Nodes fitted: the leaves and the inner nodes fitted before being split
    /// (all of them unless `max_leaf_samples` is set).
    pub nodes_fitted: usize,
    /// Wall-clock seconds of the run.
    pub wall_seconds: f64,
    /// The error threshold the run used.
    pub error_threshold: f64,
}

impl TrainReport {
    /// Number of leaves.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.leaves.len()
    }

    /// Leaves whose training and validation errors are both below the
    /// threshold.
    #[must_use]
    pub fn converged_leaves(&self) -> usize {
        self.leaves.iter().filter(|l| l.stop.converged()).count()
    }

    /// A one-line summary.
    #[must_use]
    pub fn summary(&self) -> String {
        format!(
            "{} samples, {} objects, {} leaves ({} below {:.0} %), {} weights, {} bytes, {} nodes fitted in {:.1} s",
            self.samples,
            self.objects,
            self.leaf_count(),
            self.converged_leaves(),
            100.0 * self.error_threshold,
            self.weights,
            self.model_bytes,
            self.nodes_fitted,
            self.wall_seconds
        )
    }

    /// Writes the per-leaf table as CSV: `object,leaf,depth,samples,
    /// train_error,validation_error,lm_iterations,termination,stop,seconds`,
    /// then `<column>_lo,<column>_hi` of the leaf's box for every raw input
    /// column (`px_lo,px_hi,…`).
    ///
    /// # Errors
    /// The writer's I/O errors.
    pub fn write_csv_to(&self, mut w: impl Write) -> io::Result<()> {
        let dim = self.leaves.first().map_or(0, |l| l.bounds.dim());
        let layout = rrf_core::Layout::new(dim.saturating_sub(rrf_core::GEOMETRY_ATTRIBUTES)).ok();
        write!(w, "object,leaf,depth,samples,train_error,validation_error,lm_iterations,termination,stop,seconds")?;
        for k in 0..dim {
            let name = layout.and_then(|l| l.column_name(k)).unwrap_or_else(|| format!("x{k}"));
            write!(w, ",{name}_lo,{name}_hi")?;
        }
        writeln!(w)?;
        for l in &self.leaves {
            write!(
                w,
                "{},{},{},{},{:e},{:e},{},{},{:?},{:.3}",
                l.object,
                l.leaf,
                l.depth,
                l.samples,
                l.train_error,
                l.validation_error,
                l.iterations,
                termination_name(&l.termination),
                l.stop,
                l.seconds
            )?;
            for (lo, hi) in l.bounds.min().iter().zip(l.bounds.max()) {
                write!(w, ",{lo:?},{hi:?}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    }

    /// Writes the per-leaf CSV atomically.
    ///
    /// # Errors
    /// [`CoreError::Io`] naming the path.
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), CoreError> {
        rrf_core::write_atomically(path.as_ref(), |f| {
            let mut w = io::BufWriter::new(f);
            self.write_csv_to(&mut w)?;
            w.flush()
        })
    }
}

/// The name of a termination without its data (`Converged`, `Stalled`, …).
fn termination_name(t: &Termination) -> String {
    let full = format!("{t:?}");
    full.split(|c: char| !c.is_alphanumeric() && c != '_').next().unwrap_or_default().to_owned()
}

/// A leaf's fit as the kd-tree build sees it.
struct LeafFit {
    leaf: Leaf,
    iterations: usize,
    termination: Termination,
    warnings: Vec<TrainWarning>,
    trace: Vec<TraceEntry>,
    validation_samples: usize,
}

/// Trains a leaf network on a node's samples with [`MlpTrainer`].
struct LeafFitter<'a> {
    data: &'a Dataset,
    trainer: &'a MlpTrainer,
    min_samples: usize,
}

impl Fitter for LeafFitter<'_> {
    type Fit = LeafFit;
    type Error = TrainError;

    fn min_samples(&self) -> usize {
        self.min_samples
    }

    fn fit(&self, indices: &[usize], seed: u64) -> Result<FitOutcome<LeafFit>, TrainError> {
        let subset = self.data.subset(indices)?;
        let t = self.trainer.train(&subset, &mut StdRng::seed_from_u64(seed))?;
        Ok(FitOutcome {
            train_error: t.train_error,
            validation_error: t.validation_error.unwrap_or(t.train_error),
            fit: LeafFit {
                leaf: t.leaf,
                iterations: t.report.iterations,
                termination: t.report.termination,
                warnings: t.warnings,
                trace: t.report.trace,
                validation_samples: t.validation_indices.len(),
            },
        })
    }
}

/// The dataset with the `ignore` columns set to 0: constant columns are
/// dropped from every leaf's input mask, so the model cannot depend on them.
fn without_columns(data: &Dataset, ignore: &[usize]) -> Result<Dataset, CoreError> {
    if ignore.is_empty() {
        return Ok(data.clone());
    }
    let layout = data.layout();
    let inputs = (0..layout.dim())
        .map(|k| if ignore.contains(&k) { vec![0.0; data.len()] } else { data.input(k).unwrap_or_default().to_vec() })
        .collect();
    let targets = [0, 1, 2].map(|c| data.target(c).unwrap_or_default().to_vec());
    Dataset::from_columns(layout, inputs, targets, data.objects().map(<[u32]>::to_vec))
}

/// Seed of an object's tree, so that objects do not share random streams.
fn object_seed(seed: u64, object: u32) -> u64 {
    seed ^ u64::from(object).wrapping_add(1).wrapping_mul(0xD1B5_4A32_D192_ED03)
}

/// Trains a partitioned RRF for every object of `dataset` (samples without an
/// object column form object 0): per object a kd-tree over its samples'
/// bounding box, each node fitted by [`MlpTrainer`] and split at the midpoint
/// of its longest side (among `config.split_dims`) until its training and
/// validation errors are both below `config.error_threshold`, it reaches
/// `config.max_depth`, or a split would leave fewer than the minimum samples.
///
/// The result depends only on the data and `config.seed`, not on the number
/// of threads (unless the time budget runs out).
///
/// # Errors
/// [`PipelineError::InvalidParameter`] for an empty dataset or invalid
/// settings; [`PipelineError::Train`] when a leaf cannot be trained at all
/// (e.g. fewer samples than weights); [`PipelineError::Build`] naming the
/// object whose build failed.
pub fn train_scene(dataset: &Dataset, config: &TrainConfig) -> Result<(SceneRrf, TrainReport), PipelineError> {
    let start = Instant::now();
    if dataset.is_empty() {
        return Err(PipelineError::InvalidParameter {
            parameter: "dataset",
            value: "0 samples".into(),
            reason: "there is nothing to train on",
        });
    }
    if config.samples_per_weight == 0 {
        return Err(PipelineError::InvalidParameter {
            parameter: "samples_per_weight",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    let layout = dataset.layout();
    if let Some(&k) = config.ignore_columns.iter().find(|&&k| k >= layout.dim()) {
        return Err(PipelineError::InvalidParameter {
            parameter: "ignore_columns",
            value: k.to_string(),
            reason: "past the last raw input column",
        });
    }
    let trainer = MlpTrainer::new()
        .with_hidden(&config.hidden)
        .with_solver(config.solver.clone())
        .with_validation_fraction(config.validation_fraction)
        .with_weight_decay(config.weight_decay)
        .with_restarts(config.restarts)
        .with_ensemble(config.ensemble);
    let min_samples = config.leaf_min_samples(layout.dim());

    let mut objects = Vec::new();
    let mut leaves = Vec::new();
    let mut nodes_fitted = 0;
    for (object, indices) in dataset.indices_by_object() {
        let data = without_columns(&dataset.subset(&indices)?, &config.ignore_columns)?;
        let columns = data.input_columns();
        let fitter = LeafFitter { data: &data, trainer: &trainer, min_samples };
        let build = BuildConfig {
            error_threshold: config.error_threshold,
            max_depth: config.max_depth,
            min_samples: Some(min_samples),
            max_leaf_samples: config.max_leaf_samples,
            split_dims: config.split_dims.clone(),
            time_budget: config.time_budget.map(|b| b.saturating_sub(start.elapsed())),
            seed: object_seed(config.seed, object),
        };
        let (tree, report) =
            rrf_kdtree::build(&columns, &fitter, &build).map_err(|source| PipelineError::Build { object, source })?;
        nodes_fitted += report.nodes_fitted;
        for (rep, fit) in report.leaves.iter().zip(tree.payloads()) {
            leaves.push(LeafRow {
                object,
                leaf: rep.payload,
                depth: rep.depth,
                bounds: rep.bounds.clone(),
                samples: rep.samples,
                train_error: rep.train_error,
                validation_error: rep.validation_error,
                iterations: fit.iterations,
                termination: fit.termination,
                stop: rep.stop,
                seconds: rep.seconds,
                warnings: fit.warnings.clone(),
                trace: fit.trace.clone(),
                validation_samples: fit.validation_samples,
            });
        }
        objects.push((object, Rrf::new(layout, tree.map(|f| f.leaf))?));
    }
    let scene = SceneRrf::new(layout, objects)?;
    let report = TrainReport {
        leaves,
        samples: dataset.len(),
        objects: scene.objects().len(),
        weights: scene.n_params(),
        model_bytes: scene.to_bytes()?.len(),
        nodes_fitted,
        wall_seconds: start.elapsed().as_secs_f64(),
        error_threshold: config.error_threshold,
    };
    Ok((scene, report))
}

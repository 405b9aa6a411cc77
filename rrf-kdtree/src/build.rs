//! Building a partition with the stop rule of the RRF method: fit each node,
//! keep it as a leaf when its fit is good enough, otherwise split its box at
//! the midpoint of its longest side (Ren et al. 2013 §5; seed report §4.1;
//! DESIGN §1). Optionally, nodes above a size are split without a fit
//! ([`BuildConfig::max_leaf_samples`]).

use std::time::{Duration, Instant};

use crate::{Aabb, KdTree, KdTreeError, Partition};

/// What the build asks of a leaf model: fit a subset of the samples and say
/// how well the fit does.
///
/// The fitter owns the samples; the build only passes indices into them.
/// It must be `Sync` because sibling subtrees may be fitted in parallel.
pub trait Fitter: Sync {
    /// The fitted model of a node (a leaf's payload).
    type Fit: Send;
    /// Why a fit could not be made at all (invalid input, not a poor fit).
    type Error: std::error::Error + Send;

    /// The fewest samples a fit needs; the build never creates a child with
    /// fewer (for an RRF leaf: about 10 × the network's weights).
    fn min_samples(&self) -> usize;

    /// Fits the samples `indices` (in increasing order). `seed` is derived
    /// from the build's seed and the node's position in the tree, so the
    /// result is reproducible whatever the thread count.
    ///
    /// # Errors
    /// Whatever keeps the fitter from producing any fit.
    fn fit(&self, indices: &[usize], seed: u64) -> Result<FitOutcome<Self::Fit>, Self::Error>;

    /// Called once a node has become a leaf (from the thread that fitted
    /// it), so that a caller can show progress: the leaves' samples add up
    /// to all the samples when the build ends. Does nothing by default.
    fn leaf_done(&self, _report: &LeafReport) {}

    /// Whether the node may be split on `dim` into the samples `below` and
    /// `above` (both at least the minimum size already); a refused split
    /// makes the build try the next side. Accepts every split by default;
    /// an RRF fitter refuses splits on the light position that would leave
    /// a child too few distinct lights to validate on unseen ones.
    fn accepts_split(&self, _dim: usize, _below: &[usize], _above: &[usize]) -> bool {
        true
    }
}

/// A node's fit and its errors (relative L2, DESIGN §3).
#[derive(Debug, Clone, PartialEq)]
pub struct FitOutcome<F> {
    /// The model.
    pub fit: F,
    /// Relative error on the samples it was trained on.
    pub train_error: f64,
    /// Relative error on the held-out samples of the node.
    pub validation_error: f64,
    /// The relative error that a perfect model would show on the training
    /// samples because of their targets' own estimator noise (0 when the
    /// samples carry no variance).
    pub train_noise: f64,
    /// The same on the validation samples.
    pub validation_noise: f64,
}

impl<F> FitOutcome<F> {
    /// The training error with the targets' noise taken out in quadrature,
    /// `√max(0, e² − noise²)`: the part of the error that is the model's.
    #[must_use]
    pub fn train_signal_error(&self) -> f64 {
        signal_error(self.train_error, self.train_noise)
    }

    /// The validation error with the targets' noise taken out in quadrature.
    #[must_use]
    pub fn validation_signal_error(&self) -> f64 {
        signal_error(self.validation_error, self.validation_noise)
    }
}

/// `√max(0, error² − noise²)`: an error against noisy targets with the
/// targets' own noise (independent of the model's error) subtracted.
#[must_use]
pub fn signal_error(error: f64, noise: f64) -> f64 {
    (error * error - noise * noise).max(0.0).sqrt()
}

/// Parameters of [`build`].
#[derive(Debug, Clone, PartialEq)]
pub struct BuildConfig {
    /// A node whose training **and** validation errors are both below this
    /// becomes a leaf (default 0.05, the method's 5 %). The errors compared
    /// are those of the model, with the targets' noise taken out in
    /// quadrature ([`FitOutcome::train_signal_error`]): a leaf at the noise
    /// floor of its data cannot do better by being split.
    pub error_threshold: f64,
    /// Nodes at this depth become leaves (default 12).
    pub max_depth: usize,
    /// The fewest samples a child may have; `None` (default) asks the
    /// fitter ([`Fitter::min_samples`]).
    pub min_samples: Option<usize>,
    /// A node with more samples than this is split without being fitted,
    /// as if its fit had missed the threshold (default `None`: every node
    /// is fitted). When the targets are noisy enough that no node of that
    /// size can reach the threshold, those fits only cost time: the tree is
    /// the same. A node that cannot be split (depth, minimum samples, time
    /// budget) is fitted and kept as a leaf whatever its size.
    pub max_leaf_samples: Option<usize>,
    /// The dimensions whose sides may be split (default `[0, 1, 2]`, the
    /// surface position of an RRF input).
    pub split_dims: Vec<usize>,
    /// Where along the chosen side a node is cut, as a fraction of the side
    /// from its lower end (default 0.5, the seed's midpoint; in `(0, 1)`).
    /// Two trees cut at different fractions have their seams in different
    /// places.
    pub split_at: f64,
    /// Once this much time has passed, nodes stop splitting and keep their
    /// fit as a leaf (default: no limit). A build that hits the budget is not
    /// reproducible, since where it stops depends on the machine.
    pub time_budget: Option<Duration>,
    /// Seed from which every node's fitting seed is derived.
    pub seed: u64,
}

impl Default for BuildConfig {
    fn default() -> Self {
        Self {
            error_threshold: 0.05,
            max_depth: 12,
            min_samples: None,
            max_leaf_samples: None,
            split_dims: vec![0, 1, 2],
            split_at: 0.5,
            time_budget: None,
            seed: 0,
        }
    }
}

/// Why a node became a leaf.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// Training and validation errors (less the targets' noise) are below
    /// the threshold.
    Converged,
    /// The node is at the maximum depth.
    MaxDepth,
    /// Every split of a side with non-zero extent would leave a child with
    /// fewer samples than the minimum (this covers duplicated points and
    /// halves that would be empty).
    MinSamples,
    /// The time budget ran out.
    TimeBudget,
}

impl StopReason {
    /// Whether the leaf met the error threshold.
    #[must_use]
    pub fn converged(self) -> bool {
        self == StopReason::Converged
    }

    /// The reason's name, as reports and CSV files print it
    /// (`"Converged"`, `"MaxDepth"`, `"MinSamples"`, `"TimeBudget"`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            StopReason::Converged => "Converged",
            StopReason::MaxDepth => "MaxDepth",
            StopReason::MinSamples => "MinSamples",
            StopReason::TimeBudget => "TimeBudget",
        }
    }
}

/// What the build did at one leaf.
#[derive(Debug, Clone, PartialEq)]
pub struct LeafReport {
    /// Index of the leaf's payload in the tree.
    pub payload: usize,
    /// Number of splits above it.
    pub depth: usize,
    /// The leaf's box: the root box cut by the splits above it.
    pub bounds: Aabb,
    /// Number of samples in the leaf.
    pub samples: usize,
    /// Relative training error of its fit.
    pub train_error: f64,
    /// Relative validation error of its fit.
    pub validation_error: f64,
    /// The training samples' noise floor ([`FitOutcome::train_noise`]).
    pub train_noise: f64,
    /// The validation samples' noise floor ([`FitOutcome::validation_noise`]).
    pub validation_noise: f64,
    /// Why it was not split further.
    pub stop: StopReason,
    /// Seconds spent fitting it.
    pub seconds: f64,
}

/// What the whole build did.
#[derive(Debug, Clone, PartialEq)]
pub struct BuildReport {
    /// One entry per leaf, in payload order.
    pub leaves: Vec<LeafReport>,
    /// Number of nodes fitted: the leaves, and the inner nodes that were
    /// fitted before being split (all of them unless
    /// [`BuildConfig::max_leaf_samples`] is set).
    pub nodes_fitted: usize,
    /// Seconds spent fitting all nodes (summed over threads).
    pub fit_seconds: f64,
    /// Wall-clock seconds of the build.
    pub wall_seconds: f64,
}

/// Why a build failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError<E: std::error::Error + 'static> {
    /// The points or the configuration are invalid.
    #[error(transparent)]
    Tree(#[from] KdTreeError),
    /// A configuration value is out of range.
    #[error("build parameter {parameter}: {reason}")]
    Config {
        /// The parameter.
        parameter: &'static str,
        /// The rule it breaks.
        reason: String,
    },
    /// The fitter failed on a node.
    #[error("fitting a node of {samples} samples at depth {depth} failed: {source}")]
    Fit {
        /// Depth of the node.
        depth: usize,
        /// Its number of samples.
        samples: usize,
        /// The fitter's error.
        #[source]
        source: E,
    },
}

/// Mixes a parent's seed with a child's side (SplitMix64's finaliser), so
/// that every node has a seed fixed by its position in the tree.
fn child_seed(seed: u64, side: u64) -> u64 {
    let mut z = seed ^ (side.wrapping_add(1)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

struct Ctx<'a, F> {
    columns: &'a [&'a [f32]],
    fitter: &'a F,
    config: &'a BuildConfig,
    min_samples: usize,
    start: Instant,
}

/// The result of [`build`]: the tree and the report, or why it failed.
pub type BuildResult<F> = Result<(KdTree<<F as Fitter>::Fit>, BuildReport), BuildError<<F as Fitter>::Error>>;

/// A built subtree: its partition and its leaves' reports in pre-order.
type Subtree<P, E> = Result<(Partition<P>, Vec<LeafReport>, usize, f64), BuildError<E>>;

/// Builds a partition of the points whose coordinates are `columns[d][i]`
/// (structure of arrays, one column per dimension), asking `fitter` for a
/// fit of every node (but those above `config.max_leaf_samples`, which are
/// split unfitted when they can be).
///
/// The root box is the points' bounding box. A node becomes a leaf when its
/// errors are both below `config.error_threshold`, at `config.max_depth`,
/// when the time budget is spent, or when no split leaves both children
/// with at least the minimum number of samples. Otherwise its box is cut at
/// the midpoint (or `config.split_at`) of its longest side among `config.split_dims` (ties go to
/// the lower dimension); if that cut leaves a child too small, the next
/// longest side is tried. Samples are routed exactly as
/// [`KdTree::find`] routes points (`x < mid` below, otherwise above), so a
/// leaf's samples are the ones its lookups reach.
///
/// The result depends only on the inputs and `config.seed`, not on the
/// number of threads (with the `rayon` feature, sibling subtrees are built
/// in parallel), unless the time budget runs out.
///
/// # Errors
/// [`BuildError::Tree`] for no points, columns of unequal length or a
/// non-finite coordinate; [`BuildError::Config`] for a split dimension out
/// of range or an invalid threshold; [`BuildError::Fit`] when the fitter
/// fails on a node.
pub fn build<F: Fitter>(columns: &[&[f32]], fitter: &F, config: &BuildConfig) -> BuildResult<F> {
    let start = Instant::now();
    let n = columns.first().map_or(0, |c| c.len());
    if columns.is_empty() {
        return Err(KdTreeError::ZeroDimension.into());
    }
    if let Some(c) = columns.iter().find(|c| c.len() != n) {
        return Err(KdTreeError::DimensionMismatch { what: "point column", expected: n, found: c.len() }.into());
    }
    if let Some(&d) = config.split_dims.iter().find(|&&d| d >= columns.len()) {
        return Err(BuildError::Config {
            parameter: "split_dims",
            reason: format!("dimension {d} is out of range for {} dimensions", columns.len()),
        });
    }
    if config.split_dims.is_empty() {
        return Err(BuildError::Config { parameter: "split_dims", reason: "at least one dimension is needed".into() });
    }
    if !(config.split_at > 0.0 && config.split_at < 1.0) {
        return Err(BuildError::Config {
            parameter: "split_at",
            reason: format!("{} must lie strictly between 0 and 1", config.split_at),
        });
    }
    if config.error_threshold.is_nan() || config.error_threshold < 0.0 {
        return Err(BuildError::Config {
            parameter: "error_threshold",
            reason: format!("{} must be a non-negative number", config.error_threshold),
        });
    }
    if n == 0 {
        return Err(BuildError::Config { parameter: "points", reason: "there are no points".into() });
    }
    for (axis, c) in columns.iter().enumerate() {
        if let Some(&x) = c.iter().find(|x| !x.is_finite()) {
            return Err(KdTreeError::InvalidBounds { axis, min: x, max: x }.into());
        }
    }
    let bounds = Aabb::enclosing_columns(columns)?;
    let ctx = Ctx {
        columns,
        fitter,
        config,
        min_samples: config.min_samples.unwrap_or_else(|| fitter.min_samples()).max(1),
        start,
    };
    let indices: Vec<usize> = (0..n).collect();
    let (partition, mut leaves, nodes_fitted, fit_seconds) = node(&ctx, indices, bounds.clone(), 0, config.seed)?;
    for (i, leaf) in leaves.iter_mut().enumerate() {
        leaf.payload = i;
    }
    let tree = KdTree::from_partition(bounds, partition)?;
    let wall_seconds = start.elapsed().as_secs_f64();
    Ok((tree, BuildReport { leaves, nodes_fitted, fit_seconds, wall_seconds }))
}

fn node<F: Fitter>(
    ctx: &Ctx<'_, F>,
    indices: Vec<usize>,
    bounds: Aabb,
    depth: usize,
    seed: u64,
) -> Subtree<F::Fit, F::Error> {
    let at_max_depth = depth >= ctx.config.max_depth;
    let out_of_time = || ctx.config.time_budget.is_some_and(|b| ctx.start.elapsed() >= b);
    if ctx.config.max_leaf_samples.is_some_and(|m| indices.len() > m)
        && !at_max_depth
        && !out_of_time()
        && let Some(split) = choose_split(ctx, &indices, &bounds)
    {
        return children(ctx, split, bounds, depth, seed, 0.0, 0);
    }
    let t = Instant::now();
    let outcome =
        ctx.fitter.fit(&indices, seed).map_err(|source| BuildError::Fit { depth, samples: indices.len(), source })?;
    let seconds = t.elapsed().as_secs_f64();
    let thr = ctx.config.error_threshold;
    let stop = if outcome.train_signal_error() < thr && outcome.validation_signal_error() < thr {
        Some(StopReason::Converged)
    } else if at_max_depth {
        Some(StopReason::MaxDepth)
    } else if out_of_time() {
        Some(StopReason::TimeBudget)
    } else {
        None
    };
    let split = if stop.is_none() { choose_split(ctx, &indices, &bounds) } else { None };
    let Some(split) = split else {
        let report = LeafReport {
            payload: 0,
            depth,
            bounds,
            samples: indices.len(),
            train_error: outcome.train_error,
            validation_error: outcome.validation_error,
            train_noise: outcome.train_noise,
            validation_noise: outcome.validation_noise,
            stop: stop.unwrap_or(StopReason::MinSamples),
            seconds,
        };
        ctx.fitter.leaf_done(&report);
        return Ok((Partition::Leaf(outcome.fit), vec![report], 1, seconds));
    };
    drop(outcome);
    children(ctx, split, bounds, depth, seed, seconds, 1)
}

/// Builds the two children of a node split by `split`, adding the node's
/// own fitting time and count (`seconds`, `fitted`: 0 when it was not fitted).
fn children<F: Fitter>(
    ctx: &Ctx<'_, F>,
    (dim, value, below, above): (usize, f32, Vec<usize>, Vec<usize>),
    bounds: Aabb,
    depth: usize,
    seed: u64,
    seconds: f64,
    fitted: usize,
) -> Subtree<F::Fit, F::Error> {
    let mut lower = bounds.clone();
    let mut upper = bounds;
    lower.set_max(dim, value);
    upper.set_min(dim, value);
    let (b, a) = join(
        || node(ctx, below, lower, depth + 1, child_seed(seed, 0)),
        || node(ctx, above, upper, depth + 1, child_seed(seed, 1)),
    );
    let (pb, mut lb, nb, sb) = b?;
    let (pa, la, na, sa) = a?;
    lb.extend(la);
    Ok((Partition::split(dim, value, pb, pa), lb, nb + na + fitted, sb + sa + seconds))
}

/// The split of `bounds` to use, with the samples below and above it.
fn choose_split<F: Fitter>(
    ctx: &Ctx<'_, F>,
    indices: &[usize],
    bounds: &Aabb,
) -> Option<(usize, f32, Vec<usize>, Vec<usize>)> {
    let mut dims: Vec<usize> = ctx.config.split_dims.clone();
    dims.sort_by(|&a, &b| {
        let ea = f64::from(bounds.max()[a]) - f64::from(bounds.min()[a]);
        let eb = f64::from(bounds.max()[b]) - f64::from(bounds.min()[b]);
        eb.total_cmp(&ea).then(a.cmp(&b))
    });
    dims.dedup();
    for d in dims {
        let (lo, hi) = (bounds.min()[d], bounds.max()[d]);
        let value = if ctx.config.split_at == 0.5 {
            ((f64::from(lo) + f64::from(hi)) / 2.0) as f32
        } else {
            (f64::from(lo) + ctx.config.split_at * (f64::from(hi) - f64::from(lo))) as f32
        };
        // A side too thin for f32 to hold a cut strictly inside it cannot be
        // split.
        if !(lo < value && value <= hi) {
            continue;
        }
        let col = ctx.columns[d];
        let (below, above): (Vec<usize>, Vec<usize>) = indices.iter().partition(|&&i| col[i] < value);
        if below.len() >= ctx.min_samples
            && above.len() >= ctx.min_samples
            && ctx.fitter.accepts_split(d, &below, &above)
        {
            return Some((d, value, below, above));
        }
    }
    None
}

#[cfg(feature = "rayon")]
fn join<A: Send, B: Send>(a: impl FnOnce() -> A + Send, b: impl FnOnce() -> B + Send) -> (A, B) {
    rayon::join(a, b)
}

#[cfg(not(feature = "rayon"))]
fn join<A, B>(a: impl FnOnce() -> A, b: impl FnOnce() -> B) -> (A, B) {
    (a(), b())
}

//! What a partitioned training run can be told: the kd-tree build and the
//! leaf trainer, composed.

use rrf_core::model::Mlp;
use rrf_kdtree::BuildConfig;

use crate::mlp::MlpTrainer;

/// Everything a partitioned training run ([`super::train_scene`]) can be
/// told: the kd-tree build of each object and the trainer of each leaf.
///
/// ```
/// use rrf_core::Layout;
/// use rrf_train::TrainConfig;
///
/// let mut config = TrainConfig::default();
/// config.build.max_depth = 6;
/// config.build.split_dims = vec![0, 1, 2, Layout::LIGHT, Layout::LIGHT + 1, Layout::LIGHT + 2];
/// config.leaf = config.leaf.with_ensemble(2).with_ignored_inputs(Layout::VIEW..Layout::VIEW + 3);
/// config.samples_per_weight = 6;
/// assert_eq!(config.leaf_min_samples(15), 6 * (16 * 20 + 21 * 10 + 11 * 3));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// The build of every object's kd-tree: the error threshold (5 %), the
    /// depth limit (default 8 here), the leaf sizes, the dimensions it may
    /// split (default the surface position; add [`rrf_core::Layout::LIGHT`]
    /// and [`rrf_core::Layout::NORMAL`] and the columns after them to split
    /// on the light position and the normal), the time budget of the whole
    /// run and the run's seed. Each object gets its own seed derived from
    /// `build.seed` and the part of the budget still left.
    /// `build.min_samples: None` means [`TrainConfig::leaf_min_samples`].
    pub build: BuildConfig,
    /// The trainer of every node's network: shape, solver, validation
    /// fraction, weight decay, restarts, ensemble, ignored inputs.
    pub leaf: MlpTrainer,
    /// Samples per network weight for the default minimum leaf size
    /// (default 10, the seed report's 8–10× rule).
    pub samples_per_weight: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            build: BuildConfig { max_depth: 8, ..BuildConfig::default() },
            leaf: MlpTrainer::new(),
            samples_per_weight: 10,
        }
    }
}

impl TrainConfig {
    /// The fewest samples a leaf may have for raw inputs of `dim` columns:
    /// `build.min_samples`, or `samples_per_weight` × the weights of one leaf
    /// network that reads every input (with an ensemble every member fits
    /// all of the leaf's samples, so the rule is per member).
    #[must_use]
    pub fn leaf_min_samples(&self, dim: usize) -> usize {
        self.build
            .min_samples
            .unwrap_or_else(|| self.samples_per_weight * Mlp::parameter_count(dim, self.leaf.hidden(), 3))
    }
}

//! What a partitioned training run can be told: the kd-tree build and the
//! leaf trainer, composed.

use rrf_core::Layout;
use rrf_core::data::Dataset;
use rrf_core::glam::Vec3;
use rrf_core::model::{Mlp, OutputEncoding};
use rrf_kdtree::BuildConfig;

use crate::mlp::{MIN_HOLDOUT_LIGHTS, MlpTrainer};

/// Levenberg-Marquardt iterations per leaf fit in [`TrainConfig::default`].
pub const DEFAULT_MAX_ITERATIONS: usize = 60;

/// Whether the leaves' networks read the view direction `v`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ViewInput {
    /// Where every sample was seen from one eye ([`super::common_eye`]:
    /// per-pixel samples through one fixed camera), the networks read the
    /// direction toward that eye, computed from the position, in place of
    /// `v`, and the model records the eye as its view anchor
    /// ([`rrf_core::Rrf::with_view_anchor`]; `docs/experiments.md`, "A view
    /// anchor for per-pixel data"). Otherwise `v` is left out when every
    /// material parameter of the samples is a diffuse albedo (the meaning
    /// rrf-scene records for Lambertian scenes, whose outgoing radiance does
    /// not depend on `v`) and read where not. An explicit
    /// [`MlpTrainer::with_ignored_inputs`] list wins.
    #[default]
    Auto,
    /// Always read (unless ignored explicitly).
    Keep,
    /// Always left out.
    Ignore,
}

/// Everything a partitioned training run ([`super::train_scene`]) can be
/// told: the kd-tree build of each object and the trainer of each leaf.
///
/// The defaults are the main job's (`docs/experiments.md`, "The default
/// preset"), so that `rrf train` on a user's samples gets its quality.
///
/// ```
/// use rrf_core::Layout;
/// use rrf_train::{TrainConfig, ViewInput};
///
/// let mut config = TrainConfig::default();
/// assert_eq!(config.leaf.ensemble(), 2);
/// config.build.max_depth = 8;
/// config.build.split_dims = vec![0, 1, 2, Layout::LIGHT, Layout::LIGHT + 1, Layout::LIGHT + 2];
/// config.view = ViewInput::Ignore;
/// config.samples_per_weight = 10;
/// assert_eq!(config.leaf_min_samples(15), 10 * (16 * 20 + 21 * 10 + 11 * 3));
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TrainConfig {
    /// The build of every object's kd-tree: the error threshold (5 %, on
    /// errors less the targets' noise), the depth limit, the leaf sizes, the
    /// dimensions it may split, the time budget of the whole run (a bound
    /// on its wall time: fits stop by it too) and the run's seed. Each
    /// object gets its own seed derived from `build.seed` and the part of
    /// the budget still left. `build.min_samples: None` means
    /// [`TrainConfig::leaf_min_samples`]; `build.max_leaf_samples: None`
    /// means [`TrainConfig::split_unfitted_above`].
    pub build: BuildConfig,
    /// The trainer of every node's network: shape, solver, validation
    /// fraction and how it is held out, weight decay, restarts, ensemble,
    /// ignored inputs, output encoding (the cube root of the radiance by
    /// default), iterations per fit ([`DEFAULT_MAX_ITERATIONS`] by default).
    pub leaf: MlpTrainer,
    /// Samples per network weight for the default minimum leaf size.
    pub samples_per_weight: usize,
    /// Nodes with more than this many times the minimum leaf size are split
    /// without being fitted, unless `build.max_leaf_samples` is set; `None`
    /// fits every node.
    pub split_unfitted_above: Option<usize>,
    /// A split on a light coordinate must leave each child at least this
    /// many distinct light positions, so that each can hold whole lights out
    /// for validation.
    pub min_split_lights: usize,
    /// Whether the networks read the view direction.
    pub view: ViewInput,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            build: BuildConfig {
                // The main job's measured choice at its 196 608 samples (docs/experiments.md).
                max_depth: 6,
                // Surface position, light position and normal: a block's faces get
                // leaves of their own, where the indirect light is smooth.
                split_dims: [Layout::POSITION, Layout::LIGHT, Layout::NORMAL]
                    .into_iter()
                    .flat_map(|first| first..first + 3)
                    .collect(),
                ..BuildConfig::default()
            },
            // Two averaged networks vary less against noisy targets than one; fitting the cube root
            // of the radiance lowered the main job's held-out errors most (docs/experiments.md).
            leaf: MlpTrainer::new()
                .with_ensemble(2)
                .with_output_encoding(OutputEncoding::Cbrt)
                // Cube-root fits stop later (up to 169 iterations on seed 1): 60 kept the errors and the 4-minute run.
                .with_solver(MlpTrainer::new().solver().clone().with_max_iterations(DEFAULT_MAX_ITERATIONS)),
            // Below the seed's 8–10: two averaged networks over-fit less, so leaves may be smaller.
            samples_per_weight: 6,
            // Nodes that large never reached the threshold: their fits only cost time.
            split_unfitted_above: Some(2),
            // Each child keeps twice the lights one fit needs to hold some out.
            min_split_lights: 2 * MIN_HOLDOUT_LIGHTS,
            view: ViewInput::Auto,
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

    /// The nodes above this size are split unfitted: `build.max_leaf_samples`,
    /// or [`TrainConfig::split_unfitted_above`] × the minimum leaf size.
    #[must_use]
    pub fn max_leaf_samples(&self, dim: usize) -> Option<usize> {
        self.build
            .max_leaf_samples
            .or_else(|| self.split_unfitted_above.map(|f| f.saturating_mul(self.leaf_min_samples(dim))))
    }

    /// The view anchor the model gets for `dataset` ([`ViewInput::Auto`]
    /// with one eye, and no explicit list of ignored inputs), `None` where
    /// its networks read `v` or leave it out.
    #[must_use]
    pub fn view_anchor(&self, dataset: &Dataset) -> Option<Vec3> {
        (self.view == ViewInput::Auto && self.leaf.ignored_inputs().is_empty())
            .then(|| super::common_eye(dataset))
            .flatten()
    }

    /// Whether the networks leave the view direction out for `dataset`
    /// ([`ViewInput`]); an explicit list of ignored inputs wins.
    #[must_use]
    pub fn ignores_view(&self, dataset: &Dataset) -> bool {
        let view = Layout::VIEW..Layout::VIEW + 3;
        if !self.leaf.ignored_inputs().is_empty() {
            return view.clone().all(|k| self.leaf.ignored_inputs().contains(&k));
        }
        match self.view {
            ViewInput::Keep => false,
            ViewInput::Ignore => true,
            ViewInput::Auto => {
                let params = dataset.material_params();
                // The eye (a pass over the samples) is looked for only where it decides.
                !params.is_empty()
                    && params.iter().all(|p| p.meaning.starts_with("diffuse albedo"))
                    && self.view_anchor(dataset).is_none()
            }
        }
    }

    /// The leaf trainer for `dataset`: [`TrainConfig::leaf`] with the view
    /// direction left out where [`TrainConfig::ignores_view`] says so.
    #[must_use]
    pub fn leaf_for(&self, dataset: &Dataset) -> MlpTrainer {
        if self.leaf.ignored_inputs().is_empty() && self.ignores_view(dataset) {
            self.leaf.clone().with_ignored_inputs(Layout::VIEW..Layout::VIEW + 3)
        } else {
            self.leaf.clone()
        }
    }
}

//! The kd-tree build's fitter: one leaf network per node, by the MLP
//! trainer.

use std::borrow::Cow;

use rand::SeedableRng;
use rand::rngs::StdRng;
use rrf_core::{Layout, data::Dataset, model::Leaf};
use rrf_kdtree::{FitOutcome, Fitter, LeafReport};

use crate::mlp::{MlpTrainer, TrainWarning, distinct_lights};
use crate::{Termination, TraceEntry, TrainError};

/// A node's fit as the kd-tree build sees it.
pub(super) struct LeafFit {
    pub leaf: Leaf,
    pub iterations: usize,
    pub termination: Termination,
    pub warnings: Vec<TrainWarning>,
    pub trace: Vec<TraceEntry>,
    pub validation_samples: usize,
    pub validation_lights: usize,
    pub train_noise: Option<f64>,
    pub validation_noise: Option<f64>,
    pub refit_iterations: Option<usize>,
}

/// Trains a leaf network on a node's samples with [`MlpTrainer`], and
/// reports the samples of every finished leaf to `progress`.
pub(super) struct LeafFitter<'a> {
    pub data: &'a Dataset,
    pub trainer: &'a MlpTrainer,
    pub min_samples: usize,
    /// Each sample's light position as a group id.
    pub lights: &'a [u32],
    /// The fewest distinct lights a child of a split on a light coordinate
    /// may keep.
    pub min_split_lights: usize,
    pub progress: &'a (dyn Fn(usize) + Sync),
}

impl Fitter for LeafFitter<'_> {
    type Fit = LeafFit;
    type Error = TrainError;

    fn min_samples(&self) -> usize {
        self.min_samples
    }

    fn fit(&self, indices: &[usize], seed: u64) -> Result<FitOutcome<LeafFit>, TrainError> {
        // A node of every sample in order (a root) is the data itself: no copy.
        let whole = indices.len() == self.data.len() && indices.iter().enumerate().all(|(k, &i)| k == i);
        let subset = if whole { Cow::Borrowed(self.data) } else { Cow::Owned(self.data.subset(indices)?) };
        let t = self.trainer.train(&subset, &mut StdRng::seed_from_u64(seed))?;
        Ok(FitOutcome {
            train_error: t.train_error,
            validation_error: t.validation_error.unwrap_or(t.train_error),
            train_noise: t.train_noise.unwrap_or(0.0),
            validation_noise: t.validation_noise.or(t.train_noise).unwrap_or(0.0),
            fit: LeafFit {
                leaf: t.leaf,
                iterations: t.report.iterations,
                termination: t.report.termination,
                warnings: t.warnings,
                trace: t.report.trace,
                validation_samples: t.validation_indices.len(),
                validation_lights: t.validation_lights,
                train_noise: t.train_noise,
                validation_noise: t.validation_noise,
                refit_iterations: t.refit_reports.first().map(|r| r.iterations),
            },
        })
    }

    fn leaf_done(&self, report: &LeafReport) {
        (self.progress)(report.samples);
    }

    fn accepts_split(&self, dim: usize, below: &[usize], above: &[usize]) -> bool {
        !(Layout::LIGHT..Layout::LIGHT + 3).contains(&dim)
            || (distinct_lights(self.lights, below) >= self.min_split_lights
                && distinct_lights(self.lights, above) >= self.min_split_lights)
    }
}

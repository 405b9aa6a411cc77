//! The kd-tree build's fitter: one leaf network per node, by the MLP
//! trainer.

use rand::SeedableRng;
use rand::rngs::StdRng;
use rrf_core::{data::Dataset, model::Leaf};
use rrf_kdtree::{FitOutcome, Fitter, LeafReport};

use crate::mlp::{MlpTrainer, TrainWarning};
use crate::{Termination, TraceEntry, TrainError};

/// A node's fit as the kd-tree build sees it.
pub(super) struct LeafFit {
    pub leaf: Leaf,
    pub iterations: usize,
    pub termination: Termination,
    pub warnings: Vec<TrainWarning>,
    pub trace: Vec<TraceEntry>,
    pub validation_samples: usize,
}

/// Trains a leaf network on a node's samples with [`MlpTrainer`], and
/// reports the samples of every finished leaf to `progress`.
pub(super) struct LeafFitter<'a> {
    pub data: &'a Dataset,
    pub trainer: &'a MlpTrainer,
    pub min_samples: usize,
    pub progress: &'a (dyn Fn(usize) + Sync),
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

    fn leaf_done(&self, report: &LeafReport) {
        (self.progress)(report.samples);
    }
}

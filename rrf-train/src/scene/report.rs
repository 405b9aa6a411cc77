//! What a partitioned training run did, leaf by leaf.

use std::io::{self, Write};
use std::path::Path;

use rrf_core::{CoreError, Layout, model::LeafStats, rrf_kdtree::Aabb};
use rrf_kdtree::StopReason;

use crate::mlp::TrainWarning;
use crate::{Termination, TraceEntry};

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
    /// Distinct light positions among them.
    pub validation_lights: usize,
    /// The training samples' noise floor: the relative error a perfect model
    /// would show against their targets' own noise
    /// ([`crate::mlp::noise_floor`]); `None` without variances.
    pub train_noise: Option<f64>,
    /// The validation samples' noise floor.
    pub validation_noise: Option<f64>,
    /// The time budget stopped the fit early (or left it only
    /// [`crate::mlp::ITERATIONS_PAST_DEADLINE`] iterations).
    pub budget_cut: bool,
    /// The iterations of the fit's repetition on all the leaf's samples
    /// ([`crate::mlp::Refit`]; of the first network with an ensemble), if
    /// it was repeated.
    pub refit_iterations: Option<usize>,
}

impl LeafRow {
    /// What the model file keeps of the row ([`rrf_core::model::LeafStats`]):
    /// sample counts, errors, the validation noise floor, the stop reason and
    /// the budget flag (not the timings, so the file does not depend on the
    /// machine). An error that is not finite (a leaf whose references are
    /// all zero) is kept as `f64::MAX`.
    #[must_use]
    pub fn stats(&self) -> LeafStats {
        let finite = |e: f64| if e.is_finite() { e } else { f64::MAX };
        let held = self.validation_samples > 0;
        LeafStats {
            samples: self.samples as u64,
            validation_samples: self.validation_samples as u64,
            train_error: finite(self.train_error),
            validation_error: held.then(|| finite(self.validation_error)),
            noise_floor: if held { self.validation_noise } else { None },
            stop: self.stop.name().to_owned(),
            budget_cut: self.budget_cut,
        }
    }

    /// The validation error with the noise floor taken out in quadrature
    /// ([`rrf_kdtree::signal_error`]): the model's part of it.
    #[must_use]
    pub fn validation_signal_error(&self) -> f64 {
        rrf_kdtree::signal_error(self.validation_error, self.validation_noise.unwrap_or(0.0))
    }

    /// Whether the leaf is limited by its data rather than its model: its
    /// validation error is within 1.25× its noise floor (the model's own
    /// part is below 75 % of the noise).
    #[must_use]
    pub fn at_noise_floor(&self) -> bool {
        self.validation_noise.is_some_and(|f| self.validation_error <= 1.25 * f)
    }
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
    /// Whether the networks left the view direction out.
    pub ignored_view: bool,
    /// The eye whose direction the networks read in place of `v`
    /// ([`super::TrainConfig::view_anchor`]), `None` where they read `v` or
    /// left it out.
    pub view_anchor: Option<rrf_core::glam::Vec3>,
    /// Objects with fewer samples than a leaf network has weights, as
    /// `(object, samples)`: each got one leaf predicting the mean of its
    /// targets instead of a network (they have no row in `leaves`). Only
    /// where another object has enough for a network: when none has, the
    /// training fails with [`crate::TrainError::TooFewSamples`].
    pub constant_objects: Vec<(u32, usize)>,
}

impl TrainReport {
    /// Number of leaves.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.leaves.len()
    }

    /// Leaves cut short by the time budget.
    #[must_use]
    pub fn budget_cut_leaves(&self) -> usize {
        self.leaves.iter().filter(|l| l.budget_cut).count()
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
        let constants = if self.constant_objects.is_empty() {
            String::new()
        } else {
            let list: Vec<String> = self.constant_objects.iter().map(|(o, n)| format!("{o} ({n} samples)")).collect();
            format!("; objects too small for a network, given the mean of their targets: {}", list.join(", "))
        };
        let anchor = self.view_anchor.map_or(String::new(), |c| {
            // Four decimals; the least-squares eye's 1e-9 residues print as 0.
            let [x, y, z] = c.to_array().map(|x| if x.abs() < 5e-5 { 0.0 } else { x });
            format!("; every sample seen from one eye: the networks read the direction toward ({x:.4}, {y:.4}, {z:.4}) in place of v")
        });
        format!(
            "{} samples, {} objects, {} leaves ({} below {:.0} %, {} at the noise floor, {} cut short by the time budget), \
             {} weights, {} bytes, {} nodes fitted in {:.1} s{}{}",
            self.samples,
            self.objects,
            self.leaf_count(),
            self.converged_leaves(),
            100.0 * self.error_threshold,
            self.leaves.iter().filter(|l| l.at_noise_floor()).count(),
            self.budget_cut_leaves(),
            self.weights,
            self.model_bytes,
            self.nodes_fitted,
            self.wall_seconds,
            anchor,
            constants
        )
    }

    /// Writes the per-leaf table as CSV: `object,leaf,depth,samples,
    /// train_error,validation_error,lm_iterations,termination,stop,seconds,
    /// validation_samples,validation_lights,train_noise,validation_noise,
    /// budget_cut,refit_iterations` (noise and refit empty without variances
    /// or a refit),
    /// then `<column>_lo,<column>_hi` of the leaf's box for every raw input
    /// column (`px_lo,px_hi,…`).
    ///
    /// # Errors
    /// The writer's I/O errors.
    pub fn write_csv_to(&self, mut w: impl Write) -> io::Result<()> {
        let dim = self.leaves.first().map_or(0, |l| l.bounds.dim());
        let layout = Layout::new(dim.saturating_sub(rrf_core::GEOMETRY_ATTRIBUTES)).ok();
        write!(
            w,
            "object,leaf,depth,samples,train_error,validation_error,lm_iterations,termination,stop,seconds,\
             validation_samples,validation_lights,train_noise,validation_noise,budget_cut,refit_iterations"
        )?;
        for k in 0..dim {
            let name = layout.and_then(|l| l.column_name(k)).unwrap_or_else(|| format!("x{k}"));
            write!(w, ",{name}_lo,{name}_hi")?;
        }
        writeln!(w)?;
        for l in &self.leaves {
            write!(
                w,
                "{},{},{},{},{:e},{:e},{},{},{},{:.3}",
                l.object,
                l.leaf,
                l.depth,
                l.samples,
                l.train_error,
                l.validation_error,
                l.iterations,
                l.termination.name(),
                l.stop.name(),
                l.seconds
            )?;
            let noise = |f: Option<f64>| f.map_or(String::new(), |f| format!("{f:e}"));
            write!(
                w,
                ",{},{},{},{},{},{}",
                l.validation_samples,
                l.validation_lights,
                noise(l.train_noise),
                noise(l.validation_noise),
                l.budget_cut,
                l.refit_iterations.map_or(String::new(), |n| n.to_string())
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
        rrf_core::format::write_atomically(path.as_ref(), |f| {
            let mut w = io::BufWriter::new(f);
            self.write_csv_to(&mut w)?;
            w.flush()
        })
    }
}

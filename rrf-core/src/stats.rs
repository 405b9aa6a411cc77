//! Per-leaf training statistics: how well each leaf's network fits its
//! samples, and against what noise.
//!
//! Like the object names, they do not change evaluation; training records
//! them ([`crate::SceneRrf::with_leaf_stats`]), the model file keeps them
//! (optional section `lsta`, docs/model-format.md) and `rrf inspect` shows
//! them.

/// The longest [`LeafStats::stop`], in bytes.
pub const MAX_STOP_BYTES: usize = 32;

/// What training measured at one leaf of an object's kd-tree.
///
/// The errors are relative L2 errors, `‖pred − ref‖ / ‖ref‖` over the
/// leaf's samples (`sqrt(Σ‖ŷ_i − y_i‖²) / sqrt(Σ‖y_i‖²)`, as
/// [`crate::data::RelativeL2`]): a value of 0.02 is a 2 % error.
///
/// Rules, checked where the statistics are attached
/// ([`crate::SceneRrf::with_leaf_stats`]) and when a model file is read:
/// - `train_error`, and `validation_error` and `noise_floor` when given, are
///   finite and `>= 0` (NaN and infinities are refused; `-0.0` is accepted);
/// - `validation_samples <= samples`, and a leaf without validation samples
///   has neither a validation error nor a noise floor;
/// - `stop` is 1 to [`MAX_STOP_BYTES`] bytes of printable ASCII without
///   spaces (`0x21..=0x7E`).
#[derive(Debug, Clone, PartialEq)]
pub struct LeafStats {
    /// The leaf's samples, training and validation together.
    pub samples: u64,
    /// How many of [`LeafStats::samples`] were held out to validate the fit
    /// (the fit was trained on the others).
    pub validation_samples: u64,
    /// Relative L2 error of the leaf's network on its training samples.
    pub train_error: f64,
    /// Relative L2 error of the leaf's network on its validation samples;
    /// `None` when it was not measured (always when
    /// `validation_samples == 0`).
    pub validation_error: Option<f64>,
    /// The relative L2 error a perfect model would show against the
    /// validation targets, from the targets' own estimator noise:
    /// `sqrt(Σ var / Σ‖ref‖²)` over the validation samples, with `var` the
    /// sum of a sample's three channel variances. A validation error near it
    /// cannot improve much. `None` when the samples carry no variance (or
    /// there are no validation samples).
    pub noise_floor: Option<f64>,
    /// Why the node was not split further, as short text: the trainer's
    /// reason, such as `Converged`, `MaxDepth`, `MinSamples` or
    /// `TimeBudget`. Any text that keeps the rules above is valid.
    pub stop: String,
    /// Whether the time budget stopped the fit of this leaf early.
    pub budget_cut: bool,
}

/// The field of a [`LeafStats`] that breaks a rule, and why.
pub(crate) type Violation = (&'static str, String);

fn check_error(field: &'static str, x: f64) -> Result<(), Violation> {
    // `!(x >= 0.0)` is true for NaN; -0.0 >= 0.0.
    if x.is_finite() && x >= 0.0 { Ok(()) } else { Err((field, format!("{x} is not a finite number >= 0"))) }
}

impl LeafStats {
    /// Checks the rules of [`LeafStats`]; the error names the field.
    pub(crate) fn check(&self) -> Result<(), Violation> {
        if self.validation_samples > self.samples {
            return Err((
                "validation_samples",
                format!("{} is more than the leaf's {} samples", self.validation_samples, self.samples),
            ));
        }
        check_error("train_error", self.train_error)?;
        for (field, value) in [("validation_error", self.validation_error), ("noise_floor", self.noise_floor)] {
            if let Some(x) = value {
                check_error(field, x)?;
                if self.validation_samples == 0 {
                    return Err((field, format!("{x} is given, but the leaf has no validation samples")));
                }
            }
        }
        let stop = &self.stop;
        if stop.is_empty() {
            return Err(("stop", "the text is empty".into()));
        }
        if stop.len() > MAX_STOP_BYTES {
            return Err(("stop", format!("a text of {} bytes, more than the {MAX_STOP_BYTES} allowed", stop.len())));
        }
        if !stop.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(("stop", format!("{stop:?} has a byte outside printable ASCII without spaces (0x21..=0x7E)")));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn good() -> LeafStats {
        LeafStats {
            samples: 10,
            validation_samples: 2,
            train_error: 0.01,
            validation_error: Some(0.02),
            noise_floor: Some(0.005),
            stop: "Converged".into(),
            budget_cut: false,
        }
    }

    #[test]
    fn rules() {
        assert_eq!(good().check(), Ok(()));
        let zero = LeafStats { train_error: -0.0, validation_error: Some(0.0), noise_floor: None, ..good() };
        assert_eq!(zero.check(), Ok(()));
        let fails = |s: LeafStats| s.check().unwrap_err().0;
        assert_eq!(fails(LeafStats { train_error: f64::NAN, ..good() }), "train_error");
        assert_eq!(fails(LeafStats { train_error: -1e-9, ..good() }), "train_error");
        assert_eq!(fails(LeafStats { validation_error: Some(f64::INFINITY), ..good() }), "validation_error");
        assert_eq!(fails(LeafStats { noise_floor: Some(f64::NAN), ..good() }), "noise_floor");
        assert_eq!(fails(LeafStats { validation_samples: 11, ..good() }), "validation_samples");
        assert_eq!(fails(LeafStats { validation_samples: 0, noise_floor: None, ..good() }), "validation_error");
        assert_eq!(fails(LeafStats { validation_samples: 0, validation_error: None, ..good() }), "noise_floor");
        let none = LeafStats { validation_samples: 0, validation_error: None, noise_floor: None, ..good() };
        assert_eq!(none.check(), Ok(()));
        for stop in ["", "Max Depth", "MaxDepth\n", "Convergé", &"x".repeat(33)] {
            assert_eq!(fails(LeafStats { stop: stop.into(), ..good() }), "stop", "{stop:?}");
        }
        assert_eq!(LeafStats { stop: "x".repeat(32), ..good() }.check(), Ok(()));
        assert_eq!(LeafStats { stop: "Time-budget_2!".into(), ..good() }.check(), Ok(()));
    }
}

//! The relative L2 error of DESIGN §3, overall and per object.

use std::collections::BTreeMap;

use glam::Vec3;

use crate::Result;
use crate::error::check_len;

/// Running sums for the relative L2 error
/// `sqrt(Σ_i ||ŷ_i − y_i||²) / sqrt(Σ_i ||y_i||²)`, accumulated in f64.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RelativeL2 {
    /// `Σ_i ||ŷ_i − y_i||²`.
    pub squared_error: f64,
    /// `Σ_i ||y_i||²`.
    pub squared_norm: f64,
    /// Number of samples added.
    pub count: usize,
}

impl RelativeL2 {
    /// Adds one prediction and its reference.
    #[inline]
    pub fn add(&mut self, predicted: Vec3, reference: Vec3) {
        let d = predicted.as_dvec3() - reference.as_dvec3();
        self.squared_error += d.length_squared();
        self.squared_norm += reference.as_dvec3().length_squared();
        self.count += 1;
    }

    /// Adds the sums of another accumulator.
    pub fn merge(&mut self, other: &RelativeL2) {
        self.squared_error += other.squared_error;
        self.squared_norm += other.squared_norm;
        self.count += other.count;
    }

    /// The relative error. When every reference is zero it is 0 if every
    /// prediction is too, and `+inf` otherwise (reported, not an error).
    #[must_use]
    pub fn value(&self) -> f64 {
        if self.squared_norm > 0.0 {
            (self.squared_error / self.squared_norm).sqrt()
        } else if self.squared_error == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    }
}

/// The relative L2 error of `predicted` against `reference`.
///
/// # Errors
/// [`crate::CoreError::DimensionMismatch`] for slices of unequal length.
pub fn relative_l2(predicted: &[Vec3], reference: &[Vec3]) -> Result<f64> {
    check_len("reference values", predicted.len(), reference.len())?;
    let mut acc = RelativeL2::default();
    for (&p, &r) in predicted.iter().zip(reference) {
        acc.add(p, r);
    }
    Ok(acc.value())
}

/// Relative L2 errors over all samples and per object id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ErrorReport {
    /// Over every sample.
    pub overall: RelativeL2,
    /// Per object id, in increasing id order.
    pub per_object: BTreeMap<u32, RelativeL2>,
}

impl ErrorReport {
    /// Adds one prediction of an object.
    pub fn add(&mut self, object: u32, predicted: Vec3, reference: Vec3) {
        self.overall.add(predicted, reference);
        self.per_object.entry(object).or_default().add(predicted, reference);
    }
}

/// Relative L2 errors overall and per object; `objects[i]` is the id of
/// sample `i`.
///
/// # Errors
/// [`crate::CoreError::DimensionMismatch`] for slices of unequal length.
pub fn relative_l2_by_object(objects: &[u32], predicted: &[Vec3], reference: &[Vec3]) -> Result<ErrorReport> {
    check_len("reference values", predicted.len(), reference.len())?;
    check_len("object ids", predicted.len(), objects.len())?;
    let mut report = ErrorReport::default();
    for ((&o, &p), &r) in objects.iter().zip(predicted).zip(reference) {
        report.add(o, p, r);
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definition() {
        let r = [Vec3::new(3.0, 0.0, 0.0), Vec3::new(0.0, 4.0, 0.0)];
        let p = [Vec3::new(3.0, 0.0, 1.0), Vec3::new(0.0, 4.0, 0.0)];
        assert_eq!(relative_l2(&p, &r).unwrap(), 0.2);
        assert_eq!(relative_l2(&r, &r).unwrap(), 0.0);
        assert_eq!(relative_l2(&[], &[]).unwrap(), 0.0);
        assert_eq!(relative_l2(&[Vec3::X], &[Vec3::ZERO]).unwrap(), f64::INFINITY);
        assert!(relative_l2(&p, &r[..1]).is_err());
    }

    #[test]
    fn per_object_and_overall() {
        let r = [Vec3::X, Vec3::X, Vec3::Y];
        let p = [Vec3::X * 2.0, Vec3::X, Vec3::Y];
        let rep = relative_l2_by_object(&[5, 5, 2], &p, &r).unwrap();
        assert_eq!(rep.per_object.keys().copied().collect::<Vec<_>>(), vec![2, 5]);
        assert_eq!(rep.per_object[&2].value(), 0.0);
        assert!((rep.per_object[&5].value() - 0.5f64.sqrt()).abs() < 1e-15);
        assert!((rep.overall.value() - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(rep.overall.count, 3);
        assert!(relative_l2_by_object(&[1], &p, &r).is_err());
    }
}

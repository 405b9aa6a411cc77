//! [`Design`]: an N × D point set in a box, kept with its unit-cube form.

use crate::error::{Result, SamplingError};
use crate::metrics;

/// N points in D dimensions, stored row-major both in the unit cube and
/// scaled to the box `[lo_i, hi_i]^D` they were drawn for.
///
/// Every design made by this crate is a Latin hypercube: in each dimension
/// the unit coordinates `floor(x · N)` are a permutation of `0..N`
/// ([`Design::is_latin_hypercube`]). The optimisers in
/// [`optimize`](crate::optimize) only exchange coordinates within a column,
/// which keeps that property.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    n: usize,
    dims: usize,
    unit: Vec<f64>,
    scaled: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Design {
    /// Builds a design from unit-cube coordinates (row-major, `n · dims`
    /// values in `[0, 1]`) and the box they map to.
    ///
    /// This is how designs made elsewhere (read from scipy's or SMT's output,
    /// say) get the same metrics; such a design need not be a Latin
    /// hypercube.
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for no points or no dimensions,
    /// [`SamplingError::DimensionMismatch`] when the lengths disagree,
    /// [`SamplingError::InvalidBounds`] for a bad box and
    /// [`SamplingError::InvalidCoordinate`] for a coordinate that is not in
    /// `[0, 1]`.
    pub fn from_unit(unit: Vec<f64>, lo: &[f64], hi: &[f64]) -> Result<Self> {
        let dims = lo.len();
        check_box(lo, hi)?;
        let n = metrics::check_points(&unit, dims)?;
        metrics::check_unit_cube(&unit, dims)?;
        Ok(Self::from_parts(n, unit, lo.to_vec(), hi.to_vec()))
    }

    /// Assembles a design from already validated parts.
    pub(crate) fn from_parts(n: usize, unit: Vec<f64>, lo: Vec<f64>, hi: Vec<f64>) -> Self {
        let dims = lo.len();
        let mut scaled = vec![0.0; unit.len()];
        for (row_s, row_u) in scaled.chunks_exact_mut(dims).zip(unit.chunks_exact(dims)) {
            for (j, (s, u)) in row_s.iter_mut().zip(row_u).enumerate() {
                *s = scale(*u, lo[j], hi[j]);
            }
        }
        Self { n, dims, unit, scaled, lo, hi }
    }

    /// Number of points N.
    #[inline]
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of dimensions D.
    #[inline]
    #[must_use]
    pub fn dims(&self) -> usize {
        self.dims
    }

    /// Lower corner of the box.
    #[must_use]
    pub fn lo(&self) -> &[f64] {
        &self.lo
    }

    /// Upper corner of the box.
    #[must_use]
    pub fn hi(&self) -> &[f64] {
        &self.hi
    }

    /// All unit-cube coordinates, row-major (`n · dims` values in `[0, 1)`).
    #[must_use]
    pub fn unit_points(&self) -> &[f64] {
        &self.unit
    }

    /// All coordinates scaled to the box, row-major.
    #[must_use]
    pub fn points(&self) -> &[f64] {
        &self.scaled
    }

    /// The points in the unit cube, one slice of `dims` coordinates each.
    pub fn unit_rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.unit.chunks_exact(self.dims)
    }

    /// The points in the box, one slice of `dims` coordinates each.
    pub fn rows(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.scaled.chunks_exact(self.dims)
    }

    /// Whether every dimension has exactly one point in each of its N strata
    /// `[k/N, (k+1)/N)` (unit coordinates).
    #[must_use]
    pub fn is_latin_hypercube(&self) -> bool {
        let mut seen = vec![false; self.n];
        (0..self.dims).all(|j| {
            seen.iter_mut().for_each(|s| *s = false);
            self.unit_rows().all(|row| {
                let k = stratum(row[j], self.n);
                !std::mem::replace(&mut seen[k], true)
            })
        })
    }

    /// Squared centred L2 discrepancy of the unit points, see
    /// [`metrics::centered_discrepancy`].
    #[must_use]
    pub fn centered_discrepancy(&self) -> f64 {
        metrics::discrepancy::centered_unchecked(&self.unit, self.dims)
    }

    /// Squared wrap-around L2 discrepancy of the unit points, see
    /// [`metrics::wrap_around_discrepancy`].
    #[must_use]
    pub fn wrap_around_discrepancy(&self) -> f64 {
        metrics::discrepancy::wrap_around_unchecked(&self.unit, self.dims)
    }

    /// Smallest Euclidean distance between two unit points, `None` for a
    /// single point. See [`metrics::min_distance`].
    #[must_use]
    pub fn min_distance(&self) -> Option<f64> {
        (self.n >= 2).then(|| metrics::distance::min_distance_unchecked(&self.unit, self.dims))
    }

    /// Largest absolute Pearson correlation between two columns, `None` when
    /// it is undefined (fewer than two dimensions or points, or a constant
    /// column). See [`metrics::max_abs_correlation`].
    #[must_use]
    pub fn max_abs_correlation(&self) -> Option<f64> {
        metrics::max_abs_correlation(&self.unit, self.dims).ok()
    }

    /// Exchanges coordinate `col` of rows `a` and `b` (keeps the strata).
    pub(crate) fn swap(&mut self, col: usize, a: usize, b: usize) {
        let d = self.dims;
        self.unit.swap(a * d + col, b * d + col);
        self.scaled.swap(a * d + col, b * d + col);
    }

    /// Re-pairs the strata: an independent uniform permutation of each
    /// column (Fisher–Yates on the strided column, which `SliceRandom`
    /// cannot shuffle in place).
    pub(crate) fn shuffle_columns<R: rand::Rng + ?Sized>(&mut self, rng: &mut R) {
        use rand::RngExt;
        for col in 0..self.dims {
            for i in (1..self.n).rev() {
                let j = rng.random_range(0..=i);
                self.swap(col, i, j);
            }
        }
    }

    /// Replaces the coordinates with those of `other` (same shape).
    pub(crate) fn copy_from(&mut self, other: &Design) {
        self.unit.copy_from_slice(&other.unit);
        self.scaled.copy_from_slice(&other.scaled);
    }
}

/// The stratum `floor(x · n)` of a unit coordinate, clamped to `0..n`.
#[inline]
pub(crate) fn stratum(x: f64, n: usize) -> usize {
    // `as` saturates, so NaN maps to 0 and a value of 1.0 to the last stratum.
    ((x * n as f64) as usize).min(n - 1)
}

/// Maps a unit coordinate to `[lo, hi]`; the convex form cannot overflow for
/// finite bounds, and the clamp absorbs the last rounding.
#[inline]
fn scale(u: f64, lo: f64, hi: f64) -> f64 {
    (lo * (1.0 - u) + hi * u).clamp(lo, hi)
}

/// Validates a box: equal lengths, at least one dimension, finite bounds with
/// `lo <= hi`.
pub(crate) fn check_box(lo: &[f64], hi: &[f64]) -> Result<()> {
    crate::error::check_count("dims", lo.len() as u64, 1)?;
    if hi.len() != lo.len() {
        return Err(SamplingError::DimensionMismatch { what: "hi", expected: lo.len(), found: hi.len() });
    }
    for (dim, (&l, &h)) in lo.iter().zip(hi).enumerate() {
        if !(l.is_finite() && h.is_finite() && l <= h) {
            return Err(SamplingError::InvalidBounds { dim, lo: l, hi: h });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scale_stays_in_wide_boxes() {
        let (lo, hi) = (-f64::MAX, f64::MAX);
        for u in [0.0, 0.25, 0.5, 1.0 - f64::EPSILON] {
            let x = scale(u, lo, hi);
            assert!(x.is_finite() && (lo..=hi).contains(&x));
        }
        assert_eq!(scale(0.7, 2.0, 2.0), 2.0);
    }

    #[test]
    fn from_unit_validates() {
        assert!(Design::from_unit(vec![0.5, 0.5], &[0.0, 0.0], &[1.0, 1.0]).is_ok());
        assert!(matches!(
            Design::from_unit(vec![0.5, 1.5], &[0.0, 0.0], &[1.0, 1.0]),
            Err(SamplingError::InvalidCoordinate { row: 0, column: 1, .. })
        ));
        assert!(matches!(
            Design::from_unit(vec![0.5, 0.5, 0.1], &[0.0, 0.0], &[1.0, 1.0]),
            Err(SamplingError::DimensionMismatch { .. })
        ));
        assert!(matches!(
            Design::from_unit(vec![0.5], &[0.0], &[1.0, 2.0]),
            Err(SamplingError::DimensionMismatch { what: "hi", .. })
        ));
    }

    #[test]
    fn latin_check_detects_a_repeated_stratum() {
        let good = Design::from_unit(vec![0.1, 0.6, 0.7, 0.2], &[0.0; 2], &[1.0; 2]).unwrap();
        assert!(good.is_latin_hypercube());
        let bad = Design::from_unit(vec![0.1, 0.6, 0.2, 0.7], &[0.0; 2], &[1.0; 2]).unwrap();
        assert!(!bad.is_latin_hypercube());
    }
}

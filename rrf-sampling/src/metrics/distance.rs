//! Distance criteria: the smallest pairwise distance (maximin, Johnson,
//! Moore, Ylvisaker, "Minimax and maximin distance designs", J. Stat. Plan.
//! Inference 26, 1990, doi:10.1016/0378-3758(90)90122-B) and its smooth
//! surrogate φ_p (Morris, Mitchell, "Exploratory designs for computational
//! experiments", J. Stat. Plan. Inference 43, 1995,
//! doi:10.1016/0378-3758(94)00035-T).

use super::check_points;
use crate::error::{Result, SamplingError};

/// Smallest Euclidean distance between two of the points (row-major,
/// `dims` coordinates each); scipy: `scipy.spatial.distance.pdist(x).min()`.
///
/// # Errors
/// A point set of the wrong shape, a non-finite coordinate, or fewer than two
/// points ([`SamplingError::TooFewPoints`]).
pub fn min_distance(points: &[f64], dims: usize) -> Result<f64> {
    let n = check_points(points, dims)?;
    check_pairs("minimum distance", n)?;
    Ok(min_distance_unchecked(points, dims))
}

/// The Morris–Mitchell criterion `φ_p = (Σ_{i<j} d_ij^(−p))^(1/p)`, as SMT's
/// `LHS._PhiP`; it tends to `1 / min_distance` as `p → ∞`.
///
/// # Errors
/// As [`min_distance`], and [`SamplingError::InvalidParameter`] unless
/// `p` is finite and positive.
pub fn phi_p(points: &[f64], dims: usize, p: f64) -> Result<f64> {
    let n = check_points(points, dims)?;
    check_pairs("phi_p", n)?;
    check_power(p)?;
    let rows: Vec<&[f64]> = points.chunks_exact(dims).collect();
    let mut sum = 0.0;
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            sum += inverse_power(squared_distance(a, b), p);
        }
    }
    Ok(sum.powf(1.0 / p))
}

/// Checks a φ_p power.
pub(crate) fn check_power(p: f64) -> Result<()> {
    if !(p.is_finite() && p > 0.0) {
        return Err(SamplingError::InvalidParameter {
            parameter: "p",
            value: p,
            reason: "must be finite and positive",
        });
    }
    Ok(())
}

fn check_pairs(metric: &'static str, n: usize) -> Result<()> {
    if n < 2 {
        return Err(SamplingError::TooFewPoints { metric, needed: 2, found: n });
    }
    Ok(())
}

/// Squared Euclidean distance of two rows.
#[inline]
pub(crate) fn squared_distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// `d^(−p)` from the squared distance `d²`; even integer powers avoid `powf`
/// because the maximin optimiser evaluates this millions of times.
#[inline]
pub(crate) fn inverse_power(d2: f64, p: f64) -> f64 {
    let half = 0.5 * p;
    if half == half.trunc() && half <= 64.0 { d2.powi(-(half as i32)) } else { d2.powf(-half) }
}

/// Smallest pairwise distance without validation (needs `n >= 2`).
pub(crate) fn min_distance_unchecked(points: &[f64], dims: usize) -> f64 {
    let rows: Vec<&[f64]> = points.chunks_exact(dims).collect();
    let mut best = f64::INFINITY;
    for (i, a) in rows.iter().enumerate() {
        for b in &rows[i + 1..] {
            best = best.min(squared_distance(a, b));
        }
    }
    best.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matches_scipy_pdist_on_the_docstring_design() {
        let unit = crate::metrics::scipy_docstring_design();
        // scipy 1.17.1: pdist(space).min()
        assert_relative_eq!(min_distance(&unit, 2).unwrap(), 0.3726779962499649, max_relative = 1e-14);
    }

    #[test]
    fn phi_p_of_two_points_is_the_inverse_distance() {
        let pts = [0.0, 0.0, 0.3, 0.4];
        for p in [1.0, 2.0, 10.0, 7.5] {
            assert_relative_eq!(phi_p(&pts, 2, p).unwrap(), 2.0, max_relative = 1e-12);
        }
        assert!(phi_p(&pts, 2, 0.0).is_err());
        assert!(phi_p(&pts, 2, f64::NAN).is_err());
    }

    #[test]
    fn one_point_has_no_pairs() {
        assert!(matches!(min_distance(&[0.5, 0.5], 2), Err(SamplingError::TooFewPoints { found: 1, .. })));
    }
}

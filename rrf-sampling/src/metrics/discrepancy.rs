//! Centred and wrap-around L2 discrepancies (Hickernell 1998).
//!
//! Both are returned **squared**, exactly as `scipy.stats.qmc.discrepancy`
//! with `method="CD"` and `method="WD"` returns them (the right-hand sides of
//! equations 9 and 10 of Zhou, Fang, Ning, "Mixture discrepancy for
//! quasi-random point sets", J. Complexity 29(3–4), 2013,
//! doi:10.1016/j.jco.2012.11.006; originally F. J. Hickernell, "A generalized
//! discrepancy and quadrature error bound", Math. Comp. 67, 1998,
//! doi:10.1090/S0025-5718-98-00894-1).

use super::{check_points, check_unit_cube};
use crate::error::Result;

/// Squared centred L2 discrepancy CD² of `n` points in `[0, 1]^dims`:
///
/// ```text
/// CD² = (13/12)^d − (2/n) Σ_i Π_k (1 + ½|z_ik| − ½ z_ik²)
///       + (1/n²) Σ_i Σ_j Π_k (1 + ½|z_ik| + ½|z_jk| − ½|x_ik − x_jk|),   z = x − ½
/// ```
///
/// Same definition as `scipy.stats.qmc.discrepancy(points, method="CD")`.
///
/// ```
/// // scipy's docstring example: 6 points of a 6 × 6 grid, scaled to [0, 1].
/// let grid = [[1.0, 3.0], [2.0, 6.0], [3.0, 2.0], [4.0, 5.0], [5.0, 1.0], [6.0, 4.0]];
/// let unit: Vec<f64> = grid.iter().flatten().map(|v| (v - 0.5) / 6.0).collect();
/// let cd2 = rrf_sampling::metrics::centered_discrepancy(&unit, 2)?;
/// assert!((cd2 - 0.008142039609053464).abs() < 1e-15);
/// # Ok::<(), rrf_sampling::SamplingError>(())
/// ```
///
/// # Errors
/// A point set of the wrong shape, or with a coordinate outside `[0, 1]`.
pub fn centered_discrepancy(points: &[f64], dims: usize) -> Result<f64> {
    check_points(points, dims)?;
    check_unit_cube(points, dims)?;
    Ok(centered_unchecked(points, dims))
}

/// Squared wrap-around L2 discrepancy WD² of `n` points in `[0, 1]^dims`:
///
/// ```text
/// WD² = −(4/3)^d + (1/n²) Σ_i Σ_j Π_k (3/2 − |x_ik − x_jk| (1 − |x_ik − x_jk|))
/// ```
///
/// Same definition as `scipy.stats.qmc.discrepancy(points, method="WD")`.
///
/// # Errors
/// A point set of the wrong shape, or with a coordinate outside `[0, 1]`.
pub fn wrap_around_discrepancy(points: &[f64], dims: usize) -> Result<f64> {
    check_points(points, dims)?;
    check_unit_cube(points, dims)?;
    Ok(wrap_around_unchecked(points, dims))
}

/// The centred cross term `Π_k ½(2 + |z_ik| + |z_jk| − |z_ik − z_jk|)` of two
/// centred rows (`z = x − ½`); for `i = j` it is `Π_k (1 + |z_ik|)`.
#[inline]
pub(crate) fn centered_pair(zi: &[f64], zj: &[f64]) -> f64 {
    zi.iter().zip(zj).map(|(a, b)| 0.5 * (2.0 + a.abs() + b.abs() - (a - b).abs())).product()
}

/// The centred single-point term `Π_k (1 + ½|z_k| − ½ z_k²)`.
#[inline]
pub(crate) fn centered_single(z: &[f64]) -> f64 {
    z.iter().map(|a| 1.0 + 0.5 * a.abs() - 0.5 * a * a).product()
}

/// CD² without validation; uses the symmetry of the double sum.
pub(crate) fn centered_unchecked(points: &[f64], dims: usize) -> f64 {
    let z: Vec<f64> = points.iter().map(|x| x - 0.5).collect();
    let n = (z.len() / dims) as f64;
    let rows: Vec<&[f64]> = z.chunks_exact(dims).collect();
    let mut single = 0.0;
    let mut double = 0.0;
    for (i, zi) in rows.iter().enumerate() {
        single += centered_single(zi);
        double += centered_pair(zi, zi);
        for zj in &rows[i + 1..] {
            double += 2.0 * centered_pair(zi, zj);
        }
    }
    (13.0f64 / 12.0).powi(dims as i32) - 2.0 / n * single + double / (n * n)
}

/// WD² without validation; uses the symmetry of the double sum.
pub(crate) fn wrap_around_unchecked(points: &[f64], dims: usize) -> f64 {
    let n = (points.len() / dims) as f64;
    let rows: Vec<&[f64]> = points.chunks_exact(dims).collect();
    let mut double = 0.0;
    for (i, xi) in rows.iter().enumerate() {
        double += 1.5f64.powi(dims as i32);
        for xj in &rows[i + 1..] {
            let p: f64 = xi
                .iter()
                .zip(xj.iter())
                .map(|(a, b)| {
                    let t = (a - b).abs();
                    1.5 - t * (1.0 - t)
                })
                .product();
            double += 2.0 * p;
        }
    }
    -(4.0f64 / 3.0).powi(dims as i32) + double / (n * n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::scipy_docstring_design;
    use approx::assert_relative_eq;

    #[test]
    fn centered_matches_scipy_docstring() {
        let cd2 = centered_discrepancy(&scipy_docstring_design(), 2).unwrap();
        assert_relative_eq!(cd2, 0.008142039609053464, max_relative = 1e-13);
    }

    #[test]
    fn centered_of_the_centre_point_is_one_twelfth() {
        let cd2 = centered_discrepancy(&[0.5], 1).unwrap();
        assert_relative_eq!(cd2, 1.0 / 12.0, max_relative = 1e-14);
    }

    #[test]
    fn centered_matches_scipy_on_the_first_five_points() {
        // scipy: qmc.discrepancy(space[:-1]) for the docstring space; the
        // docstring's `iterative=True` value 0.04769081147119336 is a
        // different quantity (it pretends n + 1 points).
        let design = scipy_docstring_design();
        let cd2 = centered_discrepancy(&design[..10], 2).unwrap();
        assert_relative_eq!(cd2, SCIPY_CD_FIRST_FIVE, max_relative = 1e-13);
    }

    /// `scipy.stats.qmc.discrepancy(space[:-1], method="CD")`, scipy 1.17.1.
    const SCIPY_CD_FIRST_FIVE: f64 = 0.023386381172838977;

    #[test]
    fn wrap_around_matches_scipy() {
        let wd2 = wrap_around_discrepancy(&scipy_docstring_design(), 2).unwrap();
        assert_relative_eq!(wd2, SCIPY_WD_DOCSTRING, max_relative = 1e-13);
        let wd2 = wrap_around_discrepancy(&[0.5], 1).unwrap();
        // One point: −4/3 + 3/2.
        assert_relative_eq!(wd2, 1.0 / 6.0, max_relative = 1e-14);
    }

    /// `scipy.stats.qmc.discrepancy(space, method="WD")`, scipy 1.17.1.
    const SCIPY_WD_DOCSTRING: f64 = 0.01684670781892894;

    #[test]
    fn invalid_points_are_errors() {
        assert!(centered_discrepancy(&[0.5, 1.2], 2).is_err());
        assert!(wrap_around_discrepancy(&[0.5, f64::INFINITY], 2).is_err());
    }
}

//! Design-quality metrics of a point set in the unit cube.
//!
//! Every function takes the points row-major (`n · dims` values) and
//! validates them; [`Design`](crate::Design) has infallible methods for the
//! same metrics on its unit points.
//!
//! | metric | function | lower is better? |
//! | --- | --- | --- |
//! | centred L2 discrepancy, squared (scipy `method="CD"`) | [`centered_discrepancy`] | yes |
//! | wrap-around L2 discrepancy, squared (scipy `method="WD"`) | [`wrap_around_discrepancy`] | yes |
//! | smallest pairwise Euclidean distance | [`min_distance`] | no |
//! | Morris–Mitchell φ_p | [`phi_p`] | yes |
//! | largest absolute column correlation | [`max_abs_correlation`] | yes |

pub(crate) mod correlation;
pub(crate) mod discrepancy;
pub(crate) mod distance;

pub use correlation::max_abs_correlation;
pub use discrepancy::{centered_discrepancy, wrap_around_discrepancy};
pub use distance::{min_distance, phi_p};

use crate::error::{Result, SamplingError, check_count};

/// Checks the shape of a row-major point set and that every coordinate is
/// finite; returns the number of points.
pub(crate) fn check_points(points: &[f64], dims: usize) -> Result<usize> {
    check_count("dims", dims as u64, 1)?;
    if points.is_empty() || !points.len().is_multiple_of(dims) {
        return Err(SamplingError::DimensionMismatch {
            what: "points",
            expected: (points.len() / dims).max(1) * dims,
            found: points.len(),
        });
    }
    if let Some(i) = points.iter().position(|x| !x.is_finite()) {
        return Err(SamplingError::InvalidCoordinate {
            row: i / dims,
            column: i % dims,
            value: points[i],
            reason: "not finite",
        });
    }
    Ok(points.len() / dims)
}

/// Checks that every coordinate lies in `[0, 1]`.
pub(crate) fn check_unit_cube(points: &[f64], dims: usize) -> Result<()> {
    match points.iter().position(|x| !(0.0..=1.0).contains(x)) {
        Some(i) => Err(SamplingError::InvalidCoordinate {
            row: i / dims,
            column: i % dims,
            value: points[i],
            reason: "outside [0, 1]",
        }),
        None => Ok(()),
    }
}

/// The design of scipy's `discrepancy` docstring: the 6 × 6 grid points
/// `[[1, 3], [2, 6], [3, 2], [4, 5], [5, 1], [6, 4]]` scaled from
/// `[0.5, 6.5]²` to the unit square.
#[cfg(test)]
pub(crate) fn scipy_docstring_design() -> Vec<f64> {
    let grid = [[1, 3], [2, 6], [3, 2], [4, 5], [5, 1], [6, 4]];
    grid.iter().flatten().map(|&v| (f64::from(v) - 0.5) / 6.0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_and_values_are_checked() {
        assert_eq!(check_points(&[0.1, 0.2, 0.3, 0.4], 2), Ok(2));
        assert!(matches!(check_points(&[0.1, 0.2, 0.3], 2), Err(SamplingError::DimensionMismatch { found: 3, .. })));
        assert!(matches!(check_points(&[], 2), Err(SamplingError::DimensionMismatch { found: 0, .. })));
        assert!(matches!(check_points(&[0.1], 0), Err(SamplingError::CountTooSmall { parameter: "dims", .. })));
        assert!(matches!(
            check_points(&[0.1, f64::NAN], 2),
            Err(SamplingError::InvalidCoordinate { row: 0, column: 1, .. })
        ));
        assert!(check_unit_cube(&[0.0, 1.0], 2).is_ok());
        assert!(matches!(
            check_unit_cube(&[0.0, 1.0, -0.1, 0.5], 2),
            Err(SamplingError::InvalidCoordinate { row: 1, column: 0, .. })
        ));
    }
}

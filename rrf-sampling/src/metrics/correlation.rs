//! Largest absolute Pearson correlation between two columns of a design,
//! the orthogonality criterion of e.g. Iman, Conover, "A distribution-free
//! approach to inducing rank correlation among input variables", Commun.
//! Stat. Simul. Comput. 11(3), 1982, doi:10.1080/03610918208812265.

use super::check_points;
use crate::error::{Result, SamplingError};

/// Largest `|r_jk|` over column pairs `j < k`, `r` the Pearson correlation
/// (numpy: `abs(corrcoef(x.T))[triu_indices(d, 1)].max()`).
///
/// # Errors
/// A point set of the wrong shape or with a non-finite coordinate, fewer than
/// two points or dimensions ([`SamplingError::TooFewPoints`],
/// [`SamplingError::CountTooSmall`]), or a constant column
/// ([`SamplingError::ConstantColumn`]).
pub fn max_abs_correlation(points: &[f64], dims: usize) -> Result<f64> {
    let n = check_points(points, dims)?;
    crate::error::check_count("dims", dims as u64, 2)?;
    if n < 2 {
        return Err(SamplingError::TooFewPoints { metric: "correlation", needed: 2, found: n });
    }
    let mut centred = points.to_vec();
    let mut norms = vec![0.0; dims];
    for (j, norm) in norms.iter_mut().enumerate() {
        let mean = centred.iter().skip(j).step_by(dims).sum::<f64>() / n as f64;
        let mut ss = 0.0;
        for x in centred.iter_mut().skip(j).step_by(dims) {
            *x -= mean;
            ss += *x * *x;
        }
        if ss == 0.0 {
            return Err(SamplingError::ConstantColumn { column: j });
        }
        *norm = ss.sqrt();
    }
    let mut worst: f64 = 0.0;
    for j in 0..dims {
        for k in j + 1..dims {
            let dot: f64 = centred.chunks_exact(dims).map(|row| row[j] * row[k]).sum();
            worst = worst.max((dot / (norms[j] * norms[k])).abs().min(1.0));
        }
    }
    Ok(worst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matches_numpy_on_the_docstring_design() {
        let unit = crate::metrics::scipy_docstring_design();
        // numpy 2.4: abs(corrcoef(space.T))[0, 1]
        assert_relative_eq!(max_abs_correlation(&unit, 2).unwrap(), 0.2, max_relative = 1e-13);
    }

    #[test]
    fn perfectly_correlated_and_constant_columns() {
        let pts = [0.1, 0.9, 0.5, 0.5, 0.8, 0.2];
        assert_relative_eq!(max_abs_correlation(&pts, 2).unwrap(), 1.0);
        assert!(matches!(
            max_abs_correlation(&[0.1, 0.3, 0.5, 0.3], 2),
            Err(SamplingError::ConstantColumn { column: 1 })
        ));
        assert!(max_abs_correlation(&[0.1, 0.3], 1).is_err());
    }
}

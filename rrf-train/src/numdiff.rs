//! Central-difference Jacobians, for checking analytic ones.

use nalgebra::DMatrix;

use crate::LeastSquaresProblem;
use crate::error::{Result, check_finite, check_len};

/// The Jacobian of `problem` at `params` by central differences,
/// `J_ij ≈ (e_i(p + h_j u_j) − e_i(p − h_j u_j)) / (2 h_j)` with
/// `h_j = ε^{1/3}·max(|p_j|, 1)`, which balances truncation (`O(h²)`) against
/// rounding (`O(ε/h)`) error: expect about 10 correct digits for smooth
/// residuals of moderate curvature.
///
/// # Errors
/// [`crate::TrainError::DimensionMismatch`] when `params` has the wrong
/// length, [`crate::TrainError::NonFinite`] for non-finite parameters.
pub fn numerical_jacobian<P: LeastSquaresProblem + ?Sized>(problem: &mut P, params: &[f64]) -> Result<DMatrix<f64>> {
    let (m, n) = (problem.residual_count(), problem.parameter_count());
    check_len("parameters", n, params.len())?;
    check_finite(params, "parameters")?;
    let mut jac = DMatrix::zeros(m, n);
    let mut plus = vec![0.0; m];
    let mut minus = vec![0.0; m];
    let mut p = params.to_vec();
    let cbrt_eps = f64::EPSILON.cbrt();
    for j in 0..n {
        let h = cbrt_eps * params[j].abs().max(1.0);
        p[j] = params[j] + h;
        let hp = p[j] - params[j];
        problem.residuals(&p, &mut plus);
        p[j] = params[j] - h;
        let hm = params[j] - p[j];
        problem.residuals(&p, &mut minus);
        p[j] = params[j];
        for i in 0..m {
            jac[(i, j)] = (plus[i] - minus[i]) / (hp + hm);
        }
    }
    Ok(jac)
}

/// The largest entry-wise disagreement between `analytic` and `numeric`,
/// each entry relative to `max(|numeric_ij|, scale)`; `scale` keeps entries
/// near zero from dominating (use e.g. the largest entry times 1e-6).
#[must_use]
pub fn max_relative_difference(analytic: &DMatrix<f64>, numeric: &DMatrix<f64>, scale: f64) -> f64 {
    analytic
        .iter()
        .zip(numeric.iter())
        .map(|(a, b)| (a - b).abs() / b.abs().max(scale))
        .fold(0.0, |acc: f64, x| if x.is_nan() { f64::INFINITY } else { acc.max(x) })
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Exp;
    impl LeastSquaresProblem for Exp {
        fn parameter_count(&self) -> usize {
            2
        }
        fn residual_count(&self) -> usize {
            3
        }
        fn residuals(&mut self, p: &[f64], e: &mut [f64]) {
            for (i, r) in e.iter_mut().enumerate() {
                *r = p[0] * (p[1] * i as f64).exp() - 1.0;
            }
        }
        fn jacobian(&mut self, p: &[f64], j: &mut DMatrix<f64>) {
            for i in 0..3 {
                let t = i as f64;
                j[(i, 0)] = (p[1] * t).exp();
                j[(i, 1)] = p[0] * t * (p[1] * t).exp();
            }
        }
    }

    #[test]
    fn agrees_with_an_analytic_jacobian() {
        let p = [1.5, -0.7];
        let num = numerical_jacobian(&mut Exp, &p).unwrap();
        let mut ana = DMatrix::zeros(3, 2);
        Exp.jacobian(&p, &mut ana);
        assert!(max_relative_difference(&ana, &num, 1e-8) < 1e-9);
        assert!(numerical_jacobian(&mut Exp, &[1.0]).is_err());
        assert!(numerical_jacobian(&mut Exp, &[1.0, f64::NAN]).is_err());
    }
}

//! The damped Gauss-Newton step `(JᵀJ + λ·D) δ = −r` by Cholesky.

use nalgebra::{Cholesky, DMatrix, DVector};

/// The damping matrix `D`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damping {
    /// `D = diag(JᵀJ)` at the current point (Marquardt 1963), each entry
    /// floored at `floor·max_j (JᵀJ)_jj` so that a parameter the residuals do
    /// not depend on (a dead unit, a duplicated parameter) cannot make the
    /// damped matrix singular. Invariant to the scale of each parameter.
    Marquardt {
        /// Relative floor (default 1e-12).
        floor: f64,
    },
    /// `D = I` (Levenberg 1944, "A method for the solution of certain
    /// non-linear problems in least squares", Q. Appl. Math. 2(2),
    /// doi:10.1090/qam/10666), as MATLAB `trainlm`.
    Levenberg,
    /// `D_k = max(D_{k−1}, diag(JᵀJ)_k)`, the running maximum over the
    /// iterations (Moré 1978, "The Levenberg-Marquardt algorithm:
    /// implementation and theory", doi:10.1007/BFb0067700, as in MINPACK),
    /// floored like [`Damping::Marquardt`]: a column that decays (an
    /// exponential rate running off to a plateau) keeps the damping it had,
    /// so its parameter cannot run away.
    RunningMax {
        /// Relative floor (default 1e-12).
        floor: f64,
    },
}

impl Default for Damping {
    /// [`Damping::RunningMax`] with floor 1e-12.
    fn default() -> Self {
        Damping::RunningMax { floor: 1e-12 }
    }
}

impl Damping {
    /// The diagonal of `D` for the normal matrix `jtj`; `previous` is the
    /// diagonal of the last iteration (used by [`Damping::RunningMax`]).
    pub(crate) fn diagonal(&self, jtj: &DMatrix<f64>, previous: Option<&DVector<f64>>) -> DVector<f64> {
        let n = jtj.nrows();
        let floored = |floor: f64| {
            let max = (0..n).map(|i| jtj[(i, i)]).fold(0.0f64, f64::max);
            // An all-zero Jacobian still needs a positive damping.
            let min = (floor * max).max(f64::MIN_POSITIVE);
            DVector::from_iterator(n, (0..n).map(|i| jtj[(i, i)].max(min)))
        };
        match *self {
            Damping::Levenberg => DVector::from_element(n, 1.0),
            Damping::Marquardt { floor } => floored(floor),
            Damping::RunningMax { floor } => {
                let mut d = floored(floor);
                if let Some(p) = previous.filter(|p| p.len() == n) {
                    d.zip_apply(p, |a, b| *a = a.max(b));
                }
                d
            }
        }
    }
}

/// Solves `(jtj + λ·diag(d)) δ = −rhs`, returning `None` when the damped
/// matrix is not numerically positive definite or the step is not finite.
///
/// The matrix is first scaled to unit diagonal (Jacobi equilibration), which
/// makes Cholesky's accuracy depend on the conditioning of the scaled
/// matrix only, and the solution gets one step of iterative refinement.
pub(crate) fn damped_step(
    jtj: &DMatrix<f64>,
    rhs: &DVector<f64>,
    d: &DVector<f64>,
    lambda: f64,
) -> Option<DVector<f64>> {
    let n = jtj.nrows();
    let mut m = jtj.clone();
    for i in 0..n {
        m[(i, i)] += lambda * d[i];
    }
    let mut s = DVector::zeros(n);
    for i in 0..n {
        let mii = m[(i, i)];
        if !(mii > 0.0 && mii.is_finite()) {
            return None;
        }
        s[i] = 1.0 / mii.sqrt();
    }
    let mut a = m.clone();
    for j in 0..n {
        for i in 0..n {
            a[(i, j)] *= s[i] * s[j];
        }
    }
    let chol = Cholesky::new(a)?;
    let b = -rhs.component_mul(&s);
    let mut delta = chol.solve(&b).component_mul(&s);
    // One refinement step: r = −rhs − M·δ, computed unscaled.
    let r = -rhs - &m * &delta;
    delta += chol.solve(&r.component_mul(&s)).component_mul(&s);
    delta.iter().all(|x| x.is_finite()).then_some(delta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_a_badly_scaled_system_accurately() {
        // Columns scaled by 1e-8 and 1e8: the scaled system is well
        // conditioned even though the raw one has condition number ~1e32.
        let j = DMatrix::from_row_slice(3, 2, &[1e-8, 2e8, 2e-8, 1e8, 3e-8, -1e8]);
        let jtj = j.transpose() * &j;
        let x = DVector::from_vec(vec![3e8, -4e-8]);
        let g = -(&jtj * &x);
        let d = Damping::default().diagonal(&jtj, None);
        let delta = damped_step(&jtj, &g, &d, 0.0).unwrap();
        assert!(((delta[0] - x[0]) / x[0]).abs() < 1e-12);
        assert!(((delta[1] - x[1]) / x[1]).abs() < 1e-12);
    }

    #[test]
    fn singular_matrices_are_refused_or_damped() {
        let jtj = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let g = DVector::from_vec(vec![1.0, 1.0]);
        let d = Damping::default().diagonal(&jtj, None);
        assert!(damped_step(&jtj, &g, &d, 0.0).is_none());
        let delta = damped_step(&jtj, &g, &d, 1e-3).unwrap();
        assert!((delta[0] - delta[1]).abs() < 1e-12);
        let zero = DMatrix::zeros(2, 2);
        let d = Damping::default().diagonal(&zero, None);
        assert!(d.iter().all(|&x| x > 0.0));
        let nan = DMatrix::from_element(2, 2, f64::NAN);
        assert!(damped_step(&nan, &g, &d, 1.0).is_none());
    }
}

//! The two forms of a least-squares problem the solver accepts.
//!
//! Both minimise the sum of squares `F(p) = Σ_i e_i(p)²` (not half of it:
//! the NIST residual sum of squares and the RRF training error `E(w)` of
//! DESIGN §1 are both this sum).

use nalgebra::{DMatrix, DMatrixView, DVector, Dyn, Matrix, Storage};

/// A dense least-squares problem: `m` residuals `e(p)` and their `m × n`
/// Jacobian `J = ∂e/∂p`.
///
/// The solver forms `JᵀJ` and `Jᵀe` from the whole Jacobian (through the
/// blocked matrix multiply), so memory is `O(m·n)`. For many residuals use
/// [`NormalEquationsProblem`], which streams blocks of rows.
///
/// A model that cannot be evaluated at some parameters (a logarithm of a
/// negative number, an overflow) simply writes NaN or an infinity: the
/// solver treats such a trial as a rejected step.
pub trait LeastSquaresProblem {
    /// Number of parameters `n`.
    fn parameter_count(&self) -> usize;

    /// Number of residuals `m`.
    fn residual_count(&self) -> usize;

    /// Writes `e(params)` into `residuals` (length `m`).
    fn residuals(&mut self, params: &[f64], residuals: &mut [f64]);

    /// Writes `J(params)` into `jacobian` (`m × n`, already sized): entry
    /// `(i, j)` is `∂e_i/∂p_j`.
    fn jacobian(&mut self, params: &[f64], jacobian: &mut DMatrix<f64>);

    /// The cost on held-out data at `params`, if the problem has any. The
    /// solver stops after `max_fail` consecutive iterations without a new
    /// best and returns the best-validation parameters.
    fn validation_cost(&mut self, _params: &[f64]) -> Option<f64> {
        None
    }
}

/// A least-squares problem in streaming form: it accumulates `JᵀJ` and
/// `Jᵀe` itself, block by block (for example with
/// [`crate::accumulate_blocks`]), so memory is `O(n² + B·n)` for blocks of
/// `B` residuals however many residuals there are.
pub trait NormalEquationsProblem {
    /// Number of parameters `n`.
    fn parameter_count(&self) -> usize;

    /// `F(params) = Σ e_i²`; NaN or infinite when the model cannot be
    /// evaluated there.
    fn cost(&mut self, params: &[f64]) -> f64;

    /// Overwrites `normal` with `JᵀJ`, `Jᵀe` and `F` at `params`.
    fn normal_equations(&mut self, params: &[f64], normal: &mut NormalEquations);

    /// As [`LeastSquaresProblem::validation_cost`].
    fn validation_cost(&mut self, _params: &[f64]) -> Option<f64> {
        None
    }
}

/// Width of the column panels of `JᵀJ` that [`NormalEquations::add_block`]
/// multiplies separately, so that only the lower triangle of panels is
/// computed.
pub const PANEL: usize = 128;

/// The Gauss-Newton normal equations at a point: `JᵀJ` (full symmetric
/// matrix), `Jᵀe` and the cost `Σ e²`.
#[derive(Debug, Clone, PartialEq)]
pub struct NormalEquations {
    /// `JᵀJ`, `n × n`.
    pub jtj: DMatrix<f64>,
    /// `Jᵀe`, length `n` (half the gradient of the cost).
    pub jte: DVector<f64>,
    /// `Σ e²`.
    pub cost: f64,
}

impl NormalEquations {
    /// Zero normal equations for `n` parameters.
    #[must_use]
    pub fn zeros(n: usize) -> Self {
        Self { jtj: DMatrix::zeros(n, n), jte: DVector::zeros(n), cost: 0.0 }
    }

    /// Number of parameters.
    #[must_use]
    pub fn parameter_count(&self) -> usize {
        self.jte.len()
    }

    /// Resets to zero.
    pub fn clear(&mut self) {
        self.jtj.fill(0.0);
        self.jte.fill(0.0);
        self.cost = 0.0;
    }

    /// Adds a block of residuals given **transposed**: column `i` of
    /// `jt_block` (`n × B`) is the gradient of residual `e_block[i]`.
    ///
    /// `JᵀJ += Jtᵦ·Jtᵦᵀ` goes through nalgebra's `gemm`, i.e. the blocked
    /// matrix-multiply kernel of `matrixmultiply` (forming each entry as a
    /// separate dot product, `tr_mul`, is 5–10× slower), on the panels of
    /// [`PANEL`] columns on and below the diagonal only; the upper panels
    /// are mirrored.
    ///
    /// # Panics
    /// If `jt_block` does not have `n` rows and `e_block.len()` columns (an
    /// internal invariant of the callers, not user input).
    pub fn add_block<S: Storage<f64, Dyn, Dyn>>(&mut self, jt_block: &Matrix<f64, Dyn, Dyn, S>, e_block: &[f64]) {
        assert_eq!(jt_block.nrows(), self.jte.len(), "block rows must equal the parameter count");
        assert_eq!(jt_block.ncols(), e_block.len(), "block columns must equal the residual count");
        let owned = jt_block.clone_owned();
        self.add_lower(owned.as_slice(), e_block);
        self.mirror_lower();
    }

    /// [`add_block`](Self::add_block) without the mirroring, from the
    /// column-major `n × e_block.len()` transposed block `jt` (only the
    /// panels on and below the diagonal of `JᵀJ` change; call
    /// [`mirror_lower`](Self::mirror_lower) once after the last block).
    ///
    /// # Panics
    /// If `jt` is shorter than `n · e_block.len()`.
    pub(crate) fn add_lower(&mut self, jt: &[f64], e_block: &[f64]) {
        let n = self.jte.len();
        let rows = e_block.len();
        assert!(jt.len() >= n * rows, "the block must hold n values per residual");
        if rows == 0 {
            return;
        }
        // Both operands are views of the same column-major block (the second
        // with its strides swapped, i.e. transposed), so no copy is made.
        let panels: Vec<(usize, usize)> = (0..n).step_by(PANEL).map(|s| (s, PANEL.min(n - s))).collect();
        for (i, &(ri, li)) in panels.iter().enumerate() {
            let a = DMatrixView::from_slice_with_strides(&jt[ri..], li, rows, 1, n);
            for &(rj, lj) in &panels[..=i] {
                let bt = DMatrixView::from_slice_with_strides(&jt[rj..], rows, lj, n, 1);
                self.jtj.view_mut((ri, rj), (li, lj)).gemm(1.0, &a, &bt, 1.0);
            }
        }
        let block = DMatrixView::from_slice(&jt[..n * rows], n, rows);
        let e = nalgebra::DVectorView::from_slice(e_block, rows);
        self.jte.gemv(1.0, &block, &e, 1.0);
        self.cost += e_block.iter().map(|x| x * x).sum::<f64>();
    }

    /// Copies the panels below the diagonal of `JᵀJ` onto those above it.
    pub(crate) fn mirror_lower(&mut self) {
        let n = self.jte.len();
        let panels: Vec<(usize, usize)> = (0..n).step_by(PANEL).map(|s| (s, PANEL.min(n - s))).collect();
        for (i, &(ri, li)) in panels.iter().enumerate() {
            for &(rj, lj) in &panels[..i] {
                let lower = self.jtj.view((ri, rj), (li, lj)).transpose();
                self.jtj.view_mut((rj, ri), (lj, li)).copy_from(&lower);
            }
        }
    }

    /// Adds another accumulator's sums.
    pub fn merge(&mut self, other: &NormalEquations) {
        self.jtj += &other.jtj;
        self.jte += &other.jte;
        self.cost += other.cost;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_add_up_to_the_full_product() {
        // 9 parameters (one panel) and 300 (three panels, the last short).
        for n in [9, 2 * PANEL + 44] {
            let j = DMatrix::from_fn(37, n, |r, c| ((r * n + c) as f64 * 0.37).sin());
            let e: Vec<f64> = (0..37).map(|i| (i as f64 * 0.11).cos()).collect();
            let mut ne = NormalEquations::zeros(n);
            for start in (0..37).step_by(10) {
                let end = (start + 10).min(37);
                let jt = j.rows(start, end - start).transpose();
                ne.add_block(&jt, &e[start..end]);
            }
            let full = j.transpose() * &j;
            let g = j.transpose() * DVector::from_column_slice(&e);
            assert!((&ne.jtj - full).abs().max() < 1e-11, "n = {n}");
            assert_eq!(ne.jtj, ne.jtj.transpose(), "n = {n}");
            assert!((ne.jte - g).abs().max() < 1e-11);
            assert!((ne.cost - e.iter().map(|x| x * x).sum::<f64>()).abs() < 1e-12);
        }
    }
}

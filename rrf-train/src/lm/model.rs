//! Adapters that give the iteration one view of both problem forms.

use nalgebra::{DMatrix, DVector};

use crate::{LeastSquaresProblem, NormalEquations, NormalEquationsProblem};

/// What the iteration needs from a problem.
pub(crate) trait Model {
    fn n(&self) -> usize;
    /// Whether the problem holds its Jacobian (the dense form).
    fn is_dense(&self) -> bool;
    /// `Σ e²` at `x`, `+∞` when not finite.
    fn cost(&mut self, x: &[f64]) -> f64;
    /// Fills `ne` at `x`; returns whether everything is finite.
    fn linearize(&mut self, x: &[f64], ne: &mut NormalEquations) -> bool;
    fn validation_cost(&mut self, x: &[f64]) -> Option<f64>;
    /// `Jᵀ r''` for the geodesic acceleration along `v` (Transtrum &
    /// Sethna 2012), with the second directional derivative of the
    /// residuals by finite differences of step `h`, at the point of the
    /// last linearisation. `None` where the problem form holds no Jacobian.
    fn jt_second_derivative(&mut self, x: &[f64], v: &DVector<f64>, h: f64) -> Option<DVector<f64>>;
    /// The residuals and the Jacobian at `x`; `None` where the problem form
    /// holds no Jacobian.
    fn dense_linearize(&mut self, x: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)>;
    /// The residuals at `x`; `None` where the problem form holds none.
    fn dense_residuals(&mut self, x: &[f64]) -> Option<Vec<f64>>;
}

fn finite_or_inf(c: f64) -> f64 {
    if c.is_finite() { c } else { f64::INFINITY }
}

/// A [`LeastSquaresProblem`] with its Jacobian and residual buffers.
pub(crate) struct Dense<'a, P: ?Sized> {
    problem: &'a mut P,
    e: Vec<f64>,
    trial: Vec<f64>,
    jac: DMatrix<f64>,
}

impl<'a, P: LeastSquaresProblem + ?Sized> Dense<'a, P> {
    pub(crate) fn new(problem: &'a mut P) -> Self {
        let (m, n) = (problem.residual_count(), problem.parameter_count());
        Self { problem, e: vec![0.0; m], trial: vec![0.0; m], jac: DMatrix::zeros(m, n) }
    }
}

impl<P: LeastSquaresProblem + ?Sized> Model for Dense<'_, P> {
    fn n(&self) -> usize {
        self.jac.ncols()
    }

    fn is_dense(&self) -> bool {
        true
    }

    fn cost(&mut self, x: &[f64]) -> f64 {
        self.problem.residuals(x, &mut self.trial);
        finite_or_inf(self.trial.iter().map(|r| r * r).sum())
    }

    fn linearize(&mut self, x: &[f64], ne: &mut NormalEquations) -> bool {
        self.problem.residuals(x, &mut self.e);
        self.problem.jacobian(x, &mut self.jac);
        ne.clear();
        // Jᵀ is formed once so that JᵀJ goes through the blocked gemm kernel.
        let jt = self.jac.transpose();
        ne.add_block(&jt, &self.e);
        ne.cost.is_finite() && ne.jtj.iter().all(|v| v.is_finite()) && ne.jte.iter().all(|v| v.is_finite())
    }

    fn validation_cost(&mut self, x: &[f64]) -> Option<f64> {
        self.problem.validation_cost(x)
    }

    fn jt_second_derivative(&mut self, x: &[f64], v: &DVector<f64>, h: f64) -> Option<DVector<f64>> {
        let probe: Vec<f64> = x.iter().zip(v.iter()).map(|(a, b)| a + h * b).collect();
        self.problem.residuals(&probe, &mut self.trial);
        let jv = &self.jac * v;
        let rpp = DVector::from_iterator(
            self.e.len(),
            (0..self.e.len()).map(|i| 2.0 / h * ((self.trial[i] - self.e[i]) / h - jv[i])),
        );
        let out = self.jac.tr_mul(&rpp);
        out.iter().all(|v| v.is_finite()).then_some(out)
    }

    fn dense_linearize(&mut self, x: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
        self.problem.residuals(x, &mut self.e);
        self.problem.jacobian(x, &mut self.jac);
        Some((self.e.clone(), self.jac.clone()))
    }

    fn dense_residuals(&mut self, x: &[f64]) -> Option<Vec<f64>> {
        self.problem.residuals(x, &mut self.trial);
        Some(self.trial.clone())
    }
}

/// A [`NormalEquationsProblem`] as it is.
pub(crate) struct Streaming<'a, P: ?Sized>(pub(crate) &'a mut P);

impl<P: NormalEquationsProblem + ?Sized> Model for Streaming<'_, P> {
    fn n(&self) -> usize {
        self.0.parameter_count()
    }

    fn is_dense(&self) -> bool {
        false
    }

    fn cost(&mut self, x: &[f64]) -> f64 {
        finite_or_inf(self.0.cost(x))
    }

    fn linearize(&mut self, x: &[f64], ne: &mut NormalEquations) -> bool {
        self.0.normal_equations(x, ne);
        ne.cost.is_finite() && ne.jtj.iter().all(|v| v.is_finite()) && ne.jte.iter().all(|v| v.is_finite())
    }

    fn validation_cost(&mut self, x: &[f64]) -> Option<f64> {
        self.0.validation_cost(x)
    }

    fn jt_second_derivative(&mut self, _x: &[f64], _v: &DVector<f64>, _h: f64) -> Option<DVector<f64>> {
        None
    }

    fn dense_linearize(&mut self, _x: &[f64]) -> Option<(Vec<f64>, DMatrix<f64>)> {
        None
    }

    fn dense_residuals(&mut self, _x: &[f64]) -> Option<Vec<f64>> {
        None
    }
}

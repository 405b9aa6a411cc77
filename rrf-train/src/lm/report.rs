//! What a fit returns besides the parameters: why it stopped, what it
//! cost, and the error-against-time trace.

use std::time::Duration;

/// How a fit met its convergence test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Convergence {
    /// The cost reached the goal ([`crate::LevenbergMarquardt::with_goal`]).
    Goal,
    /// Every column of `J` is nearly orthogonal to the residuals:
    /// `max_j |(Jᵀe)_j| / (‖J_j‖·‖e‖) ≤ gtol` (the scale-invariant MINPACK
    /// test; Moré 1978).
    Gradient,
    /// No decrease of the cost was possible down to a negligible step,
    /// `‖D^{1/2}δ‖ ≤ xtol·(‖D^{1/2}x‖ + xtol)`, and either the residual
    /// vector is nearly orthogonal to the range of `J` (`‖P_J e‖/‖e‖ ≤`
    /// [`crate::LevenbergMarquardt::with_stall_tolerance`]) or the
    /// undamped Gauss-Newton step is below `√ε` relative (the residuals are
    /// at their rounding floor). The point is a minimum to working
    /// precision; it is then polished by Gauss-Newton steps (see
    /// [`Report::polish_steps`]).
    Step,
}

/// Why a fit stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Termination {
    /// A convergence test held.
    Converged(Convergence),
    /// The validation cost had no new best for `max_fail` consecutive
    /// iterations (early stopping, as MATLAB `trainlm`); the parameters
    /// returned are those of the best validation cost.
    ValidationStop {
        /// Iteration of the best validation cost.
        best_iteration: usize,
    },
    /// The iteration limit was reached.
    MaxIterations,
    /// The limit on residual evaluations was reached.
    MaxEvaluations,
    /// The time budget was spent.
    TimeBudget,
    /// No step decreased the cost before the damping exceeded its maximum.
    LambdaOverflow {
        /// The damping parameter that exceeded the maximum.
        lambda: f64,
    },
    /// No decrease of the cost was possible down to a negligible step, yet
    /// the residual vector is far from orthogonal to the range of `J` and
    /// the Gauss-Newton step is far from negligible: the
    /// solver is stuck (a plateau, a minimum at infinity, a kink) and does
    /// not claim convergence.
    Stalled {
        /// `‖P_J e‖/‖e‖` there (0 at a minimum, up to 1).
        cosine: f64,
        /// The undamped Gauss-Newton step relative to the parameters, in
        /// the damping's scaled norm (astronomically large on a plateau).
        gauss_newton_step: f64,
    },
    /// A convergence test held, but `dead_parameters` parameters have an
    /// exactly zero Jacobian column (on dense problems, also a column whose
    /// `(JᵀJ)_jj` is below the damping's floor, so that no step along it was
    /// really tried): the cost does not depend on them at this point, which
    /// may be a plateau rather than a minimum (BoxBOD from start 1 can
    /// underflow into one). Not claimed as convergence; the fallback runs.
    Degenerate {
        /// Parameters with a zero (or floored) column.
        dead_parameters: usize,
    },
    /// The residuals or Jacobian at the initial parameters are not finite.
    NonFiniteStart,
}

impl Termination {
    /// Whether the fit ended as intended: converged, or stopped early on
    /// validation.
    #[must_use]
    pub fn was_successful(&self) -> bool {
        matches!(self, Termination::Converged(_) | Termination::ValidationStop { .. })
    }

    /// The variant's name without its data (`"Converged"`, `"Stalled"`, …),
    /// as reports and CSV files print it.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Termination::Converged(_) => "Converged",
            Termination::ValidationStop { .. } => "ValidationStop",
            Termination::MaxIterations => "MaxIterations",
            Termination::MaxEvaluations => "MaxEvaluations",
            Termination::TimeBudget => "TimeBudget",
            Termination::LambdaOverflow { .. } => "LambdaOverflow",
            Termination::Stalled { .. } => "Stalled",
            Termination::Degenerate { .. } => "Degenerate",
            Termination::NonFiniteStart => "NonFiniteStart",
        }
    }
}

/// One point of the error-against-time trace, recorded at the start (row 0)
/// and after every accepted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TraceEntry {
    /// Iteration (accepted steps so far).
    pub iteration: usize,
    /// Seconds since the fit started.
    pub seconds: f64,
    /// The damping parameter after this iteration.
    pub lambda: f64,
    /// Training cost `Σ e²`.
    pub cost: f64,
    /// Validation cost, when the problem has validation data.
    pub validation_cost: Option<f64>,
}

/// The outcome of [`crate::LevenbergMarquardt::minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// Why the fit stopped.
    pub termination: Termination,
    /// Accepted steps.
    pub iterations: usize,
    /// Residual (cost) evaluations, including the initial one and those of
    /// rejected trials and geodesic-acceleration probes.
    pub evaluations: usize,
    /// Jacobian (normal-equation) evaluations.
    pub jacobian_evaluations: usize,
    /// Gauss-Newton polishing steps taken after [`Convergence::Step`]
    /// (problems without validation data only). The cost cannot rank
    /// points this close to the minimum (its rounding noise is larger than
    /// their differences), so each polishing step is accepted when it
    /// shrinks the gradient measure by 10 % and raises the cost by at most
    /// a relative 1e-9; these steps are not in the trace, and they are what
    /// lets the parameters reach 9–11 correct digits on the NIST problems.
    pub polish_steps: usize,
    /// Cost at the initial parameters.
    pub initial_cost: f64,
    /// Training cost at the returned parameters.
    pub cost: f64,
    /// Validation cost at the returned parameters, if the problem has
    /// validation data.
    pub validation_cost: Option<f64>,
    /// The gradient measure `max_j |(Jᵀe)_j| / (‖J_j‖·‖e‖)` at the last
    /// linearisation (0 for a zero residual).
    pub gradient: f64,
    /// The damping parameter at the end.
    pub lambda: f64,
    /// Whether the result comes from the fallback configuration
    /// ([`crate::LevenbergMarquardt::with_fallback`]); the evaluation counts
    /// and time then cover both attempts, the trace the fallback's (its
    /// seconds counted from the start of the first attempt).
    pub fallback_used: bool,
    /// Wall-clock time of the fit.
    pub elapsed: Duration,
    /// Cost against time.
    pub trace: Vec<TraceEntry>,
}

impl Report {
    /// The report of a run that has evaluated its start only (cost
    /// `initial_cost`, damping `lambda`): `NonFiniteStart` until the run
    /// says otherwise.
    pub(crate) fn at_start(initial_cost: f64, lambda: f64, start: std::time::Instant) -> Self {
        Report {
            termination: Termination::NonFiniteStart,
            iterations: 0,
            evaluations: 1,
            jacobian_evaluations: 1,
            polish_steps: 0,
            fallback_used: false,
            initial_cost,
            cost: initial_cost,
            validation_cost: None,
            gradient: f64::NAN,
            lambda,
            elapsed: start.elapsed(),
            trace: Vec::new(),
        }
    }

    /// Shorthand for `self.termination.was_successful()`.
    #[must_use]
    pub fn was_successful(&self) -> bool {
        self.termination.was_successful()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_variants_without_their_data() {
        let all = [
            Termination::Converged(Convergence::Gradient),
            Termination::ValidationStop { best_iteration: 3 },
            Termination::MaxIterations,
            Termination::MaxEvaluations,
            Termination::TimeBudget,
            Termination::LambdaOverflow { lambda: 1e16 },
            Termination::Stalled { cosine: 0.5, gauss_newton_step: 1e30 },
            Termination::Degenerate { dead_parameters: 2 },
            Termination::NonFiniteStart,
        ];
        for t in all {
            let debug = format!("{t:?}");
            assert!(debug.starts_with(t.name()), "{debug} vs {}", t.name());
            let rest = &debug[t.name().len()..];
            assert!(rest.is_empty() || rest.starts_with(['(', ' ']), "{debug}");
        }
    }
}

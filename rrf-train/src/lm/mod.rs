//! The Levenberg-Marquardt solver: configuration and entry points.

mod damped;
mod iterate;
mod model;
mod report;
mod schedule;
mod trust;

use std::time::Duration;

pub use damped::Damping;
pub use report::{Convergence, Report, Termination, TraceEntry};
pub use schedule::Schedule;
pub use trust::{RegionMethod, TrustRegion};

use crate::error::{Result, TrainError, check_finite, check_len};
use crate::{LeastSquaresProblem, NormalEquationsProblem};

/// Geodesic acceleration (Transtrum & Sethna 2012, "Improvements to the
/// Levenberg-Marquardt algorithm for nonlinear least-squares minimization",
/// arXiv:1201.5885): a second-order correction `a` to each step `v`, from
/// the residuals' second directional derivative along `v`; the trial step is
/// `v + a/2`, refused when `2‖a‖/‖v‖ > alpha`. Costs one residual
/// evaluation per trial; available for [`LeastSquaresProblem`]s only (the
/// streaming form holds no Jacobian).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeodesicAcceleration {
    /// Finite-difference step along `v` (default 0.1).
    pub h: f64,
    /// Largest accepted `2‖a‖/‖v‖` (default 0.75).
    pub alpha: f64,
}

impl Default for GeodesicAcceleration {
    fn default() -> Self {
        Self { h: 0.1, alpha: 0.75 }
    }
}

/// A dense Levenberg-Marquardt solver for `min_p Σ e_i(p)²`.
///
/// Each iteration solves `(JᵀJ + λ·D) δ = −Jᵀe` by Cholesky (see
/// [`Damping`] for `D`, [`Schedule`] for how λ moves). A failed
/// factorisation or a trial whose cost is not finite is a rejected step
/// (λ grows), never an error: the parameters stay finite.
///
/// Configure with the `with_*` methods; the whole configuration is
/// validated once, when [`minimize`](Self::minimize) starts.
///
/// ```
/// use rrf_train::{LeastSquaresProblem, LevenbergMarquardt};
/// use rrf_train::nalgebra::DMatrix;
///
/// /// e_i = p0·exp(p1·t_i) − y_i
/// struct Decay { t: Vec<f64>, y: Vec<f64> }
/// impl LeastSquaresProblem for Decay {
///     fn parameter_count(&self) -> usize { 2 }
///     fn residual_count(&self) -> usize { self.t.len() }
///     fn residuals(&mut self, p: &[f64], e: &mut [f64]) {
///         for i in 0..self.t.len() { e[i] = p[0] * (p[1] * self.t[i]).exp() - self.y[i]; }
///     }
///     fn jacobian(&mut self, p: &[f64], j: &mut DMatrix<f64>) {
///         for i in 0..self.t.len() {
///             let g = (p[1] * self.t[i]).exp();
///             j[(i, 0)] = g;
///             j[(i, 1)] = p[0] * self.t[i] * g;
///         }
///     }
/// }
///
/// let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.3).collect();
/// let y = t.iter().map(|t| 2.0 * (-0.5 * t).exp()).collect();
/// let (p, report) = LevenbergMarquardt::new().minimize(&mut Decay { t, y }, &[1.0, 0.0])?;
/// assert!(report.was_successful());
/// assert!((p[0] - 2.0).abs() < 1e-9 && (p[1] + 0.5).abs() < 1e-9);
/// # Ok::<(), rrf_train::TrainError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LevenbergMarquardt {
    pub(crate) schedule: Schedule,
    pub(crate) damping: Damping,
    pub(crate) lambda: f64,
    pub(crate) lambda_max: f64,
    pub(crate) max_iterations: usize,
    pub(crate) max_evaluations: usize,
    pub(crate) time_budget: Option<Duration>,
    pub(crate) goal: f64,
    pub(crate) gradient_tolerance: f64,
    pub(crate) step_tolerance: f64,
    pub(crate) stall_tolerance: f64,
    pub(crate) max_fail: usize,
    pub(crate) geodesic: Option<GeodesicAcceleration>,
    pub(crate) trust_region: Option<TrustRegion>,
    pub(crate) fallback: Option<Box<LevenbergMarquardt>>,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self::new()
    }
}

impl LevenbergMarquardt {
    /// The default solver: Marquardt's schedule (ν = 10, λ₀ = 1e-3) with
    /// Marquardt's scaling kept as a running maximum
    /// ([`Damping::RunningMax`]) and geodesic acceleration (dense problems
    /// only), λ_max = 1e16, at most 1000 iterations and 100 000
    /// evaluations, gradient and step tolerances 1e-12, stall tolerance
    /// 1e-2, `max_fail` = 6, no goal (0), no time budget, and a chain of
    /// three fallbacks (see [`with_fallback`](Self::with_fallback)): MINPACK's
    /// trust region ([`minpack`](Self::minpack), dense problems only), then
    /// [`levenberg_fallback`](Self::levenberg_fallback), then the unscaled
    /// trust region with the SVD step ([`TrustRegion::svd`], dense problems
    /// only).
    ///
    /// These defaults solve every shipped NIST StRD problem from both
    /// starts; plain [`Damping::Marquardt`] without geodesic acceleration
    /// stalls on BoxBOD and MGH17 from start 1 (run the `nist` example with
    /// `--no-geodesic --damping=marquardt`).
    #[must_use]
    pub fn new() -> Self {
        let svd = Self { trust_region: Some(TrustRegion::svd()), ..Self::minpack() };
        let levenberg = Self { fallback: Some(Box::new(svd)), ..Self::levenberg_fallback() };
        let chain = Self { fallback: Some(Box::new(levenberg)), ..Self::minpack() };
        Self { fallback: Some(Box::new(chain)), ..Self::base() }
    }

    /// MINPACK's `lmder` (see [`TrustRegion`]): the trust region of radius
    /// factor 100, `ftol` 1e-15, otherwise as [`new`](Self::new) without a
    /// fallback. On the streaming form it runs the λ schedule.
    #[must_use]
    pub fn minpack() -> Self {
        Self { trust_region: Some(TrustRegion::default()), geodesic: None, ..Self::base() }
    }

    /// The defaults without a fallback.
    fn base() -> Self {
        Self {
            schedule: Schedule::default(),
            damping: Damping::default(),
            lambda: 1e-3,
            lambda_max: 1e16,
            max_iterations: 1000,
            max_evaluations: 100_000,
            time_budget: None,
            goal: 0.0,
            gradient_tolerance: 1e-12,
            step_tolerance: 1e-12,
            stall_tolerance: 1e-2,
            max_fail: 6,
            geodesic: Some(GeodesicAcceleration::default()),
            trust_region: None,
            fallback: None,
        }
    }

    /// The default fallback: Levenberg damping `D = I` without geodesic
    /// acceleration, otherwise as [`new`](Self::new). Its path differs most
    /// from the scale-invariant default where that one fails (Meyer and
    /// Bard from 100·x₀, Box 3-D from 10·x₀ in the MGH set).
    #[must_use]
    pub fn levenberg_fallback() -> Self {
        // λ multiplies I here, so its useful range follows the scale of JᵀJ
        // (1e40 for Chebyquad from 100·x₀): no practical upper bound.
        Self { damping: Damping::Levenberg, geodesic: None, lambda_max: 1e300, ..Self::base() }
    }

    /// MATLAB `trainlm`: Levenberg damping `D = I`, μ₀ = 1e-3, ×0.1 after
    /// success, ×10 after failure, μ_max = 1e10, no geodesic acceleration;
    /// other settings as [`new`](Self::new).
    #[must_use]
    pub fn trainlm() -> Self {
        Self::new()
            .with_schedule(Schedule::TRAINLM)
            .with_damping(Damping::Levenberg)
            .with_lambda_max(1e10)
            .with_geodesic_acceleration(None)
            .with_fallback(None)
    }

    /// A second method to run, from the initial parameters again, when a fit
    /// ends stalled, degenerate, with λ overflowing, out of evaluations or
    /// iterations, or with a start whose cost overflows; `None` for none. Only the
    /// fallback's schedule, damping, λ₀, λ_max, geodesic and trust-region
    /// settings and its own fallback (a chain, tried in turn) are used;
    /// limits and tolerances are this solver's. A trust-region stage is
    /// skipped on the streaming form. The evaluation budget is shared: each
    /// stage with a further one gets half of what is left, the last stage
    /// all of it (and what is left of the time budget); the iteration limit
    /// applies to each stage. The better result is
    /// returned (a successful one first, then the lower cost), with
    /// [`Report::fallback_used`] telling whether it came from a fallback and
    /// the counts of every stage run.
    #[must_use]
    pub fn with_fallback(mut self, fallback: Option<LevenbergMarquardt>) -> Self {
        self.fallback = fallback.map(Box::new);
        self
    }

    /// The λ schedule.
    #[must_use]
    pub fn with_schedule(mut self, schedule: Schedule) -> Self {
        self.schedule = schedule;
        self
    }

    /// The damping matrix.
    #[must_use]
    pub fn with_damping(mut self, damping: Damping) -> Self {
        self.damping = damping;
        self
    }

    /// Initial λ (> 0).
    #[must_use]
    pub fn with_lambda(mut self, lambda: f64) -> Self {
        self.lambda = lambda;
        self
    }

    /// Largest λ; beyond it the fit ends with
    /// [`Termination::LambdaOverflow`].
    #[must_use]
    pub fn with_lambda_max(mut self, lambda_max: f64) -> Self {
        self.lambda_max = lambda_max;
        self
    }

    /// Most accepted steps.
    #[must_use]
    pub fn with_max_iterations(mut self, n: usize) -> Self {
        self.max_iterations = n;
        self
    }

    /// Most residual evaluations (≥ 1).
    #[must_use]
    pub fn with_max_evaluations(mut self, n: usize) -> Self {
        self.max_evaluations = n;
        self
    }

    /// Wall-clock budget, checked after every trial.
    #[must_use]
    pub fn with_time_budget(mut self, budget: Duration) -> Self {
        self.time_budget = Some(budget);
        self
    }

    /// Stop once the cost is at most `goal` (≥ 0; the RRF report uses 0.05).
    #[must_use]
    pub fn with_goal(mut self, goal: f64) -> Self {
        self.goal = goal;
        self
    }

    /// `gtol` of [`Convergence::Gradient`] (≥ 0).
    #[must_use]
    pub fn with_gradient_tolerance(mut self, gtol: f64) -> Self {
        self.gradient_tolerance = gtol;
        self
    }

    /// `xtol` of [`Convergence::Step`] (≥ 0).
    #[must_use]
    pub fn with_step_tolerance(mut self, xtol: f64) -> Self {
        self.step_tolerance = xtol;
        self
    }

    /// The largest `‖P_J e‖/‖e‖` (cosine between the residuals and the
    /// range of `J`) at which a point where no decrease is possible counts
    /// as [`Convergence::Step`]; above it the fit ends as
    /// [`Termination::Stalled`] (in `[0, 1]`).
    #[must_use]
    pub fn with_stall_tolerance(mut self, tol: f64) -> Self {
        self.stall_tolerance = tol;
        self
    }

    /// Consecutive iterations without a new best validation cost before
    /// [`Termination::ValidationStop`] (≥ 1; `trainlm` uses 6).
    #[must_use]
    pub fn with_max_fail(mut self, max_fail: usize) -> Self {
        self.max_fail = max_fail;
        self
    }

    /// Geodesic acceleration, or `None` to turn it off.
    #[must_use]
    pub fn with_geodesic_acceleration(mut self, geodesic: Option<GeodesicAcceleration>) -> Self {
        self.geodesic = geodesic;
        self
    }

    /// MINPACK's trust-region method (`lmder`, Moré 1978) in place of the
    /// λ schedule, for dense problems ([`minimize`](Self::minimize)); `None`
    /// (the default) for the schedule. With it the schedule, damping, λ₀,
    /// λ_max and geodesic settings are not used; the limits, the gradient
    /// and step tolerances (`gtol`, `xtol`), the goal and the validation
    /// rule are. Streaming problems always use the schedule.
    #[must_use]
    pub fn with_trust_region(mut self, trust_region: Option<TrustRegion>) -> Self {
        self.trust_region = trust_region;
        self
    }

    /// The time budget of one minimisation, if any.
    #[must_use]
    pub fn time_budget(&self) -> Option<Duration> {
        self.time_budget
    }

    /// The iteration limit.
    #[must_use]
    pub fn max_iterations(&self) -> usize {
        self.max_iterations
    }

    /// The schedule in use.
    #[must_use]
    pub fn schedule(&self) -> Schedule {
        self.schedule
    }

    /// Checks the whole configuration.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] naming the first invalid setting.
    pub fn validate(&self) -> Result<()> {
        let bad = |parameter, value: f64, reason| {
            Err(TrainError::InvalidParameter { parameter, value: value.to_string(), reason })
        };
        let positive = |x: f64| x > 0.0 && x.is_finite();
        let non_negative = |x: f64| x >= 0.0 && x.is_finite();
        match self.schedule {
            Schedule::Marquardt { nu } if !(nu > 1.0 && nu.is_finite()) => {
                return bad("nu", nu, "must be finite and > 1");
            }
            Schedule::Trainlm { decrease, .. } if !(decrease > 0.0 && decrease < 1.0) => {
                return bad("decrease", decrease, "must be in (0, 1)");
            }
            Schedule::Trainlm { increase, .. } if !(increase > 1.0 && increase.is_finite()) => {
                return bad("increase", increase, "must be finite and > 1");
            }
            _ => {}
        }
        if let Damping::Marquardt { floor } | Damping::RunningMax { floor } = self.damping
            && !(floor > 0.0 && floor < 1.0)
        {
            return bad("floor", floor, "must be in (0, 1)");
        }
        if !positive(self.lambda) {
            return bad("lambda", self.lambda, "must be finite and > 0");
        }
        if self.lambda_max.is_nan() || self.lambda_max < self.lambda {
            return bad("lambda_max", self.lambda_max, "must be at least the initial lambda");
        }
        if self.max_evaluations == 0 {
            return bad("max_evaluations", 0.0, "must be at least 1");
        }
        if self.max_fail == 0 {
            return bad("max_fail", 0.0, "must be at least 1");
        }
        for (name, v) in [
            ("goal", self.goal),
            ("gradient_tolerance", self.gradient_tolerance),
            ("step_tolerance", self.step_tolerance),
            ("stall_tolerance", self.stall_tolerance),
        ] {
            if !non_negative(v) {
                return bad(name, v, "must be finite and >= 0");
            }
        }
        if let Some(g) = self.geodesic {
            if !positive(g.h) {
                return bad("geodesic h", g.h, "must be finite and > 0");
            }
            if !positive(g.alpha) {
                return bad("geodesic alpha", g.alpha, "must be finite and > 0");
            }
        }
        if let Some(t) = self.trust_region {
            if !positive(t.factor) {
                return bad("trust region factor", t.factor, "must be finite and > 0");
            }
            if !non_negative(t.ftol) {
                return bad("trust region ftol", t.ftol, "must be finite and >= 0");
            }
        }
        match &self.fallback {
            Some(f) => f.validate(),
            None => Ok(()),
        }
    }

    /// One attempt: the trust region where configured and the problem is
    /// dense, the λ schedule otherwise.
    fn attempt<M: model::Model>(&self, model: &mut M, initial: &[f64]) -> (Vec<f64>, Report) {
        if let Some(tr) = self.trust_region
            && let Some(out) = trust::run(self, tr, model, initial)
        {
            return out;
        }
        iterate::run(self, model, initial)
    }

    /// Runs the fit, then the fallback (and its own fallback, in turn) if
    /// the fit wants one. A stage with a further fallback gets half of the
    /// evaluations left, the last stage all of them.
    fn run<M: model::Model>(&self, model: &mut M, initial: &[f64]) -> (Vec<f64>, Report) {
        // A trust-region stage needs the Jacobian: the streaming form skips it.
        let mut next = self.fallback.as_deref();
        while let Some(f) = next.filter(|f| f.trust_region.is_some() && !model.is_dense()) {
            next = f.fallback.as_deref();
        }
        let Some(fallback) = next else {
            return self.attempt(model, initial);
        };
        let start = std::time::Instant::now();
        let first = Self { fallback: None, max_evaluations: (self.max_evaluations / 2).max(1), ..self.clone() };
        let (x1, r1) = first.attempt(model, initial);
        if !matches!(
            r1.termination,
            Termination::Stalled { .. }
                | Termination::Degenerate { .. }
                | Termination::LambdaOverflow { .. }
                | Termination::MaxEvaluations
                | Termination::MaxIterations
                | Termination::NonFiniteStart
        ) {
            return (x1, r1);
        }
        // The fallback changes the method; limits and tolerances stay.
        let mut second = Self {
            schedule: fallback.schedule,
            damping: fallback.damping,
            lambda: fallback.lambda,
            lambda_max: fallback.lambda_max,
            geodesic: fallback.geodesic,
            trust_region: fallback.trust_region,
            fallback: fallback.fallback.clone(),
            max_evaluations: self.max_evaluations.saturating_sub(r1.evaluations).max(1),
            ..self.clone()
        };
        if let Some(b) = self.time_budget {
            second.time_budget = Some(b.saturating_sub(start.elapsed()));
        }
        let (x2, mut r2) = second.run(model, initial);
        let offset = r1.elapsed.as_secs_f64();
        for t in &mut r2.trace {
            t.seconds += offset;
        }
        let better = (r2.was_successful(), -r2.cost) > (r1.was_successful(), -r1.cost);
        let (evaluations, jacobians) =
            (r1.evaluations + r2.evaluations, r1.jacobian_evaluations + r2.jacobian_evaluations);
        let (x, mut r) = if better { (x2, r2) } else { (x1, r1) };
        r.fallback_used = better;
        r.evaluations = evaluations;
        r.jacobian_evaluations = jacobians;
        r.elapsed = start.elapsed();
        (x, r)
    }

    /// Minimises a dense problem from `initial`; returns the parameters and
    /// the report. Numerical trouble is reported in
    /// [`Report::termination`], not as an error.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for an invalid configuration or a
    /// problem without parameters, [`TrainError::DimensionMismatch`] and
    /// [`TrainError::NonFinite`] for bad initial parameters.
    pub fn minimize<P: LeastSquaresProblem + ?Sized>(
        &self,
        problem: &mut P,
        initial: &[f64],
    ) -> Result<(Vec<f64>, Report)> {
        self.check(problem.parameter_count(), initial)?;
        Ok(self.run(&mut model::Dense::new(problem), initial))
    }

    /// Minimises a problem given in streaming form (see
    /// [`NormalEquationsProblem`]); geodesic acceleration does not apply.
    ///
    /// # Errors
    /// As [`minimize`](Self::minimize).
    pub fn minimize_streaming<P: NormalEquationsProblem + ?Sized>(
        &self,
        problem: &mut P,
        initial: &[f64],
    ) -> Result<(Vec<f64>, Report)> {
        self.check(problem.parameter_count(), initial)?;
        Ok(self.run(&mut model::Streaming(problem), initial))
    }

    fn check(&self, n: usize, initial: &[f64]) -> Result<()> {
        self.validate()?;
        if n == 0 {
            return Err(TrainError::InvalidParameter {
                parameter: "parameter_count",
                value: "0".into(),
                reason: "a problem needs at least one parameter",
            });
        }
        check_len("initial parameters", n, initial.len())?;
        check_finite(initial, "initial parameters")
    }
}

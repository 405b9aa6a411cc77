//! The Levenberg-Marquardt iteration shared by both problem forms.

use std::time::Instant;

use nalgebra::DVector;

use super::Damping;
use super::damped::damped_step;
use super::model::Model;
use super::schedule::ScheduleState;
use super::{Convergence, LevenbergMarquardt, Report, Termination, TraceEntry};
use crate::NormalEquations;

/// Most Gauss-Newton polishing steps after [`Convergence::Step`].
const POLISH_STEPS: usize = 30;
/// A polishing step must shrink the gradient measure at least this much.
const POLISH_GAIN: f64 = 0.9;
/// Relative cost increase a polishing step may show (rounding noise only:
/// polishing moves within the region where cost differences are noise).
const POLISH_COST_SLACK: f64 = 1e-9;

/// `max_j |(Jᵀe)_j| / (‖J_j‖·‖e‖)`, the cosine between the residual vector
/// and the Jacobian column most aligned with it (Moré 1978, "The
/// Levenberg-Marquardt algorithm: implementation and theory",
/// doi:10.1007/BFb0067700); 0 for a zero residual.
pub(crate) fn gradient_measure(ne: &NormalEquations) -> f64 {
    if ne.cost <= 0.0 {
        return 0.0;
    }
    let norm_e = ne.cost.sqrt();
    (0..ne.parameter_count())
        .filter(|&j| ne.jtj[(j, j)] > 0.0)
        .map(|j| ne.jte[j].abs() / (ne.jtj[(j, j)].sqrt() * norm_e))
        .fold(0.0, f64::max)
}

fn scaled_norm(v: &DVector<f64>, d: &DVector<f64>) -> f64 {
    v.iter().zip(d.iter()).map(|(x, di)| x * x * di).sum::<f64>().sqrt()
}

/// Reduction of `‖e + Jδ‖²` predicted by the linear model:
/// `−2 gᵀδ − δᵀ(JᵀJ)δ`.
fn predicted_reduction(ne: &NormalEquations, delta: &DVector<f64>) -> f64 {
    -2.0 * ne.jte.dot(delta) - delta.dot(&(&ne.jtj * delta))
}

/// Largest relative Gauss-Newton step (`√ε`) at which a point where no
/// decrease is possible still counts as a minimum: the linear model puts
/// the minimum within rounding distance. At the rounding floor of a
/// zero-residual fit (Lanczos1) the step is ~1e-11 while the residuals
/// are noise (cosine up to ~0.1); on a plateau it is astronomically large.
const STATIONARY_STEP: f64 = 1.5e-8;

/// Damping of [`range_cosine`]'s Gauss-Newton step, relative to the
/// diagonal: enough to regularise an exactly rank-deficient `J`, far too
/// little to hide a column however small its scale.
const RANGE_DAMPING: f64 = 1e-10;

/// `‖P e‖/‖e‖` with `P` the projection on the range of `J`: the cosine
/// between the residual vector and the Jacobian's range, through a nearly
/// undamped Gauss-Newton step scaled by the exact `diag(JᵀJ)` (a column of
/// scale 1e-48 still counts). 0 for a zero residual, 1 when unknown.
fn range_cosine(ne: &NormalEquations) -> f64 {
    if ne.cost <= 0.0 {
        return 0.0;
    }
    gauss_newton_step(ne).map_or(1.0, |delta| (predicted_reduction(ne, &delta).max(0.0) / ne.cost).sqrt().min(1.0))
}

/// The Gauss-Newton step, damped by [`RANGE_DAMPING`] times the exact
/// diagonal of `JᵀJ`.
fn gauss_newton_step(ne: &NormalEquations) -> Option<DVector<f64>> {
    let n = ne.parameter_count();
    let d = DVector::from_iterator(n, (0..n).map(|i| ne.jtj[(i, i)].max(f64::MIN_POSITIVE)));
    damped_step(&ne.jtj, &ne.jte, &d, RANGE_DAMPING)
}

/// Where no decrease of the cost is possible down to a negligible step: a
/// minimum ([`Convergence::Step`]) when the residuals are nearly orthogonal
/// to the range of `J` or the Gauss-Newton step is below `√ε` relative, a
/// stall otherwise.
///
/// The step is measured in the norm of the exact `diag(JᵀJ)`, not of a
/// floored damping diagonal: a floor relative to the largest column would
/// inflate `‖x‖` by a parameter whose column is 1e-18 of another's (a badly
/// scaled problem, not a dead one) and call a stall a minimum.
pub(crate) fn classify_stop(ne: &NormalEquations, x: &DVector<f64>, stall_tolerance: f64) -> Termination {
    let cosine = range_cosine(ne);
    let n = ne.parameter_count();
    let d = DVector::from_iterator(n, (0..n).map(|i| ne.jtj[(i, i)].max(f64::MIN_POSITIVE)));
    let d = &d;
    let x_norm = scaled_norm(x, d);
    let gauss_newton =
        gauss_newton_step(ne).map_or(f64::INFINITY, |gn| scaled_norm(&gn, d) / (x_norm + f64::MIN_POSITIVE));
    if cosine <= stall_tolerance || gauss_newton <= STATIONARY_STEP {
        Termination::Converged(Convergence::Step)
    } else {
        Termination::Stalled { cosine, gauss_newton_step: gauss_newton }
    }
}

/// Best-validation bookkeeping (early stopping as `trainlm`).
struct Validation {
    best: f64,
    best_x: DVector<f64>,
    best_cost: f64,
    best_iteration: usize,
    fails: usize,
}

struct Iteration<'a, M> {
    cfg: &'a LevenbergMarquardt,
    model: &'a mut M,
    start: Instant,
    x: DVector<f64>,
    ne: NormalEquations,
    trial_ne: NormalEquations,
    cost: f64,
    sched: ScheduleState,
    report: Report,
    /// The damping diagonal of the last iteration.
    d: Option<DVector<f64>>,
}

impl<'a, M: Model> Iteration<'a, M> {
    fn new(
        cfg: &'a LevenbergMarquardt,
        model: &'a mut M,
        start: Instant,
        x: DVector<f64>,
        ne: NormalEquations,
        report: Report,
    ) -> Self {
        let n = model.n();
        Iteration {
            cfg,
            model,
            start,
            x,
            cost: ne.cost,
            ne,
            trial_ne: NormalEquations::zeros(n),
            sched: ScheduleState::new(cfg.schedule, cfg.lambda),
            report,
            d: None,
        }
    }
}

enum Trial {
    /// A finite step that lowered the cost; the trial linearisation is in
    /// `trial_ne`.
    Accepted {
        x: DVector<f64>,
        cost: f64,
        rho: f64,
    },
    Rejected {
        small: bool,
    },
}

impl<M: Model> Iteration<'_, M> {
    fn out_of_time(&self) -> bool {
        self.cfg.time_budget.is_some_and(|b| self.start.elapsed() >= b)
    }

    /// One trial step at damping `lambda`.
    fn trial(&mut self, d: &DVector<f64>, x_norm: f64, lambda: f64) -> Trial {
        let Some(v) = damped_step(&self.ne.jtj, &self.ne.jte, d, lambda) else {
            return Trial::Rejected { small: false };
        };
        let mut step = Some(v.clone());
        if let Some(geo) = self.cfg.geodesic
            && let Some(jr) = self.model.jt_second_derivative(self.x.as_slice(), &v, geo.h)
        {
            self.report.evaluations += 1;
            if let Some(a) = damped_step(&self.ne.jtj, &jr, d, lambda) {
                let ratio = 2.0 * scaled_norm(&a, d) / scaled_norm(&v, d);
                step = (ratio <= geo.alpha).then(|| &v + 0.5 * &a);
            }
        }
        let tol = self.cfg.step_tolerance;
        let small = scaled_norm(step.as_ref().unwrap_or(&v), d) <= tol * (x_norm + tol);
        let Some(delta) = step else {
            return Trial::Rejected { small };
        };
        let x_new = &self.x + &delta;
        let c_new = self.model.cost(x_new.as_slice());
        self.report.evaluations += 1;
        // `cost` maps NaN to +∞, so this comparison is total.
        if c_new >= self.cost {
            return Trial::Rejected { small };
        }
        let pred = predicted_reduction(&self.ne, &delta);
        let rho = if pred > 0.0 { (self.cost - c_new) / pred } else { 1.0 };
        self.report.jacobian_evaluations += 1;
        if self.model.linearize(x_new.as_slice(), &mut self.trial_ne) {
            Trial::Accepted { x: x_new, cost: c_new, rho }
        } else {
            Trial::Rejected { small }
        }
    }

    /// After no decrease of the cost is possible, Gauss-Newton steps that
    /// keep shrinking the gradient: the cost can no longer tell points
    /// apart (its rounding noise exceeds the differences), the gradient
    /// still can. Returns the number of steps taken.
    fn polish(&mut self) -> usize {
        let mut grad = gradient_measure(&self.ne);
        let ceiling = self.cost * (1.0 + POLISH_COST_SLACK);
        let mut steps = 0;
        while steps < POLISH_STEPS && grad > 0.0 && self.report.evaluations < self.cfg.max_evaluations {
            // Nearly undamped (as in range_cosine), falling back to the
            // damping of the last accepted step for a singular JᵀJ.
            let Some(delta) = gauss_newton_step(&self.ne).or_else(|| {
                let d = self.cfg.damping.diagonal(&self.ne.jtj, self.d.as_ref());
                damped_step(&self.ne.jtj, &self.ne.jte, &d, self.sched.lambda())
            }) else {
                break;
            };
            let x_new = &self.x + &delta;
            self.report.evaluations += 1;
            self.report.jacobian_evaluations += 1;
            if !self.model.linearize(x_new.as_slice(), &mut self.trial_ne) {
                break;
            }
            let g_new = gradient_measure(&self.trial_ne);
            if !(self.trial_ne.cost <= ceiling && g_new <= POLISH_GAIN * grad) {
                break;
            }
            self.x = x_new;
            self.cost = self.trial_ne.cost;
            std::mem::swap(&mut self.ne, &mut self.trial_ne);
            grad = g_new;
            steps += 1;
        }
        steps
    }

    fn trace(&mut self, iteration: usize, validation_cost: Option<f64>) {
        self.report.trace.push(TraceEntry {
            iteration,
            seconds: self.start.elapsed().as_secs_f64(),
            lambda: self.sched.lambda(),
            cost: self.cost,
            validation_cost,
        });
    }
}

/// Gauss-Newton polishing (as after [`Convergence::Step`] here) of a point
/// another method converged to; returns the point, its normal equations and
/// the report with `polish_steps` and `gradient` set.
pub(crate) fn polish_at<M: Model>(
    cfg: &LevenbergMarquardt,
    model: &mut M,
    x: DVector<f64>,
    ne: NormalEquations,
    report: Report,
) -> (DVector<f64>, NormalEquations, Report) {
    let mut it = Iteration::new(cfg, model, Instant::now(), x, ne, report);
    it.report.polish_steps = it.polish();
    it.report.gradient = gradient_measure(&it.ne);
    (it.x, it.ne, it.report)
}

pub(crate) fn run<M: Model>(cfg: &LevenbergMarquardt, model: &mut M, initial: &[f64]) -> (Vec<f64>, Report) {
    let start = Instant::now();
    let n = model.n();
    let mut ne = NormalEquations::zeros(n);
    let finite = model.linearize(initial, &mut ne);
    let report = Report::at_start(ne.cost, cfg.lambda, start);
    let mut it = Iteration::new(cfg, model, start, DVector::from_column_slice(initial), ne, report);
    if !finite {
        return (initial.to_vec(), it.report);
    }
    let initial_val = it.model.validation_cost(initial);
    let mut val = initial_val.map(|v| Validation {
        best: v,
        best_x: it.x.clone(),
        best_cost: it.cost,
        best_iteration: 0,
        fails: 0,
    });
    it.trace(0, initial_val);
    let mut iteration = 0;

    let termination = 'outer: loop {
        let grad = gradient_measure(&it.ne);
        it.report.gradient = grad;
        if it.cost <= cfg.goal {
            break Termination::Converged(Convergence::Goal);
        }
        if grad <= cfg.gradient_tolerance {
            break Termination::Converged(Convergence::Gradient);
        }
        if iteration >= cfg.max_iterations {
            break Termination::MaxIterations;
        }
        if it.report.evaluations >= cfg.max_evaluations {
            break Termination::MaxEvaluations;
        }
        if it.out_of_time() {
            break Termination::TimeBudget;
        }
        let d = cfg.damping.diagonal(&it.ne.jtj, it.d.as_ref());
        it.d = Some(d.clone());
        let x_norm = scaled_norm(&it.x, &d);
        let mut lambda = it.sched.begin();
        let (x_new, c_new, rho) = loop {
            if lambda > cfg.lambda_max {
                break 'outer Termination::LambdaOverflow { lambda };
            }
            match it.trial(&d, x_norm, lambda) {
                Trial::Accepted { x, cost, rho } => break (x, cost, rho),
                Trial::Rejected { small: true } => {
                    break 'outer classify_stop(&it.ne, &it.x, cfg.stall_tolerance);
                }
                Trial::Rejected { small: false } => {}
            }
            if it.report.evaluations >= cfg.max_evaluations {
                break 'outer Termination::MaxEvaluations;
            }
            if it.out_of_time() {
                break 'outer Termination::TimeBudget;
            }
            lambda = it.sched.rejected();
        };

        it.sched.accepted(rho);
        it.x = x_new;
        it.cost = c_new;
        std::mem::swap(&mut it.ne, &mut it.trial_ne);
        iteration += 1;
        let current_val = it.model.validation_cost(it.x.as_slice());
        if let (Some(v), Some(c)) = (val.as_mut(), current_val) {
            if c < v.best {
                *v = Validation {
                    best: c,
                    best_x: it.x.clone(),
                    best_cost: it.cost,
                    best_iteration: iteration,
                    fails: 0,
                };
            } else {
                v.fails += 1;
            }
        }
        it.trace(iteration, current_val);
        if let Some(v) = &val
            && v.fails >= cfg.max_fail
        {
            break Termination::ValidationStop { best_iteration: v.best_iteration };
        }
    };

    // A column below the damping's floor was damped by the floor, not by its
    // own curvature: no step along it was really tried (a parameter scaled
    // 1e-9 against another's 1e9), so a minimum is not claimed for it.
    let floor = match cfg.damping {
        Damping::Marquardt { floor } | Damping::RunningMax { floor } if it.model.is_dense() => floor,
        _ => 0.0,
    };
    let max = (0..n).map(|j| it.ne.jtj[(j, j)]).fold(0.0f64, f64::max);
    let dead_parameters = (0..n).filter(|&j| it.ne.jtj[(j, j)] <= floor * max || it.ne.jtj[(j, j)] == 0.0).count();
    let termination = match termination {
        Termination::Converged(Convergence::Gradient | Convergence::Step) if dead_parameters > 0 => {
            Termination::Degenerate { dead_parameters }
        }
        t => t,
    };
    if termination == Termination::Converged(Convergence::Step) && val.is_none() {
        it.report.polish_steps = it.polish();
        it.report.gradient = gradient_measure(&it.ne);
    }
    let mut report = it.report;
    report.termination = termination;
    report.iterations = iteration;
    report.lambda = it.sched.lambda();
    report.elapsed = start.elapsed();
    match val {
        Some(v) => {
            report.cost = v.best_cost;
            report.validation_cost = Some(v.best);
            (v.best_x.as_slice().to_vec(), report)
        }
        None => {
            report.cost = it.cost;
            (it.x.as_slice().to_vec(), report)
        }
    }
}

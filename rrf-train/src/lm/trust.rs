//! The trust-region Levenberg-Marquardt method of MINPACK's `lmder`
//! (Moré 1978, "The Levenberg-Marquardt algorithm: implementation and
//! theory", doi:10.1007/BFb0067700; Moré, Garbow & Hillstrom 1980, MINPACK
//! User Guide, ANL-80-74): the step is bounded by a radius Δ on `‖D δ‖`
//! with `D` the running maximum of the Jacobian's column norms, λ is found
//! for the radius (`lmpar`), and the damped system is solved through the QR
//! factorisation of `J` with column pivoting (`qrfac`, `qrsolv`), never
//! through `JᵀJ`, whose condition number is the square of `J`'s.

// The index loops follow MINPACK's Fortran, so that each can be checked
// line by line against `lmder`, `lmpar`, `qrfac` and `qrsolv`.
#![allow(clippy::needless_range_loop)]

use std::time::Instant;

use nalgebra::{DMatrix, DVector};

use super::model::Model;
use super::{Convergence, LevenbergMarquardt, Report, Termination, TraceEntry};
use crate::NormalEquations;

/// MINPACK's trust-region control, for dense problems.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrustRegion {
    /// The initial radius is `factor·‖D x₀‖` (or `factor` where that is 0);
    /// MINPACK's default 100, its guide's advice 0.1–100.
    pub factor: f64,
    /// `ftol`: the fit has converged when both the actual and the predicted
    /// relative reductions of `‖e‖²` are at most this (default 1e-15).
    pub ftol: f64,
    /// How the region is measured and the step found in it.
    pub method: RegionMethod,
}

/// The two trust-region methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RegionMethod {
    /// MINPACK's `lmder`: the region on `‖D δ‖` with `D` the running maximum
    /// of the column norms, λ for the radius by `lmpar` on the pivoted QR
    /// factorisation (Moré 1978).
    #[default]
    Minpack,
    /// The region on `‖δ‖` itself (no scaling), the step found exactly from
    /// the SVD of `J` by Newton's method on `‖δ(α)‖ = Δ` (Moré & Sorensen
    /// 1983; Nocedal & Wright 2006, §4.3), the radius quartered below a
    /// ratio of 1/4 and doubled above 3/4 at the boundary (Nocedal & Wright,
    /// Algorithm 4.1), any decrease accepted: the unbounded case of the
    /// trust-region reflective method (Branch, Coleman & Li 1999), as scipy's
    /// `least_squares(method="trf")` runs it. Unscaled, it takes paths the
    /// scale-invariant methods do not (Beale and Box 3-D from 100·x₀ in the
    /// MGH set).
    Svd,
}

impl Default for TrustRegion {
    fn default() -> Self {
        Self { factor: 100.0, ftol: 1e-15, method: RegionMethod::Minpack }
    }
}

impl TrustRegion {
    /// [`RegionMethod::Svd`] with the initial radius `‖x₀‖` (factor 1) and
    /// `ftol` 1e-15.
    #[must_use]
    pub fn svd() -> Self {
        Self { factor: 1.0, ftol: 1e-15, method: RegionMethod::Svd }
    }
}

fn norm(v: &[f64]) -> f64 {
    // The components can be as large as 1e150 (a start that nearly
    // overflows): scale before squaring, as MINPACK's enorm does.
    let max = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if max == 0.0 || !max.is_finite() {
        return max;
    }
    max * v.iter().map(|x| (x / max) * (x / max)).sum::<f64>().sqrt()
}

/// `J P = Q R` by Householder reflections with column pivoting on the
/// largest remaining column norm, as MINPACK's `qrfac` (nalgebra's
/// `ColPivQR` pivots on the largest entry instead, which does not reveal the
/// rank the way `lmpar` assumes). `a` is `m × n` column-major with
/// `m ≥ n`; on return its upper triangle holds `R` above the diagonal and
/// its lower part the reflections; the diagonal of `R` is returned.
struct Qr {
    m: usize,
    n: usize,
    a: Vec<f64>,
    rdiag: Vec<f64>,
    ipvt: Vec<usize>,
    /// Column norms of `J` before the factorisation.
    acnorm: Vec<f64>,
}

impl Qr {
    fn new(jac: &DMatrix<f64>) -> Self {
        let (rows, n) = jac.shape();
        let m = rows.max(n);
        let mut a = vec![0.0; m * n];
        for j in 0..n {
            a[j * m..j * m + rows].copy_from_slice(jac.column(j).as_slice());
        }
        let acnorm: Vec<f64> = (0..n).map(|j| norm(&a[j * m..(j + 1) * m])).collect();
        let mut rdiag = acnorm.clone();
        let mut wa = acnorm.clone();
        let mut ipvt: Vec<usize> = (0..n).collect();
        for j in 0..n {
            let kmax = (j..n).fold(j, |k, i| if rdiag[i] > rdiag[k] { i } else { k });
            if kmax != j {
                for i in 0..m {
                    a.swap(j * m + i, kmax * m + i);
                }
                rdiag[kmax] = rdiag[j];
                wa[kmax] = wa[j];
                ipvt.swap(j, kmax);
            }
            let mut ajnorm = norm(&a[j * m + j..(j + 1) * m]);
            if ajnorm != 0.0 {
                if a[j * m + j] < 0.0 {
                    ajnorm = -ajnorm;
                }
                for i in j..m {
                    a[j * m + i] /= ajnorm;
                }
                a[j * m + j] += 1.0;
                for k in j + 1..n {
                    let sum: f64 = (j..m).map(|i| a[j * m + i] * a[k * m + i]).sum();
                    let temp = sum / a[j * m + j];
                    for i in j..m {
                        a[k * m + i] -= temp * a[j * m + i];
                    }
                    if rdiag[k] != 0.0 {
                        let t = a[k * m + j] / rdiag[k];
                        rdiag[k] *= (1.0 - t * t).max(0.0).sqrt();
                        if 0.05 * (rdiag[k] / wa[k]).powi(2) <= f64::EPSILON {
                            rdiag[k] = norm(&a[k * m + j + 1..(k + 1) * m]);
                            wa[k] = rdiag[k];
                        }
                    }
                }
            }
            rdiag[j] = -ajnorm;
        }
        Self { m, n, a, rdiag, ipvt, acnorm }
    }

    /// The first `n` components of `Qᵀ f` (`f` of length ≤ m, padded with 0).
    fn qt_mul(&self, f: &[f64]) -> Vec<f64> {
        let m = self.m;
        let mut w = vec![0.0; m];
        w[..f.len()].copy_from_slice(f);
        for j in 0..self.n {
            let ajj = self.a[j * m + j];
            if ajj != 0.0 {
                let sum: f64 = (j..m).map(|i| self.a[j * m + i] * w[i]).sum();
                let temp = -sum / ajj;
                for i in j..m {
                    w[i] += self.a[j * m + i] * temp;
                }
            }
        }
        w.truncate(self.n);
        w
    }

    /// `R` as a dense `n × n` row-major array (`r[i][j]`, upper triangle).
    fn r(&self) -> Vec<Vec<f64>> {
        let (m, n) = (self.m, self.n);
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| match j.cmp(&i) {
                        std::cmp::Ordering::Less => 0.0,
                        std::cmp::Ordering::Equal => self.rdiag[i],
                        std::cmp::Ordering::Greater => self.a[j * m + i],
                    })
                    .collect()
            })
            .collect()
    }
}

/// MINPACK's `qrsolv`: given `J P = Q R`, the diagonal `d` and `qtb = Qᵀb`,
/// solves `min ‖(J; D) x − (b; 0)‖` by Givens rotations that eliminate `D`
/// from `(R; Pᵀ D P)`. On return the strict lower triangle of `r` and
/// `sdiag` hold the triangular factor `S` with `Pᵀ(JᵀJ + D²)P = SᵀS`, which
/// [`lmpar`]'s Newton correction needs.
fn qrsolv(r: &mut [Vec<f64>], ipvt: &[usize], d: &[f64], qtb: &[f64], x: &mut [f64], sdiag: &mut [f64]) {
    let n = r.len();
    let mut wa = qtb.to_vec();
    for j in 0..n {
        for i in j..n {
            r[i][j] = r[j][i];
        }
        x[j] = r[j][j];
    }
    for j in 0..n {
        let l = ipvt[j];
        if d[l] != 0.0 {
            sdiag[j..].fill(0.0);
            sdiag[j] = d[l];
            let mut qtbpj = 0.0;
            for k in j..n {
                if sdiag[k] == 0.0 {
                    continue;
                }
                let (cos, sin) = if r[k][k].abs() < sdiag[k].abs() {
                    let cotan = r[k][k] / sdiag[k];
                    let sin = 0.5 / (0.25 + 0.25 * cotan * cotan).sqrt();
                    (sin * cotan, sin)
                } else {
                    let tan = sdiag[k] / r[k][k];
                    let cos = 0.5 / (0.25 + 0.25 * tan * tan).sqrt();
                    (cos, cos * tan)
                };
                r[k][k] = cos * r[k][k] + sin * sdiag[k];
                let temp = cos * wa[k] + sin * qtbpj;
                qtbpj = -sin * wa[k] + cos * qtbpj;
                wa[k] = temp;
                for i in k + 1..n {
                    let temp = cos * r[i][k] + sin * sdiag[i];
                    sdiag[i] = -sin * r[i][k] + cos * sdiag[i];
                    r[i][k] = temp;
                }
            }
        }
        sdiag[j] = r[j][j];
        r[j][j] = x[j];
    }
    let nsing = (0..n).find(|&j| sdiag[j] == 0.0).unwrap_or(n);
    wa[nsing..].fill(0.0);
    for j in (0..nsing).rev() {
        let sum: f64 = (j + 1..nsing).map(|i| r[i][j] * wa[i]).sum();
        wa[j] = (wa[j] - sum) / sdiag[j];
    }
    for j in 0..n {
        x[ipvt[j]] = wa[j];
    }
}

/// MINPACK's `lmpar`: the λ (`par`, updated in place) for which the step
/// `x` of `min ‖(J; √λ D) x + (e; 0)‖` (returned negated, as a step) has
/// `‖D x‖` within 10 % of `delta`, or λ = 0 where the Gauss-Newton step
/// is inside the region. Returns the step.
fn lmpar(r: &mut [Vec<f64>], ipvt: &[usize], d: &[f64], qtb: &[f64], delta: f64, par: &mut f64) -> Vec<f64> {
    let n = r.len();
    let dwarf = f64::MIN_POSITIVE;
    let mut x = vec![0.0; n];
    let mut sdiag = vec![0.0; n];
    // The Gauss-Newton direction (least squares where R is singular).
    let nsing = (0..n).find(|&j| r[j][j] == 0.0).unwrap_or(n);
    let mut wa1 = qtb.to_vec();
    wa1[nsing..].fill(0.0);
    for j in (0..nsing).rev() {
        wa1[j] /= r[j][j];
        let temp = wa1[j];
        for i in 0..j {
            wa1[i] -= r[i][j] * temp;
        }
    }
    for j in 0..n {
        x[ipvt[j]] = wa1[j];
    }
    let mut wa2: Vec<f64> = (0..n).map(|j| d[j] * x[j]).collect();
    let mut dxnorm = norm(&wa2);
    let mut fp = dxnorm - delta;
    if fp <= 0.1 * delta {
        *par = 0.0;
        return x;
    }
    // Lower bound from the Newton step where J has full rank.
    let mut parl = 0.0;
    if nsing == n {
        for j in 0..n {
            let l = ipvt[j];
            wa1[j] = d[l] * (wa2[l] / dxnorm);
        }
        for j in 0..n {
            let sum: f64 = (0..j).map(|i| r[i][j] * wa1[i]).sum();
            wa1[j] = (wa1[j] - sum) / r[j][j];
        }
        let temp = norm(&wa1);
        parl = ((fp / delta) / temp) / temp;
    }
    // Upper bound.
    for j in 0..n {
        let sum: f64 = (0..=j).map(|i| r[i][j] * qtb[i]).sum();
        wa1[j] = sum / d[ipvt[j]];
    }
    let gnorm = norm(&wa1);
    let mut paru = gnorm / delta;
    if paru == 0.0 {
        paru = dwarf / delta.min(0.1);
    }
    *par = par.max(parl).min(paru);
    if *par == 0.0 {
        *par = gnorm / dxnorm;
    }
    for iteration in 1.. {
        if *par == 0.0 {
            *par = dwarf.max(0.001 * paru);
        }
        let s = par.sqrt();
        let scaled: Vec<f64> = d.iter().map(|v| s * v).collect();
        qrsolv(r, ipvt, &scaled, qtb, &mut x, &mut sdiag);
        wa2 = (0..n).map(|j| d[j] * x[j]).collect();
        dxnorm = norm(&wa2);
        let previous = fp;
        fp = dxnorm - delta;
        if fp.abs() <= 0.1 * delta || (parl == 0.0 && fp <= previous && previous < 0.0) || iteration == 10 {
            break;
        }
        // Newton's correction of λ for ‖D x(λ)‖ = Δ.
        for j in 0..n {
            let l = ipvt[j];
            wa1[j] = d[l] * (wa2[l] / dxnorm);
        }
        for j in 0..n {
            wa1[j] /= sdiag[j];
            let temp = wa1[j];
            for i in j + 1..n {
                wa1[i] -= r[i][j] * temp;
            }
        }
        let temp = norm(&wa1);
        let parc = ((fp / delta) / temp) / temp;
        if fp > 0.0 {
            parl = parl.max(*par);
        } else if fp < 0.0 {
            paru = paru.min(*par);
        }
        *par = parl.max(*par + parc);
    }
    x
}

/// The gradient measure of MINPACK (`gnorm`) from the factorisation:
/// `max_j |(Jᵀe)_j| / (‖J_j‖ ‖e‖)`.
fn gnorm(r: &[Vec<f64>], qr: &Qr, qtf: &[f64], fnorm: f64) -> f64 {
    if fnorm == 0.0 {
        return 0.0;
    }
    (0..qr.n)
        .filter(|&j| qr.acnorm[qr.ipvt[j]] != 0.0)
        .map(|j| {
            let sum: f64 = (0..=j).map(|i| r[i][j] * (qtf[i] / fnorm)).sum();
            (sum / qr.acnorm[qr.ipvt[j]]).abs()
        })
        .fold(0.0, f64::max)
}

/// What stopped the iteration, before the end-point is classified.
enum Stop {
    Gradient,
    /// No further progress is possible at the tolerances (MINPACK's
    /// `info` 1, 2, 3, 6 and 7): a minimum or a stall, decided at the end.
    NoProgress,
    MaxIterations,
    MaxEvaluations,
    TimeBudget,
    Validation(usize),
}

/// Runs MINPACK's `lmder` iteration on a dense model. `None` when the model
/// holds no Jacobian (the streaming form).
pub(crate) fn run<M: Model>(
    cfg: &LevenbergMarquardt,
    tr: TrustRegion,
    model: &mut M,
    initial: &[f64],
) -> Option<(Vec<f64>, Report)> {
    match tr.method {
        RegionMethod::Minpack => run_minpack(cfg, tr, model, initial),
        RegionMethod::Svd => run_svd(cfg, tr, model, initial),
    }
}

fn finite(f: &[f64], j: &DMatrix<f64>) -> bool {
    f.iter().all(|v| v.is_finite()) && j.iter().all(|v| v.is_finite())
}

/// The best validation point so far: (validation cost, x, cost, iteration,
/// iterations since it).
type Best = (f64, Vec<f64>, f64, usize, usize);

/// Records an accepted point's validation cost; `Some(best iteration)` when
/// the validation rule stops the fit.
fn validate(
    best: &mut Option<Best>,
    v: Option<f64>,
    x: &[f64],
    cost: f64,
    iteration: usize,
    max_fail: usize,
) -> Option<usize> {
    if let (Some(best), Some(c)) = (best.as_mut(), v) {
        if c < best.0 {
            *best = (c, x.to_vec(), cost, iteration, 0);
        } else {
            best.4 += 1;
            if best.4 >= max_fail {
                return Some(best.3);
            }
        }
    }
    None
}

fn push_trace(report: &mut Report, start: Instant, iteration: usize, lambda: f64, cost: f64, v: Option<f64>) {
    report.trace.push(TraceEntry {
        iteration,
        seconds: start.elapsed().as_secs_f64(),
        lambda,
        cost,
        validation_cost: v,
    });
}

/// The evaluation and time limits, checked after each trial step.
fn limit(cfg: &LevenbergMarquardt, report: &Report, start: Instant) -> Option<Stop> {
    if report.evaluations >= cfg.max_evaluations {
        Some(Stop::MaxEvaluations)
    } else if cfg.time_budget.is_some_and(|b| start.elapsed() >= b) {
        Some(Stop::TimeBudget)
    } else {
        None
    }
}

fn run_minpack<M: Model>(
    cfg: &LevenbergMarquardt,
    tr: TrustRegion,
    model: &mut M,
    initial: &[f64],
) -> Option<(Vec<f64>, Report)> {
    let start = Instant::now();
    let n = model.n();
    let mut x = initial.to_vec();
    let (mut fvec, mut jac) = model.dense_linearize(&x)?;
    let mut report = Report::at_start(fvec.iter().map(|v| v * v).sum(), 0.0, start);
    if !finite(&fvec, &jac) {
        return Some((x, report));
    }
    let mut fnorm = norm(&fvec);
    let mut val: Option<Best> = model.validation_cost(&x).map(|v| (v, x.clone(), fnorm * fnorm, 0, 0));
    push_trace(&mut report, start, 0, 0.0, fnorm * fnorm, val.as_ref().map(|v| v.0));
    let mut diag = vec![0.0; n];
    let (mut delta, mut xnorm, mut par) = (0.0, 0.0, 0.0);
    let mut iteration = 0usize;
    let stop = 'outer: loop {
        let qr = Qr::new(&jac);
        let mut r = qr.r();
        let qtf = qr.qt_mul(&fvec);
        if iteration == 0 {
            for j in 0..n {
                diag[j] = if qr.acnorm[j] == 0.0 { 1.0 } else { qr.acnorm[j] };
            }
            xnorm = norm(&(0..n).map(|j| diag[j] * x[j]).collect::<Vec<_>>());
            delta = if xnorm == 0.0 { tr.factor } else { tr.factor * xnorm };
        }
        let g = gnorm(&r, &qr, &qtf, fnorm);
        report.gradient = g;
        if fnorm * fnorm <= cfg.goal {
            break Stop::Gradient;
        }
        if g <= cfg.gradient_tolerance {
            break Stop::Gradient;
        }
        if iteration >= cfg.max_iterations {
            break Stop::MaxIterations;
        }
        for j in 0..n {
            diag[j] = diag[j].max(qr.acnorm[j]);
        }
        // The inner loop: shrink the region until a step is accepted.
        loop {
            let p = lmpar(&mut r, &qr.ipvt, &diag, &qtf, delta, &mut par);
            let step: Vec<f64> = p.iter().map(|v| -v).collect();
            let trial: Vec<f64> = x.iter().zip(&step).map(|(a, b)| a + b).collect();
            let pnorm = norm(&(0..n).map(|j| diag[j] * step[j]).collect::<Vec<_>>());
            if iteration == 0 {
                delta = delta.min(pnorm);
            }
            let f1 = model.dense_residuals(&trial).unwrap_or_default();
            report.evaluations += 1;
            let fnorm1 = if !f1.is_empty() && f1.iter().all(|v| v.is_finite()) { norm(&f1) } else { f64::INFINITY };
            let actred = if 0.1 * fnorm1 < fnorm { 1.0 - (fnorm1 / fnorm).powi(2) } else { -1.0 };
            // Predicted reduction and directional derivative, from R Pᵀ step.
            let mut wa3 = vec![0.0; n];
            for j in 0..n {
                let temp = step[qr.ipvt[j]];
                for (i, w) in wa3.iter_mut().enumerate().take(j + 1) {
                    *w += r[i][j] * temp;
                }
            }
            let temp1 = norm(&wa3) / fnorm;
            let temp2 = par.sqrt() * pnorm / fnorm;
            let prered = temp1 * temp1 + temp2 * temp2 / 0.5;
            let dirder = -(temp1 * temp1 + temp2 * temp2);
            let ratio = if prered == 0.0 { 0.0 } else { actred / prered };
            if ratio <= 0.25 {
                let mut temp = if actred >= 0.0 { 0.5 } else { 0.5 * dirder / (dirder + 0.5 * actred) };
                if 0.1 * fnorm1 >= fnorm || temp < 0.1 {
                    temp = 0.1;
                }
                delta = temp * delta.min(pnorm / 0.1);
                par /= temp;
            } else if par == 0.0 || ratio >= 0.75 {
                delta = pnorm / 0.5;
                par *= 0.5;
            }
            let mut accepted = ratio >= 1e-4;
            if accepted {
                match model.dense_linearize(&trial) {
                    Some((f, j)) if finite(&f, &j) => {
                        x = trial;
                        fvec = f;
                        jac = j;
                        report.jacobian_evaluations += 1;
                        xnorm = norm(&(0..n).map(|j| diag[j] * x[j]).collect::<Vec<_>>());
                        fnorm = fnorm1;
                        iteration += 1;
                        let v = model.validation_cost(&x);
                        push_trace(&mut report, start, iteration, par, fnorm * fnorm, v);
                        if let Some(best) = validate(&mut val, v, &x, fnorm * fnorm, iteration, cfg.max_fail) {
                            break 'outer Stop::Validation(best);
                        }
                    }
                    // A point whose Jacobian is not finite is refused: a smaller region.
                    _ => {
                        delta *= 0.1;
                        par *= 10.0;
                        report.jacobian_evaluations += 1;
                        accepted = false;
                    }
                }
            }
            let small_reduction = actred.abs() <= tr.ftol && prered <= tr.ftol && 0.5 * ratio <= 1.0;
            let eps = f64::EPSILON;
            if small_reduction
                || delta <= cfg.step_tolerance * xnorm
                || (actred.abs() <= eps && prered <= eps && 0.5 * ratio <= 1.0)
                || delta <= eps * xnorm
                || !delta.is_finite()
            {
                break 'outer Stop::NoProgress;
            }
            if let Some(stop) = limit(cfg, &report, start) {
                break 'outer stop;
            }
            if accepted {
                break;
            }
        }
    };
    report.iterations = iteration;
    report.lambda = par;
    Some(finish(cfg, model, stop, x, &fvec, &jac, val, report, start))
}

/// Classifies the end-point as the schedule-driven iteration does,
/// polishes a step-converged point, and returns the best validation point
/// where there is a validation set.
#[allow(clippy::too_many_arguments)]
fn finish<M: Model>(
    cfg: &LevenbergMarquardt,
    model: &mut M,
    stop: Stop,
    mut x: Vec<f64>,
    fvec: &[f64],
    jac: &DMatrix<f64>,
    val: Option<Best>,
    mut report: Report,
    start: Instant,
) -> (Vec<f64>, Report) {
    let n = x.len();
    let mut fnorm = norm(fvec);
    let mut ne = NormalEquations::zeros(n);
    ne.add_block(&jac.transpose(), fvec);
    let termination = match stop {
        Stop::Gradient if fnorm * fnorm <= cfg.goal => Termination::Converged(Convergence::Goal),
        Stop::Gradient => Termination::Converged(Convergence::Gradient),
        Stop::NoProgress => super::iterate::classify_stop(&ne, &DVector::from_column_slice(&x), cfg.stall_tolerance),
        Stop::MaxIterations => Termination::MaxIterations,
        Stop::MaxEvaluations => Termination::MaxEvaluations,
        Stop::TimeBudget => Termination::TimeBudget,
        Stop::Validation(best_iteration) => Termination::ValidationStop { best_iteration },
    };
    let dead = (0..n).filter(|&j| ne.jtj[(j, j)] == 0.0).count();
    report.termination = match termination {
        Termination::Converged(Convergence::Gradient | Convergence::Step) if dead > 0 => {
            Termination::Degenerate { dead_parameters: dead }
        }
        t => t,
    };
    // The cost cannot rank points this close to a minimum; the gradient can.
    if report.termination == Termination::Converged(Convergence::Step) && val.is_none() {
        let (px, pne, r) = super::iterate::polish_at(cfg, model, DVector::from_column_slice(&x), ne, report);
        x = px.as_slice().to_vec();
        fnorm = pne.cost.sqrt();
        report = r;
    }
    report.elapsed = start.elapsed();
    match val {
        Some((best, best_x, best_cost, _, _)) => {
            report.cost = best_cost;
            report.validation_cost = Some(best);
            (best_x, report)
        }
        None => {
            report.cost = fnorm * fnorm;
            (x, report)
        }
    }
}

/// `max_j |(Jᵀe)_j| / (‖J_j‖ ‖e‖)` over the non-zero columns, from `J`.
fn gnorm_dense(jac: &DMatrix<f64>, f: &[f64], fnorm: f64) -> f64 {
    if fnorm == 0.0 {
        return 0.0;
    }
    jac.column_iter()
        .map(|c| {
            let cn = norm(c.as_slice());
            if cn == 0.0 { 0.0 } else { (c.iter().zip(f).map(|(a, b)| a * (b / fnorm)).sum::<f64>() / cn).abs() }
        })
        .fold(0.0, f64::max)
}

/// The step `δ` minimising `‖J δ + e‖` within `‖δ‖ ≤ Δ`, from the thin SVD
/// `J = U S Vᵀ` (`uf = Uᵀ e`), and its `α` (`(JᵀJ + α I) δ = −Jᵀe`): the
/// Gauss-Newton step where `J` has full column rank and that step is
/// inside, otherwise Newton's method on `‖δ(α)‖ − Δ` safeguarded in a
/// bracket (Moré & Sorensen 1983), to 1 % of Δ in at most 10 steps, the
/// result scaled onto the boundary. `alpha` is the last call's `α`, a warm
/// start.
fn svd_step(uf: &[f64], s: &[f64], v: &DMatrix<f64>, m: usize, delta: f64, alpha: Option<f64>) -> (Vec<f64>, f64) {
    let n = v.nrows();
    let combine =
        |w: &[f64]| -> Vec<f64> { (0..n).map(|i| -(0..s.len()).map(|k| v[(i, k)] * w[k]).sum::<f64>()).collect() };
    let smax = s.iter().fold(0.0f64, |a, &b| a.max(b));
    let smin = s.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    let full_rank = m >= n && s.len() == n && smin > f64::EPSILON * m as f64 * smax;
    // Rank-deficient, the step goes to the boundary as trf's does, and the
    // ratio test shrinks the region; the minimum-norm Gauss-Newton step
    // instead loses Box 3-D from 100·x₀.
    if full_rank {
        let p = combine(&uf.iter().zip(s).map(|(u, s)| u / s).collect::<Vec<_>>());
        if norm(&p) <= delta {
            return (p, 0.0);
        }
    }
    let suf: Vec<f64> = uf.iter().zip(s).map(|(u, s)| u * s).collect();
    // φ(α) = ‖δ(α)‖ − Δ and φ'(α).
    let phi = |a: f64| {
        let pn = norm(&suf.iter().zip(s).map(|(u, s)| u / (s * s + a)).collect::<Vec<_>>());
        let d: f64 = suf.iter().zip(s).map(|(u, s)| u * u / (s * s + a).powi(3)).sum();
        (pn - delta, -d / pn)
    };
    let mut upper = norm(&suf) / delta;
    let mut lower = if full_rank {
        let (p, dp) = phi(0.0);
        -p / dp
    } else {
        0.0
    };
    let guess = |lower: f64, upper: f64| (1e-3 * upper).max((lower * upper).sqrt());
    let mut a = match alpha {
        Some(a) if full_rank || a != 0.0 => a,
        _ => guess(lower, upper),
    };
    for _ in 0..10 {
        if a < lower || a > upper {
            a = guess(lower, upper);
        }
        let (p, dp) = phi(a);
        if p < 0.0 {
            upper = a;
        }
        let ratio = p / dp;
        lower = lower.max(a - ratio);
        a -= (p + delta) * ratio / delta;
        if p.abs() < 0.01 * delta {
            break;
        }
    }
    let mut p = combine(&suf.iter().zip(s).map(|(u, s)| u / (s * s + a)).collect::<Vec<_>>());
    let pn = norm(&p);
    if pn > 0.0 && pn.is_finite() {
        p.iter_mut().for_each(|x| *x *= delta / pn);
    }
    (p, a)
}

/// [`RegionMethod::Svd`]'s iteration.
fn run_svd<M: Model>(
    cfg: &LevenbergMarquardt,
    tr: TrustRegion,
    model: &mut M,
    initial: &[f64],
) -> Option<(Vec<f64>, Report)> {
    let start = Instant::now();
    let mut x = initial.to_vec();
    let (mut fvec, mut jac) = model.dense_linearize(&x)?;
    let m = fvec.len();
    let mut report = Report::at_start(fvec.iter().map(|v| v * v).sum(), 0.0, start);
    if !finite(&fvec, &jac) {
        return Some((x, report));
    }
    let mut cost = report.initial_cost;
    // Unscaled, a sum of squares that overflows has no usable gradient measure.
    if !cost.is_finite() {
        return Some((x, report));
    }
    let mut val: Option<Best> = model.validation_cost(&x).map(|v| (v, x.clone(), cost, 0, 0));
    push_trace(&mut report, start, 0, 0.0, cost, val.as_ref().map(|v| v.0));
    let xn = norm(&x);
    let mut delta = tr.factor * if xn == 0.0 { 1.0 } else { xn };
    let mut alpha = None;
    let mut iteration = 0usize;
    let stop = 'outer: loop {
        report.gradient = gnorm_dense(&jac, &fvec, cost.sqrt());
        if cost <= cfg.goal || report.gradient <= cfg.gradient_tolerance {
            break Stop::Gradient;
        }
        if iteration >= cfg.max_iterations {
            break Stop::MaxIterations;
        }
        let svd = jac.clone().svd(true, true);
        let (Some(u), Some(vt)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            break Stop::NoProgress;
        };
        let s = svd.singular_values.as_slice();
        if !s.iter().all(|v| v.is_finite()) {
            break Stop::NoProgress;
        }
        let uf: Vec<f64> = u.column_iter().map(|c| c.iter().zip(&fvec).map(|(a, b)| a * b).sum()).collect();
        let v = vt.transpose();
        // The inner loop: shrink the region until the cost decreases.
        loop {
            let (step, a) = svd_step(&uf, s, &v, m, delta, alpha);
            // −(2 eᵀJ δ + ‖J δ‖²): the reduction of ‖e‖² the linear model predicts.
            let jd = &jac * DVector::from_column_slice(&step);
            let predicted = -(2.0 * jd.iter().zip(&fvec).map(|(a, b)| a * b).sum::<f64>() + jd.norm_squared());
            let trial: Vec<f64> = x.iter().zip(&step).map(|(a, b)| a + b).collect();
            let step_norm = norm(&step);
            let f1 = model.dense_residuals(&trial).unwrap_or_default();
            report.evaluations += 1;
            let cost1 = if f1.is_empty() { f64::INFINITY } else { f1.iter().map(|v| v * v).sum::<f64>() };
            let mut accepted = false;
            let mut done = false;
            if cost1.is_finite() {
                let actual = cost - cost1;
                let ratio = if predicted > 0.0 {
                    actual / predicted
                } else if predicted == 0.0 && actual == 0.0 {
                    1.0
                } else {
                    0.0
                };
                let new_delta = if ratio < 0.25 {
                    0.25 * step_norm
                } else if ratio > 0.75 && step_norm > 0.95 * delta {
                    2.0 * delta
                } else {
                    delta
                };
                done = (actual.abs() < tr.ftol * cost && ratio > 0.25)
                    || step_norm < cfg.step_tolerance * (cfg.step_tolerance + norm(&x));
                alpha = Some(a * delta / new_delta);
                delta = new_delta;
                if actual > 0.0 {
                    match model.dense_linearize(&trial) {
                        Some((f, j)) if finite(&f, &j) => {
                            x = trial;
                            fvec = f;
                            jac = j;
                            cost = cost1;
                            report.jacobian_evaluations += 1;
                            iteration += 1;
                            accepted = true;
                            let v = model.validation_cost(&x);
                            push_trace(&mut report, start, iteration, a, cost, v);
                            if let Some(best) = validate(&mut val, v, &x, cost, iteration, cfg.max_fail) {
                                break 'outer Stop::Validation(best);
                            }
                        }
                        // A point whose Jacobian is not finite is refused: a smaller region.
                        _ => {
                            report.jacobian_evaluations += 1;
                            delta = 0.25 * step_norm;
                        }
                    }
                }
            } else {
                delta = 0.25 * step_norm;
            }
            if done || delta <= f64::EPSILON * norm(&x) || !delta.is_finite() {
                break 'outer Stop::NoProgress;
            }
            if let Some(stop) = limit(cfg, &report, start) {
                break 'outer stop;
            }
            if accepted {
                break;
            }
        }
    };
    report.iterations = iteration;
    report.lambda = alpha.unwrap_or(0.0);
    Some(finish(cfg, model, stop, x, &fvec, &jac, val, report, start))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn qr_reproduces_the_matrix_and_pivots_on_column_norms() {
        let j = DMatrix::from_row_slice(4, 3, &[1.0, 10.0, 0.1, 2.0, -20.0, 0.2, 3.0, 30.0, 0.0, 4.0, 5.0, 0.4]);
        let qr = Qr::new(&j);
        assert_eq!(qr.ipvt[0], 1, "the largest column first");
        // Rᵀ R = Pᵀ JᵀJ P.
        let r = qr.r();
        let jtj = j.transpose() * &j;
        for a in 0..3 {
            for b in 0..3 {
                let rr: f64 = (0..3).map(|k| r[k][a] * r[k][b]).sum();
                let want = jtj[(qr.ipvt[a], qr.ipvt[b])];
                assert!((rr - want).abs() < 1e-10 * want.abs().max(1.0), "{a},{b}: {rr} vs {want}");
            }
        }
        // ‖Qᵀ f‖ over the first n rows plus the rest is ‖f‖ for f in range(J).
        let f: Vec<f64> = (&j * DVector::from_vec(vec![1.0, -1.0, 2.0])).iter().copied().collect();
        let qtf = qr.qt_mul(&f);
        assert!((norm(&qtf) - norm(&f)).abs() < 1e-12 * norm(&f));
    }

    #[test]
    fn lmpar_returns_the_gauss_newton_step_inside_the_region_and_meets_the_radius_outside() {
        let j = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 7.0]);
        let e = [1.0, -2.0, 0.5];
        let qr = Qr::new(&j);
        let qtf = qr.qt_mul(&e);
        let d = [1.0, 1.0];
        let gn = {
            let mut r = qr.r();
            let mut par = 0.0;
            lmpar(&mut r, &qr.ipvt, &d, &qtf, 1e9, &mut par)
        };
        // (JᵀJ) gn = Jᵀe.
        let jtj = j.transpose() * &j;
        let jte = j.transpose() * DVector::from_column_slice(&e);
        let lhs = &jtj * DVector::from_column_slice(&gn);
        assert!((lhs - &jte).norm() < 1e-10 * jte.norm());
        let radius = 0.1 * norm(&gn);
        let mut r = qr.r();
        let mut par = 0.0;
        let x = lmpar(&mut r, &qr.ipvt, &d, &qtf, radius, &mut par);
        assert!(par > 0.0);
        assert!((norm(&x) - radius).abs() <= 0.1 * radius, "{} vs {radius}", norm(&x));
        // The damped normal equations hold at that λ.
        let damped = &jtj + DMatrix::identity(2, 2) * par;
        let lhs = damped * DVector::from_column_slice(&x);
        assert!((lhs - &jte).norm() < 1e-9 * jte.norm());
    }

    #[test]
    fn a_singular_jacobian_gets_a_finite_step() {
        let j = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 2.0, 4.0, 3.0, 6.0]);
        let qr = Qr::new(&j);
        let qtf = qr.qt_mul(&[1.0, 1.0, 1.0]);
        for radius in [1e-3, 1.0, 1e3] {
            let mut r = qr.r();
            let mut par = 0.0;
            let x = lmpar(&mut r, &qr.ipvt, &[1.0, 1.0], &qtf, radius, &mut par);
            assert!(x.iter().all(|v| v.is_finite()), "{x:?}");
            assert!(norm(&x) <= 1.1 * radius, "{} vs {radius}", norm(&x));
        }
    }

    /// The SVD step of `J`, `e` for radius `delta`.
    fn svd_step_of(j: &DMatrix<f64>, e: &[f64], delta: f64) -> (Vec<f64>, f64) {
        let svd = j.clone().svd(true, true);
        let u = svd.u.unwrap();
        let uf: Vec<f64> = u.column_iter().map(|c| c.iter().zip(e).map(|(a, b)| a * b).sum()).collect();
        svd_step(&uf, svd.singular_values.as_slice(), &svd.v_t.unwrap().transpose(), j.nrows(), delta, None)
    }

    fn model_norm(j: &DMatrix<f64>, e: &[f64], p: &[f64]) -> f64 {
        (j * DVector::from_column_slice(p) + DVector::from_column_slice(e)).norm()
    }

    #[test]
    fn the_svd_step_is_gauss_newton_inside_and_beats_the_cauchy_point_on_the_boundary() {
        let j = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 7.0]);
        let e = [1.0, -2.0, 0.5];
        let (gn, alpha) = svd_step_of(&j, &e, 1e9);
        assert_eq!(alpha, 0.0);
        let jte = j.transpose() * DVector::from_column_slice(&e);
        let lhs = j.transpose() * &j * DVector::from_column_slice(&gn);
        assert!((lhs + &jte).norm() < 1e-10 * jte.norm(), "the normal equations");
        for delta in [1e-3, 0.05, 0.3 * norm(&gn)] {
            let (p, alpha) = svd_step_of(&j, &e, delta);
            assert!(alpha > 0.0 && (norm(&p) - delta).abs() <= 1e-12 * delta, "{delta}: |p| = {}", norm(&p));
            // The Cauchy point: steepest descent to the boundary.
            let g = jte.normalize() * -delta;
            assert!(model_norm(&j, &e, &p) <= model_norm(&j, &e, g.as_slice()) + 1e-15, "{delta}");
            // Nearly the α of the damped normal equations (Newton stops at 1 % of Δ).
            let damped = j.transpose() * &j + DMatrix::identity(2, 2) * alpha;
            let lhs = damped * DVector::from_column_slice(&p);
            assert!((lhs + &jte).norm() < 0.05 * jte.norm(), "{delta}");
        }
    }

    #[test]
    fn the_svd_step_of_a_rank_deficient_jacobian_is_finite_on_the_boundary_and_leaves_a_dead_column_alone() {
        // Column 2 is twice column 1; column 3 is zero.
        let j = DMatrix::from_row_slice(3, 3, &[1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 3.0, 6.0, 0.0]);
        let e = [1.0, 1.0, 1.0];
        for delta in [1e-3, 1.0, 1e3] {
            let (p, _) = svd_step_of(&j, &e, delta);
            assert!(p.iter().all(|v| v.is_finite()) && (norm(&p) - delta).abs() <= 1e-12 * delta, "{p:?}");
            assert!(p[2].abs() <= 1e-12 * delta, "{p:?}");
            // Downhill, along −Jᵀe = −(6, 12, 0).
            assert!(p[0] < 0.0 && (p[1] / p[0] - 2.0).abs() < 1e-9, "{p:?}");
        }
        // Short enough, the step decreases the model.
        let (p, _) = svd_step_of(&j, &e, 0.1);
        assert!(model_norm(&j, &e, &p) < norm(&e));
        // Fewer residuals than parameters, the minimum-norm step (length 2) outside.
        let wide = DMatrix::from_row_slice(1, 2, &[3.0, 4.0]);
        let (p, alpha) = svd_step_of(&wide, &[10.0], 1.0);
        assert!(alpha > 0.0 && (norm(&p) - 1.0).abs() < 1e-12, "{p:?}");
        assert!((p[0] / p[1] - 0.75).abs() < 1e-9, "along Jᵀ: {p:?}");
    }
}

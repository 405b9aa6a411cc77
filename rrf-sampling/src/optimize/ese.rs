//! Maximin Latin hypercubes by the enhanced stochastic evolutionary (ESE)
//! algorithm of R. Jin, W. Chen, A. Sudjianto, "An efficient algorithm for
//! constructing optimal design of computer experiments", J. Stat. Plan.
//! Inference 134(1), 2005, doi:10.1016/j.jspi.2004.02.014, on the φ_p
//! criterion of Morris and Mitchell (1995), following SMT's
//! `LHS(criterion="ese")` (`smt.sampling_methods.LHS._maximinESE`).

use rand::{Rng, RngExt};

use super::budget::{Budget, OptimizationReport, StopReason};
use super::distinct_pair;
use crate::design::Design;
use crate::error::{Result, SamplingError, check_count};
use crate::metrics::distance::{check_power, inverse_power};

/// Raises the smallest pairwise distance of a design by minimising
/// `φ_p = (Σ_{i<j} d_ij^(−p))^(1/p)` with ESE.
///
/// The schedule is SMT's: `outer` loops of `inner` steps; step `i` builds
/// `candidates` designs from the current one, each by one exchange of two
/// random rows in column `(i + 1) mod D`, takes the best and accepts it when
/// `φ_p(try) − φ_p(current) ≤ T · U(0, 1)`. The threshold `T` starts at
/// `0.005 · φ_p(initial)` and after each outer loop is multiplied by 0.8 or
/// divided by 0.8 / 0.7, or multiplied by 0.9, from the acceptance and
/// improvement ratios of that loop (Jin et al. 2005, §3.2). The best design
/// seen is returned.
///
/// Defaults (SMT's): `p = 10`, 20 candidates, `inner = min(20·D, 100)`,
/// `outer = max(1, min(⌊1.5·D⌋, 30))`, improvement tolerance `1e-3` on φ_p.
/// A try costs O(N) through stored matrices of squared distances and their
/// powers (16·N² bytes), instead of SMT's O(N·D) `cdist` plus a copy of the design.
///
/// ```
/// use rand::SeedableRng;
/// use rrf_sampling::{LatinHypercube, optimize::MaximinOptimizer};
///
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
/// let mut design = LatinHypercube::unit(20, 3)?.sample(&mut rng);
/// let before = design.min_distance().unwrap();
/// let report = MaximinOptimizer::new().optimize(&mut design, &mut rng);
/// assert!(report.best <= report.initial);
/// assert!(design.min_distance().unwrap() >= before);
/// assert!(design.is_latin_hypercube());
/// # Ok::<(), rrf_sampling::SamplingError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct MaximinOptimizer {
    outer: Option<usize>,
    inner: Option<usize>,
    candidates: usize,
    p: f64,
    tolerance: f64,
    budget: Option<Budget>,
}

impl Default for MaximinOptimizer {
    fn default() -> Self {
        Self::new()
    }
}

impl MaximinOptimizer {
    /// SMT's settings (see the type's documentation).
    #[must_use]
    pub fn new() -> Self {
        Self { outer: None, inner: None, candidates: 20, p: 10.0, tolerance: 1e-3, budget: None }
    }

    /// Number of outer loops (threshold updates).
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for 0.
    pub fn with_outer_loops(mut self, n: usize) -> Result<Self> {
        check_count("outer_loops", n as u64, 1)?;
        self.outer = Some(n);
        Ok(self)
    }

    /// Number of steps per outer loop.
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for 0.
    pub fn with_inner_loops(mut self, n: usize) -> Result<Self> {
        check_count("inner_loops", n as u64, 1)?;
        self.inner = Some(n);
        Ok(self)
    }

    /// Number of candidate exchanges compared at each step (SMT's `J`).
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for 0.
    pub fn with_candidates(mut self, n: usize) -> Result<Self> {
        check_count("candidates", n as u64, 1)?;
        self.candidates = n;
        Ok(self)
    }

    /// The power `p` of φ_p; larger values weigh the closest pair more.
    ///
    /// # Errors
    /// [`SamplingError::InvalidParameter`] unless finite and positive.
    pub fn with_power(mut self, p: f64) -> Result<Self> {
        check_power(p)?;
        self.p = p;
        Ok(self)
    }

    /// The φ_p decrease over an outer loop that counts as an improvement.
    ///
    /// # Errors
    /// [`SamplingError::InvalidParameter`] unless finite and `>= 0`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Result<Self> {
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(SamplingError::InvalidParameter {
                parameter: "tolerance",
                value: tolerance,
                reason: "must be finite and non-negative",
            });
        }
        self.tolerance = tolerance;
        Ok(self)
    }

    /// An extra limit on steps (inner-loop iterations, all outer loops
    /// together) or time; by default the schedule runs to its end.
    #[must_use]
    pub fn with_budget(mut self, budget: Budget) -> Self {
        self.budget = Some(budget);
        self
    }

    /// Optimises `design` in place (leaving the best design seen) and
    /// reports φ_p before and after.
    pub fn optimize<R: Rng + ?Sized>(&self, design: &mut Design, rng: &mut R) -> OptimizationReport {
        let (n, d) = (design.n(), design.dims());
        let outer = self.outer.unwrap_or((3 * d / 2).clamp(1, 30));
        let inner = self.inner.unwrap_or((20 * d).min(100));
        let scheduled = (outer * inner) as u64;
        let budget = self.budget.unwrap_or(Budget::fixed_iterations(scheduled));
        let clock = budget.start();
        if n < 2 || d < 2 {
            // One point has no pairs (φ_p = 0); in one dimension an exchange
            // only relabels the points.
            let phi = if n < 2 { 0.0 } else { PhiState::new(design, self.p).phi() };
            return OptimizationReport {
                initial: phi,
                best: phi,
                iterations: 0,
                accepted: 0,
                restarts: 0,
                elapsed: clock.elapsed(),
                stop: StopReason::Trivial,
            };
        }
        let mut state = PhiState::new(design, self.p);
        let initial = state.phi();
        let mut best = design.clone();
        let (mut phi, mut phi_best) = (initial, initial);
        let mut threshold = 0.005 * initial;
        let (mut iterations, mut accepted) = (0u64, 0u64);
        let mut stop = StopReason::Completed;
        'outer: for _ in 0..outer {
            let phi_old_best = phi_best;
            let (mut n_accept, mut n_improve) = (0usize, 0usize);
            for i in 0..inner {
                // Without a user budget the clock's limit is the schedule
                // itself, which these loops never pass.
                if let Some(s) = clock.exhausted(iterations, true) {
                    stop = s;
                    break 'outer;
                }
                iterations += 1;
                let col = (i + 1) % d;
                let mut chosen = (0, 0, f64::INFINITY);
                for _ in 0..self.candidates {
                    let (i1, i2) = distinct_pair(rng, n);
                    let delta = state.delta(col, i1, i2);
                    if delta < chosen.2 {
                        chosen = (i1, i2, delta);
                    }
                }
                let (i1, i2, delta) = chosen;
                let phi_try = (state.sum + delta).max(0.0).powf(1.0 / self.p);
                if phi_try - phi <= threshold * rng.random::<f64>() {
                    state.apply(design, col, i1, i2, delta);
                    phi = phi_try;
                    n_accept += 1;
                    accepted += 1;
                    if phi < phi_best {
                        best.copy_from(design);
                        phi_best = phi;
                        n_improve += 1;
                    }
                }
            }
            // The running sum drifts by rounding; resynchronise once a loop.
            state.resum();
            phi = state.phi();
            threshold = next_threshold(
                threshold,
                phi_old_best - phi_best > self.tolerance,
                n_accept as f64 / inner as f64,
                n_improve as f64 / inner as f64,
            );
        }
        design.copy_from(&best);
        OptimizationReport {
            initial,
            best: PhiState::new(design, self.p).phi(),
            iterations,
            accepted,
            restarts: 0,
            elapsed: clock.elapsed(),
            stop,
        }
    }
}

/// Jin et al.'s threshold control, as in SMT.
fn next_threshold(t: f64, improved: bool, p_accept: f64, p_improve: f64) -> f64 {
    if improved {
        if p_accept >= 0.1 && p_improve < p_accept {
            0.8 * t
        } else if p_accept >= 0.1 && p_improve == p_accept {
            t
        } else {
            t / 0.8
        }
    } else if p_accept <= 0.1 {
        t / 0.7
    } else {
        0.9 * t
    }
}

/// Column-major coordinates, the matrix of squared distances and the φ_p sum.
struct PhiState {
    n: usize,
    p: f64,
    /// `x[k * n + i]`.
    x: Vec<f64>,
    /// `d2[i * n + j]`, symmetric.
    d2: Vec<f64>,
    /// `f[i * n + j] = d_ij^(−p)` (zero on the diagonal), kept so that a try
    /// evaluates two powers per row instead of four.
    f: Vec<f64>,
    /// `Σ_{i<j} d_ij^(−p)`.
    sum: f64,
}

impl PhiState {
    fn new(design: &Design, p: f64) -> Self {
        let (n, d) = (design.n(), design.dims());
        let mut x = vec![0.0; n * d];
        for (i, row) in design.unit_rows().enumerate() {
            for (k, v) in row.iter().enumerate() {
                x[k * n + i] = *v;
            }
        }
        let mut state = Self { n, p, x, d2: vec![0.0; n * n], f: vec![0.0; n * n], sum: 0.0 };
        for i in 0..n {
            state.refresh_row(i);
        }
        state.resum();
        state
    }

    fn phi(&self) -> f64 {
        self.sum.powf(1.0 / self.p)
    }

    fn refresh_row(&mut self, i: usize) {
        let n = self.n;
        let mut acc = vec![0.0; n];
        for col in self.x.chunks_exact(n) {
            let a = col[i];
            for (s, &c) in acc.iter_mut().zip(col) {
                *s += (a - c) * (a - c);
            }
        }
        for (j, &s) in acc.iter().enumerate() {
            let f = if j == i { 0.0 } else { inverse_power(s, self.p) };
            self.d2[i * n + j] = s;
            self.d2[j * n + i] = s;
            self.f[i * n + j] = f;
            self.f[j * n + i] = f;
        }
    }

    fn resum(&mut self) {
        let n = self.n;
        self.sum = (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).map(|(i, j)| self.f[i * n + j]).sum();
    }

    /// Change of `Σ d^(−p)` when rows `i1` and `i2` exchange column `k`.
    fn delta(&self, k: usize, i1: usize, i2: usize) -> f64 {
        let n = self.n;
        let col = &self.x[k * n..(k + 1) * n];
        let (a, b) = (col[i1], col[i2]);
        let r1 = &self.d2[i1 * n..(i1 + 1) * n];
        let r2 = &self.d2[i2 * n..(i2 + 1) * n];
        let f1 = &self.f[i1 * n..(i1 + 1) * n];
        let f2 = &self.f[i2 * n..(i2 + 1) * n];
        let p = self.p;
        let span = |range: std::ops::Range<usize>| -> f64 {
            let mut s = 0.0;
            for j in range {
                let c = col[j];
                let shift = (b - c) * (b - c) - (a - c) * (a - c);
                s += inverse_power((r1[j] + shift).max(0.0), p) - f1[j] + inverse_power((r2[j] - shift).max(0.0), p)
                    - f2[j];
            }
            s
        };
        // The pair (i1, i2) keeps its distance; skipping it (rather than
        // subtracting it) avoids cancelling huge terms.
        let (lo, hi) = (i1.min(i2), i1.max(i2));
        span(0..lo) + span(lo + 1..hi) + span(hi + 1..n)
    }

    fn apply(&mut self, design: &mut Design, k: usize, i1: usize, i2: usize, delta: f64) {
        self.x.swap(k * self.n + i1, k * self.n + i2);
        design.swap(k, i1, i2);
        self.refresh_row(i1);
        self.refresh_row(i2);
        self.sum += delta;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LatinHypercube;
    use crate::metrics::phi_p;
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn the_fast_update_matches_a_full_recomputation() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut design = LatinHypercube::unit(12, 3).unwrap().sample(&mut rng);
        let mut state = PhiState::new(&design, 10.0);
        for _ in 0..100 {
            let k = rng.random_range(0..3);
            let (i1, i2) = distinct_pair(&mut rng, 12);
            let before = state.sum;
            let delta = state.delta(k, i1, i2);
            let mut moved = design.clone();
            moved.swap(k, i1, i2);
            let after = phi_p(moved.unit_points(), 3, 10.0).unwrap().powi(10);
            assert_relative_eq!(before + delta, after, max_relative = 1e-9);
            state.apply(&mut design, k, i1, i2, delta);
            assert_relative_eq!(state.sum, after, max_relative = 1e-9);
        }
    }

    #[test]
    fn one_point_or_one_column_is_trivial() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut one = LatinHypercube::unit(1, 3).unwrap().sample(&mut rng);
        let r = MaximinOptimizer::new().optimize(&mut one, &mut rng);
        assert_eq!((r.stop, r.initial, r.best), (StopReason::Trivial, 0.0, 0.0));
        let mut line = LatinHypercube::unit(9, 1).unwrap().sample(&mut rng);
        let before = line.clone();
        let r = MaximinOptimizer::new().optimize(&mut line, &mut rng);
        assert_eq!(r.stop, StopReason::Trivial);
        assert!(r.best.is_finite() && r.best > 0.0);
        assert_eq!(line, before);
    }

    #[test]
    fn threshold_rules_follow_smt() {
        assert_eq!(next_threshold(1.0, true, 0.5, 0.2), 0.8);
        assert_eq!(next_threshold(1.0, true, 0.5, 0.5), 1.0);
        assert_eq!(next_threshold(1.0, true, 0.05, 0.05), 1.0 / 0.8);
        assert_eq!(next_threshold(1.0, false, 0.05, 0.0), 1.0 / 0.7);
        assert_eq!(next_threshold(1.0, false, 0.5, 0.0), 0.9);
    }

    #[test]
    fn budgets_and_parameters() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let mut design = LatinHypercube::unit(10, 2).unwrap().sample(&mut rng);
        let r = MaximinOptimizer::new().optimize(&mut design, &mut rng);
        assert_eq!((r.stop, r.iterations), (StopReason::Completed, 3 * 40));
        let r = MaximinOptimizer::new().with_budget(Budget::iterations(7).unwrap()).optimize(&mut design, &mut rng);
        assert_eq!((r.stop, r.iterations), (StopReason::IterationLimit, 7));
        assert!(MaximinOptimizer::new().with_candidates(0).is_err());
        assert!(MaximinOptimizer::new().with_outer_loops(0).is_err());
        assert!(MaximinOptimizer::new().with_inner_loops(0).is_err());
        assert!(MaximinOptimizer::new().with_power(-1.0).is_err());
        assert!(MaximinOptimizer::new().with_tolerance(f64::NAN).is_err());
    }
}

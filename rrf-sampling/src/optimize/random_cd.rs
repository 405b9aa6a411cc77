//! Centred-discrepancy optimisation of a Latin hypercube by random column
//! exchanges (scipy's `random-cd`), with the fast update of R. Jin, W. Chen,
//! A. Sudjianto, "An efficient algorithm for constructing optimal design of
//! computer experiments", J. Stat. Plan. Inference 134(1), 2005,
//! doi:10.1016/j.jspi.2004.02.014, §4.2 (eqs. 19–26).

use rand::{Rng, RngExt};

use super::budget::{Budget, OptimizationReport, StopReason};
use super::distinct_pair;
use crate::design::Design;
use crate::error::{Result, check_count};
use crate::metrics::discrepancy::{centered_pair, centered_single};

/// Lowers the squared centred L2 discrepancy (CD²,
/// [`metrics::centered_discrepancy`](crate::metrics::centered_discrepancy))
/// of a design by exchanging two coordinates of one column at a time.
///
/// Each iteration draws a column and two distinct rows uniformly and keeps the
/// exchange if it lowers CD², as scipy's `random-cd` does. Where scipy
/// recomputes O(N·D) products per try, this keeps the N × N matrix of
/// pairwise CD products (Jin et al. 2005, eq. 19) so that a try costs O(N)
/// and an accepted exchange O(N·D) to refresh two rows exactly; memory is
/// 8·N² bytes.
///
/// A run that goes [`CdOptimizer::with_stall_limit`] consecutive tries
/// without improvement is a local optimum; by default it then restarts from
/// a random re-pairing of the columns and the best design of all runs is
/// kept ([`CdOptimizer::with_restarts`]). Everything stops at the
/// [`Budget`].
///
/// Defaults: a budget of `min(200 000, 1000 · N · D)` tries and a stall limit
/// of `clamp(4 · D · N(N−1)/2, 1000, 20 000)`, i.e. four times the number of
/// distinct exchanges. Against scipy's defaults (10 000 tries, stall 100, no
/// restart) they give a lower mean CD² at every size of the crate's
/// `quality` example, in less time
/// (`cargo run --release -p rrf-sampling --example quality`).
///
/// ```
/// use rand::SeedableRng;
/// use rrf_sampling::{LatinHypercube, optimize::CdOptimizer};
///
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(3);
/// let mut design = LatinHypercube::unit(32, 4)?.sample(&mut rng);
/// let report = CdOptimizer::new().optimize(&mut design, &mut rng);
/// assert!(report.best < report.initial);
/// assert!(design.is_latin_hypercube());
/// # Ok::<(), rrf_sampling::SamplingError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CdOptimizer {
    /// `None`: the size-dependent default.
    budget: Option<Budget>,
    stall: Stall,
    restart: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stall {
    Auto,
    Fixed(u64),
    Off,
}

impl Default for CdOptimizer {
    fn default() -> Self {
        Self::new()
    }
}

/// Default budget of tried exchanges for an N × D design.
fn default_iterations(n: usize, d: usize) -> u64 {
    (1000 * n as u64 * d as u64).min(200_000)
}

/// Default stall limit for an N × D design.
fn default_stall(n: usize, d: usize) -> u64 {
    let exchanges = d as u64 * n as u64 * (n as u64 - 1) / 2;
    (4 * exchanges).clamp(1_000, 20_000)
}

impl CdOptimizer {
    /// The default optimiser (see the type's documentation).
    #[must_use]
    pub fn new() -> Self {
        Self { budget: None, stall: Stall::Auto, restart: true }
    }

    /// Replaces the size-dependent default budget (an iteration counts one
    /// tried exchange).
    #[must_use]
    pub fn with_budget(mut self, budget: Budget) -> Self {
        self.budget = Some(budget);
        self
    }

    /// Stops after `n` consecutive tries that do not lower CD².
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`](crate::SamplingError::CountTooSmall)
    /// for `n = 0`.
    pub fn with_stall_limit(mut self, n: u64) -> Result<Self> {
        check_count("stall_limit", n, 1)?;
        self.stall = Stall::Fixed(n);
        Ok(self)
    }

    /// Never detects a stall: one run to the budget whatever the progress.
    #[must_use]
    pub fn without_stall_limit(mut self) -> Self {
        self.stall = Stall::Off;
        self
    }

    /// Whether a run that stalls before its budget is spent starts again
    /// from a random re-pairing of the design's columns (default `true`;
    /// the best design of all runs is returned). Without restarts a stall
    /// ends the optimisation, as in scipy.
    #[must_use]
    pub fn with_restarts(mut self, restart: bool) -> Self {
        self.restart = restart;
        self
    }

    /// Optimises `design` in place and reports what happened. Column
    /// exchanges keep the Latin hypercube property and the box.
    pub fn optimize<R: Rng + ?Sized>(&self, design: &mut Design, rng: &mut R) -> OptimizationReport {
        let (n, d) = (design.n(), design.dims());
        let budget = self.budget.unwrap_or(Budget::fixed_iterations(default_iterations(n, d)));
        let clock = budget.start();
        let initial = design.centered_discrepancy();
        let stall_limit = match self.stall {
            Stall::Auto => Some(default_stall(n, d.max(1))),
            Stall::Fixed(s) => Some(s),
            Stall::Off => None,
        };
        let mut report = OptimizationReport {
            initial,
            best: initial,
            iterations: 0,
            accepted: 0,
            restarts: 0,
            elapsed: clock.elapsed(),
            stop: StopReason::Trivial,
        };
        if n < 2 || d < 2 {
            // CD² is invariant under permutations of runs, so with one
            // column (or one point) no exchange can change it.
            return report;
        }
        let mut state = CdState::new(design);
        let mut best = design.clone();
        let (mut current, mut best_cd) = (initial, initial);
        let mut stalled = 0u64;
        report.stop = loop {
            let done = report.iterations;
            if let Some(stop) = clock.exhausted(done, done.is_multiple_of(256)) {
                break stop;
            }
            if let Some(limit) = stall_limit.filter(|&s| stalled >= s) {
                if !self.restart {
                    break StopReason::Stalled { iterations: limit };
                }
                if current < best_cd {
                    best.copy_from(design);
                    best_cd = current;
                }
                design.shuffle_columns(rng);
                state = CdState::new(design);
                current = design.centered_discrepancy();
                stalled = 0;
                report.restarts += 1;
            }
            report.iterations += 1;
            let col = rng.random_range(0..d);
            let (i1, i2) = distinct_pair(rng, n);
            let delta = state.delta(col, i1, i2);
            if delta < 0.0 {
                state.apply(design, col, i1, i2);
                current += delta;
                report.accepted += 1;
                stalled = 0;
            } else {
                stalled += 1;
            }
        };
        if current >= best_cd {
            design.copy_from(&best);
        }
        report.best = design.centered_discrepancy();
        report.elapsed = clock.elapsed();
        report
    }
}

/// What the O(N) update needs: centred coordinates column-major, the
/// off-diagonal pair products, and the two per-row products.
struct CdState {
    n: usize,
    d: usize,
    /// `z[k * n + i] = x_ik − ½`.
    z: Vec<f64>,
    /// `pair[i * n + j] = Π_k ½(2 + |z_ik| + |z_jk| − |z_ik − z_jk|)`, zero on
    /// the diagonal.
    pair: Vec<f64>,
    /// `g_i = Π_k (1 + |z_ik|)`.
    g: Vec<f64>,
    /// `h_i = Π_k (1 + ½|z_ik| − ½ z_ik²)`.
    h: Vec<f64>,
}

impl CdState {
    fn new(design: &Design) -> Self {
        let (n, d) = (design.n(), design.dims());
        let mut z = vec![0.0; n * d];
        for (i, row) in design.unit_rows().enumerate() {
            for (k, x) in row.iter().enumerate() {
                z[k * n + i] = x - 0.5;
            }
        }
        let mut state = Self { n, d, z, pair: vec![0.0; n * n], g: vec![0.0; n], h: vec![0.0; n] };
        for i in 0..n {
            state.refresh_row(i);
        }
        state
    }

    fn row(&self, i: usize) -> Vec<f64> {
        (0..self.d).map(|k| self.z[k * self.n + i]).collect()
    }

    /// Recomputes the products of row `i` (and its column of `pair`).
    fn refresh_row(&mut self, i: usize) {
        let zi = self.row(i);
        self.g[i] = centered_pair(&zi, &zi);
        self.h[i] = centered_single(&zi);
        let n = self.n;
        let mut prod = vec![1.0; n];
        for (k, &a) in zi.iter().enumerate() {
            let col = &self.z[k * n..(k + 1) * n];
            for (p, &b) in prod.iter_mut().zip(col) {
                *p *= 0.5 * (2.0 + a.abs() + b.abs() - (a - b).abs());
            }
        }
        prod[i] = 0.0;
        for (j, &p) in prod.iter().enumerate() {
            self.pair[i * n + j] = p;
            self.pair[j * n + i] = p;
        }
    }

    /// CD² after exchanging `z[i1, k]` and `z[i2, k]`, minus CD² before
    /// (Jin et al. 2005, eqs. 19–26, with scipy's corrections of the typos
    /// in eqs. 22, 25 and 26).
    fn delta(&self, k: usize, i1: usize, i2: usize) -> f64 {
        let n = self.n;
        let col = &self.z[k * n..(k + 1) * n];
        let (a, b) = (col[i1], col[i2]);
        let (aa, ba) = (a.abs(), b.abs());
        let p1 = &self.pair[i1 * n..(i1 + 1) * n];
        let p2 = &self.pair[i2 * n..(i2 + 1) * n];
        // Row i1 takes b and row i2 takes a: each product with a third row j
        // changes by the factor gamma_j = num_j / den_j (eq. 22) or its
        // inverse; the pair (i1, i2) itself is symmetric in the exchange.
        let factor = |c: f64| {
            let num = 2.0 + ba + c.abs() - (b - c).abs();
            let den = 2.0 + aa + c.abs() - (a - c).abs();
            (num, den)
        };
        let mut sum = 0.0;
        for ((&c, &q1), &q2) in col.iter().zip(p1).zip(p2) {
            let (num, den) = factor(c);
            // (gamma − 1) q1 + (1/gamma − 1) q2 with one division.
            sum += (num - den) * (q1 * num - q2 * den) / (num * den);
        }
        // Remove the j = i1 and j = i2 terms (pair[i, i] = 0 leaves one
        // product in each).
        let (num, den) = factor(a);
        sum -= (num - den) * (-p2[i1] / num);
        let (num, den) = factor(b);
        sum -= (num - den) * (p1[i2] / den);

        let nf = n as f64;
        let alpha = (1.0 + ba) / (1.0 + aa);
        let alpha_beta = alpha * (2.0 - ba) / (2.0 - aa);
        let diag = (self.g[i1] * (alpha - 1.0) + self.g[i2] * (1.0 / alpha - 1.0)) / (nf * nf)
            - 2.0 / nf * (self.h[i1] * (alpha_beta - 1.0) + self.h[i2] * (1.0 / alpha_beta - 1.0));
        diag + 2.0 * sum / (nf * nf)
    }

    /// Performs the exchange in the design and the state.
    fn apply(&mut self, design: &mut Design, k: usize, i1: usize, i2: usize) {
        self.z.swap(k * self.n + i1, k * self.n + i2);
        design.swap(k, i1, i2);
        self.refresh_row(i1);
        self.refresh_row(i2);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::LatinHypercube;
    use approx::assert_relative_eq;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn the_fast_update_matches_a_full_recomputation() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let mut design = LatinHypercube::unit(13, 4).unwrap().sample(&mut rng);
        let mut state = CdState::new(&design);
        for _ in 0..200 {
            let k = rng.random_range(0..4);
            let (i1, i2) = distinct_pair(&mut rng, 13);
            let before = design.centered_discrepancy();
            let delta = state.delta(k, i1, i2);
            let mut moved = design.clone();
            moved.swap(k, i1, i2);
            let after = moved.centered_discrepancy();
            assert_relative_eq!(delta, after - before, epsilon = 1e-14);
            if rng.random::<bool>() {
                state.apply(&mut design, k, i1, i2);
                assert_eq!(design, moved);
            }
        }
    }

    #[test]
    fn stops_on_each_limit() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let lhs = LatinHypercube::unit(16, 3).unwrap();
        let mut design = lhs.sample(&mut rng);
        let opt = CdOptimizer::new().with_budget(Budget::iterations(100).unwrap());
        let r = opt.optimize(&mut design, &mut rng);
        assert_eq!((r.stop, r.iterations), (StopReason::IterationLimit, 100));

        let opt = CdOptimizer::new().with_stall_limit(50).unwrap().with_restarts(false);
        let r = opt.optimize(&mut design, &mut rng);
        assert_eq!(r.stop, StopReason::Stalled { iterations: 50 });

        let opt = CdOptimizer::new()
            .without_stall_limit()
            .with_budget(Budget::time(std::time::Duration::from_millis(5)).unwrap());
        let r = opt.optimize(&mut design, &mut rng);
        assert_eq!(r.stop, StopReason::TimeLimit);
        assert!(CdOptimizer::new().with_stall_limit(0).is_err());
    }

    #[test]
    fn one_column_is_trivial() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
        let mut design = LatinHypercube::unit(16, 1).unwrap().sample(&mut rng);
        let before = design.clone();
        let r = CdOptimizer::new().optimize(&mut design, &mut rng);
        assert_eq!(r.stop, StopReason::Trivial);
        assert_eq!(design, before);
    }
}

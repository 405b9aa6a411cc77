//! Optimised Latin hypercubes: improve a design by exchanging two
//! coordinates within a column, which keeps every point in its strata.
//!
//! - [`CdOptimizer`]: lowers the centred L2 discrepancy by random column
//!   swaps with an O(N) update per tried swap (Jin, Chen, Sudjianto 2005, as
//!   scipy's `LatinHypercube(optimization="random-cd")`).
//! - [`MaximinOptimizer`]: raises the smallest pairwise distance with the
//!   enhanced stochastic evolutionary algorithm on φ_p (Jin, Chen, Sudjianto
//!   2005, as SMT's `LHS(criterion="ese")`).
//!
//! Both take a [`Budget`] and return an [`OptimizationReport`] — the outcome
//! is data, not an error.

mod budget;
mod ese;
mod random_cd;

pub use budget::{Budget, OptimizationReport, StopReason};
pub use ese::MaximinOptimizer;
pub use random_cd::CdOptimizer;

/// Draws two distinct row indices in `0..n` (needs `n >= 2`).
#[inline]
fn distinct_pair<R: rand::Rng + ?Sized>(rng: &mut R, n: usize) -> (usize, usize) {
    use rand::RngExt;
    let a = rng.random_range(0..n);
    // Drawing from n − 1 values and skipping `a` needs no retry loop, so a
    // degenerate RNG cannot stall it.
    let b = rng.random_range(0..n - 1);
    (a, if b >= a { b + 1 } else { b })
}

//! Deterministic, optionally parallel accumulation of the normal equations
//! over blocks of residuals.
//!
//! The blocks are split into a fixed number of contiguous groups that
//! depends only on the number of blocks, each group sums its blocks in order
//! and the group sums are added in order. The floating-point operations are
//! therefore the same with or without the `rayon` feature and for any number
//! of threads: results are bit-identical.

use std::sync::Mutex;

use nalgebra::DMatrix;

use crate::NormalEquations;

/// Largest number of groups (partial sums) blocks are split into. Each group
/// holds an `n × n` partial `JᵀJ`, so memory is `O(GROUPS·(n² + B·n))`.
pub const GROUPS: usize = 16;

/// Contiguous block ranges of the fixed partition.
fn groups(n_blocks: usize) -> impl Iterator<Item = std::ops::Range<usize>> + Clone {
    let g = GROUPS.min(n_blocks).max(1);
    (0..g).map(move |p| p * n_blocks / g..(p + 1) * n_blocks / g)
}

fn run_groups<T: Send>(n_blocks: usize, work: impl Fn(std::ops::Range<usize>) -> T + Sync + Send) -> Vec<T> {
    let ranges: Vec<_> = groups(n_blocks).collect();
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        ranges.into_par_iter().map(work).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        ranges.into_iter().map(work).collect()
    }
}

/// Overwrites `normal` with the sum over `n_blocks` blocks of
/// `Jtᵦ·Jtᵦᵀ`, `Jtᵦ·eᵦ` and `Σ eᵦ²`.
///
/// `fill(b, jt, e)` writes block `b` **transposed**: column `i` of `jt`
/// (`n × block_rows`) is the gradient of residual `e[i]`; it returns how
/// many of the `block_rows` columns it filled (the last block may be short).
/// It must write every entry of the columns it fills: the buffers hold an
/// earlier block's values, not zeros. With the `rayon` feature, groups of
/// blocks run in parallel; the result is bit-identical either way (see the
/// module docs).
pub fn accumulate_blocks<F>(normal: &mut NormalEquations, block_rows: usize, n_blocks: usize, fill: F)
where
    F: Fn(usize, &mut DMatrix<f64>, &mut [f64]) -> usize + Sync + Send,
{
    let n = normal.parameter_count();
    let partials = run_groups(n_blocks, |range| {
        let mut s = Scratch::take(n, block_rows);
        for b in range {
            let rows = fill(b, &mut s.jt, &mut s.e).min(block_rows);
            s.acc.add_lower(&s.jt.as_slice()[..n * rows], &s.e[..rows]);
        }
        s
    });
    normal.clear();
    for p in &partials {
        normal.merge(&p.acc);
    }
    // Only the panels on and below the diagonal were summed.
    normal.mirror_lower();
    Scratch::give_back(partials);
}

/// One group's buffers: its partial sums, the transposed block and its
/// residuals. A fit accumulates thousands of times with the same sizes, and
/// fresh buffers of megabytes each cost page faults every time (9 % of the
/// main job's training in a profile), so they are kept for the next call.
struct Scratch {
    acc: NormalEquations,
    jt: DMatrix<f64>,
    e: Vec<f64>,
}

/// Buffers kept between calls (at most [`GROUPS`] of the last sizes used).
static POOL: Mutex<Vec<Scratch>> = Mutex::new(Vec::new());

impl Scratch {
    /// Buffers for `n` parameters and blocks of `rows` residuals, the
    /// partial sums zeroed.
    fn take(n: usize, rows: usize) -> Self {
        let kept = POOL.lock().ok().and_then(|mut pool| {
            let i = pool.iter().position(|s| s.acc.parameter_count() == n && s.e.len() == rows)?;
            Some(pool.swap_remove(i))
        });
        match kept {
            Some(mut s) => {
                s.acc.clear();
                s
            }
            None => Self { acc: NormalEquations::zeros(n), jt: DMatrix::zeros(n, rows), e: vec![0.0; rows] },
        }
    }

    fn give_back(used: Vec<Scratch>) {
        if let Ok(mut pool) = POOL.lock() {
            // Sizes of another problem make room for these.
            if let Some(s) = used.first() {
                let (n, rows) = (s.acc.parameter_count(), s.e.len());
                pool.retain(|p| p.acc.parameter_count() == n && p.e.len() == rows);
            }
            pool.extend(used);
            pool.truncate(GROUPS * 2);
        }
    }
}

/// `Σ_b f(b)` over `n_blocks` blocks with the same fixed partition as
/// [`accumulate_blocks`] (bit-identical with and without `rayon`).
pub fn sum_blocks<F>(n_blocks: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync + Send,
{
    run_groups(n_blocks, |range| range.map(&f).sum::<f64>()).into_iter().sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_covers_every_block_once_in_order() {
        for n_blocks in [0, 1, 5, 16, 17, 100] {
            let all: Vec<usize> = groups(n_blocks).flatten().collect();
            assert_eq!(all, (0..n_blocks).collect::<Vec<_>>());
        }
    }

    /// The kept buffers of one call do not leak into the next: a second
    /// accumulation of other values gives what adding its blocks one by one
    /// gives, to the bit.
    #[test]
    fn kept_buffers_do_not_change_the_sums() {
        let (n, rows, blocks) = (150, 12, 20);
        let value = |seed: f64, r: usize, c: usize| ((r * n + c) as f64 * 0.37 + seed).sin();
        for seed in [0.0, 1.0, 2.0] {
            let mut ne = NormalEquations::zeros(n);
            accumulate_blocks(&mut ne, rows, blocks, |b, jt, e| {
                let k = if b + 1 == blocks { rows / 2 } else { rows };
                for i in 0..k {
                    for c in 0..n {
                        jt[(c, i)] = value(seed, b * rows + i, c);
                    }
                    e[i] = value(seed + 0.5, b, i);
                }
                k
            });
            // The same sums in the same order: groups of blocks, then the groups.
            let mut expected = NormalEquations::zeros(n);
            for range in groups(blocks) {
                let mut part = NormalEquations::zeros(n);
                for b in range {
                    let k = if b + 1 == blocks { rows / 2 } else { rows };
                    let jt = DMatrix::from_fn(n, k, |c, i| value(seed, b * rows + i, c));
                    let e: Vec<f64> = (0..k).map(|i| value(seed + 0.5, b, i)).collect();
                    part.add_block(&jt, &e);
                }
                expected.merge(&part);
            }
            assert_eq!(ne.jtj, expected.jtj, "seed {seed}");
            assert_eq!(ne.jte, expected.jte);
            assert_eq!(ne.cost.to_bits(), expected.cost.to_bits());
        }
    }

    #[test]
    fn blocked_sum_matches_a_direct_product() {
        let (m, n, rows) = (203, 7, 16);
        let j = DMatrix::from_fn(m, n, |r, c| ((r * n + c) as f64 * 0.731).sin());
        let e: Vec<f64> = (0..m).map(|i| (i as f64 * 0.3).cos()).collect();
        let mut ne = NormalEquations::zeros(n);
        accumulate_blocks(&mut ne, rows, m.div_ceil(rows), |b, jt, eb| {
            let start = b * rows;
            let k = rows.min(m - start);
            for i in 0..k {
                for c in 0..n {
                    jt[(c, i)] = j[(start + i, c)];
                }
                eb[i] = e[start + i];
            }
            k
        });
        assert!((ne.jtj - j.transpose() * &j).abs().max() < 1e-11);
        let cost = sum_blocks(m.div_ceil(rows), |b| e[b * rows..((b + 1) * rows).min(m)].iter().map(|x| x * x).sum());
        assert!((ne.cost - cost).abs() < 1e-12);
    }
}

//! Deterministic, optionally parallel accumulation of the normal equations
//! over blocks of residuals.
//!
//! The blocks are split into a fixed number of contiguous groups that
//! depends only on the number of blocks, each group sums its blocks in order
//! and the group sums are added in order. The floating-point operations are
//! therefore the same with or without the `rayon` feature and for any number
//! of threads: results are bit-identical.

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
/// With the `rayon` feature, groups of blocks run in parallel; the result is
/// bit-identical either way (see the module docs).
pub fn accumulate_blocks<F>(normal: &mut NormalEquations, block_rows: usize, n_blocks: usize, fill: F)
where
    F: Fn(usize, &mut DMatrix<f64>, &mut [f64]) -> usize + Sync + Send,
{
    let n = normal.parameter_count();
    let partials = run_groups(n_blocks, |range| {
        let mut acc = NormalEquations::zeros(n);
        let mut jt = DMatrix::zeros(n, block_rows);
        let mut e = vec![0.0; block_rows];
        for b in range {
            let rows = fill(b, &mut jt, &mut e).min(block_rows);
            acc.add_block(&jt.columns(0, rows), &e[..rows]);
        }
        acc
    });
    normal.clear();
    for p in &partials {
        normal.merge(p);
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

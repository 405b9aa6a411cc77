//! Batch evaluation: samples grouped by leaf and fed to the SIMD kernel.

use glam::Vec3;

use crate::error::check_len;
use crate::isa::Isa;
use crate::kernel::{LeafRun, Rows, Scratch, dispatch};
use crate::options::EvalOptions;
use crate::rrf::{PointLight, accumulate, anchored_view, saturate};
use crate::{CoreError, Layout, MAX_WIDTH, Result, Rrf};

/// Samples grouped by leaf at a time; the grouping tables live on the stack.
const CHUNK: usize = 1024;
/// Distinct leaves a chunk may have for the counting sort; beyond, the
/// chunk is sorted by comparison.
const MAX_BUCKETS: usize = 64;
const TABLE: usize = 2 * MAX_BUCKETS;
const EMPTY: u32 = u32::MAX;

/// Reusable stack tables for grouping one chunk.
struct Groups {
    leaf_of: [u32; CHUNK],
    slot_of: [u8; CHUNK],
    order: [u32; CHUNK],
    keys: [u64; CHUNK],
}

impl Rrf {
    /// Evaluates many samples given as structure of arrays: `columns[k][i]` is
    /// raw attribute `k` (layout order) of sample `i`; `out[i]` receives its
    /// radiance. Bit-identical to [`Rrf::eval`] per sample, with the same
    /// [`Rrf::options`].
    ///
    /// Samples are grouped by leaf (per chunk of 1024 consecutive samples) so
    /// that the kernel runs on full blocks of 16, on the instruction set of
    /// the options (by default the fastest of the CPU, [`Isa::best`]). No
    /// heap allocation.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when there are not `layout().dim()`
    /// columns or a column's length differs from `out.len()`;
    /// [`CoreError::InvalidParameter`] when the CPU lacks the options' `isa`.
    pub fn eval_batch(&self, columns: &[&[f32]], out: &mut [Vec3]) -> Result<()> {
        let isa = self.options().isa;
        self.check_batch(isa, columns, out.len(), &[])?;
        let mut scratch = Scratch::new();
        self.eval_columns(isa, columns, out, &mut scratch);
        Ok(())
    }

    /// Indirect radiance of many samples under several point lights:
    /// [`Rrf::eval_lights`] per sample, bit for bit. `columns` are as in
    /// [`Rrf::eval_batch`] except that the three light-position columns are
    /// not read (pass empty slices); each light's position takes their place.
    ///
    /// # Errors
    /// As [`Rrf::eval_batch`], for the columns other than the light's.
    pub fn eval_lights_batch(&self, columns: &[&[f32]], lights: &[PointLight], out: &mut [Vec3]) -> Result<()> {
        let isa = self.options().isa;
        let light_cols = [Layout::LIGHT, Layout::LIGHT + 1, Layout::LIGHT + 2];
        self.check_batch(isa, columns, out.len(), &light_cols)?;
        let mut scratch = Scratch::new();
        let mut phi = [Vec3::ZERO; CHUNK];
        let mut sums = [[0.0f64; 3]; CHUNK];
        let mut light_pos = [[0.0f32; CHUNK]; 3];
        let mut views = [[0.0f32; CHUNK]; 3];
        for (c, out_chunk) in out.chunks_mut(CHUNK).enumerate() {
            let (start, m) = (c * CHUNK, out_chunk.len());
            sums[..m].fill([0.0; 3]);
            let anchored = self.view_anchor().map(|anchor| {
                anchored_views(anchor, columns, start, m, &mut views);
                &views
            });
            for light in lights {
                for (axis, col) in light_pos.iter_mut().enumerate() {
                    col[..m].fill(light.position[axis]);
                }
                let chunk = chunk_columns(columns, start, m, anchored, Some(&light_pos));
                self.eval_rows(isa, &chunk[..columns.len()], &mut phi[..m], &mut scratch);
                for (s, &p) in sums[..m].iter_mut().zip(&phi[..m]) {
                    accumulate(s, light.intensity, p);
                }
            }
            for (o, s) in out_chunk.iter_mut().zip(&sums[..m]) {
                *o = saturate(*s);
            }
        }
        Ok(())
    }

    /// [`Rrf::eval_batch`] split over the threads of the current rayon pool,
    /// in blocks of 16384 samples. Same results; worth it for batches of
    /// about 50 000 samples and more.
    ///
    /// # Errors
    /// As [`Rrf::eval_batch`].
    #[cfg(feature = "rayon")]
    pub fn eval_batch_par(&self, columns: &[&[f32]], out: &mut [Vec3]) -> Result<()> {
        use rayon::prelude::*;
        const PAR: usize = 16 * CHUNK;
        let isa = self.options().isa;
        self.check_batch(isa, columns, out.len(), &[])?;
        out.par_chunks_mut(PAR).enumerate().for_each(|(c, out_chunk)| {
            let start = c * PAR;
            let block = chunk_columns(columns, start, out_chunk.len(), None, None);
            let mut scratch = Scratch::new();
            self.eval_columns(isa, &block[..columns.len()], out_chunk, &mut scratch);
        });
        Ok(())
    }

    fn check_batch(&self, isa: Isa, columns: &[&[f32]], n: usize, skip: &[usize]) -> Result<()> {
        if !isa.is_available() {
            return Err(CoreError::InvalidParameter {
                parameter: "isa",
                value: format!("{isa:?}"),
                reason: "this CPU does not support the instruction set",
            });
        }
        check_len("input columns", self.layout().dim(), columns.len())?;
        for (k, c) in columns.iter().enumerate().filter(|(k, _)| !skip.contains(k)) {
            check_len(|| format!("length of input column {k}"), n, c.len())?;
        }
        Ok(())
    }

    /// [`Rrf::eval_rows`] with the view columns replaced, chunk by chunk,
    /// where the model has a view anchor (shapes checked).
    fn eval_columns(&self, isa: Isa, columns: &[&[f32]], out: &mut [Vec3], scratch: &mut Scratch) {
        let Some(anchor) = self.view_anchor() else {
            self.eval_rows(isa, columns, out, scratch);
            return;
        };
        let mut views = [[0.0f32; CHUNK]; 3];
        for (c, out_chunk) in out.chunks_mut(CHUNK).enumerate() {
            let (start, m) = (c * CHUNK, out_chunk.len());
            anchored_views(anchor, columns, start, m, &mut views);
            let chunk = chunk_columns(columns, start, m, Some(&views), None);
            self.eval_rows(isa, &chunk[..columns.len()], out_chunk, scratch);
        }
    }

    /// Evaluates `out.len()` samples of `columns` (shapes checked).
    fn eval_rows(&self, isa: Isa, columns: &[&[f32]], out: &mut [Vec3], scratch: &mut Scratch) {
        let tree = self.tree();
        let leaves = tree.payloads();
        let EvalOptions { tanh, arithmetic, .. } = self.options();
        if leaves.len() == 1 {
            let rows = Rows::Range { start: 0, len: out.len() };
            dispatch(isa, arithmetic, LeafRun { leaf: &leaves[0], tanh, columns, rows, out, scratch });
            return;
        }
        let mut g = Groups { leaf_of: [0; CHUNK], slot_of: [0; CHUNK], order: [0; CHUNK], keys: [0; CHUNK] };
        let n = out.len();
        for start in (0..n).step_by(CHUNK) {
            let m = CHUNK.min(n - start);
            tree.find_indices_by(&mut g.leaf_of[..m], |i, d| columns[d][start + i]);
            let first = g.leaf_of[0];
            if g.leaf_of[..m].iter().all(|&l| l == first) {
                let rows = Rows::Range { start, len: m };
                dispatch(isa, arithmetic, LeafRun { leaf: &leaves[first as usize], tanh, columns, rows, out, scratch });
                continue;
            }
            group(&mut g, start, m, |leaf, rows| {
                let rows = Rows::Indices(rows);
                dispatch(isa, arithmetic, LeafRun { leaf: &leaves[leaf as usize], tanh, columns, rows, out, scratch });
            });
        }
    }
}

/// Writes [`anchored_view`] of samples `start..start + m` (their position
/// columns) into `views[axis][..m]`.
fn anchored_views(anchor: Vec3, columns: &[&[f32]], start: usize, m: usize, views: &mut [[f32; CHUNK]; 3]) {
    let p = Layout::POSITION;
    for i in 0..m {
        let x_p = Vec3::new(columns[p][start + i], columns[p + 1][start + i], columns[p + 2][start + i]);
        let v = anchored_view(anchor, x_p);
        for (axis, col) in views.iter_mut().enumerate() {
            col[i] = v[axis];
        }
    }
}

/// The columns of samples `start..start + m`, the view columns taken from
/// `views` and the light columns from `lights` where given.
fn chunk_columns<'a>(
    columns: &[&'a [f32]],
    start: usize,
    m: usize,
    views: Option<&'a [[f32; CHUNK]; 3]>,
    lights: Option<&'a [[f32; CHUNK]; 3]>,
) -> [&'a [f32]; MAX_WIDTH] {
    let mut chunk: [&[f32]; MAX_WIDTH] = [&[]; MAX_WIDTH];
    for (k, c) in chunk.iter_mut().enumerate().take(columns.len()) {
        let view = Layout::VIEW..Layout::VIEW + 3;
        let light = Layout::LIGHT..Layout::LIGHT + 3;
        *c = match (views, lights) {
            (Some(v), _) if view.contains(&k) => &v[k - Layout::VIEW][..m],
            (_, Some(l)) if light.contains(&k) => &l[k - Layout::LIGHT][..m],
            _ => &columns[k][start..start + m],
        };
    }
    chunk
}

/// Groups the `m` samples of a chunk by leaf and calls `f(leaf, sample
/// indices)` once per leaf. A counting sort over a small open-addressing
/// table when the chunk has at most [`MAX_BUCKETS`] distinct leaves, a
/// comparison sort otherwise.
fn group(g: &mut Groups, start: usize, m: usize, mut f: impl FnMut(u32, &[u32])) {
    let mut table_leaf = [EMPTY; TABLE];
    let mut count = [0u32; TABLE];
    let mut distinct = 0;
    let mut overflow = false;
    'samples: for i in 0..m {
        let leaf = g.leaf_of[i];
        let mut h = (leaf.wrapping_mul(0x9E37_79B1) >> 25) as usize % TABLE;
        while table_leaf[h] != leaf {
            if table_leaf[h] == EMPTY {
                if distinct == MAX_BUCKETS {
                    overflow = true;
                    break 'samples;
                }
                table_leaf[h] = leaf;
                distinct += 1;
                break;
            }
            h = (h + 1) % TABLE;
        }
        count[h] += 1;
        g.slot_of[i] = h as u8;
    }
    if overflow {
        for (i, k) in g.keys[..m].iter_mut().enumerate() {
            *k = (u64::from(g.leaf_of[i]) << 32) | (start + i) as u64;
        }
        g.keys[..m].sort_unstable();
        for (o, &k) in g.order[..m].iter_mut().zip(&g.keys[..m]) {
            *o = k as u32;
        }
        let mut s = 0;
        while s < m {
            let leaf = (g.keys[s] >> 32) as u32;
            let e = s + g.keys[s..m].iter().take_while(|&&k| (k >> 32) as u32 == leaf).count();
            f(leaf, &g.order[s..e]);
            s = e;
        }
        return;
    }
    let mut offset = [0u32; TABLE];
    let mut acc = 0;
    for h in 0..TABLE {
        offset[h] = acc;
        acc += count[h];
    }
    for i in 0..m {
        let h = usize::from(g.slot_of[i]);
        g.order[offset[h] as usize] = (start + i) as u32;
        offset[h] += 1;
    }
    for h in 0..TABLE {
        if count[h] > 0 {
            let e = offset[h] as usize;
            f(table_leaf[h], &g.order[e - count[h] as usize..e]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arith::Arithmetic;
    use crate::layout::InputMask;
    use crate::leaf::Leaf;
    use crate::minmax::MinMax;
    use crate::mlp::Mlp;
    use crate::tanh::Tanh;
    use rrf_kdtree::Aabb;

    /// One leaf reading 5 of the raw inputs through a 7-4 network: the batch
    /// of 21 samples (a full block of 16 and a partial one) gives `eval`'s
    /// bits sample by sample, for every instruction set, `tanh` and
    /// arithmetic. (Was the test of `Mlp::forward_batch`, which the batch
    /// kernel served and nothing else called.)
    #[test]
    fn batch_is_bit_identical_to_single() {
        let layout = Layout::new(0).unwrap();
        let kept = vec![0, 2, 4, 7, 11];
        let n = Mlp::parameter_count(5, &[7, 4], 3);
        let params: Vec<f32> = (0..n).map(|i| (i as f32 * 0.618_034).fract() * 2.0 - 1.0).collect();
        let leaf = Leaf::new(
            InputMask::new(layout.dim(), kept).unwrap(),
            MinMax::from_ranges(&[-1.0; 5], &[1.0; 5]).unwrap(),
            MinMax::from_ranges(&[0.0; 3], &[1.0, 2.0, 3.0]).unwrap(),
            Mlp::from_parameters(5, &[7, 4], 3, &params).unwrap(),
        )
        .unwrap();
        let rrf = Rrf::single(layout, Aabb::new(vec![-1.0; 12], vec![1.0; 12]).unwrap(), leaf).unwrap();
        let count = 21;
        let cols: Vec<Vec<f32>> =
            (0..layout.dim()).map(|k| (0..count).map(|i| ((i * 5 + k) as f32 * 0.37).sin()).collect()).collect();
        let refs: Vec<&[f32]> = cols.iter().map(Vec::as_slice).collect();
        for isa in Isa::available() {
            for tanh in [Tanh::Fast, Tanh::Exact] {
                for arithmetic in [Arithmetic::Fused, Arithmetic::Separate] {
                    let rrf = rrf.clone().with_options(EvalOptions { tanh, arithmetic, isa });
                    let mut out = vec![Vec3::ZERO; count];
                    rrf.eval_batch(&refs, &mut out).unwrap();
                    for (i, o) in out.iter().enumerate() {
                        let v = |k: usize| Vec3::new(cols[k][i], cols[k + 1][i], cols[k + 2][i]);
                        let single = rrf.eval(v(0), v(3), v(6), v(9), &[]);
                        assert_eq!(o.to_array().map(f32::to_bits), single.to_array().map(f32::to_bits), "{isa:?} {i}");
                    }
                }
            }
        }
    }
}

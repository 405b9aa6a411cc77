//! The radiance regression function of one object: a kd-tree of leaves.

use glam::Vec3;
use rrf_kdtree::{Aabb, KdTree};
use serde::{Deserialize, Serialize};

use crate::mlp::{LANES, LaneActivations, check_len};
use crate::{CoreError, Layout, Leaf, MAX_WIDTH, Result};

/// A point light: position and RGB radiant intensity (per steradian).
///
/// The RRF is trained for a light of unit intensity, so by linearity a
/// light's indirect contribution is `intensity ⊙ Φ(…, position, …)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PointLight {
    /// Position in scene units.
    pub position: Vec3,
    /// Radiant intensity per colour channel.
    pub intensity: Vec3,
}

/// The RRF of one object: `Φ(x_p, v, l, n, a) → RGB` indirect radiance
/// (Ren et al., "Global Illumination with Radiance Regression Functions",
/// ACM TOG 32(4), 2013).
///
/// The raw input vector (see [`Layout`]) is routed through a kd-tree to a
/// [`Leaf`], whose network gives the indirect radiance leaving `x_p` toward
/// the viewer for a unit-intensity point light at `l`.
///
/// Evaluation never fails and never panics; for any input, finite or not,
/// the result is finite (see [`Leaf`] for the clamping that guarantees it,
/// and [`rrf_kdtree::KdTree`] for how points outside the training box and
/// NaN are routed).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawRrf")]
pub struct Rrf {
    layout: Layout,
    tree: KdTree<Leaf>,
}

#[derive(Deserialize)]
struct RawRrf {
    layout: Layout,
    tree: KdTree<Leaf>,
}

impl TryFrom<RawRrf> for Rrf {
    type Error = CoreError;
    fn try_from(r: RawRrf) -> Result<Self> {
        Rrf::new(r.layout, r.tree)
    }
}

impl Rrf {
    /// An RRF from its partition.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when the tree or a leaf's mask is not
    /// of dimension `layout.dim()`.
    pub fn new(layout: Layout, tree: KdTree<Leaf>) -> Result<Self> {
        check_len("kd-tree dimension", layout.dim(), tree.dim())?;
        for (i, leaf) in tree.payloads().iter().enumerate() {
            check_len(&format!("input mask dimension of leaf {i}"), layout.dim(), leaf.mask().dim())?;
        }
        Ok(Self { layout, tree })
    }

    /// An RRF with a single leaf; `bounds` is the box of raw inputs it was
    /// trained on (reported by [`Rrf::tree`]; lookups do not depend on it).
    ///
    /// # Errors
    /// As [`Rrf::new`].
    pub fn single(layout: Layout, bounds: Aabb, leaf: Leaf) -> Result<Self> {
        Self::new(layout, KdTree::single(bounds, leaf))
    }

    /// The attribute layout.
    #[must_use]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The partition and its leaves.
    #[must_use]
    pub fn tree(&self) -> &KdTree<Leaf> {
        &self.tree
    }

    /// Total number of network parameters over all leaves.
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.tree.payloads().iter().map(|l| l.mlp().n_params()).sum()
    }

    /// Indirect radiance at `x_p` toward the viewer for a unit point light at
    /// `l`.
    ///
    /// `v` points from the surface toward the viewer, `n` is the shading
    /// normal on the viewer's side, `a` the material parameters: if `a` is
    /// shorter than the layout's `n_p` the missing parameters read as 0,
    /// extra entries are ignored. Allocation-free.
    #[inline]
    #[must_use]
    pub fn eval(&self, x_p: Vec3, v: Vec3, l: Vec3, n: Vec3, a: &[f32]) -> Vec3 {
        let mut raw = [0.0; MAX_WIDTH];
        self.layout.assemble(x_p, v, l, n, a, &mut raw);
        self.eval_assembled(&raw)
    }

    #[inline]
    fn eval_assembled(&self, raw: &[f32; MAX_WIDTH]) -> Vec3 {
        let leaf = self.tree.find_index_by(|d| raw[d]);
        self.tree.payloads()[leaf].eval_raw_unchecked(raw)
    }

    /// Indirect radiance for several point lights, `Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)`
    /// (DESIGN §1). The sum is accumulated in f64 and saturates at
    /// `±f32::MAX`, so it is finite for any finite intensities.
    #[must_use]
    pub fn eval_lights(&self, x_p: Vec3, v: Vec3, n: Vec3, a: &[f32], lights: &[PointLight]) -> Vec3 {
        let mut raw = [0.0; MAX_WIDTH];
        self.layout.assemble(x_p, v, Vec3::ZERO, n, a, &mut raw);
        let mut sum = [0.0f64; 3];
        for light in lights {
            raw[Layout::LIGHT..Layout::LIGHT + 3].copy_from_slice(&light.position.to_array());
            let phi = self.eval_assembled(&raw);
            for c in 0..3 {
                sum[c] += f64::from(light.intensity[c]) * f64::from(phi[c]);
            }
        }
        let sat = |x: f64| {
            if x.is_nan() { 0.0 } else { x.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32 }
        };
        Vec3::new(sat(sum[0]), sat(sum[1]), sat(sum[2]))
    }

    /// Evaluates many samples given as structure of arrays: `columns[k][i]` is
    /// raw attribute `k` (layout order) of sample `i`; `out[i]` receives its
    /// radiance. Bit-identical to [`Rrf::eval`] per sample.
    ///
    /// Runs of [`LANES`] consecutive samples that fall in the same leaf are
    /// evaluated together in SIMD-friendly loops; mixed runs fall back to one
    /// sample at a time. No allocation.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when there are not `layout().dim()`
    /// columns or a column's length differs from `out.len()`.
    pub fn eval_batch(&self, columns: &[&[f32]], out: &mut [Vec3]) -> Result<()> {
        check_len("input columns", self.layout.dim(), columns.len())?;
        for (k, c) in columns.iter().enumerate() {
            check_len(&format!("length of input column {k}"), out.len(), c.len())?;
        }
        let mut a: LaneActivations = [[0.0; LANES]; MAX_WIDTH];
        let mut b: LaneActivations = [[0.0; LANES]; MAX_WIDTH];
        let mut lanes_out = [Vec3::ZERO; LANES];
        let mut leaves = [0usize; LANES];
        let leaf_of = |i: usize| self.tree.find_index_by(|d| columns[d][i]);
        for (chunk, out_chunk) in out.chunks_mut(LANES).enumerate() {
            let start = chunk * LANES;
            let m = out_chunk.len();
            for (lane, slot) in leaves.iter_mut().take(m).enumerate() {
                *slot = leaf_of(start + lane);
            }
            if leaves[..m].iter().all(|&l| l == leaves[0]) {
                let leaf = &self.tree.payloads()[leaves[0]];
                // Unused lanes of a short final chunk repeat the first sample.
                let raw = |k: usize, lane: usize| columns[k][start + if lane < m { lane } else { 0 }];
                leaf.eval_lanes(raw, &mut a, &mut b, &mut lanes_out);
                out_chunk.copy_from_slice(&lanes_out[..m]);
            } else {
                let mut raw = [0.0; MAX_WIDTH];
                for (lane, o) in out_chunk.iter_mut().enumerate() {
                    for (r, c) in raw.iter_mut().zip(columns) {
                        *r = c[start + lane];
                    }
                    *o = self.tree.payloads()[leaves[lane]].eval_raw_unchecked(&raw);
                }
            }
        }
        Ok(())
    }
}

//! The radiance regression function of one object: a kd-tree of leaves.

use glam::Vec3;
use rrf_kdtree::{Aabb, KdTree};

use crate::error::check_len;
use crate::leaf::Leaf;
use crate::options::EvalOptions;
use crate::{Layout, MAX_WIDTH, Result};

/// The f64 light sum as f32, saturating at `±f32::MAX` (NaN, impossible for
/// finite intensities, reads as 0).
#[inline]
pub(crate) fn saturate(sum: [f64; 3]) -> Vec3 {
    let sat = |x: f64| if x.is_nan() { 0.0 } else { x.clamp(-f64::from(f32::MAX), f64::from(f32::MAX)) as f32 };
    Vec3::new(sat(sum[0]), sat(sum[1]), sat(sum[2]))
}

/// Adds `intensity ⊙ phi` to an f64 light sum.
#[inline]
pub(crate) fn accumulate(sum: &mut [f64; 3], intensity: Vec3, phi: Vec3) {
    for c in 0..3 {
        sum[c] += f64::from(intensity[c]) * f64::from(phi[c]);
    }
}

/// A point light: position and RGB radiant intensity (per steradian).
///
/// The RRF is trained for a light of unit intensity, so by linearity a
/// light's indirect contribution is `intensity ⊙ Φ(…, position, …)`.
#[derive(Debug, Clone, Copy, PartialEq)]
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
#[derive(Debug, Clone, PartialEq)]
pub struct Rrf {
    layout: Layout,
    tree: KdTree<Leaf>,
    /// How it evaluates; not part of the model file.
    options: EvalOptions,
}

impl Rrf {
    /// An RRF from its partition.
    ///
    /// # Errors
    /// [`crate::CoreError::DimensionMismatch`] when the tree or a leaf's mask is not
    /// of dimension `layout.dim()`.
    pub fn new(layout: Layout, tree: KdTree<Leaf>) -> Result<Self> {
        check_len("kd-tree dimension", layout.dim(), tree.dim())?;
        for (i, leaf) in tree.payloads().iter().enumerate() {
            check_len(|| format!("input mask dimension of leaf {i}"), layout.dim(), leaf.mask().dim())?;
        }
        Ok(Self { layout, tree, options: EvalOptions::default() })
    }

    /// An RRF with a single leaf; `bounds` is the box of raw inputs it was
    /// trained on (reported by [`Rrf::tree`]; lookups do not depend on it).
    ///
    /// # Errors
    /// As [`Rrf::new`].
    pub fn single(layout: Layout, bounds: Aabb, leaf: Leaf) -> Result<Self> {
        Self::new(layout, KdTree::single(bounds, leaf))
    }

    /// How the model evaluates ([`EvalOptions::default`] unless chosen with
    /// [`Rrf::with_options`]).
    #[must_use]
    pub fn options(&self) -> EvalOptions {
        self.options
    }

    /// The same model evaluating with `options`.
    #[must_use]
    pub fn with_options(mut self, options: EvalOptions) -> Self {
        self.set_options(options);
        self
    }

    pub(crate) fn set_options(&mut self, options: EvalOptions) {
        self.options = options;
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
        self.tree.payloads()[leaf].eval_raw_unchecked(self.options, raw)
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
            accumulate(&mut sum, light.intensity, self.eval_assembled(&raw));
        }
        saturate(sum)
    }
}

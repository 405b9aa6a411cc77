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

/// The view input of an object with a view anchor `c`: the unit direction
/// from `x_p` toward `c` (zero where `x_p` is `c`, or either is not finite).
///
/// Through one fixed camera the view direction is this function of the
/// position with `c` the camera's eye; a model trained on such samples
/// ([`Rrf::with_view_anchor`]) computes it instead of reading the caller's
/// `v`, so that it reads from any camera what it was trained on.
///
/// ```
/// use rrf_core::{anchored_view, glam::Vec3};
/// assert_eq!(anchored_view(Vec3::new(0.0, 0.0, 4.0), Vec3::new(0.0, 0.0, 1.0)), Vec3::Z);
/// assert_eq!(anchored_view(Vec3::ONE, Vec3::ONE), Vec3::ZERO);
/// ```
#[inline]
#[must_use]
pub fn anchored_view(anchor: Vec3, x_p: Vec3) -> Vec3 {
    (anchor - x_p).normalize_or_zero()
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
    /// Where set, the view input is [`anchored_view`] of it, not the caller's `v`.
    view_anchor: Option<Vec3>,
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
        Ok(Self { layout, tree, view_anchor: None, options: EvalOptions::default() })
    }

    /// An RRF with a single leaf; `bounds` is the box of raw inputs it was
    /// trained on (reported by [`Rrf::tree`]; lookups do not depend on it).
    ///
    /// # Errors
    /// As [`Rrf::new`].
    pub fn single(layout: Layout, bounds: Aabb, leaf: Leaf) -> Result<Self> {
        Self::new(layout, KdTree::single(bounds, leaf))
    }

    /// The same model with its view input taken from `anchor`: every
    /// evaluation reads [`anchored_view`]`(anchor, x_p)` in the view slot
    /// and ignores the `v` it is given (`None`: reads `v`, the default).
    /// Training sets it where every sample was seen from one eye
    /// (`rrf_train::ViewInput::Auto`); the model file records it.
    ///
    /// # Errors
    /// [`crate::CoreError::NonFinite`] for an anchor that is not finite.
    pub fn with_view_anchor(mut self, anchor: Option<Vec3>) -> Result<Self> {
        self.set_view_anchor(anchor)?;
        Ok(self)
    }

    pub(crate) fn set_view_anchor(&mut self, anchor: Option<Vec3>) -> Result<()> {
        if let Some(c) = anchor
            && let Some(axis) = (0..3).find(|&k| !c[k].is_finite())
        {
            return Err(crate::CoreError::NonFinite {
                what: "view anchor".into(),
                index: axis,
                value: f64::from(c[axis]),
            });
        }
        self.view_anchor = anchor;
        Ok(())
    }

    /// The view anchor, `None` when the model reads the caller's `v`
    /// ([`Rrf::with_view_anchor`]).
    #[must_use]
    pub fn view_anchor(&self) -> Option<Vec3> {
        self.view_anchor
    }

    /// The view input evaluation reads for `(x_p, v)`: `v`, or the anchored
    /// direction where the model has a view anchor.
    #[inline]
    #[must_use]
    pub fn view_input(&self, x_p: Vec3, v: Vec3) -> Vec3 {
        self.view_anchor.map_or(v, |c| anchored_view(c, x_p))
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
    /// extra entries are ignored. A model with a view anchor ignores `v`
    /// ([`Rrf::view_input`]). Allocation-free.
    #[inline]
    #[must_use]
    pub fn eval(&self, x_p: Vec3, v: Vec3, l: Vec3, n: Vec3, a: &[f32]) -> Vec3 {
        let mut raw = [0.0; MAX_WIDTH];
        self.layout.assemble(x_p, self.view_input(x_p, v), l, n, a, &mut raw);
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
        self.layout.assemble(x_p, self.view_input(x_p, v), Vec3::ZERO, n, a, &mut raw);
        let mut sum = [0.0f64; 3];
        for light in lights {
            raw[Layout::LIGHT..Layout::LIGHT + 3].copy_from_slice(&light.position.to_array());
            accumulate(&mut sum, light.intensity, self.eval_assembled(&raw));
        }
        saturate(sum)
    }
}

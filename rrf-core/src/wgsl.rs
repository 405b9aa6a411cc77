//! GPU evaluation: a model as a WGSL function and one storage buffer
//! (feature `wgsl`; text and bytes only, no GPU dependency).
//!
//! The paper evaluates the RRF per pixel in a shader (Ren et al., "Global
//! Illumination with Radiance Regression Functions", ACM TOG 32(4), 2013,
//! §6). [`WgslModel::new`] turns a [`SceneRrf`] into
//! - [`WgslModel::source`]: a WGSL module without entry points that a
//!   renderer prepends to its own shader, defining
//!   `fn rrf_eval(object: u32, x_p: vec3<f32>, v: vec3<f32>, l: vec3<f32>,
//!   n: vec3<f32>, a: array<f32, RRF_N_A>) -> vec3<f32>` (the kd-tree walk,
//!   the masked and normalised inputs, the leaf network; an object with a
//!   view anchor reads the direction toward it instead of `v`, as
//!   [`Rrf::view_anchor`](crate::Rrf::view_anchor) says, the anchors being
//!   constants of the generated `rrf_view`) and, when the
//!   options bind a light buffer, `fn rrf_eval_lights(object, x_p, v, n, a)`
//!   summing `I_k ⊙ Φ(…, l_k, …)` over it;
//! - [`WgslModel::to_bytes`]: the storage buffer the module reads, with the
//!   layout below.
//!
//! Material parameters are passed as `array<f32, RRF_N_A>` with `RRF_N_A =
//! max(n_p, 1)` (WGSL has no zero-length arrays; with `n_p = 0` the single
//! entry is ignored). An object without a model gives 0. The functions use
//! no workgroup memory, barriers or derivatives, so compute, fragment and
//! vertex shaders may call them.
//!
//! # Buffer layout
//! An array of little-endian `u32` words (`array<u32>` in WGSL); f32 values
//! are stored as their IEEE-754 bits. Every section and leaf record starts
//! on a 16-byte boundary and the length is a multiple of 16 bytes, so the
//! same bytes may also be viewed as `array<vec4<u32>>`.
//!
//! | words | content |
//! | --- | --- |
//! | 0..8 | header: [`BUFFER_MAGIC`], [`BUFFER_VERSION`], `n_p`, object count, object table offset, node table offset, first leaf record offset, total words |
//! | object table | per object, by increasing id: object id, index of its root node |
//! | node table | 4 words per node, the trees of all objects with global child indices. Split: `dim`, split value (f32), `below` child, `above` child. Leaf: `0xffff_ffff`, word offset of its leaf record, 0, 0 |
//! | leaf records | `n_in`, `n_layers`, the output encoding's code ([`crate::model::OutputEncoding::code`]: 0 linear, 1 square root, 2 cube root), 0; the `n_in` raw input indices the network reads; `n_in` pairs (gain, xoffset) of the input normalisation; 3 output gains, 3 output xoffsets; per layer `n_in`, `n_out`, `n_out` biases, `n_out` input spans (`first \| end << 16`: row `j` reads inputs `first..end`, outside which its weights are zero — an averaged ensemble's zero blocks), `n_out × n_in` weights row-major; padding |
//!
//! # Agreement with [`Rrf::eval`](crate::Rrf::eval)
//! The shader performs the same operations in the same order: inputs
//! normalised `gain·(x − xoffset) − 1` and clamped to `[−1, 1]` (NaN → −1,
//! ±inf → ±1, tested on the bits because WGSL may assume finite floats),
//! the split rule `x[dim] < value` → below (NaN → above), each layer's sum
//! started at the bias with products added in input order, tanh hidden
//! layers, and the output de-normalised `(y + 1)/gain + xoffset`. Results
//! still differ in the last bits: a GPU may or may not fuse a multiply and
//! an add into one rounding (the CPU does as its model's
//! [`Arithmetic`](crate::Arithmetic) says), WGSL division is accurate to 2.5 ulp, and
//! `rrf_eval_lights` sums the lights in f32 where the CPU sums in f64.
//!
//! `tanh` follows [`WgslOptions::tanh`]: [`crate::Tanh::Fast`] (the default, as for
//! [`Rrf`](crate::Rrf)) emits rrf-core's rational [`crate::model::fast_tanh`] with
//! its coefficients, whose error is known over all f32
//! ([`crate::model::FAST_TANH_MAX_ABS_ERROR`]); [`crate::Tanh::Exact`] emits WGSL's
//! builtin `tanh`, whose accuracy WGSL leaves to the implementation (it
//! inherits it from `sinh`/`cosh`, i.e. from `exp`, and some GPUs use a
//! hardware approximation). Use `Fast` when GPU and CPU must agree closely.
//!
//! ```
//! use rrf_core::model::{InputMask, Leaf, MinMax, Mlp};
//! use rrf_core::rrf_kdtree::Aabb;
//! use rrf_core::wgsl::{WgslModel, WgslOptions};
//! use rrf_core::{Layout, Rrf, SceneRrf};
//!
//! let layout = Layout::new(3)?;
//! let mask = InputMask::new(layout.dim(), vec![0, 1, 2, 6, 7, 8])?;
//! let input = MinMax::from_ranges(&[-1.0; 6], &[1.0; 6])?;
//! let output = MinMax::from_ranges(&[0.0; 3], &[0.5; 3])?;
//! let params = vec![0.1; Mlp::parameter_count(6, &[20, 10], 3)];
//! let leaf = Leaf::new(mask, input, output, Mlp::from_parameters(6, &[20, 10], 3, &params)?)?;
//! let model = SceneRrf::single(Rrf::single(layout, Aabb::new(vec![-1.0; 15], vec![1.0; 15])?, leaf)?);
//!
//! let gpu = WgslModel::new(&model, &WgslOptions { group: 1, ..WgslOptions::default() })?;
//! assert!(gpu.source().contains("fn rrf_eval("));
//! assert!(gpu.source().contains("@group(1) @binding(0) var<storage, read> rrf_model"));
//! let bytes = gpu.to_bytes(); // upload as a STORAGE buffer
//! assert_eq!(bytes.len() % 16, 0);
//! assert_eq!(&bytes[..4], b"RRFG");
//! # Ok::<(), rrf_core::CoreError>(())
//! ```

mod buffer;
mod options;
mod source;

use crate::{CoreError, PointLight, Result, SceneRrf};

pub use buffer::{BUFFER_MAGIC, BUFFER_VERSION};
pub use options::WgslOptions;

/// Bytes per light in the `rrf_lights` buffer: `position: vec4<f32>`,
/// `intensity: vec4<f32>` (the `w` components are padding).
pub const LIGHT_BYTES: usize = 32;

/// A scene model ready for a GPU: the WGSL source that evaluates it and the
/// storage buffer that source reads (see the module documentation).
#[derive(Debug, Clone, PartialEq)]
pub struct WgslModel {
    source: String,
    words: Vec<u32>,
    options: WgslOptions,
    n_p: usize,
    max_width: usize,
    leaves: usize,
}

impl WgslModel {
    /// Generates the source and packs the buffer.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] when the model and light bindings are
    /// the same; [`CoreError::InvalidModel`] for a model of more than 4 GiB.
    pub fn new(model: &SceneRrf, options: &WgslOptions) -> Result<Self> {
        if options.lights_binding == Some(options.model_binding) {
            return Err(CoreError::InvalidParameter {
                parameter: "lights_binding",
                value: options.model_binding.to_string(),
                reason: "the light buffer needs a binding of its own, not the model buffer's",
            });
        }
        let packed = buffer::pack(model)?;
        let n_p = model.layout().n_p();
        let anchors: Vec<_> = model.objects().filter_map(|(id, r)| r.view_anchor().map(|c| (id, c))).collect();
        let source = source::generate(&packed, n_p, &anchors, options);
        Ok(Self {
            source,
            options: *options,
            n_p,
            max_width: packed.max_width,
            leaves: packed.leaves,
            words: packed.words,
        })
    }

    /// The WGSL module: constants, bindings and functions, no entry point.
    #[must_use]
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The storage buffer as words.
    #[must_use]
    pub fn words(&self) -> &[u32] {
        &self.words
    }

    /// The storage buffer as little-endian bytes, what a GPU buffer holds.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        self.words.iter().flat_map(|w| w.to_le_bytes()).collect()
    }

    /// Length of the buffer in bytes (a multiple of 16).
    #[must_use]
    pub fn byte_len(&self) -> usize {
        4 * self.words.len()
    }

    /// The options the source was generated with.
    #[must_use]
    pub fn options(&self) -> &WgslOptions {
        &self.options
    }

    /// Number of material parameters the model reads.
    #[must_use]
    pub fn n_p(&self) -> usize {
        self.n_p
    }

    /// Length of the `a` argument of `rrf_eval`, `max(n_p, 1)`.
    #[must_use]
    pub fn param_slots(&self) -> usize {
        self.n_p.max(1)
    }

    /// The widest layer of any leaf, inputs included: the shader's
    /// per-invocation activations are two arrays of this many f32.
    #[must_use]
    pub fn max_width(&self) -> usize {
        self.max_width
    }

    /// Number of leaf networks.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.leaves
    }
}

/// The `rrf_lights` buffer for `lights`: [`LIGHT_BYTES`] per light,
/// position then intensity, each padded to a `vec4<f32>` with 0.
#[must_use]
pub fn lights_to_bytes(lights: &[PointLight]) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(LIGHT_BYTES * lights.len());
    for light in lights {
        for x in light.position.extend(0.0).to_array().into_iter().chain(light.intensity.extend(0.0).to_array()) {
            bytes.extend_from_slice(&x.to_le_bytes());
        }
    }
    bytes
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Layout;
    use glam::Vec3;

    #[test]
    fn options_are_checked_and_lights_are_packed() {
        let scene = SceneRrf::new(Layout::new(1).unwrap(), []).unwrap();
        let clash = WgslOptions { model_binding: 3, lights_binding: Some(3), ..WgslOptions::default() };
        assert!(matches!(
            WgslModel::new(&scene, &clash),
            Err(CoreError::InvalidParameter { parameter: "lights_binding", .. })
        ));
        let no_lights =
            WgslModel::new(&scene, &WgslOptions { lights_binding: None, ..WgslOptions::default() }).unwrap();
        assert!(!no_lights.source().contains("rrf_lights"));
        assert_eq!((no_lights.n_p(), no_lights.param_slots(), no_lights.byte_len()), (1, 1, 32));
        let bytes = lights_to_bytes(&[PointLight { position: Vec3::new(1.0, 2.0, 3.0), intensity: Vec3::splat(0.5) }]);
        let floats: Vec<f32> = bytes.chunks(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect();
        assert_eq!(floats, [1.0, 2.0, 3.0, 0.0, 0.5, 0.5, 0.5, 0.0]);
    }
}

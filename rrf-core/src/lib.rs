//! The radiance regression function a renderer embeds.
//!
//! A radiance regression function (RRF; Ren, Wang, Gong, Lin, Tong, Guo,
//! "Global Illumination with Radiance Regression Functions", ACM TOG 32(4),
//! 2013) is a small neural network, trained once per scene, that maps a
//! visible surface point's attributes to its **indirect** illumination:
//! `Φ(x_p, v, l, n, a) → RGB`. A renderer computes direct light itself and
//! adds [`Rrf::eval`] for the indirect part.
//!
//! What a renderer uses is at the root: [`SceneRrf`] (the model file:
//! [`SceneRrf::load`]), [`Rrf`] (one object's kd-tree of leaf networks:
//! [`Rrf::eval`], [`Rrf::eval_lights`], [`Rrf::eval_batch`],
//! [`Rrf::eval_lights_batch`]), [`PointLight`], the raw input
//! [`Layout`] (`[x_p, v, l, n, a(n_p)]`, [`Layout::assemble`]), how a model
//! evaluates ([`EvalOptions`]: [`Tanh`], [`Arithmetic`], [`Isa`]; with every
//! option [`Rrf::eval`] and [`Rrf::eval_batch`] agree bit for bit) and
//! [`CoreError`]. The rest is in a few modules:
//! - [`model`]: the parts a model is built from (leaf, network,
//!   normalisation, input mask, material parameter descriptions, per-leaf
//!   training statistics), for training and inspection;
//! - [`data`]: training samples ([`data::Dataset`], with the CSV sample
//!   file and its binary form) and the relative L2 error metric;
//! - [`mod@format`]: the model and sample files' byte layout and atomic
//!   writes;
//! - `wgsl` (feature `wgsl`): the model as WGSL source and a storage buffer.
//!
//! ```
//! use rrf_core::glam::Vec3;
//! use rrf_core::model::{InputMask, Leaf, MinMax, Mlp};
//! use rrf_core::rrf_kdtree::Aabb;
//! use rrf_core::{Layout, Rrf, SceneRrf};
//!
//! // A Lambertian scene: the material parameters are the albedo, n_p = 3.
//! let layout = Layout::new(3)?;
//! // A one-leaf model whose network reads x_p and l (training decides this;
//! // here the parameters are made up).
//! let mask = InputMask::new(layout.dim(), vec![0, 1, 2, 6, 7, 8])?;
//! let input = MinMax::from_ranges(&[-1.0; 6], &[1.0; 6])?;
//! let output = MinMax::from_ranges(&[0.0; 3], &[0.5; 3])?;
//! let params: Vec<f32> = (0..Mlp::parameter_count(6, &[20, 10], 3))
//!     .map(|i| (i as f32 * 0.37).sin() * 0.5)
//!     .collect();
//! let mlp = Mlp::from_parameters(6, &[20, 10], 3, &params)?;
//! let leaf = Leaf::new(mask, input, output, mlp)?;
//! let bounds = Aabb::new(vec![-1.0; 15], vec![1.0; 15])?;
//! let model = SceneRrf::single(Rrf::single(layout, bounds, leaf)?);
//!
//! // What a renderer does: load the model file, evaluate per pixel.
//! let model = SceneRrf::from_bytes(&model.to_bytes()?, "in memory")?;
//! let rrf = model.get(0).expect("object 0 has a model");
//! let indirect = rrf.eval(
//!     Vec3::new(0.1, -1.0, 0.3), // x_p: a point on the floor
//!     Vec3::new(0.0, 0.6, 0.8),  // v: toward the camera
//!     Vec3::new(0.0, 0.9, 0.0),  // l: the light
//!     Vec3::Y,                   // n
//!     &[0.7, 0.7, 0.7],          // a: albedo
//! );
//! assert!(indirect.is_finite());
//! # Ok::<(), rrf_core::CoreError>(())
//! ```
//!
//! # Guarantees
//! - [`Rrf::eval`] never panics, never allocates, and returns finite values
//!   for any input (inputs are clamped to each leaf's training range; NaN
//!   reads as the low end of the range). [`Rrf::eval_batch`] gives the same
//!   bits per sample.
//! - Model and binary sample files have an explicit byte layout
//!   ([`mod@format`], specified in `docs/model-format.md`): tagged sections that
//!   a later version can extend, a CRC-32 over the whole file. Loading
//!   checks magic bytes, version, lengths and the checksum before decoding,
//!   and validates every structure it decodes through the same constructors
//!   that build models; a damaged file is an error naming the section, field
//!   and byte offset, never a panic. Format-1 files still load. Saving is
//!   atomic.
//!
//! # Cargo features
//! - `rayon`: `Rrf::eval_batch_par`, batch evaluation on a rayon pool.
//! - `wgsl`: the `wgsl` module (`wgsl::WgslModel`), the model as a WGSL
//!   function and a storage-buffer byte array for GPU evaluation (text and
//!   bytes only, no dependency).
//!
//! Dependencies are `glam`, `serde` and `bincode` (only to read format-1
//! files), `thiserror` and `rrf-kdtree`, nothing else: no RNG, linear
//! algebra or thread pool.

mod arith;
mod atomic;
mod batch;
mod crc32;
mod csv;
mod dataset;
mod error;
pub mod format;
mod isa;
mod kernel;
mod layout;
mod leaf;
mod meta;
mod metric;
mod minmax;
mod mlp;
mod model_file;
mod options;
mod rrf;
mod scene;
mod simd;
mod stats;
mod tanh;
#[cfg(feature = "wgsl")]
pub mod wgsl;

pub use glam;
pub use rrf_kdtree;

pub use arith::Arithmetic;
pub use error::{CoreError, Result};
pub use isa::Isa;
pub use layout::{Attribute, GEOMETRY_ATTRIBUTES, Layout, MAX_PARAMS, MAX_WIDTH};
pub use options::EvalOptions;
pub use rrf::{PointLight, Rrf, anchored_view};
pub use scene::SceneRrf;
pub use tanh::Tanh;

/// The parts a model is made of, for code that builds, trains or inspects
/// models (a renderer only loads them): the leaf ([`model::Leaf`]: input
/// mask, normalisations, network), the network ([`model::Mlp`] of
/// [`model::Dense`] layers) and its activation ([`model::fast_tanh`]), the
/// normalisation ([`model::MinMax`], MATLAB `mapminmax`), the input mask
/// ([`model::InputMask`]), the material parameters' descriptions
/// ([`model::MaterialParam`]), what training measured at each leaf
/// ([`model::LeafStats`]), and the bounds that make every evaluation
/// finite. The kd-tree they sit in is [`rrf_kdtree::KdTree`].
pub mod model {
    pub use crate::layout::InputMask;
    pub use crate::leaf::{Leaf, OUTPUT_LIMIT, OutputEncoding};
    pub use crate::meta::{MAX_MEANING_BYTES, MAX_NAME_BYTES, MaterialParam};
    pub use crate::minmax::{MAX_GAIN, MIN_RELATIVE_RANGE, MinMax, YMAX, YMIN, column_range};
    pub use crate::mlp::{ACTIVATION_LIMIT, Dense, Mlp};
    pub use crate::stats::{LeafStats, MAX_STOP_BYTES};
    pub use crate::tanh::{FAST_TANH_MAX_ABS_ERROR, FAST_TANH_MAX_ULPS, fast_tanh};
}

/// Training samples and how well a model fits them: [`data::Sample`],
/// [`data::Dataset`] (structure of arrays, with the CSV sample file of
/// DESIGN §4 and its binary form), and the relative L2 error metric
/// ([`data::relative_l2`], [`data::ErrorReport`]).
pub mod data {
    pub use crate::csv::MAX_LINE_BYTES;
    pub use crate::dataset::{Dataset, Sample, TARGET_NAMES, VARIANCE_NAMES};
    pub use crate::error::CsvProblem;
    pub use crate::metric::{ErrorReport, RelativeL2, relative_l2, relative_l2_by_object};
}

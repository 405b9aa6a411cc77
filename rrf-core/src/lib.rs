//! The radiance regression function a renderer embeds.
//!
//! A radiance regression function (RRF; Ren, Wang, Gong, Lin, Tong, Guo,
//! "Global Illumination with Radiance Regression Functions", ACM TOG 32(4),
//! 2013) is a small neural network, trained once per scene, that maps a
//! visible surface point's attributes to its **indirect** illumination:
//! `Φ(x_p, v, l, n, a) → RGB`. A renderer computes direct light itself and
//! adds [`Rrf::eval`] for the indirect part.
//!
//! This crate holds the runtime model and the project's shared vocabulary:
//! - [`Layout`]: the raw input vector `[x_p, v, l, n, a(n_p)]`, and
//!   [`InputMask`], the columns a leaf network reads;
//! - [`MinMax`]: MATLAB `mapminmax` normalisation;
//! - [`Mlp`]: the f32 network (tanh hidden layers, linear output);
//! - [`Leaf`], [`Rrf`] (a kd-tree of leaves for one object) and [`SceneRrf`]
//!   (one RRF per object id), with the model file ([`SceneRrf::save`],
//!   [`SceneRrf::load`]);
//! - [`Sample`] and [`Dataset`] with the CSV sample file
//!   ([`Dataset::read_csv`]) and its binary form;
//! - the relative L2 error metric ([`relative_l2`], [`ErrorReport`]);
//! - the evaluation settings of a model: [`Tanh`] (the fast rational
//!   [`fast_tanh`] or the exact one) and [`Arithmetic`] (fused or separate
//!   multiply-adds), with which [`Rrf::eval`] and [`Rrf::eval_batch`] agree
//!   bit for bit on every instruction set.
//!
//! ```
//! use rrf_core::{Aabb, InputMask, Layout, Leaf, MinMax, Mlp, Rrf, SceneRrf};
//! use rrf_core::glam::Vec3;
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
//! - `wgsl`: `WgslModel`, the model as a WGSL function and a storage-buffer
//!   byte array for GPU evaluation (text and bytes only, no dependency).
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
mod kernel;
mod layout;
mod leaf;
mod meta;
mod metric;
pub mod minmax;
pub mod mlp;
mod model_file;
mod rrf;
mod scene;
mod simd;
mod tanh;
#[cfg(feature = "wgsl")]
mod wgsl;

pub use glam;
pub use rrf_kdtree;
pub use rrf_kdtree::{Aabb, KdTree, Partition};

pub use arith::Arithmetic;
pub use atomic::{write_atomically, write_atomically_via};
pub use csv::MAX_LINE_BYTES;
pub use dataset::{Dataset, Sample, TARGET_NAMES, VARIANCE_NAMES};
pub use error::{CoreError, CsvProblem, FormatProblem, Result};
pub use kernel::Isa;
pub use layout::{Attribute, GEOMETRY_ATTRIBUTES, InputMask, Layout, MAX_PARAMS, MAX_WIDTH};
pub use leaf::{Leaf, OUTPUT_LIMIT};
pub use meta::{MAX_MEANING_BYTES, MAX_NAME_BYTES, MaterialParam};
pub use metric::{ErrorReport, RelativeL2, relative_l2, relative_l2_by_object};
pub use minmax::MinMax;
pub use mlp::{Dense, Mlp};
pub use model_file::{MAX_MODEL_BYTES, MAX_SAMPLE_BYTES};
pub use rrf::{PointLight, Rrf};
pub use scene::SceneRrf;
pub use tanh::{FAST_TANH_MAX_ABS_ERROR, FAST_TANH_MAX_ULPS, Tanh, fast_tanh, fast_tanh_with};
#[cfg(feature = "wgsl")]
pub use wgsl::{BUFFER_MAGIC, BUFFER_VERSION, LIGHT_BYTES, WgslModel, WgslOptions, lights_to_bytes};

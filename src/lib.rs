//! `rrf`: real-time global illumination with radiance regression functions.
//!
//! This is the facade of the crate family (DESIGN §2). It re-exports the
//! crates that exist so far:
//! - [`rrf_core`]: the runtime model a renderer embeds — `Rrf::eval(x_p, v,
//!   l, n, a)` — with the model file, the sample file and the error metric;
//! - [`rrf_kdtree`]: the kd-tree partition the model is built on.
//!
//! Sampling designs, the Levenberg-Marquardt trainer, the path tracer and the
//! pipeline that wires extraction → training → partition → model file join
//! it as their issues land.
//!
//! ```
//! use rrf::{Dataset, Layout, Sample};
//! use rrf::glam::Vec3;
//!
//! let mut samples = Dataset::new(Layout::new(3)?, false);
//! samples.push(&Sample {
//!     object: 0,
//!     x_p: Vec3::new(0.0, -1.0, 0.0),
//!     v: Vec3::Y,
//!     l: Vec3::new(0.0, 0.9, 0.0),
//!     n: Vec3::Y,
//!     a: vec![0.7, 0.7, 0.7],
//!     rgb: Vec3::splat(0.05),
//! })?;
//! let mut csv = Vec::new();
//! samples.write_csv_to(&mut csv).expect("writing to memory");
//! let back = Dataset::from_csv_reader(&csv[..], "memory", None)?;
//! assert_eq!(back, samples);
//! # Ok::<(), rrf::CoreError>(())
//! ```

pub use rrf_core;
pub use rrf_kdtree;
pub use rrf_scene;

pub use rrf_core::{
    Aabb, CoreError, CsvProblem, Dataset, ErrorReport, FormatProblem, InputMask, KdTree, Layout, Leaf, MinMax, Mlp,
    Partition, PointLight, RelativeL2, Rrf, Sample, SceneRrf, glam, relative_l2, relative_l2_by_object,
};

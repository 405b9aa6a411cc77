//! `rrf`: real-time global illumination with radiance regression functions.
//!
//! This is the facade of the crate family (DESIGN §2). It re-exports:
//! - [`rrf_core`]: the runtime model a renderer embeds — `Rrf::eval(x_p, v,
//!   l, n, a)` — with the model file, the sample file and the error metric;
//! - [`rrf_kdtree`]: the kd-tree partition the model is built on, and its
//!   stop-rule build;
//! - [`rrf_train`]: the Levenberg-Marquardt solver and the leaf trainer;
//! - [`rrf_sampling`]: Latin hypercube designs and sphere samplers;
//! - [`rrf_scene`]: scenes, BRDFs, the path tracer, reference renders and
//!   training-sample extraction (the `rrf render` and `rrf extract` tool);
//!
//! and wires them together: [`train_scene`] turns a sample file into a
//! partitioned model (one kd-tree of leaf networks per object) and a
//! [`TrainReport`] of every leaf; [`render_rrf`] renders a view of a scene
//! as a renderer would use the model: a G-buffer, the direct term from the
//! lights, and the RRF's indirect term.
//!
//! ```no_run
//! use rrf::{Dataset, TrainConfig, train_scene};
//!
//! let samples = Dataset::read_csv("samples.csv")?; // from `rrf extract` or any renderer
//! let (model, report) = train_scene(&samples, &TrainConfig::default())?;
//! println!("{}", report.summary());
//! report.write_csv("leaves.csv")?;
//! model.save("scene.rrf")?; // what a renderer loads with SceneRrf::load
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The same in a form that runs (a small network on synthetic samples):
//!
//! ```
//! use rrf::glam::Vec3;
//! use rrf::{Dataset, Layout, Sample, TrainConfig, train_scene};
//!
//! let mut samples = Dataset::new(Layout::new(3)?, false);
//! for i in 0..400 {
//!     let x = i as f32 / 200.0 - 1.0;
//!     samples.push(&Sample {
//!         object: 0,
//!         x_p: Vec3::new(x, -1.0, 0.5 * x),
//!         v: Vec3::Y,
//!         l: Vec3::new(0.0, 0.9, 0.0),
//!         n: Vec3::Y,
//!         a: vec![0.7, 0.7, 0.7],
//!         rgb: Vec3::splat(0.05 + 0.02 * x * x),
//!         var: None,
//!     })?;
//! }
//! let mut csv = Vec::new();
//! samples.write_csv_to(&mut csv)?; // the sample-file format
//! let samples = Dataset::from_csv_reader(&csv[..], "memory", None)?;
//! let config = TrainConfig { hidden: vec![4], min_samples: Some(100), ..TrainConfig::default() };
//! let (model, report) = train_scene(&samples, &config)?;
//! assert_eq!(report.converged_leaves(), report.leaf_count());
//! let rgb = model.eval(0, Vec3::new(0.5, -1.0, 0.25), Vec3::Y, Vec3::new(0.0, 0.9, 0.0), Vec3::Y, &[0.7; 3]);
//! assert!((rgb.unwrap().x - 0.055).abs() < 0.005);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Cargo features
//! - `gpu` (default): [`gpu`], the RRF evaluated on the GPU through wgpu 30
//!   (Vulkan, Metal, DX12) from the WGSL that `rrf-core`'s `wgsl` feature
//!   generates, and `rrf render --gpu`; `default-features = false` drops
//!   wgpu.
//!
//! It also enables the `rayon` features of `rrf-core` and `rrf-kdtree`
//! (parallel batch evaluation and tree builds).

pub mod demo;
#[cfg(feature = "gpu")]
pub mod gpu;
mod render;
mod train;

pub use render::{GBuffer, RrfFrame, RrfMode, RrfTiming, render_rrf, shade};
pub use rrf_core;
pub use rrf_kdtree;
pub use rrf_sampling;
pub use rrf_scene;
pub use rrf_train;
pub use train::{LeafRow, PipelineError, TrainConfig, TrainReport, train_scene};

pub use rrf_core::{
    Aabb, CoreError, CsvProblem, Dataset, ErrorReport, FormatProblem, InputMask, KdTree, Layout, Leaf, MinMax, Mlp,
    Partition, PointLight, RelativeL2, Rrf, Sample, SceneRrf, glam, relative_l2, relative_l2_by_object,
};

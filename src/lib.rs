//! `rrf`: real-time global illumination with radiance regression functions.
//!
//! This is the facade of the crate family (DESIGN §2). It re-exports:
//! - [`rrf_core`]: the runtime model a renderer embeds — `Rrf::eval(x_p, v,
//!   l, n, a)` — with the model file, the sample file and the error metric;
//! - [`rrf_kdtree`]: the kd-tree partition the model is built on, and its
//!   stop-rule build;
//! - [`rrf_train`]: the Levenberg-Marquardt solver, the leaf trainer and
//!   partitioned training of a whole scene ([`train_scene`]);
//! - [`rrf_sampling`]: Latin hypercube designs and sphere samplers;
//! - [`rrf_scene`]: scenes, BRDFs, the path tracer, reference renders, the
//!   G-buffer and training-sample extraction;
//! - [`gpu`] (feature `gpu`): the `rrf-gpu` crate, the RRF evaluated with
//!   wgpu;
//!
//! and renders a view as a renderer uses the model ([`render_rrf`]): a
//! G-buffer, the direct term from the lights, and the RRF's indirect term
//! on the CPU or on the GPU ([`IndirectTerm`]).
//!
//! ```no_run
//! use rrf::{Dataset, TrainConfig, train_scene};
//!
//! let samples = Dataset::read_csv("samples.csv")?; // from `rrf extract` or any renderer
//! let (model, report) = train_scene(&samples, &TrainConfig::default(), &|_| {})?;
//! println!("{}", report.summary());
//! report.write_csv("leaves.csv")?;
//! model.save("scene.rrf")?; // what a renderer loads with SceneRrf::load
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! The same in a form that runs (a small network on synthetic samples),
//! and an RRF render of the Cornell box with the model trained on it:
//!
//! ```
//! use rrf::glam::Vec3;
//! use rrf::rrf_scene::{ExtractSettings, SceneFile, SphereMethod, extract_scene};
//! use rrf::{Dataset, Layout, RrfMode, Sample, TrainConfig, render_rrf, train_scene};
//!
//! let mut samples = Dataset::new(Layout::new(3)?, false);
//! for i in 0..400 {
//!     let x = i as f32 / 200.0 - 1.0;
//!     let (v, l, n, a) = (Vec3::Y, Vec3::new(0.0, 0.9, 0.0), Vec3::Y, vec![0.7; 3]);
//!     let rgb = Vec3::splat(0.05 + 0.02 * x * x);
//!     samples.push(&Sample { object: 0, x_p: Vec3::new(x, -1.0, 0.5 * x), v, l, n, a, rgb, var: None })?;
//! }
//! let mut csv = Vec::new();
//! samples.write_csv_to(&mut csv)?; // the sample-file format
//! let samples = Dataset::from_csv_reader(&csv[..], "memory", None)?;
//! let mut config = TrainConfig::default();
//! config.leaf = config.leaf.with_hidden(&[4]);
//! config.build.min_samples = Some(100);
//! let (model, report) = train_scene(&samples, &config, &|_| {})?;
//! assert_eq!(report.converged_leaves(), report.leaf_count());
//! let rgb = model.eval(0, Vec3::new(0.5, -1.0, 0.25), Vec3::Y, Vec3::new(0.0, 0.9, 0.0), Vec3::Y, &[0.7; 3]);
//! assert!((rgb.unwrap().x - 0.055).abs() < 0.005);
//!
//! let file = SceneFile::load(concat!(env!("CARGO_MANIFEST_DIR"), "/scenes/cornell/scene.json"))?;
//! let settings = ExtractSettings { dirs: 8, spp: 2, ..ExtractSettings::default() };
//! let (samples, _) = extract_scene(&file, 256, SphereMethod::Marsaglia, &settings, &|_| {})?;
//! config.build.max_depth = 0;
//! config.leaf = config.leaf.with_hidden(&[2]); // every object has more samples than weights
//! let (model, _) = train_scene(&samples, &config, &|_| {})?;
//! let camera = file.camera.with_size(16, 16)?;
//! let frame = render_rrf(&file.scene, &camera, &model, file.scene.lights(), RrfMode::Full)?;
//! assert_eq!(frame.missing, 0);
//! assert!(frame.image.pixels().iter().all(|p| p.is_finite()));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Cargo features
//! - `gpu` (off by default): [`gpu`], the `rrf-gpu` crate (wgpu 30:
//!   Vulkan, Metal, DX12), and [`IndirectTerm`] for its `GpuRrf`, so that
//!   [`render_rrf`] evaluates the indirect term on the GPU. Without it no
//!   wgpu is compiled.
//!
//! The facade enables the `rayon` features of `rrf-core` and `rrf-kdtree`
//! (parallel batch evaluation and tree builds).

mod render;

#[cfg(feature = "gpu")]
pub use render::gpu_pixels;
pub use render::{IndirectTerm, RenderError, RrfFrame, RrfMode, RrfTiming, render_rrf, shade};
pub use rrf_core;
#[cfg(feature = "gpu")]
pub use rrf_gpu as gpu;
pub use rrf_kdtree;
pub use rrf_sampling;
pub use rrf_scene;
pub use rrf_train;

pub use rrf_core::{
    CoreError, Layout, PointLight, Rrf, SceneRrf,
    data::{CsvProblem, Dataset, ErrorReport, RelativeL2, Sample, relative_l2, relative_l2_by_object},
    format::FormatProblem,
    glam,
    model::{InputMask, Leaf, MinMax, Mlp},
    rrf_kdtree::{Aabb, KdTree, Partition},
};
pub use rrf_scene::GBuffer;
pub use rrf_train::{LeafRow, TrainConfig, TrainError, TrainReport, ViewInput, train_scene};

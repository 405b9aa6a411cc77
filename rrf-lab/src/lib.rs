//! The main job's harness: the whole RRF method on one scene, from
//! extraction to the error-against-time report (what `cargo run --release
//! --example cornell_box` runs). Unpublished: it serves the example, the
//! integration test and the measurements in `docs/experiments.md`.
//!
//! 1. Extract training samples with the path tracer
//!    ([`rrf::rrf_scene::extract_scene`]): camera and light positions from
//!    a Latin hypercube over the scene's regions, uniform directions around
//!    each camera, the indirect radiance of a unit light at each visible
//!    point, estimated by the path tracer with light connections.
//! 2. Train a partitioned RRF ([`rrf::train_scene`]) and save the model.
//! 3. For held-out lights (not in the training design) seen by the scene's
//!    own camera (outside the training camera region), render direct + RRF
//!    indirect ([`rrf::render_rrf`]) and converged path-traced references
//!    whose paths start at the pixel centres (where the RRF render evaluates
//!    the model), and compare; also two lights at once, by linearity, and
//!    the RRF against box-filtered (anti-aliased) references.
//! 4. Measure the path tracer's error against its render time as the sample
//!    count doubles, against the RRF's (time, error) point, and the
//!    equal-error speed-up.
//!
//! Everything is written under the output directory: images (PNG for
//! people, EXR for tools), the model, the per-leaf CSV, SVG plots and
//! `report.md`. The library does not print; progress goes through
//! [`Progress`].
//!
//! ```no_run
//! use rrf_lab::{DemoConfig, Quiet, run};
//!
//! let config = DemoConfig::tiny("scenes/cornell/scene.json");
//! let report = run(&config, "out/tiny".as_ref(), &Quiet)?;
//! println!("{}", report.train.summary());
//! # Ok::<(), rrf_lab::LabError>(())
//! ```
//!
//! Modules by concern: [`DemoConfig`] and its presets; [`run`]; the
//! numbers and `report.md` ([`DemoReport`]); the plots (false-colour error
//! images, error against time, training traces).

mod config;
mod error;
mod plot;
mod progress;
mod refine;
mod report;
mod run;
pub mod stored;

pub use config::{DemoConfig, ObjectMinimum, Refine};
pub use error::LabError;
pub use progress::{Progress, Quiet};
pub use refine::{RefineTarget, pilot_config, refine_samples, refine_targets};
pub use report::{
    CurvePoint, DemoReport, HeldOut, OBJECT_SHARE, ObjectShare, RefineReport, TopUpReport, time_to_error,
};
pub use run::{held_out_configurations, measured_pixels, render_reference, run};

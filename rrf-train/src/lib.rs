//! Levenberg-Marquardt training of radiance regression functions.
//!
//! - [`LevenbergMarquardt`]: a dense LM solver in f64 for any least-squares
//!   problem, given as residuals and Jacobian ([`LeastSquaresProblem`]) or
//!   in streaming form, accumulating `JᵀJ` and `Jᵀe` block by block
//!   ([`NormalEquationsProblem`], [`accumulate_blocks`]). It returns the
//!   parameters and a [`Report`]: the [`Termination`] (with
//!   [`Termination::was_successful`]), counts, final cost and the
//!   error-against-time trace. Numerical trouble is data, never an `Err`.
//! - [`mlp`]: the RRF network in f64 with back-propagated Jacobians
//!   ([`mlp::Network`]), its streaming least-squares problem
//!   ([`mlp::MlpProblem`]) and the leaf trainer ([`mlp::MlpTrainer`]) that
//!   turns an [`rrf_core::data::Dataset`] into an [`rrf_core::model::Leaf`].
//! - [`train_scene`]: partitioned training of a whole scene, one kd-tree of
//!   leaf networks per object ([`rrf_kdtree::build`] with the leaf trainer
//!   as its fitter), configured by a [`TrainConfig`] that composes the
//!   kd-tree's [`rrf_kdtree::BuildConfig`] and the [`mlp::MlpTrainer`], and
//!   reported leaf by leaf in a [`TrainReport`].
//! - [`numerical_jacobian`]: central differences, to check a Jacobian.
//! - [`nist`] and [`mgh`]: the NIST StRD nonlinear regression problems and
//!   the Moré–Garbow–Hillstrom problems 1–35, with analytic Jacobians.
//!
//! ```
//! use rand::SeedableRng;
//! use rrf_core::{Layout, glam::Vec3, data::{Dataset, Sample}};
//! use rrf_train::{LevenbergMarquardt, mlp::MlpTrainer, nist::NistProblem};
//!
//! // A NIST problem that plain LM fails from its first start.
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist/MGH09.dat");
//! let mut problem = NistProblem::read(path)?;
//! let outcome = problem.fit(&LevenbergMarquardt::new(), 1)?;
//! assert!(outcome.report.was_successful());
//! assert!(outcome.lre_params > 8.0); // correct significant digits
//!
//! // A leaf network for a dataset (here: radiance varying with x_p only).
//! let mut data = Dataset::new(Layout::new(0)?, false);
//! for i in 0..300 {
//!     let x = i as f32 / 150.0 - 1.0;
//!     let x_p = Vec3::new(x, 0.5 * x * x, 0.0);
//!     let rgb = Vec3::splat(0.3 + 0.2 * (2.0 * x).sin());
//!     data.push(&Sample { object: 0, x_p, v: Vec3::Z, l: Vec3::Y, n: Vec3::Y, a: vec![], rgb, var: None })?;
//! }
//! let trainer = MlpTrainer::new().with_hidden(&[5]).with_solver(LevenbergMarquardt::new().with_max_iterations(50));
//! let fit = trainer.train(&data, &mut rand::rngs::StdRng::seed_from_u64(7))?;
//! assert!(fit.validation_error.unwrap() < 0.02);
//! let rgb = fit.leaf.eval_raw(rrf_core::EvalOptions::reference(), &[0.5, 0.125, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0])?;
//! assert!((rgb.x - (0.3 + 0.2 * 1f32.sin())).abs() < 0.02);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Cargo features
//! - `rayon` (default): [`accumulate_blocks`] and [`sum_blocks`] (and so
//!   [`mlp::MlpProblem`]) run groups of blocks in parallel, and
//!   [`train_scene`] fits sibling kd-tree nodes in parallel. Results are
//!   bit-identical without it and for any number of threads: the blocks are
//!   split into a fixed partition summed in a fixed order.

pub mod accumulate;
mod error;
mod lm;
pub mod mgh;
pub mod mlp;
pub mod nist;
mod numdiff;
mod problem;
mod scene;

pub use accumulate::{accumulate_blocks, sum_blocks};
pub use error::{Result, TrainError};
pub use lm::{
    Convergence, Damping, GeodesicAcceleration, LevenbergMarquardt, RegionMethod, Report, Schedule, Termination,
    TraceEntry, TrustRegion,
};
pub use nalgebra;
pub use numdiff::{max_relative_difference, numerical_jacobian};
pub use problem::{LeastSquaresProblem, NormalEquations, NormalEquationsProblem, PANEL};
pub use rrf_kdtree;
pub use scene::{DEFAULT_MAX_ITERATIONS, LeafRow, TrainConfig, TrainReport, ViewInput, common_eye, train_scene};

//! Levenberg-Marquardt training of radiance regression functions.
//!
//! - [`LevenbergMarquardt`]: a dense LM solver in f64 for any least-squares
//!   problem, given as residuals and Jacobian ([`LeastSquaresProblem`]) or
//!   in streaming form, accumulating `JᵀJ` and `Jᵀe` block by block
//!   ([`NormalEquationsProblem`], [`accumulate_blocks`]). It returns the
//!   parameters and a [`Report`]: termination reason, counts, final cost
//!   and the error-against-time trace.
//! - [`numerical_jacobian`]: central differences, to check a Jacobian.
//! - [`nist`]: the NIST StRD nonlinear regression problems (parser, the 27
//!   models with analytic Jacobians, LRE grading).
//!
//! ```
//! use rrf_train::{LevenbergMarquardt, nist::NistProblem};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist/MGH09.dat");
//! let mut problem = NistProblem::read(path)?;
//! let outcome = problem.fit(&LevenbergMarquardt::new(), 1)?;
//! assert!(outcome.report.was_successful());
//! assert!(outcome.lre_params > 8.0); // correct significant digits
//! # Ok::<(), rrf_train::TrainError>(())
//! ```
//!
//! # Cargo features
//! - `rayon` (default): [`accumulate_blocks`] and [`sum_blocks`] run groups
//!   of blocks in parallel. Results are bit-identical without it and for
//!   any number of threads (fixed partition, fixed reduction order).

pub mod accumulate;
mod error;
mod lm;
pub mod mgh;
pub mod mlp;
pub mod nist;
mod numdiff;
mod problem;

pub use accumulate::{accumulate_blocks, sum_blocks};
pub use error::{Result, TrainError};
pub use lm::{
    Convergence, Damping, GeodesicAcceleration, LevenbergMarquardt, Report, Schedule, Termination, TraceEntry,
};
pub use nalgebra;
pub use numdiff::{max_relative_difference, numerical_jacobian};
pub use problem::{LeastSquaresProblem, NormalEquations, NormalEquationsProblem};

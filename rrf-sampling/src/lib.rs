//! Latin hypercube designs, sphere sampling and sample-quality metrics.
//!
//! The training data of a radiance regression function (DESIGN §1) cover
//! camera and light positions with a Latin hypercube and the directions seen
//! from each camera with uniform sphere samples. This crate provides
//!
//! - [`LatinHypercube`]: N points over a box, one per stratum per dimension
//!   (McKay, Beckman, Conover 1979), random or centred in the strata;
//! - [`optimize`]: designs improved by column exchanges that keep the strata:
//!   [`CdOptimizer`](optimize::CdOptimizer) (centred discrepancy, as scipy's
//!   `random-cd`) and [`MaximinOptimizer`](optimize::MaximinOptimizer)
//!   (maximin by enhanced stochastic evolution, as SMT's `ese`);
//! - [`metrics`]: centred and wrap-around L2 discrepancy (squared, as
//!   `scipy.stats.qmc.discrepancy`), minimum distance, φ_p, column
//!   correlation;
//! - [`sphere`]: uniform directions by Marsaglia (1972), Cook (1957) and
//!   Muller (1959) as [`rand::distr::Distribution`]s of [`glam::Vec3`] and
//!   [`glam::DVec3`], and the closed-form equal-area map with its pdf and
//!   inverse.
//!
//! Nothing here creates a random number generator: the caller passes one, so
//! every result is reproducible from a seed. Builders validate their input
//! once and return [`SamplingError`]; sampling itself cannot fail.
//!
//! ```
//! use rand::{SeedableRng, distr::Distribution};
//! use rrf_sampling::{LatinHypercube, optimize::MaximinOptimizer, sphere::Marsaglia};
//!
//! let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(42);
//! // 16 light positions in a box, spread out by maximin optimisation.
//! let mut lights = LatinHypercube::new(16, &[-0.8, -0.8, -0.8], &[0.8, 0.8, 0.8])?.sample(&mut rng);
//! let report = MaximinOptimizer::new().optimize(&mut lights, &mut rng);
//! assert!(lights.is_latin_hypercube() && report.best <= report.initial);
//! // 1000 directions around a spherical camera.
//! let dirs: Vec<glam::Vec3> = Marsaglia.sample_iter(&mut rng).take(1000).collect();
//! assert!(dirs.iter().all(|d| (d.length() - 1.0).abs() < 1e-6));
//! # Ok::<(), rrf_sampling::SamplingError>(())
//! ```
//!
//! # Cargo features
//! None. The crate depends on `rand`, `rand_distr`, `glam` and `thiserror`.
//! The examples `lhs`, `sphere` and `quality` write points for other tools
//! and print the quality table:
//! `cargo run --release -p rrf-sampling --example quality`.

mod design;
mod error;
mod lhs;
pub mod metrics;
pub mod optimize;
pub mod sphere;

pub use design::Design;
pub use error::{Result, SamplingError};
pub use lhs::{LatinHypercube, Placement};

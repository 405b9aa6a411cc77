//! Uniform directions on the unit sphere S².
//!
//! | sampler | uniforms per direction (mean) | method |
//! | --- | --- | --- |
//! | [`Marsaglia`] | 2 · 4/π ≈ 2.55 | a point of the unit disc, mapped to the sphere (Marsaglia 1972) |
//! | [`Cook`] | 4 · 32/π² ≈ 12.97 | a point of the unit 4-ball as a quaternion rotating +z (Cook 1957) |
//! | [`Muller`] | 3 Gaussians | an isotropic Gaussian vector, normalised (Muller 1959) |
//! | [`SphereMap`] | 2 | the closed-form equal-area map `z = 1 − 2u`, `φ = 2πv` |
//!
//! Each is a unit struct implementing [`Distribution`](rand::distr::Distribution)
//! for [`glam::Vec3`] (computed in f32) and [`glam::DVec3`] (in f64). The map
//! is also exposed as the pure functions [`sample_uniform_sphere`],
//! [`uniform_sphere_pdf`] and [`invert_uniform_sphere`], which turn
//! stratified or Latin-hypercube points of the unit square into direction
//! sets:
//!
//! ```
//! use rand::SeedableRng;
//! use rrf_sampling::{LatinHypercube, sphere::sample_uniform_sphere};
//!
//! let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
//! let square = LatinHypercube::unit(64, 2)?.sample(&mut rng);
//! let dirs: Vec<glam::DVec3> = square.unit_rows().map(|u| sample_uniform_sphere([u[0], u[1]])).collect();
//! assert!(dirs.iter().all(|d| (d.length() - 1.0).abs() < 1e-12));
//! # Ok::<(), rrf_sampling::SamplingError>(())
//! ```
//!
//! # Degenerate random number generators
//! No sampler can loop forever, whatever the generator returns. The
//! rejection samplers ([`Marsaglia`], [`Cook`], and [`Muller`]'s rejection of
//! a zero vector) try at most [`MAX_TRIES`] times; then they draw two fresh
//! uniforms and return [`sample_uniform_sphere`] of them. Because that map is
//! itself exactly uniform, the fallback biases nothing; with a working
//! generator it essentially never runs (probability below 10⁻¹⁰ per sample
//! for Cook, 10⁻⁴² for Marsaglia). [`Muller`]'s Gaussians come from
//! `rand_distr::StandardNormal`, whose ziggurat rejection would spin forever
//! on, e.g., an all-zero generator; Muller therefore feeds it through a guard
//! that passes at most [`MAX_WORDS`] words of the caller's generator per
//! sample and then continues with a SplitMix64 stream seeded from those
//! words. A generator that always returns the same word thus gives the same
//! direction every time (a unit vector, never NaN), and returns promptly.

mod cook;
mod guard;
mod map;
mod marsaglia;
mod muller;
mod ziggurat;

pub use cook::Cook;
pub use map::{SphereMap, invert_uniform_sphere, sample_uniform_sphere, sample_uniform_sphere_f32, uniform_sphere_pdf};
pub use marsaglia::Marsaglia;
pub use muller::Muller;

/// A uniform value in `[−1, 1)` from one word, built through the exponent
/// bits (as `rand`'s `UniformFloat` does) because the integer-to-float
/// conversion of `RngExt::random` costs the rejection samplers about a
/// quarter of their time.
pub(crate) trait SignedUnit: Sized {
    fn draw<R: rand::Rng + ?Sized>(rng: &mut R) -> Self;
}

impl SignedUnit for f64 {
    #[inline(always)]
    fn draw<R: rand::Rng + ?Sized>(rng: &mut R) -> f64 {
        // [1, 2) from 52 random mantissa bits, then 2v − 3 exactly.
        f64::from_bits(0x3ff0_0000_0000_0000 | (rng.next_u64() >> 12)) * 2.0 - 3.0
    }
}

impl SignedUnit for f32 {
    #[inline(always)]
    fn draw<R: rand::Rng + ?Sized>(rng: &mut R) -> f32 {
        f32::from_bits(0x3f80_0000 | (rng.next_u32() >> 9)) * 2.0 - 3.0
    }
}

/// Most rejection tries per sample before the fallback to
/// [`sample_uniform_sphere`] (see the module documentation).
pub const MAX_TRIES: u32 = 64;

/// Most words of the caller's generator that [`Muller`]'s f64 path uses per
/// sample before it continues on its own SplitMix64 stream.
pub const MAX_WORDS: u32 = 256;

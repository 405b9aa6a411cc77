//! A uniformity battery for the sphere samplers.
//!
//! Each case draws N = 20 000 directions from a fixed seed and computes six
//! p-values:
//!
//! 1. Rayleigh: `3N‖mean‖² ~ χ²₃` (no preferred direction);
//! 2. Bingham: `(15N/2) Σ_ij (T_ij − δ_ij/3)² ~ χ²₅`, `T` the scatter matrix
//!    (no axial concentration: poles, girdles);
//! 3. Kolmogorov–Smirnov of `(z + 1)/2` against U(0, 1);
//! 4. Kolmogorov–Smirnov of the azimuth `/2π` against U(0, 1);
//! 5. χ² of 200 equal-area cells (10 z-bands × 20 azimuth bins), χ²₁₉₉;
//! 6. the same after a fixed rotation that takes the poles to cell centres:
//!    a defect at a pole is spread over the 20 cells of a polar band in the
//!    original frame, but falls into a few cells once rotated.
//!
//! A case fails when any p-value is below α/6 with α = 10⁻³: by Bonferroni,
//! a correct sampler fails a case with probability at most 10⁻³ over the
//! choice of seed, so the eight cases (four samplers × f32/f64) have a
//! false-failure rate of at most 0.8 %. The seeds are fixed, so the outcome is
//! deterministic in CI. Statistics and distributions come from `statrs`.
//!
//! Two known-bad samplers show that the battery has power at this N: a
//! uniform polar angle (directions crowd at the poles) and a sphere with a
//! 1 % cap missing at the pole (caught by the rotated χ²; the other five
//! tests miss it for most seeds at this N).

use std::f64::consts::PI;

use glam::{DMat3, DQuat, DVec3, Vec3};
use rand::distr::Distribution;
use rand::rngs::Xoshiro256PlusPlus;
use rand::{Rng, RngExt, SeedableRng};
use rrf_sampling::sphere::{Cook, Marsaglia, Muller, SphereMap};
use statrs::distribution::{ChiSquared, ContinuousCDF, Uniform};
use statrs::stats_tests::NaNPolicy;
use statrs::stats_tests::ks_test::{KSOneSampleAlternativeMethod, ks_onesample};

const N: usize = 20_000;
/// Family-wise false-failure rate of one case.
const ALPHA: f64 = 1e-3;
const TESTS: usize = 6;

/// Names of the six p-values, in order.
const NAMES: [&str; TESTS] = ["Rayleigh", "Bingham", "KS z", "KS azimuth", "chi2 cells", "chi2 cells rotated"];

fn chi2_sf(stat: f64, df: f64) -> f64 {
    ChiSquared::new(df).map(|c| c.sf(stat)).unwrap_or(0.0)
}

fn ks_uniform(data: Vec<f64>) -> f64 {
    let u = Uniform::new(0.0, 1.0).expect("valid uniform");
    ks_onesample(data, &u, KSOneSampleAlternativeMethod::TwoSidedAsymptotic, NaNPolicy::Error)
        .map(|(_, p)| p)
        .unwrap_or(0.0)
}

fn azimuth(d: DVec3) -> f64 {
    let v = d.y.atan2(d.x) / (2.0 * PI);
    if v < 0.0 { v + 1.0 } else { v.min(1.0 - f64::EPSILON) }
}

/// χ² p-value of `BANDS` equal-width z-bands × `BINS` azimuth bins, cells
/// of equal area by Archimedes' theorem.
fn cells(dirs: &[DVec3]) -> f64 {
    let mut counts = vec![0u32; BANDS * BINS];
    for d in dirs {
        let band = (((d.z + 1.0) * 0.5 * BANDS as f64) as usize).min(BANDS - 1);
        let bin = ((azimuth(*d) * BINS as f64) as usize).min(BINS - 1);
        counts[band * BINS + bin] += 1;
    }
    let expected = dirs.len() as f64 / (BANDS * BINS) as f64;
    let stat: f64 = counts.iter().map(|&c| (f64::from(c) - expected).powi(2) / expected).sum();
    chi2_sf(stat, (BANDS * BINS - 1) as f64)
}

const BANDS: usize = 10;
const BINS: usize = 20;

/// The fixed rotation of test 6: it takes the poles, where the grid's cells
/// meet and a small defect is spread over all 20 azimuth bins, to the
/// centres of two cells (z = ±0.1, azimuth 9° and 189°), so that a defect
/// at a pole of the original frame falls into few cells of the rotated one.
fn rotation() -> DMat3 {
    let (z, phi) = (0.1f64, 9f64.to_radians());
    let r = (1.0 - z * z).sqrt();
    let target = DVec3::new(r * phi.cos(), r * phi.sin(), z);
    DMat3::from_quat(DQuat::from_rotation_arc(DVec3::Z, target))
}

/// The six p-values of a set of (unit) directions.
fn battery(dirs: &[DVec3]) -> [f64; TESTS] {
    let n = dirs.len() as f64;
    let mean = dirs.iter().copied().sum::<DVec3>() / n;
    let rayleigh = chi2_sf(3.0 * n * mean.length_squared(), 3.0);
    let mut t = DMat3::ZERO;
    for d in dirs {
        t += DMat3::from_cols(*d * d.x, *d * d.y, *d * d.z);
    }
    t = t * (1.0 / n) - DMat3::IDENTITY * (1.0 / 3.0);
    let frob: f64 = t.to_cols_array().iter().map(|x| x * x).sum();
    let bingham = chi2_sf(7.5 * n * frob, 5.0);
    let ks_z = ks_uniform(dirs.iter().map(|d| 0.5 * (d.z + 1.0)).collect());
    let ks_phi = ks_uniform(dirs.iter().map(|d| azimuth(*d)).collect());
    let r = rotation();
    let rotated: Vec<DVec3> = dirs.iter().map(|d| r * *d).collect();
    [rayleigh, bingham, ks_z, ks_phi, cells(dirs), cells(&rotated)]
}

/// The names of the tests that reject at α/6.
fn rejections(p: &[f64; TESTS]) -> Vec<&'static str> {
    NAMES.iter().zip(p).filter(|(_, p)| **p < ALPHA / TESTS as f64).map(|(n, _)| *n).collect()
}

fn draw_f64<D: Distribution<DVec3>>(d: &D, seed: u64) -> Vec<DVec3> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..N).map(|_| d.sample(&mut rng)).collect()
}

fn draw_f32<D: Distribution<Vec3>>(d: &D, seed: u64) -> Vec<Vec3> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..N).map(|_| d.sample(&mut rng)).collect()
}

/// Runs the battery on both precisions of a sampler and checks unit norms.
fn passes<D: Distribution<DVec3> + Distribution<Vec3>>(name: &str, d: D, seed: u64) {
    let a = draw_f64(&d, seed);
    let worst = a.iter().map(|v| (v.length() - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst <= 4.0 * f64::EPSILON, "{name} f64: | |v| - 1 | up to {worst:e}");
    let p = battery(&a);
    assert!(rejections(&p).is_empty(), "{name} f64 rejected by {:?}: {p:?}", rejections(&p));

    let b = draw_f32(&d, seed + 1);
    let worst = b.iter().map(|v| (v.as_dvec3().length() - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst <= 4.0 * f64::from(f32::EPSILON), "{name} f32: | |v| - 1 | up to {worst:e}");
    let b: Vec<DVec3> = b.iter().map(|v| v.as_dvec3()).collect();
    let p = battery(&b);
    assert!(rejections(&p).is_empty(), "{name} f32 rejected by {:?}: {p:?}", rejections(&p));
}

#[test]
fn marsaglia_is_uniform() {
    passes("Marsaglia", Marsaglia, 101);
}

#[test]
fn cook_is_uniform() {
    passes("Cook", Cook, 202);
}

#[test]
fn muller_is_uniform() {
    passes("Muller", Muller, 303);
}

#[test]
fn sphere_map_is_uniform() {
    passes("SphereMap", SphereMap, 404);
}

/// θ uniform on [0, π] instead of cos θ uniform: too many points near the
/// poles.
struct UniformPolarAngle;

impl Distribution<DVec3> for UniformPolarAngle {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        let theta = PI * rng.random::<f64>();
        let phi = 2.0 * PI * rng.random::<f64>();
        DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
    }
}

/// Uniform, except that the cap z > 0.98 (1 % of the sphere) is never hit.
struct MissingCap;

impl Distribution<DVec3> for MissingCap {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        loop {
            let d: DVec3 = Marsaglia.sample(rng);
            if d.z <= 0.98 {
                return d;
            }
        }
    }
}

#[test]
fn rejects_a_uniform_polar_angle() {
    let p = battery(&draw_f64(&UniformPolarAngle, 505));
    let r = rejections(&p);
    assert!(r.contains(&"KS z") && r.contains(&"Bingham"), "{r:?} {p:?}");
}

#[test]
fn the_rotated_frame_catches_a_missing_cap() {
    // For this seed nothing else rejects: the original grid spreads the
    // hole over the 20 cells of its top band (p = 0.89 there).
    let p = battery(&draw_f64(&MissingCap, 606));
    assert_eq!(rejections(&p), ["chi2 cells rotated"], "{p:?}");
    // The rotated test has the power to do so for any seed: p ≤ 2e-6 over
    // seeds 600..612 when this was written, against a threshold of 1.7e-4.
    for seed in 600..604 {
        let p = battery(&draw_f64(&MissingCap, seed));
        assert!(p[5] < 1e-5, "seed {seed}: {p:?}");
    }
}

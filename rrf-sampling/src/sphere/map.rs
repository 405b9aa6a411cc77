//! The closed-form equal-area map from the unit square to the sphere
//! (Archimedes' hat-box theorem: `z` uniform on `[−1, 1]` and an independent
//! uniform azimuth give a uniform direction; pbrt-v4 `SampleUniformSphere`).

use std::f64::consts::PI;

use glam::{DVec3, Vec3};
use rand::distr::Distribution;
use rand::{Rng, RngExt};

/// Uniform directions from two uniforms through [`sample_uniform_sphere`].
///
/// ```
/// use rand::{SeedableRng, distr::Distribution};
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(2);
/// let d: glam::DVec3 = rrf_sampling::sphere::SphereMap.sample(&mut rng);
/// assert!((d.length() - 1.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SphereMap;

/// Clamps a square coordinate to `[0, 1]`; NaN becomes 0.
macro_rules! clamp_unit {
    ($u:expr) => {{
        let u = $u;
        if u >= 0.0 { u.min(1.0) } else { 0.0 }
    }};
}

/// Maps `u = [u, v]` of the unit square to the direction with
/// `z = 1 − 2u` and azimuth `φ = 2πv`; the map preserves area, so uniform
/// `u` give uniform directions with density [`uniform_sphere_pdf`].
///
/// Coordinates outside `[0, 1]` are clamped to it (NaN counts as 0), so
/// the result is always a unit vector.
#[inline]
#[must_use]
pub fn sample_uniform_sphere(u: [f64; 2]) -> DVec3 {
    let (u, v) = (clamp_unit!(u[0]), clamp_unit!(u[1]));
    let z = 1.0 - 2.0 * u;
    // 2√(u(1−u)) = √(1 − z²) without cancellation near the poles.
    let r = 2.0 * (u * (1.0 - u)).sqrt();
    let (s, c) = (2.0 * PI * v).sin_cos();
    DVec3::new(r * c, r * s, z)
}

/// [`sample_uniform_sphere`] in f32.
#[inline]
#[must_use]
pub fn sample_uniform_sphere_f32(u: [f32; 2]) -> Vec3 {
    let (u, v) = (clamp_unit!(u[0]), clamp_unit!(u[1]));
    let z = 1.0 - 2.0 * u;
    let r = 2.0 * (u * (1.0 - u)).sqrt();
    let (s, c) = (2.0 * std::f32::consts::PI * v).sin_cos();
    Vec3::new(r * c, r * s, z)
}

/// The density of uniform directions with respect to solid angle, `1/(4π)`.
#[inline]
#[must_use]
pub const fn uniform_sphere_pdf() -> f64 {
    0.25 / PI
}

/// The inverse of [`sample_uniform_sphere`]: `[u, v]` in `[0, 1) × [0, 1)`
/// with `u = (1 − z)/2` and `v = atan2(y, x)/(2π)` wrapped to `[0, 1)`.
///
/// `w` need not be normalised; a zero or non-finite vector is taken as +z
/// (`[0, 0]`). At the poles every `v` maps to the same direction and `0` is
/// returned.
#[must_use]
pub fn invert_uniform_sphere(w: DVec3) -> [f64; 2] {
    let w = w.normalize_or(DVec3::Z);
    let u = (0.5 * (1.0 - w.z)).clamp(0.0, 1.0);
    let mut v = w.y.atan2(w.x) / (2.0 * PI);
    if v < 0.0 {
        v += 1.0;
    }
    if v >= 1.0 {
        v = 0.0;
    }
    [u, v]
}

impl Distribution<DVec3> for SphereMap {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        sample_uniform_sphere([rng.random(), rng.random()])
    }
}

impl Distribution<Vec3> for SphereMap {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        sample_uniform_sphere_f32([rng.random(), rng.random()])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn square_to_sphere_and_back(u in 0.0..1.0f64, v in 0.0..1.0f64) {
            let w = sample_uniform_sphere([u, v]);
            prop_assert!((w.length() - 1.0).abs() < 4.0 * f64::EPSILON);
            let [u2, v2] = invert_uniform_sphere(w);
            prop_assert!((u2 - u).abs() < 1e-12);
            // The azimuth is defined away from the poles and is periodic.
            if u > 1e-6 && u < 1.0 - 1e-6 {
                let dv = (v2 - v).abs();
                prop_assert!(dv.min(1.0 - dv) < 1e-9, "v {} -> {}", v, v2);
            }
        }

        #[test]
        fn sphere_to_square_and_back(x in -1.0..1.0f64, y in -1.0..1.0f64, z in -1.0..1.0f64) {
            let w = DVec3::new(x, y, z);
            prop_assume!(w.length() > 1e-3);
            let back = sample_uniform_sphere(invert_uniform_sphere(w));
            prop_assert!((back - w.normalize()).length() < 1e-12);
        }

        #[test]
        fn f32_agrees_with_f64(u in 0.0..1.0f32, v in 0.0..1.0f32) {
            let a = sample_uniform_sphere_f32([u, v]).as_dvec3();
            let b = sample_uniform_sphere([f64::from(u), f64::from(v)]);
            prop_assert!((a - b).length() < 1e-5);
        }
    }

    #[test]
    fn out_of_range_input_is_clamped() {
        assert_eq!(sample_uniform_sphere([-3.0, 0.0]), DVec3::Z);
        assert_eq!(sample_uniform_sphere([f64::NAN, f64::NAN]), DVec3::Z);
        assert_eq!(sample_uniform_sphere([7.0, 0.0]), DVec3::NEG_Z);
        assert!(sample_uniform_sphere([0.3, f64::INFINITY]).is_normalized());
        assert_eq!(invert_uniform_sphere(DVec3::ZERO), [0.0, 0.0]);
        assert_eq!(invert_uniform_sphere(DVec3::splat(f64::NAN)), [0.0, 0.0]);
        assert!((uniform_sphere_pdf() * 4.0 * PI - 1.0).abs() < 1e-15);
    }
}

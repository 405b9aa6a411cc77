//! Maps from uniform numbers to directions, as pbrt-style triads
//! `sample_…(u) → value`, `…_pdf(value)`, `invert_…(value) → u`.

use std::f32::consts::{FRAC_1_PI, FRAC_PI_2, FRAC_PI_4};

use glam::{Vec2, Vec3};

/// Shirley–Chiu concentric map of `[0,1)²` onto the unit disk (Shirley and
/// Chiu, "A Low Distortion Map Between Disk and Square", JGT 2(3), 1997).
#[inline]
#[must_use]
pub fn sample_concentric_disk(u: Vec2) -> Vec2 {
    let o = 2.0 * u - Vec2::ONE;
    if o == Vec2::ZERO {
        return Vec2::ZERO;
    }
    let (r, theta) =
        if o.x.abs() > o.y.abs() { (o.x, FRAC_PI_4 * (o.y / o.x)) } else { (o.y, FRAC_PI_2 - FRAC_PI_4 * (o.x / o.y)) };
    r * Vec2::new(theta.cos(), theta.sin())
}

/// Inverse of [`sample_concentric_disk`].
#[inline]
#[must_use]
pub fn invert_concentric_disk(p: Vec2) -> Vec2 {
    let r = p.length();
    if r == 0.0 {
        return Vec2::splat(0.5);
    }
    let mut phi = p.y.atan2(p.x);
    if phi < -FRAC_PI_4 {
        phi += 2.0 * std::f32::consts::PI;
    }
    // The four wedges of the forward map, in the order of increasing phi.
    let o = if phi < FRAC_PI_4 {
        Vec2::new(r, r * phi / FRAC_PI_4)
    } else if phi < 3.0 * FRAC_PI_4 {
        Vec2::new(r * (FRAC_PI_2 - phi) / FRAC_PI_4, r)
    } else if phi < 5.0 * FRAC_PI_4 {
        Vec2::new(-r, -r * (phi - std::f32::consts::PI) / FRAC_PI_4)
    } else {
        Vec2::new(-r * (3.0 * FRAC_PI_2 - phi) / FRAC_PI_4, -r)
    };
    (o + Vec2::ONE) * 0.5
}

/// Cosine-weighted direction on the upper hemisphere (local `z` up), by
/// Malley's method: a concentric disk sample lifted to the hemisphere.
#[inline]
#[must_use]
pub fn sample_cosine_hemisphere(u: Vec2) -> Vec3 {
    let d = sample_concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    Vec3::new(d.x, d.y, z)
}

/// Density of [`sample_cosine_hemisphere`] per unit solid angle:
/// `cos θ / π` above the horizon, 0 below.
#[inline]
#[must_use]
pub fn cosine_hemisphere_pdf(w: Vec3) -> f32 {
    if w.z > 0.0 { w.z * FRAC_1_PI } else { 0.0 }
}

/// Inverse of [`sample_cosine_hemisphere`].
#[inline]
#[must_use]
pub fn invert_cosine_hemisphere(w: Vec3) -> Vec2 {
    invert_concentric_disk(Vec2::new(w.x, w.y))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn concentric_disk_round_trips(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let u = Vec2::new(x, y);
            let p = sample_concentric_disk(u);
            prop_assert!(p.length() <= 1.0 + 1e-6);
            let back = invert_concentric_disk(p);
            prop_assert!((back - u).abs().max_element() < 1e-4, "{u} -> {p} -> {back}");
        }

        #[test]
        fn cosine_hemisphere_round_trips(x in 0.0f32..1.0, y in 0.0f32..1.0) {
            let u = Vec2::new(x, y);
            let w = sample_cosine_hemisphere(u);
            prop_assert!((w.length() - 1.0).abs() < 1e-5 && w.z >= 0.0);
            prop_assert!((invert_cosine_hemisphere(w) - u).abs().max_element() < 1e-4);
            prop_assert!((cosine_hemisphere_pdf(w) - w.z / std::f32::consts::PI).abs() < 1e-7);
        }
    }

    #[test]
    fn value_stability() {
        let w = sample_cosine_hemisphere(Vec2::new(0.25, 0.75));
        assert!((w - Vec3::new(-0.353_553_4, 0.353_553_4, 0.866_025_4)).length() < 1e-6, "{w}");
    }
}

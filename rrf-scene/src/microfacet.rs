//! The GGX (Trowbridge–Reitz) microfacet distribution with Smith masking.
//!
//! Walter, Marschner, Li and Torrance, "Microfacet Models for Refraction
//! through Rough Surfaces", EGSR 2007; height-correlated Smith masking as in
//! Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based
//! BRDFs", JCGT 3(2), 2014. Directions are in the local shading frame
//! (`z` = normal).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};

/// The smallest `α` used, to keep the distribution finite in f32.
pub const MIN_ALPHA: f32 = 1e-3;

/// An isotropic GGX distribution of microfacet normals with width `α`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ggx {
    alpha: f32,
}

impl Ggx {
    /// A distribution of width `alpha` (clamped to at least [`MIN_ALPHA`]).
    #[inline]
    #[must_use]
    pub fn new(alpha: f32) -> Self {
        Self { alpha: alpha.max(MIN_ALPHA) }
    }

    /// The width `α`.
    #[inline]
    #[must_use]
    pub fn alpha(&self) -> f32 {
        self.alpha
    }

    /// The normal distribution `D(h) = α² / (π (cos²θ (α² − 1) + 1)²)`,
    /// 0 below the horizon; `∫ D(h) cos θ_h dω_h = 1`.
    #[inline]
    #[must_use]
    pub fn d(&self, h: Vec3) -> f32 {
        if h.z <= 0.0 {
            return 0.0;
        }
        let a2 = self.alpha * self.alpha;
        let t = h.z * h.z * (a2 - 1.0) + 1.0;
        a2 / (PI * t * t)
    }

    /// Smith's `Λ(w) = (√(1 + α² tan²θ) − 1) / 2`.
    #[inline]
    #[must_use]
    pub fn lambda(&self, w: Vec3) -> f32 {
        let c2 = w.z * w.z;
        if c2 <= 0.0 {
            return f32::INFINITY;
        }
        let tan2 = ((1.0 - c2) / c2).max(0.0);
        ((1.0 + self.alpha * self.alpha * tan2).sqrt() - 1.0) * 0.5
    }

    /// Height-correlated masking–shadowing `G₂ = 1 / (1 + Λ(wo) + Λ(wi))`.
    #[inline]
    #[must_use]
    pub fn g2(&self, wo: Vec3, wi: Vec3) -> f32 {
        1.0 / (1.0 + self.lambda(wo) + self.lambda(wi))
    }

    /// Draws a microfacet normal with density `D(h) cos θ_h`
    /// ([`Ggx::pdf_h`]): `tan²θ = α² u₀ / (1 − u₀)`, `φ = 2π u₁`.
    #[inline]
    #[must_use]
    pub fn sample_h(&self, u: Vec2) -> Vec3 {
        let a2 = self.alpha * self.alpha;
        // cos²θ = (1 − u₀) / (1 + (α² − 1) u₀), the same map without the
        // division by (1 − u₀) that overflows as u₀ → 1.
        let cos2 = ((1.0 - u.x) / (1.0 + (a2 - 1.0) * u.x)).clamp(0.0, 1.0);
        let cos_t = cos2.sqrt();
        let sin_t = (1.0 - cos2).max(0.0).sqrt();
        let phi = TAU * u.y;
        Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t)
    }

    /// Density of [`Ggx::sample_h`] per unit solid angle of `h`.
    #[inline]
    #[must_use]
    pub fn pdf_h(&self, h: Vec3) -> f32 {
        self.d(h) * h.z.max(0.0)
    }

    /// Inverse of [`Ggx::sample_h`].
    #[inline]
    #[must_use]
    pub fn invert_h(&self, h: Vec3) -> Vec2 {
        let a2 = self.alpha * self.alpha;
        let cos2 = h.z * h.z;
        let sin2 = (1.0 - cos2).max(0.0);
        let u0 = sin2 / (a2 * cos2 + sin2);
        let mut phi = h.y.atan2(h.x);
        if phi < 0.0 {
            phi += TAU;
        }
        Vec2::new(u0, (phi / TAU).min(1.0 - f32::EPSILON))
    }
}

/// Schlick's Fresnel approximation `F₀ + (1 − F₀)(1 − cos θ)⁵` (Schlick,
/// "An Inexpensive BRDF Model for Physically-based Rendering", CGF 13(3),
/// 1994).
#[inline]
#[must_use]
pub fn schlick(f0: Vec3, cos_theta: f32) -> Vec3 {
    let m = (1.0 - cos_theta).clamp(0.0, 1.0);
    let m5 = (m * m) * (m * m) * m;
    f0 + (Vec3::ONE - f0) * m5
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn sample_h_round_trips(x in 0.0f32..0.999, y in 0.0f32..1.0, alpha in 0.01f32..1.0) {
            let g = Ggx::new(alpha);
            let u = Vec2::new(x, y);
            let h = g.sample_h(u);
            prop_assert!((h.length() - 1.0).abs() < 1e-5 && h.z >= 0.0);
            let back = g.invert_h(h);
            prop_assert!((back - u).abs().max_element() < 2e-3, "{u} -> {h} -> {back}");
        }
    }

    #[test]
    fn projected_area_of_microfacets_is_one() {
        // ∫ D(h) cos θ_h dω = 1, by the midpoint rule in cos θ (dω = dcosθ dφ).
        for alpha in [0.05f32, 0.3, 1.0] {
            let g = Ggx::new(alpha);
            let n = 200_000;
            let sum: f64 = (0..n)
                .map(|k| {
                    let c = (k as f32 + 0.5) / n as f32;
                    let h = Vec3::new((1.0 - c * c).sqrt(), 0.0, c);
                    f64::from(g.d(h) * c) * std::f64::consts::TAU / f64::from(n)
                })
                .sum();
            assert!((sum - 1.0).abs() < 2e-3, "alpha {alpha}: {sum}");
        }
    }

    #[test]
    fn masking_is_one_at_normal_incidence_and_falls_at_grazing() {
        let g = Ggx::new(0.5);
        assert!((g.g2(Vec3::Z, Vec3::Z) - 1.0).abs() < 1e-6);
        let grazing = Vec3::new(0.999, 0.0, (1.0f32 - 0.998).sqrt());
        assert!(g.g2(grazing, Vec3::Z) < 0.5);
        assert_eq!(schlick(Vec3::splat(0.04), 1.0), Vec3::splat(0.04));
        assert_eq!(schlick(Vec3::splat(0.04), 0.0), Vec3::ONE);
    }
}

//! BRDFs: Lambert and Burley diffuse + GGX specular, with importance
//! sampling. Directions are in the local shading frame (`z` = shading
//! normal), both pointing away from the surface.

use std::f32::consts::FRAC_1_PI;

use glam::{Vec2, Vec3};

use crate::error::{Result, invalid};
use crate::microfacet::{Ggx, schlick};
use crate::warp::{cosine_hemisphere_pdf, sample_cosine_hemisphere};

/// Number of material parameters of a Lambertian material: the albedo RGB.
pub const LAMBERT_PARAMS: usize = 3;
/// Number of material parameters of a [`BurleyGgx`] material.
pub const BURLEY_GGX_PARAMS: usize = 7;
/// The smallest roughness a [`BurleyGgx`] material accepts.
pub const MIN_ROUGHNESS: f32 = 0.01;

/// A direction drawn from a BRDF's sampling density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BsdfSample {
    /// The incident direction (local frame, away from the surface).
    pub wi: Vec3,
    /// `f(wo, wi) cos θ_i / pdf`, the path throughput factor.
    pub weight: Vec3,
    /// The density of `wi` per unit solid angle.
    pub pdf: f32,
}

/// Lambertian reflection, `f = albedo / π`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lambert {
    /// Diffuse albedo (linear RGB), each channel in `[0, 1]`.
    pub albedo: Vec3,
}

/// Burley's diffuse term plus a Cook–Torrance specular lobe with the GGX
/// distribution, height-correlated Smith masking and Schlick's Fresnel.
///
/// `f = f_s + f_d` with
/// - `f_s = D(h) G₂(wo, wi) F(wi·h) / (4 cos θ_o cos θ_i)` (Cook and Torrance,
///   "A Reflectance Model for Computer Graphics", ACM TOG 1(1), 1982; GGX
///   after Walter et al. 2007), `α = roughness²`;
/// - `f_d = albedo/π · e · (1 + (F_D90 − 1)(1 − cos θ_i)⁵)(1 + (F_D90 − 1)(1 − cos θ_o)⁵)
///   · (1 − F(cos θ_i))(1 − F(cos θ_o))`, Burley's diffuse ("Physically Based
///   Shading at Disney", SIGGRAPH course notes 2012) with the energy
///   renormalisation of Lagarde and de Rousiers ("Moving Frostbite to
///   Physically Based Rendering", SIGGRAPH course notes 2014):
///   `F_D90 = r/2 + 2 r cos²θ_d`, `e = 1 − r (1 − 1/1.51)`. The last factor
///   takes out the light the specular layer reflects at either end (as in
///   Ashikhmin and Shirley, "An Anisotropic Phong BRDF Model", JGT 5(2),
///   2000); it keeps the BRDF reciprocal and its directional albedo ≤ 1.
///
/// Its RRF parameter vector `a` (n_p = 7) is
/// `[albedo.r, albedo.g, albedo.b, specular.r, specular.g, specular.b, roughness]`,
/// `specular` being the Fresnel reflectance at normal incidence `F₀`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BurleyGgx {
    albedo: Vec3,
    specular: Vec3,
    roughness: f32,
    ggx: Ggx,
}

impl BurleyGgx {
    /// A material; `name` is used in error messages.
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] unless every channel of
    /// `albedo` and `specular` lies in `[0, 1]` and `roughness` in
    /// `[MIN_ROUGHNESS, 1]`.
    pub fn new(name: &str, albedo: Vec3, specular: Vec3, roughness: f32) -> Result<Self> {
        check_unit_rgb(&format!("materials.{name}.albedo"), albedo)?;
        check_unit_rgb(&format!("materials.{name}.specular"), specular)?;
        if !(MIN_ROUGHNESS..=1.0).contains(&roughness) {
            return Err(invalid(format!("materials.{name}.roughness"), roughness, "must lie in [0.01, 1]"));
        }
        Ok(Self { albedo, specular, roughness, ggx: Ggx::new(roughness * roughness) })
    }

    fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Vec3::ZERO;
        }
        let h = (wo + wi).normalize();
        let cos_d = wi.dot(h).clamp(0.0, 1.0);
        let f = schlick(self.specular, cos_d);
        let spec = f * (self.ggx.d(h) * self.ggx.g2(wo, wi) / (4.0 * wo.z * wi.z));
        let r = self.roughness;
        let fd90 = 0.5 * r + 2.0 * r * cos_d * cos_d;
        let lobe = |c: f32| {
            let m = 1.0 - c;
            1.0 + (fd90 - 1.0) * (m * m) * (m * m) * m
        };
        let energy = 1.0 - r * (1.0 - 1.0 / 1.51);
        let coupling = (Vec3::ONE - schlick(self.specular, wi.z)) * (Vec3::ONE - schlick(self.specular, wo.z));
        spec + self.albedo * coupling * (FRAC_1_PI * energy * lobe(wi.z) * lobe(wo.z))
    }

    /// Probability of sampling the specular lobe for `wo`.
    fn specular_probability(&self, wo: Vec3) -> f32 {
        let f = schlick(self.specular, wo.z.max(0.0)).element_sum() / 3.0;
        let d = self.albedo.element_sum() / 3.0 * (1.0 - f);
        (f / (f + d).max(1e-6)).clamp(0.05, 0.95)
    }

    fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return 0.0;
        }
        let h = (wo + wi).normalize();
        let p = self.specular_probability(wo);
        let spec = self.ggx.pdf_h(h) / (4.0 * wo.dot(h).abs().max(1e-12));
        p * spec + (1.0 - p) * cosine_hemisphere_pdf(wi)
    }

    fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<Vec3> {
        if wo.z <= 0.0 {
            return None;
        }
        if u_lobe < self.specular_probability(wo) {
            let h = self.ggx.sample_h(u);
            let wi = 2.0 * wo.dot(h) * h - wo;
            (wi.z > 0.0).then_some(wi)
        } else {
            Some(sample_cosine_hemisphere(u))
        }
    }
}

fn check_unit_rgb(parameter: &str, c: Vec3) -> Result<()> {
    if c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0 {
        Ok(())
    } else {
        Err(invalid(parameter, format!("{:?}", c.to_array()), "each channel must lie in [0, 1]"))
    }
}

/// A BRDF of the supported kinds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Bsdf {
    /// [`Lambert`].
    Lambert(Lambert),
    /// [`BurleyGgx`].
    BurleyGgx(BurleyGgx),
}

impl Bsdf {
    /// A Lambertian BRDF; `name` is used in error messages.
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] unless every channel of
    /// `albedo` lies in `[0, 1]`.
    pub fn lambert(name: &str, albedo: Vec3) -> Result<Self> {
        check_unit_rgb(&format!("materials.{name}.albedo"), albedo)?;
        Ok(Self::Lambert(Lambert { albedo }))
    }

    /// The BRDF value `f(wo, wi)`; 0 when either direction is below the
    /// horizon.
    #[inline]
    #[must_use]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Vec3 {
        match self {
            Self::Lambert(l) => {
                if wo.z > 0.0 && wi.z > 0.0 {
                    l.albedo * FRAC_1_PI
                } else {
                    Vec3::ZERO
                }
            }
            Self::BurleyGgx(b) => b.eval(wo, wi),
        }
    }

    /// The density of [`Bsdf::sample`] drawing `wi` given `wo`, per unit
    /// solid angle.
    #[inline]
    #[must_use]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        match self {
            Self::Lambert(_) => {
                if wo.z > 0.0 {
                    cosine_hemisphere_pdf(wi)
                } else {
                    0.0
                }
            }
            Self::BurleyGgx(b) => b.pdf(wo, wi),
        }
    }

    /// Draws an incident direction by importance sampling: cosine-weighted
    /// for Lambert; for [`BurleyGgx`] a mixture of the cosine density and the
    /// GGX half-vector density `D(h) cos θ_h / (4 |wo·h|)`, the specular one
    /// chosen with `u_lobe` with a probability that follows the Fresnel
    /// weight. `None` when the sample carries no energy.
    #[inline]
    #[must_use]
    pub fn sample(&self, wo: Vec3, u_lobe: f32, u: Vec2) -> Option<BsdfSample> {
        match self {
            Self::Lambert(l) => {
                if wo.z <= 0.0 {
                    return None;
                }
                let wi = sample_cosine_hemisphere(u);
                let pdf = cosine_hemisphere_pdf(wi);
                // f cos / pdf = albedo exactly, so skip the division.
                (pdf > 0.0).then_some(BsdfSample { wi, weight: l.albedo, pdf })
            }
            Self::BurleyGgx(b) => {
                let wi = b.sample(wo, u_lobe, u)?;
                let pdf = b.pdf(wo, wi);
                if pdf.is_nan() || pdf <= 0.0 {
                    return None;
                }
                let weight = b.eval(wo, wi) * (wi.z / pdf);
                weight.is_finite().then_some(BsdfSample { wi, weight, pdf })
            }
        }
    }

    /// The same BRDF with diffuse albedo `albedo` (a texture's value at a
    /// point; the caller checks its range).
    #[inline]
    #[must_use]
    pub fn with_albedo(self, albedo: Vec3) -> Self {
        match self {
            Self::Lambert(_) => Self::Lambert(Lambert { albedo }),
            Self::BurleyGgx(b) => Self::BurleyGgx(BurleyGgx { albedo, ..b }),
        }
    }

    /// Number of RRF material parameters of this kind of BRDF.
    #[must_use]
    pub fn n_params(&self) -> usize {
        match self {
            Self::Lambert(_) => LAMBERT_PARAMS,
            Self::BurleyGgx(_) => BURLEY_GGX_PARAMS,
        }
    }

    /// The RRF material parameter vector `a`: the albedo for Lambert; see
    /// [`BurleyGgx`] for the other kind.
    #[must_use]
    pub fn params(&self) -> Vec<f32> {
        match self {
            Self::Lambert(l) => l.albedo.to_array().to_vec(),
            Self::BurleyGgx(b) => {
                let mut a = b.albedo.to_array().to_vec();
                a.extend_from_slice(&b.specular.to_array());
                a.push(b.roughness);
                a
            }
        }
    }
}

//! Direct illumination from point lights, with shadow rays.

use glam::Vec3;
use rrf_core::PointLight;

use crate::bsdf::Bsdf;
use crate::frame::Frame;
use crate::mesh::SurfacePoint;
use crate::scene::Scene;

/// The radiance that `lights` reflect directly at `sp` toward `wo` (unit,
/// from the surface toward the viewer): `Σ_k f(wo, ω_k) I_k cos θ_k / d_k² · V_k`,
/// with the visibility `V_k` decided by a shadow ray (point light:
/// irradiance `I cos θ / d²`, DESIGN §3).
///
/// This is the direct term a renderer adds to the RRF's indirect term, and
/// the next-event estimate of the path tracer: the same BRDF code. A light
/// below the shading normal (which faces `wo`) contributes nothing; so does
/// any light at the back of a one-sided material.
#[must_use]
pub fn direct_light(scene: &Scene, sp: &SurfacePoint, wo: Vec3, lights: &[PointLight]) -> Vec3 {
    let Some(bsdf) = scene.bsdf_at(sp) else { return Vec3::ZERO };
    let frame = Frame::from_normal(sp.ns);
    direct_in_frame(scene, sp, &frame, frame.to_local(wo), &bsdf, lights)
}

/// [`direct_light`] with `sp`'s shading frame, the viewer direction in it
/// and the BRDF already at hand (the path tracer's vertex setup).
pub(crate) fn direct_in_frame(
    scene: &Scene,
    sp: &SurfacePoint,
    frame: &Frame,
    wo_local: Vec3,
    bsdf: &Bsdf,
    lights: &[PointLight],
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for light in lights {
        if let Some(d) = direct_from(scene, sp, frame, wo_local, bsdf, light) {
            sum += d.radiance;
        }
    }
    sum
}

/// One light's direct term at a surface point, with what the path tracer's
/// multiple importance sampling needs to weight it.
pub(crate) struct DirectTerm {
    /// `f(wo, ω) I cos θ / d²` (visible, non-zero).
    pub radiance: Vec3,
    /// Unit direction from the point toward the light.
    pub wi: Vec3,
    /// Squared distance to the light.
    pub dist2: f32,
}

/// The direct term of `light` at `sp` (`frame` is `sp`'s shading frame,
/// `wo_local` the direction toward the viewer in it); `None` when it is 0:
/// light behind the surface, zero BRDF or intensity, or a blocked shadow ray.
#[inline]
pub(crate) fn direct_from(
    scene: &Scene,
    sp: &SurfacePoint,
    frame: &Frame,
    wo_local: Vec3,
    bsdf: &Bsdf,
    light: &PointLight,
) -> Option<DirectTerm> {
    let d = light.position - sp.p;
    let dist2 = d.length_squared();
    if dist2.is_nan() || dist2 <= 0.0 || light.intensity == Vec3::ZERO {
        return None;
    }
    let wi = d / dist2.sqrt();
    // The side is the shading frame's (the BRDF is 0 below it), as in
    // Mitsuba 3, which makes no test against the geometric normal.
    let wi_local = frame.to_local(wi);
    let f = bsdf.eval(wo_local, wi_local);
    if f == Vec3::ZERO || !scene.unoccluded(sp, light.position) {
        return None;
    }
    Some(DirectTerm { radiance: f * light.intensity * (wi_local.z / dist2), wi, dist2 })
}

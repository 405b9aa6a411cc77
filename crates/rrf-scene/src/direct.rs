//! Direct illumination from point lights, with shadow rays.

use glam::Vec3;
use rrf_core::PointLight;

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
/// on the other side of the surface than `wo` contributes nothing.
#[must_use]
pub fn direct_light(scene: &Scene, sp: &SurfacePoint, wo: Vec3, lights: &[PointLight]) -> Vec3 {
    let frame = Frame::from_normal(sp.ns);
    let wo_local = frame.to_local(wo);
    let bsdf = scene.bsdf(sp.material);
    let mut sum = Vec3::ZERO;
    for light in lights {
        let d = light.position - sp.p;
        let dist2 = d.length_squared();
        if dist2.is_nan() || dist2 <= 0.0 || light.intensity == Vec3::ZERO {
            continue;
        }
        let wi = d / dist2.sqrt();
        if wi.dot(sp.ng) <= 0.0 {
            continue;
        }
        let wi_local = frame.to_local(wi);
        let f = bsdf.eval(wo_local, wi_local);
        if f == Vec3::ZERO || !scene.unoccluded(sp, light.position) {
            continue;
        }
        sum += f * light.intensity * (wi_local.z / dist2);
    }
    sum
}

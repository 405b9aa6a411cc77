//! The path tracer: full, direct-only and indirect-only radiance.

use std::f32::consts::PI;

use glam::{Vec2, Vec3};
use rand::distr::Distribution;
use rand::{Rng, RngExt};
use rrf_core::PointLight;
use rrf_sampling::sphere::Marsaglia;
use smallvec::SmallVec;

use crate::bsdf::Bsdf;
use crate::direct::{direct_from, direct_in_frame};
use crate::error::{Result, invalid};
use crate::frame::Frame;
use crate::mesh::SurfacePoint;
use crate::ray::Ray;
use crate::scene::Scene;

/// What a path tracer returns at the first visible point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Mode {
    /// All light: direct plus indirect.
    Full,
    /// Light that reaches the visible point straight from a point light.
    Direct,
    /// Everything else: light that bounced at least once more before the
    /// visible point (the RRF's target). `Full = Direct + Indirect` exactly,
    /// in expectation and, for the same random numbers, sample by sample.
    Indirect,
}

/// An unbiased path tracer for point lights (Kajiya, "The Rendering
/// Equation", SIGGRAPH 1986): next-event estimation to every point light at
/// every vertex, BRDF importance sampling for the next direction, Russian
/// roulette (Arvo and Kirk, "Particle Transport and Image Synthesis",
/// SIGGRAPH 1990) from depth `rr_depth` on with survival probability
/// `min(1, max_c β_c)`, and a maximum depth.
///
/// Depth counts path segments as Mitsuba 3's `path` integrator does: the
/// camera ray is segment 1, so `max_depth = 2` allows direct light only and
/// Mitsuba's `path(max_depth = D) − path(max_depth = 2)` is this tracer's
/// [`Mode::Indirect`] with `max_depth = D`.
///
/// With [`PathTracer::with_light_connections`] each estimate also follows
/// one ray emitted by every light to the first surface it meets, `z`, and
/// connects every path vertex to `z` (the light-tracing strategy of
/// bidirectional path tracing with a one-vertex light subpath: Veach and
/// Guibas, "Bidirectional Estimators for Light Transport", EGWR 1994). The
/// connection and next-event estimation at the following vertex sample the
/// same paths `… → v → z → light`, and are combined with the power
/// heuristic (Veach and Guibas, "Optimally Combining Sampling Techniques
/// for Monte Carlo Rendering", SIGGRAPH 1995). Still unbiased, with much
/// less variance where a light is close to a surface: BRDF sampling rarely
/// finds the small bright spot that surface gets, which the emitted ray
/// finds by construction (the heavy tail of indirect estimates).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathTracer {
    max_depth: u32,
    rr_depth: u32,
    light_connections: bool,
}

impl Default for PathTracer {
    /// `max_depth = 32`, `rr_depth = 4`, no light connections.
    fn default() -> Self {
        Self { max_depth: 32, rr_depth: 4, light_connections: false }
    }
}

/// The first surface point a light's emitted ray meets, ready to connect to.
struct LightVertex {
    sp: SurfacePoint,
    frame: Frame,
    /// Direction toward the light, in `frame`.
    wl_local: Vec3,
    /// `I cos θ_s / d² / p`: the light's direct irradiance factor at the
    /// vertex over the vertex's density `p`; the vertex's outgoing radiance
    /// toward `w` over `p` is `f(w, wl) · scale`.
    scale: Vec3,
    /// The density of the vertex per unit area, `cos θ_g / (4π d²)`.
    pdf: f32,
}

impl LightVertex {
    /// Emits one ray from `light` uniformly over the sphere; `None` when it
    /// meets nothing or carries nothing.
    fn emit<R: Rng + ?Sized>(scene: &Scene, light: &PointLight, rng: &mut R) -> Option<Self> {
        let dir: Vec3 = Marsaglia.sample(rng);
        if light.intensity == Vec3::ZERO {
            return None;
        }
        let sp = scene.intersect(&Ray::new(light.position, dir))?;
        let dist2 = (sp.p - light.position).length_squared();
        let cos_g = -dir.dot(sp.ng);
        let frame = Frame::from_normal(sp.ns);
        let wl_local = frame.to_local(-dir);
        // Comparisons that also reject NaN.
        let usable = dist2 > 0.0 && cos_g > 0.0 && wl_local.z > 0.0;
        if !usable {
            return None;
        }
        let pdf = cos_g / (4.0 * PI * dist2);
        let scale = light.intensity * (4.0 * PI * wl_local.z / cos_g);
        Some(Self { sp, frame, wl_local, scale, pdf })
    }
}

/// The power heuristic's weight (exponent 2) of the technique of density
/// `p` against one of density `q`, written as a ratio so that huge
/// densities do not overflow.
#[inline]
fn power_weight(p: f32, q: f32) -> f32 {
    if p <= 0.0 {
        return 0.0;
    }
    let r = q / p;
    1.0 / (1.0 + r * r)
}

impl PathTracer {
    /// A tracer with the given maximum depth and Russian-roulette start
    /// depth.
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] when `max_depth < 1` or
    /// `rr_depth < 1`.
    pub fn new(max_depth: u32, rr_depth: u32) -> Result<Self> {
        if max_depth < 1 {
            return Err(invalid("max_depth", max_depth, "must be at least 1 (the camera segment)"));
        }
        if rr_depth < 1 {
            return Err(invalid("rr_depth", rr_depth, "must be at least 1"));
        }
        Ok(Self { max_depth, rr_depth, light_connections: false })
    }

    /// The maximum number of path segments.
    #[must_use]
    pub fn max_depth(&self) -> u32 {
        self.max_depth
    }

    /// The depth from which Russian roulette applies.
    #[must_use]
    pub fn rr_depth(&self) -> u32 {
        self.rr_depth
    }

    /// The same tracer with light connections on or off (see
    /// [`PathTracer`]): one more ray per light and one more shadow ray per
    /// light and path vertex, for much less variance when lights are close
    /// to surfaces. Off by default, which is the estimator checked against
    /// Mitsuba 3's `path` integrator.
    #[must_use]
    pub fn with_light_connections(self, on: bool) -> Self {
        Self { light_connections: on, ..self }
    }

    /// Whether light connections are on.
    #[must_use]
    pub fn light_connections(&self) -> bool {
        self.light_connections
    }

    /// One estimate of the radiance arriving along `ray` (from the first
    /// surface it hits), lit by the scene's lights. The scenes have no
    /// emitting surfaces and point lights are not visible, so this is 0 for
    /// a ray that hits nothing.
    pub fn radiance<R: Rng + ?Sized>(&self, scene: &Scene, ray: &Ray, mode: Mode, rng: &mut R) -> Vec3 {
        match scene.intersect(ray) {
            Some(sp) => self.radiance_at(scene, &sp, -ray.dir.normalize(), scene.lights(), mode, rng),
            None => Vec3::ZERO,
        }
    }

    /// One estimate of the radiance leaving the visible point `sp` toward
    /// `wo` (unit, toward the viewer) for `lights`; the camera segment
    /// counts as segment 1.
    pub fn radiance_at<R: Rng + ?Sized>(
        &self,
        scene: &Scene,
        sp: &SurfacePoint,
        wo: Vec3,
        lights: &[PointLight],
        mode: Mode,
        rng: &mut R,
    ) -> Vec3 {
        let mut sp = *sp;
        let mut wo = wo;
        let mut sum = Vec3::ZERO;
        let mut beta = Vec3::ONE;
        let mut depth = 1;
        let mut first = true;
        // Connections need a path of at least three segments (camera, to the
        // light vertex, to the light).
        let connect = self.light_connections && mode != Mode::Direct && self.max_depth >= 3;
        // On the stack for up to 4 lights: one set per estimate.
        let vertices: SmallVec<[Option<LightVertex>; 4]> = if connect {
            lights.iter().map(|light| LightVertex::emit(scene, light, rng)).collect()
        } else {
            SmallVec::new()
        };
        // How the current vertex was reached: the BRDF density (solid angle)
        // and the previous vertex, for the weights of next-event estimation.
        let mut reached: Option<(f32, Vec3)> = None;
        loop {
            let frame = Frame::from_normal(sp.ns);
            let wo_local = frame.to_local(wo);
            // The back of a one-sided material reflects nothing.
            let Some(bsdf) = scene.bsdf_at(&sp) else { break };
            let bsdf = &bsdf;
            if (!first || mode != Mode::Indirect) && depth < self.max_depth {
                sum += beta
                    * match reached {
                        Some((pdf, from)) if connect => {
                            weighted_direct(scene, &sp, &frame, wo_local, bsdf, lights, pdf, from)
                        }
                        _ => direct_in_frame(scene, &sp, &frame, wo_local, bsdf, lights),
                    };
            }
            if first && mode == Mode::Direct {
                break;
            }
            first = false;
            // A further bounce needs two more segments (to the next vertex
            // and from it to a light).
            if depth + 2 > self.max_depth {
                break;
            }
            // The light connections compete with next-event estimation at
            // the next vertex, which exists under the same depth condition.
            for v in vertices.iter().flatten() {
                sum += beta * connection(scene, &sp, &frame, wo_local, bsdf, v);
            }
            let u_lobe: f32 = rng.random();
            let u = Vec2::new(rng.random(), rng.random());
            let Some(s) = bsdf.sample(wo_local, u_lobe, u) else { break };
            // A sample below the geometric surface (shading normals) goes on
            // through it, as in Mitsuba 3.
            let wi = frame.to_world(s.wi);
            beta *= s.weight;
            if depth >= self.rr_depth {
                let q = beta.max_element().min(1.0);
                if rng.random::<f32>() >= q {
                    break;
                }
                beta /= q;
            }
            let next = Ray::new(sp.spawn_origin(wi), wi);
            let Some(hit) = scene.intersect(&next) else { break };
            reached = Some((s.pdf, sp.p));
            sp = hit;
            wo = -wi;
            depth += 1;
        }
        sum
    }
}

/// Next-event estimation at `sp`, reached by BRDF sampling with solid-angle
/// density `pdf` from `from`, each light's term weighted against the light
/// connection that samples the same path (power heuristic).
#[allow(clippy::too_many_arguments)] // the vertex's setup, shared with the loop
fn weighted_direct(
    scene: &Scene,
    sp: &SurfacePoint,
    frame: &Frame,
    wo_local: Vec3,
    bsdf: &Bsdf,
    lights: &[PointLight],
    pdf: f32,
    from: Vec3,
) -> Vec3 {
    // Density of this vertex per unit area under BRDF sampling, with the
    // geometry of the segment between the two vertices themselves (not the
    // offset ray origin), as the light connection from `from` measures it.
    let back = from - sp.p;
    let dist2 = back.length_squared();
    let p_brdf = pdf * (back.dot(sp.ng) / dist2.sqrt()).abs() / dist2;
    let mut sum = Vec3::ZERO;
    for light in lights {
        if let Some(d) = direct_from(scene, sp, frame, wo_local, bsdf, light) {
            let p_light = d.wi.dot(sp.ng).abs() / (4.0 * PI * d.dist2);
            sum += d.radiance * power_weight(p_brdf, p_light);
        }
    }
    // A degenerate segment (a NaN weight) drops this measure-zero term.
    if sum.is_finite() { sum } else { Vec3::ZERO }
}

/// The light connection from path vertex `sp` (shading `frame`, viewer
/// direction `wo_local`, BRDF `bsdf`) to the light vertex `v`: the
/// radiance `v` sends to `sp` by one reflection of the light, reflected at
/// `sp` toward the viewer, weighted against BRDF sampling of `v` from `sp`
/// followed by next-event estimation (power heuristic); 0 when blocked.
fn connection(scene: &Scene, sp: &SurfacePoint, frame: &Frame, wo_local: Vec3, bsdf: &Bsdf, v: &LightVertex) -> Vec3 {
    let d = v.sp.p - sp.p;
    let dist2 = d.length_squared();
    if dist2.is_nan() || dist2 <= 0.0 {
        return Vec3::ZERO;
    }
    let w = d / dist2.sqrt();
    // Which sides count is the BRDFs' business (their shading frames), as
    // for the paths this connection stands for.
    let cos_v = w.dot(v.sp.ng).abs();
    let w_local = frame.to_local(w);
    let f = bsdf.eval(wo_local, w_local);
    if f == Vec3::ZERO {
        return Vec3::ZERO;
    }
    let Some(bsdf_v) = scene.bsdf_at(&v.sp) else { return Vec3::ZERO };
    let f_v = bsdf_v.eval(v.frame.to_local(-w), v.wl_local);
    if f_v == Vec3::ZERO || !scene.unoccluded(sp, v.sp.p) {
        return Vec3::ZERO;
    }
    let p_brdf = bsdf.pdf(wo_local, w_local) * cos_v / dist2;
    let value = f * f_v * v.scale * (w_local.z * cos_v / dist2 * power_weight(v.pdf, p_brdf));
    // A vertex a hair from `sp` can overflow the geometry term (its weight
    // is then 0): drop the non-finite value of that measure-zero event.
    if value.is_finite() { value } else { Vec3::ZERO }
}

#[cfg(test)]
mod tests {
    use super::power_weight;

    #[test]
    fn power_weights_sum_to_one_and_survive_extreme_densities() {
        for (p, q) in [(1.0f32, 1.0f32), (2.0, 1.0), (1e-30, 3.0), (1e30, 1e-30), (5e-3, 7e4)] {
            let (a, b) = (power_weight(p, q), power_weight(q, p));
            assert!((a + b - 1.0).abs() < 1e-6, "{p} {q}: {a} + {b}");
        }
        assert_eq!(power_weight(1.0, 1.0), 0.5);
        assert_eq!(power_weight(0.0, 1.0), 0.0);
        assert_eq!(power_weight(1.0, 0.0), 1.0);
        assert_eq!(power_weight(f32::INFINITY, 1.0), 1.0);
        assert_eq!(power_weight(1.0, f32::INFINITY), 0.0);
        // Densities whose squares overflow f32 still give the right weight.
        assert!((power_weight(3e30, 1e30) - 0.9).abs() < 1e-6);
    }
}

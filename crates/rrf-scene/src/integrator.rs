//! The path tracer: full, direct-only and indirect-only radiance.

use glam::{Vec2, Vec3};
use rand::{Rng, RngExt};
use rrf_core::PointLight;

use crate::direct::direct_light;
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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PathTracer {
    max_depth: u32,
    rr_depth: u32,
}

impl Default for PathTracer {
    /// `max_depth = 32`, `rr_depth = 4`.
    fn default() -> Self {
        Self { max_depth: 32, rr_depth: 4 }
    }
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
        Ok(Self { max_depth, rr_depth })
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
        loop {
            if (!first || mode != Mode::Indirect) && depth < self.max_depth {
                sum += beta * direct_light(scene, &sp, wo, lights);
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
            let frame = Frame::from_normal(sp.ns);
            let u_lobe: f32 = rng.random();
            let u = Vec2::new(rng.random(), rng.random());
            let Some(s) = scene.bsdf(sp.material).sample(frame.to_local(wo), u_lobe, u) else { break };
            let wi = frame.to_world(s.wi);
            // Shading normals can send a sample below the geometric surface.
            if wi.dot(sp.ng) <= 0.0 {
                break;
            }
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
            sp = hit;
            wo = -wi;
            depth += 1;
        }
        sum
    }
}

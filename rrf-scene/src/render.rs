//! Rendering images with the path tracer, in parallel and reproducibly.

use glam::{DVec3, Vec2, Vec3};
use rand::RngExt;
use rayon::prelude::*;

use crate::camera::PinholeCamera;
use crate::error::{Result, invalid};
use crate::image::Image;
use crate::integrator::{Mode, PathTracer};
use crate::rng::stream;
use crate::scene::Scene;

/// How to render an image.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RenderSettings {
    /// Samples (paths) per pixel, at least 1.
    pub spp: u32,
    /// What to compute.
    pub mode: Mode,
    /// The seed: the same seed gives the same image on any number of
    /// threads.
    pub seed: u64,
    /// The path tracer.
    pub tracer: PathTracer,
    /// Where in its pixel each path starts.
    pub filter: PixelFilter,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self { spp: 16, mode: Mode::Full, seed: 0, tracer: PathTracer::default(), filter: PixelFilter::Box }
    }
}

/// Where in its pixel each camera path starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PixelFilter {
    /// A uniform position in the pixel (a box filter): the anti-aliased
    /// image, what Mitsuba's `box` reconstruction filter computes.
    #[default]
    Box,
    /// The pixel centre: every path of a pixel starts at the one surface
    /// point seen through its centre, the point at which a renderer that
    /// traces one G-buffer sample per pixel evaluates an RRF
    /// (`rrf::render_rrf`). A converged render is then the radiance at that
    /// point, the quantity the RRF approximates, without the edge aliasing
    /// that separates a one-sample-per-pixel image from a box-filtered one.
    Centre,
}

/// Renders the scene through `camera` with `settings.filter` (by default a
/// box pixel filter: each sample at a uniform position in its pixel). Pixels are spread over the rayon
/// thread pool and the result does not depend on the number of threads. Each sample (path) draws from its own random stream, keyed
/// by the seed, the pixel and the sample index: renders in different modes
/// with the same seed use the same numbers for the same paths (so
/// `Full = Direct + Indirect` pixel by pixel up to rounding), and a render
/// with more samples continues one with fewer. `progress(rows)` is called as rows complete, from any thread.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] when `spp == 0`.
pub fn render(
    scene: &Scene,
    camera: &PinholeCamera,
    settings: &RenderSettings,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<Image> {
    if settings.spp == 0 {
        return Err(invalid("spp", 0, "must be at least 1"));
    }
    let (w, h) = (camera.width(), camera.height());
    let mut pixels = vec![Vec3::ZERO; w as usize * h as usize];
    pixels.par_chunks_mut(w as usize).enumerate().for_each(|(j, row)| {
        for (i, out) in row.iter_mut().enumerate() {
            let pixel = j as u64 * u64::from(w) + i as u64;
            let mut sum = DVec3::ZERO;
            for s in 0..settings.spp {
                let mut rng = stream(settings.seed, (pixel << 32) | u64::from(s));
                let jitter = match settings.filter {
                    PixelFilter::Box => Vec2::new(rng.random(), rng.random()),
                    PixelFilter::Centre => Vec2::splat(0.5),
                };
                let ray = camera.ray(Vec2::new(i as f32, j as f32) + jitter);
                let l = settings.tracer.radiance(scene, &ray, settings.mode, &mut rng);
                sum += l.as_dvec3();
            }
            *out = (sum / f64::from(settings.spp)).as_vec3();
        }
        progress(1);
    });
    Image::from_pixels(w, h, pixels)
}

/// Which pixels' centres lie within `within` pixels of an edge between two
/// objects (the centre ray and a ray `within` pixels away along x or y hit
/// different objects). A path started exactly on such an edge — the
/// Cornell box's wall-to-wall edges project onto the image diagonals, and
/// through pixel centres there when the image is square — leaves one
/// surface from a point on the other's plane, and the directions toward
/// that other surface escape through it: a pixel-centre reference
/// ([`PixelFilter::Centre`]) is then about half as bright there as the
/// limit of its neighbours, which is what an RRF predicts (a limit of this
/// tracer's ray offsets, along one surface's normal, at points that lie on
/// two surfaces). Metrics against such a reference leave these pixels out.
/// Silhouettes between objects (a block in front of a wall) are flagged
/// too, where nothing is lost: leaving them out costs only their share of
/// the metric. `within` is a distance in pixels; NaN flags nothing.
#[must_use]
pub fn edge_pixels(scene: &Scene, camera: &PinholeCamera, within: f32) -> Vec<bool> {
    let (w, h) = (camera.width(), camera.height());
    let object = |x: f32, y: f32| scene.intersect(&camera.ray(Vec2::new(x, y))).map(|sp| sp.object);
    (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|(i, j)| {
            let (x, y) = (i as f32 + 0.5, j as f32 + 0.5);
            match object(x, y) {
                None => false,
                Some(o) => [(within, 0.0), (-within, 0.0), (0.0, within), (0.0, -within)]
                    .iter()
                    .any(|&(dx, dy)| object(x + dx, y + dy).is_some_and(|other| other != o)),
            }
        })
        .collect()
}

//! Rendering with an RRF: a G-buffer of visible points, the direct term
//! from the scene's lights, and the indirect term from the model
//! (DESIGN §1: `L = direct + Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)`).

use std::time::Instant;

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use rrf_core::{Layout, PointLight, SceneRrf};
use rrf_scene::{Image, PinholeCamera, Scene, SurfacePoint, direct_light};

use crate::PipelineError;

/// What an RRF render computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RrfMode {
    /// Direct light plus the RRF's indirect light.
    Full,
    /// The RRF's indirect light alone.
    Indirect,
}

/// The visible point of every pixel through its centre (what a
/// rasteriser's G-buffer holds), `None` where the ray leaves the scene.
#[derive(Debug, Clone)]
pub struct GBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Row-major visible points.
    pub points: Vec<Option<SurfacePoint>>,
    /// Row-major unit directions from the points toward the camera.
    pub view: Vec<Vec3>,
}

impl GBuffer {
    /// Traces one primary ray per pixel centre, in parallel.
    #[must_use]
    pub fn trace(scene: &Scene, camera: &PinholeCamera) -> Self {
        let (w, h) = (camera.width(), camera.height());
        let (points, view): (Vec<_>, Vec<_>) = (0..w as usize * h as usize)
            .into_par_iter()
            .map(|p| {
                let (i, j) = ((p % w as usize) as f32, (p / w as usize) as f32);
                let ray = camera.ray(Vec2::new(i + 0.5, j + 0.5));
                (scene.intersect(&ray), -ray.dir.normalize())
            })
            .unzip();
        Self { width: w, height: h, points, view }
    }

    /// Which pixels see geometry.
    #[must_use]
    pub fn coverage(&self) -> Vec<bool> {
        self.points.iter().map(Option::is_some).collect()
    }
}

/// Seconds spent in each part of an RRF render.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RrfTiming {
    /// Tracing the G-buffer (primary rays).
    pub gbuffer: f64,
    /// Direct light (shadow rays), zero in [`RrfMode::Indirect`].
    pub direct: f64,
    /// Evaluating the RRF for every pixel and light.
    pub rrf: f64,
}

impl RrfTiming {
    /// The whole render.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.gbuffer + self.direct + self.rrf
    }
}

/// An RRF render and what it cost.
#[derive(Debug, Clone)]
pub struct RrfFrame {
    /// The image.
    pub image: Image,
    /// Seconds per part.
    pub timing: RrfTiming,
    /// Covered pixels whose object has no model (they get no indirect light).
    pub missing: usize,
}

/// Shades a G-buffer with the scene's BRDFs for the direct term and `model`
/// for the indirect term, under `lights`. Pixels whose object has no model
/// get no indirect light and are counted in [`RrfFrame::missing`].
///
/// The RRF term runs through [`rrf_core::Rrf::eval_lights_batch`], one
/// object at a time, its pixels split over the rayon pool.
///
/// # Errors
/// [`PipelineError::Core`] when the model's layout does not match the
/// scene's material parameters.
pub fn shade(
    scene: &Scene,
    gbuffer: &GBuffer,
    model: &SceneRrf,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, PipelineError> {
    let mut timing = RrfTiming::default();
    let n = gbuffer.points.len();
    let mut pixels = vec![Vec3::ZERO; n];
    if mode == RrfMode::Full {
        let t = Instant::now();
        pixels.par_iter_mut().zip(&gbuffer.points).zip(&gbuffer.view).for_each(|((px, sp), &v)| {
            if let Some(sp) = sp {
                *px = direct_light(scene, sp, v, lights);
            }
        });
        timing.direct = t.elapsed().as_secs_f64();
    }
    let t = Instant::now();
    let layout = model.layout();
    let mut missing = 0;
    let mut by_object: std::collections::BTreeMap<u32, Vec<usize>> = std::collections::BTreeMap::new();
    for (p, sp) in gbuffer.points.iter().enumerate() {
        if let Some(sp) = sp {
            by_object.entry(sp.object).or_default().push(p);
        }
    }
    for (object, idx) in by_object {
        let Some(rrf) = model.get(object) else {
            missing += idx.len();
            continue;
        };
        let columns = gather(scene, gbuffer, &idx, layout);
        let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
        let mut indirect = vec![Vec3::ZERO; idx.len()];
        const CHUNK: usize = 4096;
        indirect.par_chunks_mut(CHUNK).enumerate().try_for_each(|(c, out)| {
            let range = c * CHUNK..c * CHUNK + out.len();
            let part: Vec<&[f32]> =
                refs.iter().map(|col| if col.is_empty() { *col } else { &col[range.clone()] }).collect();
            rrf.eval_lights_batch(&part, lights, out)
        })?;
        for (&p, ind) in idx.iter().zip(indirect) {
            pixels[p] += ind;
        }
    }
    timing.rrf = t.elapsed().as_secs_f64();
    let image = Image::from_pixels(gbuffer.width, gbuffer.height, pixels)?;
    Ok(RrfFrame { image, timing, missing })
}

/// The raw RRF inputs of the pixels `idx`, structure of arrays; the light
/// columns are left empty (each light fills them).
fn gather(scene: &Scene, gbuffer: &GBuffer, idx: &[usize], layout: Layout) -> Vec<Vec<f32>> {
    let dim = layout.dim();
    let mut columns = vec![Vec::with_capacity(idx.len()); dim];
    for &p in idx {
        let Some(sp) = &gbuffer.points[p] else { continue };
        let v = gbuffer.view[p];
        let params = scene.params(sp.material);
        for (k, col) in columns.iter_mut().enumerate() {
            let x = match k {
                0..3 => sp.p[k],
                3..6 => v[k - 3],
                6..9 => continue,
                9..12 => sp.ns[k - 9],
                _ => params.get(k - Layout::PARAMS).copied().unwrap_or(0.0),
            };
            col.push(x);
        }
    }
    columns
}

/// Traces the G-buffer and shades it: a whole RRF render of `camera`'s view.
///
/// # Errors
/// As [`shade`].
pub fn render_rrf(
    scene: &Scene,
    camera: &PinholeCamera,
    model: &SceneRrf,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, PipelineError> {
    traced(scene, camera, |gbuffer| shade(scene, gbuffer, model, lights, mode))
}

/// Traces the G-buffer, shades it with `shade`, and adds the tracing time
/// to the frame's timing (shared by the CPU and GPU renders).
pub(crate) fn traced<E>(
    scene: &Scene,
    camera: &PinholeCamera,
    shade: impl FnOnce(&GBuffer) -> Result<RrfFrame, E>,
) -> Result<RrfFrame, E> {
    let t = Instant::now();
    let gbuffer = GBuffer::trace(scene, camera);
    let gbuffer_secs = t.elapsed().as_secs_f64();
    let mut frame = shade(&gbuffer)?;
    frame.timing.gbuffer = gbuffer_secs;
    Ok(frame)
}

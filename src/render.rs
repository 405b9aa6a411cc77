//! Rendering with an RRF as a renderer does: a G-buffer of visible points,
//! the direct term from the scene's lights, and the indirect term from the
//! model (DESIGN §1: `L = direct + Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)`), the
//! last on the CPU ([`SceneRrf`]) or, with the `gpu` feature, on the GPU
//! ([`crate::gpu::GpuRrf`]).

use std::collections::BTreeMap;
use std::time::Instant;

use glam::Vec3;
use rayon::prelude::*;
use rrf_core::{CoreError, Layout, MAX_WIDTH, PointLight, SceneRrf};
use rrf_scene::{GBuffer, Image, PinholeCamera, Scene, SceneError};

/// What an RRF render computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RrfMode {
    /// Direct light plus the RRF's indirect light.
    Full,
    /// The RRF's indirect light alone.
    Indirect,
}

/// Seconds spent in each part of an RRF render.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RrfTiming {
    /// Tracing the G-buffer (primary rays).
    pub gbuffer: f64,
    /// Direct light (shadow rays), zero in [`RrfMode::Indirect`].
    pub direct: f64,
    /// The RRF's indirect term for every pixel and light (on the GPU: the
    /// round trip of upload, dispatch and read-back).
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

/// Why an RRF render failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// The model does not fit the scene (its material parameters), or the
    /// batch evaluation refused its input.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The image could not be assembled.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The GPU failed.
    #[cfg(feature = "gpu")]
    #[error(transparent)]
    Gpu(#[from] rrf_gpu::GpuError),
}

/// An evaluator of the RRF's indirect term over a G-buffer: [`SceneRrf`]
/// on the CPU, [`crate::gpu::GpuRrf`] on the GPU.
pub trait IndirectTerm {
    /// The material parameters per point the model reads.
    fn n_p(&self) -> usize;

    /// Whether the model has an RRF for `object`.
    fn has_object(&self, object: u32) -> bool;

    /// `Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)` for every pixel of `gbuffer`
    /// ([`GBuffer::inputs`]), 0 where it sees no geometry or its object has
    /// no model.
    ///
    /// # Errors
    /// What the evaluator reports.
    fn indirect(&self, scene: &Scene, gbuffer: &GBuffer, lights: &[PointLight]) -> Result<Vec<Vec3>, RenderError>;
}

/// Pixels evaluated per batch call: the split over the rayon pool.
const CHUNK: usize = 4096;

impl IndirectTerm for SceneRrf {
    fn n_p(&self) -> usize {
        self.layout().n_p()
    }

    fn has_object(&self, object: u32) -> bool {
        self.get(object).is_some()
    }

    /// Per object, its pixels' raw inputs as structure of arrays
    /// ([`Layout::assemble`] without the light, which each light fills in)
    /// through [`rrf_core::Rrf::eval_lights_batch`], split over the rayon
    /// pool.
    fn indirect(&self, scene: &Scene, gbuffer: &GBuffer, lights: &[PointLight]) -> Result<Vec<Vec3>, RenderError> {
        let layout = self.layout();
        let light = Layout::LIGHT..Layout::LIGHT + 3;
        // Per object with a model: its pixels, and their inputs by column.
        type Group = (Vec<usize>, Vec<Vec<f32>>);
        let mut groups: BTreeMap<u32, Group> = BTreeMap::new();
        let mut raw = [0.0; MAX_WIDTH];
        for p in 0..gbuffer.len() {
            let Some(x) = gbuffer.inputs(scene, p) else { continue };
            if self.get(x.object).is_none() {
                continue;
            }
            let (idx, columns) = groups.entry(x.object).or_insert_with(|| (Vec::new(), vec![Vec::new(); layout.dim()]));
            idx.push(p);
            layout.assemble(x.x_p, x.v, Vec3::ZERO, x.n, x.a, &mut raw);
            for (k, col) in columns.iter_mut().enumerate().filter(|(k, _)| !light.contains(k)) {
                col.push(raw[k]);
            }
        }
        let mut pixels = vec![Vec3::ZERO; gbuffer.len()];
        for (object, (idx, columns)) in groups {
            let Some(rrf) = self.get(object) else { continue };
            let mut indirect = vec![Vec3::ZERO; idx.len()];
            indirect.par_chunks_mut(CHUNK).enumerate().try_for_each(|(c, out)| {
                let range = c * CHUNK..c * CHUNK + out.len();
                let part: Vec<&[f32]> =
                    columns.iter().map(|col| if col.is_empty() { &col[..] } else { &col[range.clone()] }).collect();
                rrf.eval_lights_batch(&part, lights, out)
            })?;
            for (&p, ind) in idx.iter().zip(indirect) {
                pixels[p] = ind;
            }
        }
        Ok(pixels)
    }
}

#[cfg(feature = "gpu")]
impl IndirectTerm for rrf_gpu::GpuRrf {
    fn n_p(&self) -> usize {
        self.model().n_p()
    }

    fn has_object(&self, object: u32) -> bool {
        rrf_gpu::GpuRrf::has_object(self, object)
    }

    /// [`gpu_pixels`], evaluated in one round trip.
    fn indirect(&self, scene: &Scene, gbuffer: &GBuffer, lights: &[PointLight]) -> Result<Vec<Vec3>, RenderError> {
        Ok(self.eval(&gpu_pixels(scene, gbuffer, self.model().n_p()), lights)?.0)
    }
}

/// The pixels' RRF inputs ([`GBuffer::inputs`]) packed as the GPU shader
/// reads them, for a model with `n_p` material parameters.
#[cfg(feature = "gpu")]
#[must_use]
pub fn gpu_pixels(scene: &Scene, gbuffer: &GBuffer, n_p: usize) -> rrf_gpu::GpuInput {
    let mut input = rrf_gpu::GpuInput::pixels(n_p);
    input.reserve(gbuffer.len());
    for p in 0..gbuffer.len() {
        match gbuffer.inputs(scene, p) {
            Some(x) => input.push_pixel(Some(x.object), x.x_p, x.v, x.n, x.a),
            None => input.push_pixel(None, Vec3::ZERO, Vec3::ZERO, Vec3::ZERO, &[]),
        }
    }
    input
}

/// Shades a G-buffer: the direct term with the scene's BRDFs (in
/// [`RrfMode::Full`]) plus `model`'s indirect term, under `lights`. Pixels
/// whose object has no model get no indirect light and are counted in
/// [`RrfFrame::missing`].
///
/// # Errors
/// [`RenderError::Core`] when the model's material parameters are not the
/// scene's, and the evaluator's errors.
pub fn shade(
    scene: &Scene,
    gbuffer: &GBuffer,
    model: &impl IndirectTerm,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, RenderError> {
    let n_p = scene.layout().n_p();
    if model.n_p() != n_p {
        return Err(CoreError::DimensionMismatch {
            what: "material parameters per point (n_p) of the model and the scene".into(),
            expected: model.n_p(),
            found: n_p,
        }
        .into());
    }
    let mut timing = RrfTiming::default();
    let t = Instant::now();
    let direct = match mode {
        RrfMode::Full => Some(gbuffer.direct(scene, lights)),
        RrfMode::Indirect => None,
    };
    timing.direct = if direct.is_some() { t.elapsed().as_secs_f64() } else { 0.0 };
    let t = Instant::now();
    let mut pixels = model.indirect(scene, gbuffer, lights)?;
    timing.rrf = t.elapsed().as_secs_f64();
    if let Some(direct) = direct {
        for (px, d) in pixels.iter_mut().zip(direct) {
            *px += d;
        }
    }
    let missing = gbuffer.points().iter().flatten().filter(|sp| !model.has_object(sp.object)).count();
    let image = Image::from_pixels(gbuffer.width(), gbuffer.height(), pixels)?;
    Ok(RrfFrame { image, timing, missing })
}

/// Traces the G-buffer and shades it ([`shade`]): a whole RRF render of
/// `camera`'s view, timed part by part.
///
/// # Errors
/// As [`shade`].
pub fn render_rrf(
    scene: &Scene,
    camera: &PinholeCamera,
    model: &impl IndirectTerm,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, RenderError> {
    let t = Instant::now();
    let gbuffer = GBuffer::trace(scene, camera);
    let gbuffer_secs = t.elapsed().as_secs_f64();
    let mut frame = shade(scene, &gbuffer, model, lights, mode)?;
    frame.timing.gbuffer = gbuffer_secs;
    Ok(frame)
}

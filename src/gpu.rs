//! The RRF on the GPU through wgpu (feature `gpu`): the model's generated
//! WGSL ([`rrf_core::WgslModel`]) in a compute shader with one invocation
//! per pixel.
//!
//! [`GpuRrf`] owns a device, the model buffer and the pipelines.
//! [`GpuRrf::eval`] evaluates a G-buffer ([`GpuInput`]) under point
//! lights; [`render_rrf_gpu`] is [`crate::render_rrf`] with the RRF term on
//! the GPU (the direct term stays on the CPU: it is [`crate::shade`]'s). [`GpuRrf::eval_dataset`] evaluates samples that each
//! have their own light, for comparing with [`rrf_core::SceneRrf::eval`].
//!
//! ```no_run
//! use rrf::gpu::{GpuInput, GpuRrf};
//! use rrf::glam::Vec3;
//! use rrf::{PointLight, SceneRrf};
//! use rrf_core::Tanh;
//!
//! let model = SceneRrf::load("model.rrf")?;
//! let gpu = GpuRrf::new(&model, Tanh::Fast)?;
//! println!("{}", gpu.adapter_summary());
//! let mut pixels = GpuInput::pixels(model.layout().n_p());
//! pixels.push_pixel(Some(0), Vec3::new(0.1, -1.0, 0.3), Vec3::Y, Vec3::Y, &[0.7; 3]);
//! let lights = [PointLight { position: Vec3::new(0.0, 0.9, 0.0), intensity: Vec3::splat(10.0) }];
//! let (rgb, timing) = gpu.eval(&pixels, &lights)?;
//! println!("{:?} in {:.3} ms", rgb[0], 1e3 * timing.dispatch.dispatch_wall);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! # Agreement with the CPU
//! See [`Agreement`] for the tolerance and why: with [`rrf_core::Tanh::Fast`]
//! GPU and CPU differ only by rounding (fused multiply-adds, the GPU's
//! division, the f32 light sum).

mod device;
mod input;
mod tolerance;

pub use device::{DispatchTiming, GpuFrame, GpuRrf, GpuTiming};
pub use input::{GpuInput, NO_GEOMETRY};
pub use tolerance::{Agreement, RELATIVE_TOLERANCE, TINY_FRACTION, compare};

use std::time::Instant;

use glam::Vec3;
use rrf_core::{CoreError, PointLight, SceneRrf};
use rrf_scene::{Image, PinholeCamera, Scene, SceneError};

use crate::{GBuffer, PipelineError, RrfFrame, RrfMode, RrfTiming, shade};

/// What can go wrong on the GPU path.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter at all (no GPU and no software driver).
    #[error(
        "no GPU adapter: {reason} (without a GPU on Linux, install Mesa's software Vulkan driver: \
         apt-get install mesa-vulkan-drivers libvulkan1)"
    )]
    NoAdapter {
        /// wgpu's reason.
        reason: String,
    },
    /// The adapter refused to open a device.
    #[error("adapter {adapter}: cannot open a device: {reason}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        reason: String,
    },
    /// wgpu reported a validation or out-of-memory error.
    #[error("GPU error while {during}: {reason}")]
    Gpu {
        /// What was being done.
        during: &'static str,
        /// wgpu's message.
        reason: String,
    },
    /// A buffer exceeds what the adapter can allocate or bind.
    #[error("{what} needs {bytes} bytes, more than the adapter's limit of {limit} bytes")]
    TooLarge {
        /// Which buffer.
        what: &'static str,
        /// Bytes needed.
        bytes: u64,
        /// The adapter's limit.
        limit: u64,
    },
    /// An input does not fit the model.
    #[error("{what}: the model has {expected}, the input {found}")]
    Mismatch {
        /// What differs.
        what: &'static str,
        /// The model's value.
        expected: usize,
        /// The input's value.
        found: usize,
    },
    /// The model could not be turned into WGSL.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// The image could not be assembled.
    #[error(transparent)]
    Scene(#[from] SceneError),
}

/// [`crate::shade`] with the RRF term evaluated on the GPU: the direct term
/// is `shade`'s own (it runs `shade` with a model of no objects), plus
/// `Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)` from `gpu`. `timing.rrf` is the GPU
/// round trip (upload, dispatch, read-back).
///
/// # Errors
/// [`GpuError::Mismatch`] when the model's `n_p` is not the scene's, and
/// the GPU errors of [`GpuRrf::eval`].
pub fn shade_gpu(
    scene: &Scene,
    gbuffer: &GBuffer,
    gpu: &GpuRrf,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, GpuError> {
    let n_p = gpu.model().n_p();
    if scene.layout().n_p() != n_p {
        return Err(GpuError::Mismatch {
            what: "material parameters per point (n_p)",
            expected: n_p,
            found: scene.layout().n_p(),
        });
    }
    let (mut pixels, mut timing) = match mode {
        RrfMode::Full => {
            let no_objects = SceneRrf::new(scene.layout(), [])?;
            let direct = shade(scene, gbuffer, &no_objects, lights, RrfMode::Full).map_err(|e| match e {
                PipelineError::Core(e) => GpuError::Core(e),
                other => GpuError::Gpu { during: "shading the direct term", reason: other.to_string() },
            })?;
            let timing = RrfTiming { direct: direct.timing.direct, ..RrfTiming::default() };
            (direct.image.pixels().to_vec(), timing)
        }
        RrfMode::Indirect => (vec![Vec3::ZERO; gbuffer.points.len()], RrfTiming::default()),
    };
    let t = Instant::now();
    let input = GpuInput::from_gbuffer(scene, gbuffer, n_p);
    let (indirect, _) = gpu.eval(&input, lights)?;
    for (px, ind) in pixels.iter_mut().zip(indirect) {
        *px += ind;
    }
    timing.rrf = t.elapsed().as_secs_f64();
    let missing = gbuffer.points.iter().flatten().filter(|sp| !gpu.has_object(sp.object)).count();
    let image = Image::from_pixels(gbuffer.width, gbuffer.height, pixels)?;
    Ok(RrfFrame { image, timing, missing })
}

/// [`crate::render_rrf`] with the RRF term on the GPU ([`shade_gpu`]).
///
/// # Errors
/// As [`shade_gpu`].
pub fn render_rrf_gpu(
    scene: &Scene,
    camera: &PinholeCamera,
    gpu: &GpuRrf,
    lights: &[PointLight],
    mode: RrfMode,
) -> Result<RrfFrame, GpuError> {
    crate::render::traced(scene, camera, |gbuffer| shade_gpu(scene, gbuffer, gpu, lights, mode))
}

//! Radiance regression functions on the GPU through wgpu: the model's
//! generated WGSL ([`rrf_core::wgsl::WgslModel`]) in a compute shader with one
//! invocation per pixel, on the application's own `wgpu::Device` or on one
//! this crate opens.
//!
//! [`GpuRrf`] holds the model buffer and the pipelines on a device.
//! [`GpuRrf::eval`] evaluates G-buffer pixels ([`GpuInput::pixels`] and
//! [`GpuInput::push_pixel`]) under point lights,
//! `Σ_k I_k ⊙ Φ(x_p, v, l_k, n, a)`; [`GpuRrf::eval_dataset`] evaluates
//! samples that each have their own light, for comparing with
//! [`rrf_core::SceneRrf::eval`]. A renderer that already has a device
//! passes it to [`GpuRrf::new`]; [`open_default_device`] opens one.
//!
//! ```no_run
//! use rrf_core::glam::Vec3;
//! use rrf_core::{PointLight, SceneRrf, Tanh};
//! use rrf_gpu::{GpuInput, GpuRrf, open_default_device};
//!
//! let model = SceneRrf::load("model.rrf")?;
//! let (device, queue) = open_default_device()?; // or the application's own
//! let gpu = GpuRrf::new(&device, &queue, &model, Tanh::Fast)?;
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
//!
//! # Dependencies
//! `rrf-core` (with its `wgsl` feature), `wgpu` 30 (Vulkan, Metal, DX12),
//! `pollster`, `glam` and `thiserror`: no training, scene or thread-pool
//! crates.

mod device;
mod input;
mod tolerance;

pub use device::{DispatchTiming, GpuFrame, GpuRrf, GpuTiming, open_default_device, open_device};
pub use input::{GpuInput, NO_GEOMETRY};
pub use tolerance::{Agreement, RELATIVE_TOLERANCE, TINY_FRACTION, compare};

use rrf_core::CoreError;

/// What can go wrong on the GPU path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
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
    /// A buffer exceeds what the device can allocate or bind.
    #[error("{what} needs {bytes} bytes, more than the device's limit of {limit} bytes")]
    TooLarge {
        /// Which buffer.
        what: &'static str,
        /// Bytes needed.
        bytes: u64,
        /// The device's limit.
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
    /// Records of the wrong kind were pushed into a [`GpuInput`] (a sample
    /// into G-buffer pixels, or a pixel into samples).
    #[error("{count} {pushed} record(s) pushed into an input of {input}")]
    WrongRecord {
        /// How many.
        count: usize,
        /// What was pushed: "pixel" or "sample".
        pushed: &'static str,
        /// What the input holds: "pixels" or "samples".
        input: &'static str,
    },
    /// The model could not be turned into WGSL.
    #[error(transparent)]
    Core(#[from] CoreError),
}

//! Where the generated WGSL binds its buffers, and which `tanh` it uses.

use crate::tanh::Tanh;

/// Where the generated module binds its buffers, and which `tanh` it uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct WgslOptions {
    /// Bind group of the buffers.
    pub group: u32,
    /// Binding of the model buffer (`var<storage, read> rrf_model: array<u32>`).
    pub model_binding: u32,
    /// Binding of the light buffer (`var<storage, read> rrf_lights:
    /// array<RrfLight>`, see [`super::lights_to_bytes`]); `None` leaves out the
    /// buffer and `rrf_eval_lights`.
    pub lights_binding: Option<u32>,
    /// The hidden layers' `tanh` (see the module documentation); every
    /// object uses it, whatever its [`crate::Rrf::options`].
    pub tanh: Tanh,
}

impl Default for WgslOptions {
    /// Group 0, the model at binding 0, the lights at binding 1,
    /// [`Tanh::Fast`].
    fn default() -> Self {
        Self { group: 0, model_binding: 0, lights_binding: Some(1), tanh: Tanh::Fast }
    }
}

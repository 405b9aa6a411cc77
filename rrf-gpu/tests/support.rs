//! What the GPU tests share: the model on whatever adapter exists, and
//! models evaluating in a chosen arithmetic on the CPU.

#![allow(dead_code, clippy::print_stderr)]

use std::sync::OnceLock;

use rrf_core::{Arithmetic, EvalOptions, SceneRrf, Tanh};
use rrf_gpu::{GpuError, GpuRrf, open_default_device};

/// `scene` with every object evaluating on the CPU in `arithmetic`.
pub fn in_arithmetic(scene: &SceneRrf, arithmetic: Arithmetic) -> SceneRrf {
    scene.clone().with_options(EvalOptions { arithmetic, ..EvalOptions::default() })
}

/// Says why a GPU test does not run, and fails it instead when the
/// environment variable `RRF_REQUIRE_GPU` is set (CI sets it where it has
/// installed a driver), so that the GPU tests cannot silently stop running.
pub fn skip(why: &str) {
    assert!(std::env::var_os("RRF_REQUIRE_GPU").is_none(), "RRF_REQUIRE_GPU is set, but {why}");
    eprintln!("SKIPPED: {why}");
}

/// The model on the GPU; `None` (after saying why) when no adapter exists.
pub fn gpu(model: &SceneRrf, tanh: Tanh) -> Option<GpuRrf> {
    let (device, queue) = match open_default_device() {
        Ok(dq) => dq,
        Err(GpuError::NoAdapter { reason }) => {
            skip(&format!("no GPU adapter ({reason}); install mesa-vulkan-drivers libvulkan1 to run on llvmpipe"));
            return None;
        }
        Err(e) => panic!("GPU setup failed: {e}"),
    };
    let g = GpuRrf::new(&device, &queue, model, tanh).unwrap_or_else(|e| panic!("GPU setup failed: {e}"));
    static SAID: OnceLock<()> = OnceLock::new();
    SAID.get_or_init(|| eprintln!("GPU tests on {}", g.adapter_summary()));
    Some(g)
}

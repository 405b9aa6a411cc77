//! RRF renders of the Cornell box with the indirect term on the GPU
//! against the same renders on the CPU, on whatever adapter exists (Mesa's
//! llvmpipe in CI; skipped, saying so, only when there is none).
#![cfg(feature = "gpu")]
#![allow(clippy::print_stderr)]

#[path = "../rrf-gpu/tests/support.rs"]
mod support;

use std::path::PathBuf;
use std::time::Duration;

use rrf::glam::Vec3;
use rrf::gpu::{RELATIVE_TOLERANCE, compare};
use rrf::rrf_core::{Arithmetic, Tanh};
use rrf::rrf_scene::{ExtractSettings, SceneFile, SphereMethod, extract_scene};
use rrf::rrf_train::LevenbergMarquardt;
use rrf::{GBuffer, PointLight, RrfMode, SceneRrf, TrainConfig, shade, train_scene};
use support::{gpu, in_arithmetic};

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell/scene.json")
}

/// A small Cornell box model trained in-process: the default architecture
/// (20, 10 hidden), one leaf per object, a few LM iterations on noisy
/// samples (the GPU must reproduce the model, whatever its quality).
fn cornell_model(file: &SceneFile) -> SceneRrf {
    let settings = ExtractSettings { dirs: 48, spp: 2, seed: 3, ..ExtractSettings::default() };
    let (samples, _) = extract_scene(file, 256, SphereMethod::Marsaglia, &settings, &|_| {}).unwrap();
    let mut config = TrainConfig { samples_per_weight: 1, ..TrainConfig::default() };
    config.build.max_depth = 0;
    config.build.time_budget = Some(Duration::from_secs(30));
    config.leaf = config.leaf.with_solver(LevenbergMarquardt::new().with_fallback(None).with_max_iterations(8));
    train_scene(&samples, &config, &|_| {}).unwrap().0
}

/// The Cornell box through its camera: the GPU render (`rrf render --model
/// … --gpu`'s path) against the CPU render, the whole image and the RRF
/// term alone, with the scene's light and with four lights.
#[test]
fn cornell_renders_agree_with_the_cpu() {
    let mut file = SceneFile::load(cornell()).unwrap();
    let model = cornell_model(&file);
    let Some(gpu) = gpu(&model, Tanh::Fast) else { return };
    let camera = file.camera.with_size(64, 64).unwrap();
    let scene_lights = file.scene.lights().to_vec();
    let four: Vec<PointLight> = [[0.3, 0.6, -0.2], [-0.5, 0.0, 0.4], [0.5, -0.55, -0.45], [0.0, 0.0, 0.0]]
        .into_iter()
        .map(|p| PointLight { position: Vec3::from_array(p), intensity: Vec3::new(10.0, 8.0, 6.0) })
        .collect();
    for lights in [scene_lights, four] {
        file.scene.set_lights(lights.clone()).unwrap();
        let gbuffer = GBuffer::trace(&file.scene, &camera);
        for mode in [RrfMode::Indirect, RrfMode::Full] {
            let on_gpu = shade(&file.scene, &gbuffer, &gpu, &lights, mode).unwrap();
            for arithmetic in [Arithmetic::Separate, Arithmetic::Fused] {
                let cpu = shade(&file.scene, &gbuffer, &in_arithmetic(&model, arithmetic), &lights, mode).unwrap();
                assert_eq!(on_gpu.missing, cpu.missing);
                let agreement = compare(on_gpu.image.pixels(), cpu.image.pixels());
                eprintln!("Cornell, {} light(s), {mode:?}, vs CPU {arithmetic:?}: {agreement:?}", lights.len());
                assert!(agreement.within(RELATIVE_TOLERANCE), "{} lights, {mode:?}: {agreement:?}", lights.len());
                assert!(agreement.peak > 0.0);
            }
        }
    }
}

//! The RRF on the GPU against the CPU `eval`, on whatever adapter exists
//! (Mesa's llvmpipe in CI). Skips, saying so, only when there is no adapter
//! at all.
//!
//! Each comparison is made against the CPU in both arithmetics
//! (`Arithmetic::Separate` and `Fused`), with `Tanh::Fast`, within
//! [`rrf_gpu::RELATIVE_TOLERANCE`] (whose documentation gives the measured
//! differences and why). Run with `-- --nocapture` to see them.
#![allow(clippy::print_stderr)]

#[path = "../../rrf-core/tests/common/mod.rs"]
mod common;
mod support;

use common::{Gen, random_dataset, random_scene, with_anchors};
use proptest::prelude::*;
use rrf_core::glam::Vec3;
use rrf_core::{Arithmetic, EvalOptions, PointLight, Tanh};
use rrf_gpu::{GpuError, GpuInput, RELATIVE_TOLERANCE, compare};
use support::{gpu, in_arithmetic};

fn light(g: &mut Gen) -> PointLight {
    PointLight {
        position: Vec3::new(g.range(-1.5, 1.5), g.range(-1.5, 1.5), g.range(-1.5, 1.5)),
        intensity: Vec3::new(g.range(0.0, 10.0), g.range(0.0, 10.0), g.range(0.0, 10.0)),
    }
}

/// A pixel as the CPU evaluates it: object, `[x_p, v, n]`, `a`.
type Pixel = (Option<u32>, [Vec3; 3], Vec<f32>);

/// Random G-buffer pixels: some without geometry, some of objects without
/// a model, the rest inside and around the models' training ranges.
fn random_pixels(seed: u64, n_p: usize, objects: u32, len: usize) -> (GpuInput, Vec<Pixel>) {
    let mut g = Gen::new(seed);
    let mut input = GpuInput::pixels(n_p);
    let mut pixels = Vec::with_capacity(len);
    for _ in 0..len {
        let object = match g.below(10) {
            0 => None,
            _ => Some(3 * g.below(objects as usize + 1) as u32),
        };
        let mut v3 = || Vec3::new(g.range(-1.5, 1.5), g.range(-1.5, 1.5), g.range(-1.5, 1.5));
        let geometry = [v3(), v3(), v3()];
        let a: Vec<f32> = (0..n_p).map(|_| g.range(-1.5, 1.5)).collect();
        input.push_pixel(object, geometry[0], geometry[1], geometry[2], &a);
        pixels.push((object, geometry, a));
    }
    (input, pixels)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Random architectures (1 to 3 hidden layers of 1 to 24 units, random
    /// masks and kd-trees), n_p 0..=4, 1 to 4 objects (every other one with
    /// a view anchor): `rrf_eval` per
    /// sample against `SceneRrf::eval`, and `rrf_eval_lights` for 1 and 4
    /// lights against `SceneRrf::eval_lights`.
    #[test]
    fn random_models_agree_with_the_cpu(seed in any::<u64>(), n_p in 0usize..=4, objects in 1u32..=4) {
        // Objects 3 and 9 read the direction toward a view anchor in place of `v`.
        let scene = with_anchors(random_scene(seed, n_p, objects), seed);
        let Some(gpu) = gpu(&scene, Tanh::Fast) else { return Ok(()) };
        let data = random_dataset(seed ^ 1, n_p, 3000, Some(objects));
        let (input, pixels) = random_pixels(seed ^ 2, n_p, objects, 2000);
        // Against the CPU in both arithmetics: the shader's `a * b + c` is
        // fused or not as the GPU's compiler decides.
        for arithmetic in [Arithmetic::Separate, Arithmetic::Fused] {
            let scene = in_arithmetic(&scene, arithmetic);
            let cpu = scene.predict(&data).unwrap();
            let agreement = compare(&gpu.eval_dataset(&data).unwrap(), &cpu);
            eprintln!(
                "random model n_p {n_p}, {objects} object(s), rrf_eval vs CPU {arithmetic:?}: max relative {:.2e}",
                agreement.max_relative
            );
            prop_assert!(agreement.within(RELATIVE_TOLERANCE), "rrf_eval: {agreement:?}");

            let mut g = Gen::new(seed ^ 3);
            for count in [1, 4] {
                let lights: Vec<PointLight> = (0..count).map(|_| light(&mut g)).collect();
                let cpu: Vec<Vec3> = pixels
                    .iter()
                    .map(|(object, [x_p, v, n], a)| {
                        object.and_then(|o| scene.eval_lights(o, *x_p, *v, *n, a, &lights)).unwrap_or(Vec3::ZERO)
                    })
                    .collect();
                let (rgb, _) = gpu.eval(&input, &lights).unwrap();
                let agreement = compare(&rgb, &cpu);
                eprintln!(
                    "random model, {count} light(s), vs CPU {arithmetic:?}: max relative {:.2e}",
                    agreement.max_relative
                );
                prop_assert!(agreement.within(RELATIVE_TOLERANCE), "{count} lights: {agreement:?}");
            }
        }
    }
}

/// Objects with a view anchor read the direction toward it on the GPU too:
/// the same values as the CPU whatever `v` is given, and different ones from
/// the same networks reading `v`.
#[test]
fn anchored_objects_agree_with_the_cpu() {
    let n_p = 2;
    let (seed, scene) = (0..64)
        .map(|seed| (seed, with_anchors(random_scene(seed, n_p, 2), seed)))
        .find(|(_, s)| s.get(3).is_some_and(|r| r.view_anchor().is_some()))
        .expect("a seed whose object 3 gets an anchor");
    let plain = random_scene(seed, n_p, 2);
    let Some(gpu) = gpu(&scene, Tanh::Fast) else { return };
    let data = random_dataset(seed ^ 1, n_p, 2000, Some(2));
    for arithmetic in [Arithmetic::Separate, Arithmetic::Fused] {
        let cpu = in_arithmetic(&scene, arithmetic).predict(&data).unwrap();
        let agreement = compare(&gpu.eval_dataset(&data).unwrap(), &cpu);
        eprintln!("anchored model vs CPU {arithmetic:?}: max relative {:.2e}", agreement.max_relative);
        assert!(agreement.within(RELATIVE_TOLERANCE), "{agreement:?}");
        let reads_v =
            compare(&gpu.eval_dataset(&data).unwrap(), &in_arithmetic(&plain, arithmetic).predict(&data).unwrap());
        assert!(!reads_v.within(RELATIVE_TOLERANCE), "the anchor changed nothing: {reads_v:?}");
    }
}

/// NaN and infinite inputs follow the CPU's rules (NaN reads as the low end
/// of a range and goes above at splits; ±inf clamps), and an empty input or
/// no lights give nothing or zeros.
#[test]
fn special_inputs_and_empty_frames() {
    let n_p = 2;
    let scene = random_scene(77, n_p, 3);
    let Some(gpu) = gpu(&scene, Tanh::Fast) else { return };
    let mut g = Gen::new(78);
    let mut input = GpuInput::samples(n_p);
    let mut cpu = Vec::new();
    for i in 0..900 {
        let mut raw: Vec<f32> = (0..12 + n_p).map(|_| g.range(-1.5, 1.5)).collect();
        let at = g.below(raw.len());
        raw[at] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][i % 3];
        let v3 = |k: usize| Vec3::new(raw[k], raw[k + 1], raw[k + 2]);
        let object = 3 * g.below(3) as u32;
        input.push_sample(object, v3(0), v3(3), v3(6), v3(9), &raw[12..]);
        cpu.push(scene.eval(object, v3(0), v3(3), v3(6), v3(9), &raw[12..]).unwrap());
    }
    let (rgb, _) = gpu.eval(&input, &[]).unwrap();
    let agreement = compare(&rgb, &cpu);
    assert!(agreement.within(RELATIVE_TOLERANCE), "{agreement:?}");

    let (empty, _) = gpu.eval(&GpuInput::pixels(n_p), &[]).unwrap();
    assert!(empty.is_empty());
    let (pixels, _) = random_pixels(79, n_p, 3, 100);
    let (dark, _) = gpu.eval(&pixels, &[]).unwrap();
    assert_eq!(dark, vec![Vec3::ZERO; 100]);
    assert!(matches!(gpu.eval(&GpuInput::pixels(3), &[]), Err(GpuError::Mismatch { expected: 2, found: 3, .. })));
    // A sample pushed into pixels is not appended, and the input is refused.
    let (mut mixed, _) = random_pixels(80, n_p, 3, 10);
    mixed.push_sample(0, Vec3::ZERO, Vec3::Y, Vec3::Y, Vec3::Y, &[0.5; 2]);
    assert_eq!(mixed.len(), 10);
    let e = gpu.eval(&mixed, &[]).unwrap_err();
    assert!(matches!(e, GpuError::WrongRecord { count: 1, pushed: "sample", input: "pixels" }), "{e}");
}

/// With the builtin `tanh` the agreement depends on the implementation's
/// `tanh`; on llvmpipe it is measured and bounded loosely here, so that a
/// broken builtin path (or a wrong `tanh` branch) is still caught.
#[test]
fn builtin_tanh_is_close_on_this_adapter() {
    let scene = random_scene(91, 3, 3);
    let exact = scene.with_options(EvalOptions { tanh: Tanh::Exact, ..EvalOptions::default() });
    let Some(gpu) = gpu(&exact, Tanh::Exact) else { return };
    let data = random_dataset(92, 3, 3000, Some(3));
    let agreement = compare(&gpu.eval_dataset(&data).unwrap(), &exact.predict(&data).unwrap());
    eprintln!("builtin tanh on {}: {agreement:?}", gpu.adapter().name);
    assert!(agreement.within(1e-3), "{agreement:?}");
}

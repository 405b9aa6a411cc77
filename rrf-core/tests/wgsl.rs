//! The `wgsl` feature without a GPU: every generated module parses and
//! validates with naga (the WGSL front end of wgpu) in compute and fragment
//! shaders, and the buffer, decoded step by step as the shader does,
//! reproduces `Rrf::eval` bit for bit. The GPU itself is tested in the root
//! package's `tests/gpu.rs`.

mod common;

use common::{Gen, random_scene, with_anchors};
use proptest::prelude::*;
use rrf_core::glam::Vec3;
use rrf_core::{
    Arithmetic, Layout, SceneRrf, Tanh,
    model::fast_tanh,
    wgsl::{BUFFER_MAGIC, WgslModel, WgslOptions},
};

/// The module with a compute and a fragment entry point calling the
/// library's functions, as a renderer's shader would.
fn with_entry_points(model: &WgslModel) -> String {
    let o = model.options();
    let lights = if o.lights_binding.is_some() { " + rrf_eval_lights(object, p, p, p, a)" } else { "" };
    format!(
        "{lib}
@group({g}) @binding(0) var<storage, read_write> test_out: array<vec4<f32>>;

@compute @workgroup_size(64)
fn test_cs(@builtin(global_invocation_id) id: vec3<u32>) {{
    var a: array<f32, RRF_N_A>;
    a[0] = f32(id.y);
    let object = id.x % 7u;
    let p = vec3<f32>(f32(id.x), -0.5, 0.25);
    test_out[id.x] = vec4<f32>(rrf_eval(object, p, p, p, p, a){lights}, 1.0);
}}

@fragment
fn test_fs(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {{
    var a: array<f32, RRF_N_A>;
    let object = u32(pos.x) % 5u;
    let p = pos.xyz;
    return vec4<f32>(rrf_eval(object, p, p, p, p, a){lights}, 1.0);
}}
",
        lib = model.source(),
        g = o.group + 1,
    )
}

/// Parses and validates a module, with naga's diagnostic on failure.
fn validate(source: &str) -> Result<naga::Module, String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| e.emit_to_string(source))?;
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
        .validate(&module)
        .map_err(|e| e.emit_to_string(source))?;
    Ok(module)
}

fn check_module(model: &WgslModel) -> Result<(), String> {
    validate(model.source()).map_err(|e| format!("library alone: {e}"))?;
    let module = validate(&with_entry_points(model)).map_err(|e| format!("with entry points: {e}"))?;
    let stages: Vec<_> = module.entry_points.iter().map(|e| e.stage).collect();
    if stages != [naga::ShaderStage::Compute, naga::ShaderStage::Fragment] {
        return Err(format!("entry points {stages:?}"));
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random architectures (1 to 3 hidden layers of 1 to 24 units, random
    /// masks, kd-trees up to depth 3), n_p 0..=4, 1 to 6 objects, both
    /// `tanh`s, with and without the light buffer, at any binding.
    #[test]
    fn every_generated_module_validates(
        seed in any::<u64>(),
        n_p in 0usize..=4,
        objects in 1u32..=6,
        exact in any::<bool>(),
        lights in any::<bool>(),
        group in 0u32..4,
        binding in 0u32..8,
        anchored in any::<bool>(),
    ) {
        let scene = random_scene(seed, n_p, objects);
        let scene = if anchored { with_anchors(scene, seed) } else { scene };
        let options = WgslOptions {
            group,
            model_binding: binding,
            lights_binding: lights.then_some(binding + 1),
            tanh: if exact { Tanh::Exact } else { Tanh::Fast },
        };
        let model = WgslModel::new(&scene, &options).unwrap();
        let declaration = format!("@group({group}) @binding({binding}) var<storage, read> rrf_model");
        prop_assert!(model.source().contains(&declaration));
        prop_assert_eq!(model.source().contains("fn rrf_eval_lights("), lights);
        if let Err(e) = check_module(&model) {
            return Err(TestCaseError::fail(format!("{e}\n{}", model.source())));
        }
    }
}

#[test]
fn a_model_without_objects_validates() {
    for n_p in [0, 3] {
        let scene = SceneRrf::new(Layout::new(n_p).unwrap(), []).unwrap();
        let model = WgslModel::new(&scene, &WgslOptions::default()).unwrap();
        check_module(&model).unwrap();
    }
}

#[test]
fn the_source_names_its_constants_and_documents_the_layout() {
    let scene = random_scene(5, 3, 2);
    let model = WgslModel::new(&scene, &WgslOptions::default()).unwrap();
    let src = model.source();
    for needle in [
        "const RRF_N_P: u32 = 3u;",
        "const RRF_DIM: u32 = 15u;",
        "const RRF_OBJECT_COUNT: u32 = 2u;",
        &format!("const RRF_MAX_WIDTH: u32 = {}u;", model.max_width()),
        "// Buffer layout",
        "fn rrf_tanh(x: f32) -> f32",
        "RRF_TANH_ALPHA4",
        "RRF_TANH_BETA3",
        "fn rrf_eval(object: u32, x_p: vec3<f32>, v: vec3<f32>, l: vec3<f32>, n: vec3<f32>, a: array<f32, RRF_N_A>) -> vec3<f32>",
    ] {
        assert!(src.contains(needle), "no {needle:?} in\n{src}");
    }
    let exact = WgslModel::new(&scene, &WgslOptions { tanh: Tanh::Exact, ..WgslOptions::default() }).unwrap();
    assert!(exact.source().contains("return tanh(clamp(x, -9.100000381469727, 9.100000381469727));"));
    assert_eq!(model.words(), exact.words(), "the buffer does not depend on the tanh");
    assert_eq!(model.words()[0], BUFFER_MAGIC);
}

/// `rrf_eval` transcribed from the generated WGSL (`eval.wgsl`) into Rust,
/// reading only the buffer: the same operations in the same order (the
/// multiply-adds rounded as the CPU's native [`Arithmetic`] does), so that
/// with `fast_tanh` it must give `Rrf::eval`'s bits exactly.
fn buffer_eval(w: &[u32], object: u32, raw: &[f32]) -> Vec3 {
    let f = |i: usize| f32::from_bits(w[i]);
    let (count, objects, nodes) = (w[3] as usize, w[4] as usize, w[5] as usize);
    let Some(slot) = (0..count).find(|&k| w[objects + 2 * k] == object) else { return Vec3::ZERO };
    let mut node = w[objects + 2 * slot + 1] as usize;
    let leaf = loop {
        let at = nodes + 4 * node;
        if w[at] == u32::MAX {
            break w[at + 1] as usize;
        }
        let x = raw[w[at] as usize];
        node = if !x.is_nan() && x < f(at + 1) { w[at + 2] } else { w[at + 3] } as usize;
    };
    let (n_in, n_layers) = (w[leaf] as usize, w[leaf + 1] as usize);
    let (mask, norm) = (leaf + 4, leaf + 4 + n_in);
    let mut act: Vec<f32> = (0..n_in)
        .map(|k| {
            let x = raw[w[mask + k] as usize];
            if x.is_nan() { -1.0 } else { (f(norm + 2 * k) * (x - f(norm + 2 * k + 1)) + -1.0).clamp(-1.0, 1.0) }
        })
        .collect();
    let out_norm = norm + 2 * n_in;
    let mut layer = out_norm + 6;
    for l in 0..n_layers {
        let (width_in, width_out) = (w[layer] as usize, w[layer + 1] as usize);
        let (bias, spans) = (layer + 2, layer + 2 + width_out);
        let weights = spans + width_out;
        let next: Vec<f32> = (0..width_out)
            .map(|j| {
                let mut acc = f(bias + j);
                let (first, end) = ((w[spans + j] & 0xffff) as usize, ((w[spans + j] >> 16) as usize).min(width_in));
                for (k, &x) in act.iter().enumerate().take(end).skip(first) {
                    acc = Arithmetic::native().mul_add(f(weights + j * width_in + k), x, acc);
                }
                if l + 1 < n_layers { fast_tanh(acc, Arithmetic::native()) } else { acc }
            })
            .collect();
        act = next;
        layer = weights + width_out * width_in;
    }
    // The record's third word is the output encoding's code: z^(code + 1) with z = max(u, 0), left to right.
    let code = w[leaf + 2];
    let out = |c: usize| {
        let u = (act[c] - -1.0) / f(out_norm + c) + f(out_norm + 3 + c);
        if code == 0 {
            return u;
        }
        let z = u.max(0.0);
        (0..code).fold(z, |r, _| r * z)
    };
    Vec3::new(out(0), out(1), out(2))
}

#[test]
fn the_buffer_reproduces_cpu_eval_bit_for_bit() {
    for (seed, n_p, objects) in [(1u64, 0usize, 1u32), (2, 3, 4), (3, 4, 6), (4, 1, 2)] {
        let scene = random_scene(seed, n_p, objects);
        let model = WgslModel::new(&scene, &WgslOptions::default()).unwrap();
        let mut g = Gen::new(seed ^ 0xabc);
        for i in 0..2000 {
            let object = 3 * g.below(objects as usize + 1) as u32; // one id past the last has no model
            let mut raw: Vec<f32> = (0..12 + n_p).map(|_| g.range(-1.7, 1.7)).collect();
            if i % 97 == 0 {
                let at = g.below(raw.len());
                raw[at] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY][i % 3];
            }
            let v3 = |k: usize| Vec3::new(raw[k], raw[k + 1], raw[k + 2]);
            let cpu = scene.eval(object, v3(0), v3(3), v3(6), v3(9), &raw[12..]).unwrap_or(Vec3::ZERO);
            let buffer = buffer_eval(model.words(), object, &raw);
            assert_eq!(cpu.to_array().map(f32::to_bits), buffer.to_array().map(f32::to_bits), "sample {i}: {raw:?}");
        }
    }
}
/// The checks above can fail: naga rejects a module with a type error.
#[test]
fn validation_rejects_a_broken_module() {
    let model = WgslModel::new(&random_scene(5, 3, 2), &WgslOptions::default()).unwrap();
    assert!(validate(model.source()).is_ok());
    let broken = model.source().replace("return vec3<f32>(0.0);", "return 0.0;");
    assert!(validate(&broken).unwrap_err().contains("return"), "a scalar returned as vec3<f32>");
}

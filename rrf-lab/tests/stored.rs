//! The stored held-out references of the default preset
//! (`scenes/cornell/references/`): they match the preset's held-out renders
//! (same scene, camera, lights and tracer), and a fresh render agrees with
//! each of them within its noise, so a change of the path tracer or of the
//! preset that would make them stale fails here.
//!
//! The comparison is per block of 8×8 pixels: the fresh render is 16
//! independent parts of 32 paths, whose spread gives each block mean's
//! standard error (15 degrees of freedom), and the stored one's own noise
//! is added. With the renders unbiased, Σ z² over the 64 blocks has mean
//! about 64 · 15/13 = 74 and standard deviation about 17 (measured: 71–80
//! on the four configurations); the bound 160 is 5 of them above (a
//! false-failure rate below 1e-4 for a χ²-like sum; the seeds are fixed, so
//! the test is deterministic). Measured power: the stored image scaled by
//! 1.02 gives 161–483; 3 % over one 16×16 corner and 1 % over a quarter,
//! 90–160.

use rrf::PointLight;
use rrf::rrf_scene::{Image, Mode, PathTracer, PinholeCamera, PixelFilter, RenderSettings, Scene, SceneFile, render};
use rrf_lab::stored::{Stored, find_stored, read_manifest, reference_key};
use rrf_lab::{DemoConfig, held_out_configurations, measured_pixels};

const PARTS: usize = 16;
const PART_SPP: u32 = 32;
const BLOCK: u32 = 8;

/// Σ z² over the blocks of `fresh` parts against `stored` (noise `stored_noise`).
fn block_chi2(parts: &[Image], stored: &Image, stored_noise: f64, mask: &[bool]) -> (f64, usize) {
    let (w, h) = (stored.width(), stored.height());
    let block_sum = |img: &Image, bx: u32, by: u32| -> f64 {
        let mut s = 0.0;
        for y in by * BLOCK..((by + 1) * BLOCK).min(h) {
            for x in bx * BLOCK..((bx + 1) * BLOCK).min(w) {
                let i = (y * w + x) as usize;
                if mask[i] {
                    s += f64::from(img.pixels()[i].element_sum());
                }
            }
        }
        s
    };
    let (mut chi2, mut blocks) = (0.0, 0);
    for by in 0..h.div_ceil(BLOCK) {
        for bx in 0..w.div_ceil(BLOCK) {
            let sums: Vec<f64> = parts.iter().map(|p| block_sum(p, bx, by)).collect();
            let mean = sums.iter().sum::<f64>() / PARTS as f64;
            let var = sums.iter().map(|s| (s - mean) * (s - mean)).sum::<f64>() / (PARTS - 1) as f64;
            let se2 = var / PARTS as f64;
            let s = block_sum(stored, bx, by);
            if se2 <= 0.0 || s <= 0.0 {
                continue;
            }
            // The stored image's relative noise, applied to this block.
            let stored_se = stored_noise * s;
            chi2 += (mean - s) * (mean - s) / (se2 + stored_se * stored_se / 64.0);
            blocks += 1;
        }
    }
    (chi2, blocks)
}

/// The stored reference of `config`'s held-out render `name` (`scene` with
/// its lights set) through `filter`, at the paths a run asks for (a quarter
/// for the box filter), with a plausible noise.
fn stored_for(
    config: &DemoConfig,
    scene: &Scene,
    camera: &PinholeCamera,
    lights: &[PointLight],
    name: &str,
    filter: PixelFilter,
) -> Stored {
    let min_spp = if filter == PixelFilter::Box { config.reference_spp / 4 } else { config.reference_spp };
    let key = reference_key(scene, camera, lights, (Mode::Indirect, filter, PathTracer::default()));
    let stored = find_stored(config.scene.as_ref(), &key, min_spp, config.size).unwrap().unwrap_or_else(|| {
        panic!("{} {name} {filter:?}: no stored reference of this render (re-run the references example)", config.name)
    });
    assert!(stored.noise > 0.0 && stored.noise < 0.03, "{name}: noise {}", stored.noise);
    stored
}

#[test]
fn the_stored_references_are_the_default_presets_and_a_fresh_render_agrees() {
    let scene_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let config = DemoConfig::default_preset(scene_path);
    let manifest = read_manifest(config.scene.as_ref()).unwrap().expect("scenes/cornell/references/manifest.json");
    assert!(!manifest.made_by.is_empty());
    let file = SceneFile::load(&config.scene).unwrap();
    let camera = file.camera.with_size(config.size.0, config.size.1).unwrap();
    let mask = measured_pixels(&file.scene, &camera);
    let configurations = held_out_configurations(&config);
    assert_eq!(configurations.len(), 4);
    for (index, (name, lights)) in configurations.iter().enumerate() {
        let mut scene = file.scene.clone();
        scene.set_lights(lights.clone()).unwrap();
        for filter in [PixelFilter::Centre, PixelFilter::Box] {
            let stored = stored_for(&config, &scene, &camera, lights, name, filter);
            if filter == PixelFilter::Box {
                continue;
            }
            let parts: Vec<Image> = (0..PARTS)
                .map(|k| {
                    let settings = RenderSettings {
                        spp: PART_SPP,
                        mode: Mode::Indirect,
                        seed: 0xC4EC + 100 * index as u64 + k as u64,
                        filter,
                        ..Default::default()
                    };
                    render(&scene, &camera, &settings, &|_| {}).unwrap()
                })
                .collect();
            let (chi2, blocks) = block_chi2(&parts, &stored.image, stored.noise, &mask);
            assert!(blocks >= 50, "{name}: {blocks} blocks");
            assert!(chi2 < 160.0, "{name}: Σz² = {chi2:.1} over {blocks} blocks: the stored reference is stale");
        }
    }
    // A reference of another render has another key.
    let mut scene = file.scene.clone();
    scene.set_lights(configurations[1].1.clone()).unwrap();
    let other = reference_key(
        &scene,
        &camera,
        &configurations[1].1,
        (Mode::Indirect, PixelFilter::Centre, PathTracer::default()),
    );
    scene.set_lights(configurations[0].1.clone()).unwrap();
    let key = reference_key(
        &scene,
        &camera,
        &configurations[0].1,
        (Mode::Indirect, PixelFilter::Centre, PathTracer::default()),
    );
    assert_ne!(key, other);
    let tracer = PathTracer::default().with_light_connections(true);
    assert_ne!(
        key,
        reference_key(&scene, &camera, &configurations[0].1, (Mode::Indirect, PixelFilter::Centre, tracer))
    );
}

/// The quality preset's references (`references/quality/`) are stored
/// beside the default's, under their own keys and size, so a quality run
/// does not render them (a fresh render's comparison is the default's test
/// above: the same tracer and scene, at 96×96).
#[test]
fn the_quality_presets_references_are_stored_beside_the_defaults() {
    let scene_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let config = DemoConfig::quality(scene_path);
    let file = SceneFile::load(&config.scene).unwrap();
    let camera = file.camera.with_size(config.size.0, config.size.1).unwrap();
    let configurations = held_out_configurations(&config);
    for (name, lights) in &configurations {
        let mut scene = file.scene.clone();
        scene.set_lights(lights.clone()).unwrap();
        for filter in [PixelFilter::Centre, PixelFilter::Box] {
            let stored = stored_for(&config, &scene, &camera, lights, name, filter);
            assert_eq!((stored.image.width(), stored.image.height()), (96, 96));
        }
    }
    // Storing the quality preset kept the default's entries and names both commands.
    let manifest = read_manifest(config.scene.as_ref()).unwrap().unwrap();
    assert_eq!(manifest.references.len(), 16);
    assert!(manifest.made_by.contains("--preset default") && manifest.made_by.contains("--preset quality"));
}

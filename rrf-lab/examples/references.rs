//! Renders the held-out references of a preset once, at more paths than a
//! run affords, and stores them beside the scene (`references/`, the
//! default preset's at its top and every other preset's in a folder of its
//! name, `references/quality/`; read by every run whose held-out renders
//! they match: `DemoConfig::stored_references`).
//!
//! ```text
//! cargo run --release -p rrf-lab --example references -- [--preset default] [--spp 16384]
//! ```
//!
//! The pixel-centre indirect reference gets `--spp` paths, the box-filtered
//! one a quarter (as a run's). Each is the mean of two independent halves
//! whose difference gives its noise; the seeds are fixed (not the run's).

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rrf::rrf_scene::{Mode, PathTracer, PixelFilter, SceneFile};
use rrf_lab::stored::{StoredEntry, reference_key, store};
use rrf_lab::{DemoConfig, held_out_configurations, measured_pixels, render_reference};

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut preset = "default".to_owned();
    let mut spp: u32 = 16384;
    let mut i = 0;
    while i < args.len() {
        let value = args.get(i + 1).ok_or_else(|| format!("{} needs a value", args[i]))?;
        match args[i].as_str() {
            "--preset" => preset.clone_from(value),
            "--spp" => spp = value.parse().map_err(|_| format!("--spp: cannot read {value:?}"))?,
            other => return Err(format!("unknown argument {other:?} (see the example's header)")),
        }
        i += 2;
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let scene_path = if preset == "room" { "scenes/breakfast-room/scene.xml" } else { "scenes/cornell/scene.json" };
    let config = DemoConfig::preset(&preset, root.join(scene_path)).ok_or(format!("unknown preset {preset:?}"))?;
    if spp < config.reference_spp {
        return Err(format!(
            "--spp {spp}: below the preset's own {} paths, no run would read it",
            config.reference_spp
        ));
    }
    let file = SceneFile::load(&config.scene).map_err(|e| e.to_string())?;
    let camera = file.camera.with_size(config.size.0, config.size.1).map_err(|e| e.to_string())?;
    let mask = measured_pixels(&file.scene, &camera);
    let made_by = format!("cargo run --release -p rrf-lab --example references -- --preset {preset} --spp {spp}");
    for (index, (name, lights)) in held_out_configurations(&config).into_iter().enumerate() {
        let mut scene = file.scene.clone();
        scene.set_lights(lights.clone()).map_err(|e| e.to_string())?;
        for (filter, paths, suffix) in
            [(PixelFilter::Centre, spp, "indirect"), (PixelFilter::Box, (spp / 4).max(2), "box_indirect")]
        {
            let t = Instant::now();
            let seed = 0x5708_ED00 + 2 * index as u64 + u64::from(filter == PixelFilter::Box);
            let (image, noise) = render_reference(&scene, &camera, (Mode::Indirect, filter), paths, seed, &mask)
                .map_err(|e| e.to_string())?;
            let key = reference_key(&scene, &camera, &lights, (Mode::Indirect, filter, PathTracer::default()));
            // Each preset's images in a folder of its own, so that storing one keeps the others.
            let file = match preset.as_str() {
                "default" => format!("{name}_{suffix}.exr"),
                p => format!("{p}/{name}_{suffix}.exr"),
            };
            let entry = StoredEntry { name: name.clone(), key, spp: paths, noise, file };
            store(&config.scene, entry, &image, &made_by).map_err(|e| e.to_string())?;
            println!(
                "{name} {suffix}: {paths} paths, noise {:.2} %, {:.1} s",
                100.0 * noise,
                t.elapsed().as_secs_f64()
            );
        }
    }
    Ok(())
}

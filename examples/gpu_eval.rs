//! The RRF of the Cornell box evaluated on the GPU for a 1920×1080 frame,
//! with 1 and 4 point lights: time per frame, against the CPU evaluation of
//! the same G-buffer in the same run, and the largest GPU–CPU difference.
//!
//! Run: `cargo run --release --example gpu_eval --features gpu` after
//! `cargo run --release --example cornell_box` (which writes
//! `out/cornell_box/model.rrf`; `-- --preset tiny` makes a small model in
//! seconds). Options: `--model M.rrf`, `--scene S.json`, `--width W
//! --height H`, `--repeats N`, `--peak-gflops G` (the GPU's FP32 peak, to
//! print the fraction of it achieved).
//!
//! GPU time is from timestamp queries around the compute pass when the
//! adapter has them (the table says which); "submit→done" is host wall
//! time from submitting the dispatch to its completion, "round trip" adds
//! the upload of the G-buffer and the read-back of the results. FLOPs count
//! two per multiply-add of the leaf networks each pixel reaches (the
//! normalisation and tanh are not counted).

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Parser;
use rrf::glam::Vec3;
use rrf::gpu::{GpuRrf, RELATIVE_TOLERANCE, compare, open_default_device};
use rrf::rrf_core::Tanh;
use rrf::rrf_scene::SceneFile;
use rrf::{GBuffer, PointLight, RrfMode, SceneRrf, gpu_pixels, shade};

#[derive(Parser)]
struct Args {
    /// Model file (from the cornell_box example).
    #[arg(long, default_value = "out/cornell_box/model.rrf")]
    model: PathBuf,
    /// Scene file (default: the repository's scenes/cornell/scene.json).
    #[arg(long)]
    scene: Option<PathBuf>,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Timed dispatches per light count (after one warm-up); the median is reported.
    #[arg(long, default_value_t = 5)]
    repeats: usize,
    /// The GPU's FP32 peak in GFLOP/s, to report the fraction achieved.
    #[arg(long)]
    peak_gflops: Option<f64>,
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Two FLOPs per multiply-add of the leaf networks the pixels reach.
fn network_flops(model: &SceneRrf, file: &SceneFile, gbuffer: &GBuffer, lights: &[PointLight]) -> f64 {
    let mut flops = 0.0;
    let mut raw = [0.0f32; rrf::rrf_core::MAX_WIDTH];
    for p in 0..gbuffer.len() {
        let Some(x) = gbuffer.inputs(&file.scene, p) else { continue };
        let Some(rrf) = model.get(x.object) else { continue };
        for light in lights {
            model.layout().assemble(x.x_p, x.v, light.position, x.n, x.a, &mut raw);
            let leaf = &rrf.tree().payloads()[rrf.tree().find_index_by(|d| raw[d])];
            flops += leaf.mlp().layers().iter().map(|l| 2.0 * (l.n_in() * l.n_out()) as f64).sum::<f64>();
        }
    }
    flops
}

fn default_scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/cornell/scene.json")
}

fn run(args: &Args) -> Result<(), String> {
    if !args.model.exists() {
        return Err(format!(
            "no model at {}: run `cargo run --release --example cornell_box` first \
             (`-- --preset tiny` for a small one in seconds), or pass --model",
            args.model.display()
        ));
    }
    let model = SceneRrf::load(&args.model).map_err(|e| e.to_string())?;
    let scene_path = args.scene.clone().unwrap_or_else(default_scene);
    let file = SceneFile::load(&scene_path).map_err(|e| e.to_string())?;
    let camera = file.camera.with_size(args.width, args.height).map_err(|e| e.to_string())?;
    let (device, queue) = open_default_device().map_err(|e| e.to_string())?;
    let gpu = GpuRrf::new(&device, &queue, &model, Tanh::Fast).map_err(|e| e.to_string())?;
    println!("adapter: {}", gpu.adapter_summary());
    println!(
        "model: {} ({} objects, {} leaves, {} weights; GPU buffer {} bytes, widest layer {})",
        args.model.display(),
        model.objects().len(),
        model.leaf_count(),
        model.n_params(),
        gpu.model().byte_len(),
        gpu.model().max_width()
    );
    let t = Instant::now();
    let gbuffer = GBuffer::trace(&file.scene, &camera);
    let covered = gbuffer.points().iter().flatten().count();
    println!(
        "G-buffer: {}×{} through {}'s camera, {covered} pixels see geometry (traced on the CPU in {:.2} s)",
        args.width,
        args.height,
        scene_path.display(),
        t.elapsed().as_secs_f64()
    );
    let input = gpu_pixels(&file.scene, &gbuffer, model.layout().n_p());
    let frame = gpu.upload(&input).map_err(|e| e.to_string())?;
    let timer = if gpu.has_timestamps() { "GPU timestamps" } else { "no timestamp queries: wall time only" };
    println!("GPU time: {timer}; {} timed dispatches per row, median\n", args.repeats.max(1));
    println!(
        "| lights | GPU pass (ms) | submit→done (ms) | round trip (ms) | CPU RRF term (ms, {} threads) | CPU / GPU | GFLOP/s | max rel. diff |",
        rayon::current_num_threads()
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let all = [[0.3, 0.6, -0.2], [-0.5, 0.0, 0.4], [0.5, -0.55, -0.45], [0.0, 0.3, 0.3]];
    let intensity = file.scene.lights().first().map_or(Vec3::splat(10.0), |l| l.intensity);
    let mut ok = true;
    for count in [1, 4] {
        let lights: Vec<PointLight> =
            all[..count].iter().map(|&p| PointLight { position: Vec3::from_array(p), intensity }).collect();
        gpu.dispatch(&frame, &lights).map_err(|e| e.to_string())?;
        let mut timings = Vec::new();
        for _ in 0..args.repeats.max(1) {
            timings.push(gpu.dispatch(&frame, &lights).map_err(|e| e.to_string())?);
        }
        let wall = median(timings.iter().map(|t| t.dispatch_wall).collect());
        let pass = timings.iter().map(|t| t.gpu).collect::<Option<Vec<f64>>>().map(median);
        let (rgb, round_trip) = gpu.eval(&input, &lights).map_err(|e| e.to_string())?;
        let cpu = shade(&file.scene, &gbuffer, &model, &lights, RrfMode::Indirect).map_err(|e| e.to_string())?;
        let agreement = compare(&rgb, cpu.image.pixels());
        ok &= agreement.within(RELATIVE_TOLERANCE);
        let gpu_time = pass.unwrap_or(wall);
        let gflops = network_flops(&model, &file, &gbuffer, &lights) / gpu_time * 1e-9;
        let fraction = args.peak_gflops.map_or(String::new(), |p| format!(" ({:.1} % of peak)", 100.0 * gflops / p));
        println!(
            "| {count} | {} | {:.2} | {:.2} | {:.2} | {:.1}× | {gflops:.1}{fraction} | {:.2e} |",
            pass.map_or("n/a".into(), |p| format!("{:.2}", 1e3 * p)),
            1e3 * wall,
            1e3 * round_trip.total_wall,
            1e3 * cpu.timing.rrf,
            cpu.timing.rrf / gpu_time,
            agreement.max_relative
        );
    }
    println!(
        "\nmax rel. diff: ‖gpu − cpu‖∞ / max(‖cpu‖∞, 1e-3 × peak) per pixel against the CPU `shade` \
         (tolerance {RELATIVE_TOLERANCE:e}): {}",
        if ok { "within" } else { "EXCEEDED" }
    );
    if ok { Ok(()) } else { Err("GPU and CPU disagree beyond the tolerance".into()) }
}

fn main() -> ExitCode {
    match run(&Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! The `rrf` command-line tool: reference renders and training-sample
//! extraction.
//!
//! ```text
//! rrf render --scene S.json [--light x,y,z]… [--intensity r,g,b] [--spp N]
//!            [--mode full|direct|indirect] [--width W --height H] [--seed s] --out IMG.{pfm,exr,png}
//! rrf extract --scene S.json --configs C --dirs D --spp K [--seed s] [--sphere marsaglia|cook|muller]
//!             --out samples.csv
//! ```
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use rrf_core::PointLight;
use rrf_scene::{ExtractSettings, Mode, PathTracer, RenderSettings, SceneFile, SphereMethod, extract_scene, render};

#[derive(Parser)]
#[command(name = "rrf", version, about = "Radiance regression functions: reference renders and training data")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene with the path tracer (full, direct-only or indirect-only light).
    Render(RenderArgs),
    /// Extract training samples (x_p, v, l, n, a) -> indirect RGB into a sample file (CSV).
    Extract(ExtractArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum SphereArg {
    Marsaglia,
    Cook,
    Muller,
}

#[derive(clap::Args)]
struct ExtractArgs {
    /// Scene file (JSON, DESIGN §4); its camera_region and light_region bound the configurations.
    #[arg(long)]
    scene: PathBuf,
    /// Camera/light configurations, drawn with a Latin hypercube.
    #[arg(long)]
    configs: usize,
    /// Directions (samples) per configuration, uniform on the sphere around the camera.
    #[arg(long)]
    dirs: usize,
    /// Paths per sample.
    #[arg(long)]
    spp: u32,
    /// Random seed; the same seed gives the same file on any number of threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Uniform sphere sampler for the directions.
    #[arg(long, value_enum, default_value_t = SphereArg::Marsaglia)]
    sphere: SphereArg,
    #[command(flatten)]
    trace: TraceArgs,
    /// Output sample file (CSV with an object column), written atomically.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum ModeArg {
    Full,
    Direct,
    Indirect,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Scene file (JSON, DESIGN §4).
    #[arg(long)]
    scene: PathBuf,
    /// A point light position `x,y,z`; repeat for several. Replaces the scene's lights.
    #[arg(long = "light", value_parser = parse_vec3, allow_hyphen_values = true)]
    lights: Vec<Vec3>,
    /// Radiant intensity `r,g,b` of the lights (default: the scene's first light's, else 1,1,1).
    #[arg(long, value_parser = parse_vec3)]
    intensity: Option<Vec3>,
    /// Paths per pixel.
    #[arg(long, default_value_t = 64)]
    spp: u32,
    /// What to render.
    #[arg(long, value_enum, default_value_t = ModeArg::Full)]
    mode: ModeArg,
    /// Image width (default: the scene camera's).
    #[arg(long)]
    width: Option<u32>,
    /// Image height (default: the scene camera's).
    #[arg(long)]
    height: Option<u32>,
    /// Random seed; the same seed gives the same image on any number of threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    #[command(flatten)]
    trace: TraceArgs,
    /// Exposure multiplier for `.png` output.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// Output image: `.pfm` or `.exr` (linear float) or `.png` (sRGB tonemap).
    #[arg(long)]
    out: PathBuf,
}

/// Path tracer and thread options shared by the subcommands.
#[derive(clap::Args)]
struct TraceArgs {
    /// Maximum path depth in segments (Mitsuba 3's convention: 2 = direct light only).
    #[arg(long, default_value_t = 32)]
    max_depth: u32,
    /// Depth from which Russian roulette applies.
    #[arg(long, default_value_t = 4)]
    rr_depth: u32,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

impl TraceArgs {
    fn tracer(&self) -> Result<PathTracer, String> {
        PathTracer::new(self.max_depth, self.rr_depth).map_err(|e| e.to_string())
    }

    fn pool(&self) -> Result<rayon::ThreadPool, String> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.threads {
            b = b.num_threads(n);
        }
        b.build().map_err(|e| format!("thread pool: {e}"))
    }
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> =
        s.split(',').map(|c| c.trim().parse::<f32>().map_err(|e| format!("{c:?}: {e}"))).collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        [_, _, _] => Err("components must be finite".into()),
        _ => Err(format!("expected three comma-separated numbers, got {}", v.len())),
    }
}

fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} (ETA {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// Loads a scene file and warns about skipped degenerate triangles.
fn load(path: &std::path::Path) -> Result<SceneFile, String> {
    let file = SceneFile::load(path).map_err(|e| e.to_string())?;
    let skipped = file.scene.degenerate_triangles();
    if skipped > 0 {
        eprintln!("warning: {}: {skipped} degenerate triangles skipped", path.display());
    }
    Ok(file)
}

fn run_render(a: &RenderArgs) -> Result<(), String> {
    let mut file = load(&a.scene)?;
    let default_intensity = file.scene.lights().first().map_or(Vec3::ONE, |l| l.intensity);
    let intensity = a.intensity.unwrap_or(default_intensity);
    let lights: Vec<PointLight> = if a.lights.is_empty() {
        file.scene.lights().iter().map(|l| PointLight { intensity: a.intensity.unwrap_or(l.intensity), ..*l }).collect()
    } else {
        a.lights.iter().map(|&position| PointLight { position, intensity }).collect()
    };
    file.scene.set_lights(lights).map_err(|e| e.to_string())?;
    let camera = file
        .camera
        .with_size(a.width.unwrap_or(file.camera.width()), a.height.unwrap_or(file.camera.height()))
        .map_err(|e| e.to_string())?;
    let mode = match a.mode {
        ModeArg::Full => Mode::Full,
        ModeArg::Direct => Mode::Direct,
        ModeArg::Indirect => Mode::Indirect,
    };
    let tracer = a.trace.tracer()?;
    let settings = RenderSettings { spp: a.spp, mode, seed: a.seed, tracer };
    let bar = progress_bar(u64::from(camera.height()), "rendering");
    let pool = a.trace.pool()?;
    let start = Instant::now();
    let image = pool
        .install(|| render(&file.scene, &camera, &settings, &|rows| bar.inc(u64::from(rows))))
        .map_err(|e| e.to_string())?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    let ext = a.out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "png" { image.write_png(&a.out, a.exposure) } else { image.write(&a.out) }.map_err(|e| e.to_string())?;
    let paths = f64::from(camera.width()) * f64::from(camera.height()) * f64::from(a.spp);
    println!(
        "{}: {}x{} {} spp, {:?}, {} threads, {:.3} s ({:.1} ns per path)",
        a.out.display(),
        camera.width(),
        camera.height(),
        a.spp,
        mode,
        pool.current_num_threads(),
        seconds,
        seconds * 1e9 / paths
    );
    Ok(())
}

fn run_extract(a: &ExtractArgs) -> Result<(), String> {
    let file = load(&a.scene)?;
    let tracer = a.trace.tracer()?;
    let settings = ExtractSettings { dirs: a.dirs, spp: a.spp, seed: a.seed, tracer, ..Default::default() };
    let sphere = match a.sphere {
        SphereArg::Marsaglia => SphereMethod::Marsaglia,
        SphereArg::Cook => SphereMethod::Cook,
        SphereArg::Muller => SphereMethod::Muller,
    };
    let total = a.configs.checked_mul(a.dirs).ok_or("--configs x --dirs overflows")?;
    let bar = progress_bar(total as u64, "extracting");
    let pool = a.trace.pool()?;
    let start = Instant::now();
    let (data, report) = pool
        .install(|| extract_scene(&file, a.configs, sphere, &settings, &|n| bar.inc(n as u64)))
        .map_err(|e| e.to_string())?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    data.write_csv(&a.out).map_err(|e| e.to_string())?;
    println!(
        "{}: {} samples ({} directions hit nothing), {} camera and {} light positions inside closed geometry replaced, \
         {} configs x {} dirs x {} spp, {} threads, {:.2} s",
        a.out.display(),
        report.samples,
        report.misses,
        report.replaced_cameras,
        report.replaced_lights,
        a.configs,
        a.dirs,
        a.spp,
        pool.current_num_threads(),
        seconds
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Render(a) => run_render(a),
        Command::Extract(a) => run_extract(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

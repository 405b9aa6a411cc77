//! `rrf extract` and the path tracer options it shares with `rrf render`.

use std::path::PathBuf;
use std::time::Instant;

use clap::ValueEnum;
use rrf_scene::{ExtractSettings, PathTracer, SphereMethod, extract_scene};

use crate::common::{ThreadArgs, check_output, load_scene, progress_bar};

/// Path tracer and thread options.
#[derive(clap::Args)]
pub struct TraceArgs {
    /// Maximum path depth in segments (Mitsuba 3's convention: 2 = direct light only).
    #[arg(long, default_value_t = 32)]
    max_depth: u32,
    /// Depth from which Russian roulette applies.
    #[arg(long, default_value_t = 4)]
    rr_depth: u32,
    #[command(flatten)]
    pub threads: ThreadArgs,
}

impl TraceArgs {
    pub fn tracer(&self) -> Result<PathTracer, String> {
        PathTracer::new(self.max_depth, self.rr_depth).map_err(|e| e.to_string())
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SphereArg {
    Marsaglia,
    Cook,
    Muller,
}

#[derive(clap::Args)]
pub struct ExtractArgs {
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

pub fn run_extract(a: &ExtractArgs) -> Result<(), String> {
    check_output("--out", &a.out)?;
    let file = load_scene(&a.scene)?;
    let tracer = a.trace.tracer()?;
    let settings = ExtractSettings { dirs: a.dirs, spp: a.spp, seed: a.seed, tracer, ..Default::default() };
    let sphere = match a.sphere {
        SphereArg::Marsaglia => SphereMethod::Marsaglia,
        SphereArg::Cook => SphereMethod::Cook,
        SphereArg::Muller => SphereMethod::Muller,
    };
    let total = a.configs.checked_mul(a.dirs).ok_or("--configs x --dirs overflows")?;
    let pool = a.trace.threads.pool()?;
    let bar = progress_bar(total as u64, "extracting");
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

//! `rrf extract` and the path tracer options it shares with `rrf render`.

use std::path::PathBuf;
use std::time::Instant;

use clap::ValueEnum;
use rrf::rrf_scene::{ExtractSettings, PathTracer, SphereMethod, extract_scene};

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
    /// Connect every path vertex to a ray emitted by each light, combined with next-event estimation
    /// by multiple importance sampling: unbiased, with less variance where lights are close to
    /// surfaces, for 1.5-1.75x the time per path [default: on for extract, off for render].
    #[arg(long, value_enum, value_name = "on|off")]
    light_connections: Option<Switch>,
    #[command(flatten)]
    pub threads: ThreadArgs,
}

/// An on/off option.
#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Switch {
    On,
    Off,
}

impl TraceArgs {
    /// The path tracer; light connections as `--light-connections` says, or
    /// `connections` when it is not given.
    pub fn tracer(&self, connections: bool) -> Result<PathTracer, String> {
        let on = self.light_connections.map_or(connections, |s| s == Switch::On);
        Ok(PathTracer::new(self.max_depth, self.rr_depth).map_err(|e| e.to_string())?.with_light_connections(on))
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
    let tracer = a.trace.tracer(true)?;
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

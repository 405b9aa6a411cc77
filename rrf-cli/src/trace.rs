//! `rrf extract` and the path tracer options it shares with `rrf render`.

use std::path::PathBuf;
use std::time::Instant;

use clap::ValueEnum;
use rrf::rrf_scene::{ExtractSettings, PathTracer, SceneError, SphereMethod, extract_scene};

use crate::common::{
    SampleFormat, Stdout, ThreadArgs, check_output, load_scene, parse_at_least_one, progress_bar, sample_format,
};
use crate::error::{CliError, CliResult, ResultExt};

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
    /// `connections` when it is not given. Depths it refuses are input.
    pub fn tracer(&self, connections: bool) -> CliResult<PathTracer> {
        let on = self.light_connections.map_or(connections, |s| s == Switch::On);
        Ok(PathTracer::new(self.max_depth, self.rr_depth).or_input()?.with_light_connections(on))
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
    /// Camera/light configurations, drawn with a Latin hypercube (at least 1).
    #[arg(long, value_parser = parse_at_least_one)]
    configs: usize,
    /// Directions (samples) per configuration, uniform on the sphere around the camera (at least 1).
    #[arg(long, value_parser = parse_at_least_one)]
    dirs: usize,
    /// Paths per sample (at least 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    /// Random seed; the same seed gives the same file on any number of threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Uniform sphere sampler for the directions.
    #[arg(long, value_enum, default_value_t = SphereArg::Marsaglia)]
    sphere: SphereArg,
    #[command(flatten)]
    trace: TraceArgs,
    /// Output sample file, written atomically: `.csv` for the CSV sample-file format (with an
    /// object column), `.bin` for its binary form (what `Dataset::load_bin` reads; `rrf train` and
    /// `rrf eval` read either).
    #[arg(long)]
    out: PathBuf,
}

/// Whether an extraction error is the request's or the scene file's
/// (regions that cannot be sampled, no free position in a region): input.
fn is_input_error(e: &SceneError) -> bool {
    matches!(e, SceneError::InvalidParameter { .. } | SceneError::Sampling(_))
}

pub fn run_extract(a: &ExtractArgs) -> CliResult<Stdout> {
    check_output("--out", &a.out)?;
    let format = sample_format(&a.out)?;
    let file = load_scene(&a.scene)?;
    let tracer = a.trace.tracer(true)?;
    let settings = ExtractSettings { dirs: a.dirs, spp: a.spp, seed: a.seed, tracer, ..Default::default() };
    let sphere = match a.sphere {
        SphereArg::Marsaglia => SphereMethod::Marsaglia,
        SphereArg::Cook => SphereMethod::Cook,
        SphereArg::Muller => SphereMethod::Muller,
    };
    let total = a.configs.checked_mul(a.dirs).ok_or_else(|| CliError::input("--configs x --dirs overflows"))?;
    let pool = a.trace.threads.pool()?;
    let bar = progress_bar(total as u64, "extracting");
    let start = Instant::now();
    let (data, report) = pool
        .install(|| extract_scene(&file, a.configs, sphere, &settings, &|n| bar.inc(n as u64)))
        .map_err(|e| if is_input_error(&e) { CliError::input(e.to_string()) } else { CliError::run(e.to_string()) })?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    match format {
        SampleFormat::Csv => data.write_csv(&a.out),
        SampleFormat::Binary => data.save_bin(&a.out),
    }
    .or_run()?;
    let mut out = Stdout::default();
    out.line(format_args!(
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
    ));
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    #[test]
    fn the_extension_chooses_the_sample_format() {
        assert_eq!(sample_format(Path::new("a/b.csv")), Ok(SampleFormat::Csv));
        assert_eq!(sample_format(Path::new("b.CSV")), Ok(SampleFormat::Csv));
        assert_eq!(sample_format(Path::new("b.bin")), Ok(SampleFormat::Binary));
        for bad in ["b.rrfs", "b", "b.csv.gz"] {
            let e = sample_format(Path::new(bad)).unwrap_err();
            assert_eq!(e.status(), 2);
            assert!(e.message().starts_with(&format!("--out {bad}: ")), "{e}");
        }
    }
}

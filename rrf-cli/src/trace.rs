//! `rrf extract` (spherical cameras, or `--per-pixel` through the scene
//! file's camera) and the path tracer options it shares with `rrf render`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use glam::Vec3;
use rrf::Dataset;
use rrf::rrf_scene::{
    ExtractSettings, InsideTest, PathTracer, PixelSettings, SceneError, SceneFile, SphereMethod, extract_pixels,
    extract_scene, lhs_light_positions,
};

use crate::common::{
    SampleFormat, Stdout, ThreadArgs, check_output, load_scene, parse_at_least_one, parse_vec3, progress_bar,
    sample_format,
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

/// `--per-pixel` and the options only it reads. (A `requires = "per_pixel"`
/// on the others would always hold: clap counts a flag's default `false` as
/// present. So they conflict with the spherical mode's options instead, and
/// [`run_extract`] refuses them without `--per-pixel`.)
const PER_PIXEL_ONLY: [&str; 5] = ["per_pixel", "lights", "light", "width", "height"];

/// `rrf extract` in one of two modes: spherical cameras (`--configs`,
/// `--dirs`) or, with `--per-pixel`, the scene file's pinhole camera and a
/// few light positions (`--lights N` or `--light x,y,z`…).
#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("light_source").args(["lights", "light"]).multiple(false)))]
pub struct ExtractArgs {
    /// Scene file (JSON, DESIGN §4, or Mitsuba 3 XML with a NAME.rrf.json sidecar): its camera_region and light_region bound the configurations;
    /// with --per-pixel, its camera and its light_region (for --lights) are used.
    #[arg(long)]
    scene: PathBuf,
    /// Mitsuba scenes: replace each BSDF outside the supported subset by a two-sided diffuse of its
    /// nearest colour (listed on stderr) instead of failing.
    #[arg(long)]
    approximate: bool,
    /// Camera/light configurations, drawn with a Latin hypercube (at least 1; spherical-camera mode).
    #[arg(long, value_parser = parse_at_least_one, required_unless_present_any = PER_PIXEL_ONLY, conflicts_with = "per_pixel")]
    configs: Option<usize>,
    /// Directions (samples) per configuration, uniform on the sphere around the camera (at least 1;
    /// spherical-camera mode).
    #[arg(long, value_parser = parse_at_least_one, required_unless_present_any = PER_PIXEL_ONLY, conflicts_with = "per_pixel")]
    dirs: Option<usize>,
    /// Per-pixel mode: the scene file's pinhole camera, one sample per pixel whose centre sees
    /// geometry and per light position (`--lights N` or `--light x,y,z`), each with the variance of
    /// its target (var_r, var_g, var_b; with --spp 2 or more). The data a renderer of its own
    /// produces for training: a few dozen light positions through one fixed camera.
    #[arg(long, requires = "light_source")]
    per_pixel: bool,
    /// Per-pixel mode: N light positions drawn with a Latin hypercube over the scene file's
    /// light_region (with --seed), those inside closed geometry replaced.
    #[arg(long, value_parser = parse_at_least_one, conflicts_with_all = ["configs", "dirs"])]
    lights: Option<usize>,
    /// Per-pixel mode: a light position `x,y,z` (unit intensity); repeat for several.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true, conflicts_with_all = ["configs", "dirs"])]
    light: Vec<Vec3>,
    /// Per-pixel mode: image width (default: the scene file's camera.width).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), conflicts_with_all = ["configs", "dirs"])]
    width: Option<u32>,
    /// Per-pixel mode: image height (default: the scene file's camera.height).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), conflicts_with_all = ["configs", "dirs"])]
    height: Option<u32>,
    /// Paths per sample (at least 1).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    /// Random seed; the same seed gives the same file on any number of threads.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Uniform sphere sampler for the directions (spherical-camera mode).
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

/// An extraction error as the CLI's: input or run-time.
fn classify(e: SceneError) -> CliError {
    if is_input_error(&e) { CliError::input(e.to_string()) } else { CliError::run(e.to_string()) }
}

/// Writes the samples in the format `--out` asked for.
fn write_samples(data: &Dataset, format: SampleFormat, out: &Path) -> CliResult<()> {
    match format {
        SampleFormat::Csv => data.write_csv(out),
        SampleFormat::Binary => data.save_bin(out),
    }
    .or_run()
}

pub fn run_extract(a: &ExtractArgs) -> CliResult<Stdout> {
    if !a.per_pixel && (a.lights.is_some() || !a.light.is_empty() || a.width.is_some() || a.height.is_some()) {
        return Err(CliError::input("--lights, --light, --width and --height need --per-pixel"));
    }
    check_output("--out", &a.out)?;
    let format = sample_format(&a.out)?;
    let file = load_scene(&a.scene, a.approximate)?;
    let tracer = a.trace.tracer(true)?;
    let pool = a.trace.threads.pool()?;
    let (configs, dirs) = match (a.per_pixel, a.configs, a.dirs) {
        (true, _, _) => return run_per_pixel(a, &file, tracer, &pool, format),
        (false, Some(configs), Some(dirs)) => (configs, dirs),
        // clap requires both without --per-pixel or its options.
        _ => return Err(CliError::input("--configs and --dirs are required without --per-pixel")),
    };
    let settings = ExtractSettings { dirs, spp: a.spp, seed: a.seed, tracer, ..Default::default() };
    let sphere = match a.sphere {
        SphereArg::Marsaglia => SphereMethod::Marsaglia,
        SphereArg::Cook => SphereMethod::Cook,
        SphereArg::Muller => SphereMethod::Muller,
    };
    let total = configs.checked_mul(dirs).ok_or_else(|| CliError::input("--configs x --dirs overflows"))?;
    let bar = progress_bar(total as u64, "extracting");
    let start = Instant::now();
    let (data, report) =
        pool.install(|| extract_scene(&file, configs, sphere, &settings, &|n| bar.inc(n as u64))).map_err(classify)?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_samples(&data, format, &a.out)?;
    let mut out = Stdout::default();
    out.line(format_args!(
        "{}: {} samples ({} directions hit nothing), {} camera and {} light positions inside closed geometry replaced, \
         {} configs x {} dirs x {} spp, {} threads, {:.2} s",
        a.out.display(),
        report.samples,
        report.misses,
        report.replaced_cameras,
        report.replaced_lights,
        configs,
        dirs,
        a.spp,
        pool.current_num_threads(),
        seconds
    ));
    Ok(out)
}

/// `rrf extract --per-pixel`: the scene file's camera at `--width` x
/// `--height` (default its own size), the lights of `--lights N` (a Latin
/// hypercube over its light_region) or of `--light`.
fn run_per_pixel(
    a: &ExtractArgs,
    file: &SceneFile,
    tracer: PathTracer,
    pool: &rayon::ThreadPool,
    format: SampleFormat,
) -> CliResult<Stdout> {
    let camera = file
        .camera
        .with_size(a.width.unwrap_or(file.camera.width()), a.height.unwrap_or(file.camera.height()))
        .or_input()?;
    let (lights, replaced) = match a.lights {
        Some(n) => pool
            .install(|| lhs_light_positions(&file.scene, &file.light_region, n, &InsideTest::default(), a.seed))
            .map_err(classify)?,
        None => (a.light.clone(), 0),
    };
    let settings = PixelSettings { spp: a.spp, seed: a.seed, tracer };
    let pixels = camera.width() as u64 * u64::from(camera.height());
    let bar = progress_bar(pixels.saturating_mul(lights.len() as u64), "extracting");
    let start = Instant::now();
    let (data, report) = pool
        .install(|| extract_pixels(&file.scene, &camera, &lights, &settings, &|n| bar.inc(n as u64)))
        .map_err(classify)?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_samples(&data, format, &a.out)?;
    let mut out = Stdout::default();
    out.line(format_args!(
        "{}: {} samples ({} of {} pixels see geometry) x {} lights ({} positions inside closed geometry replaced), \
         {}x{} pixels x {} spp, {} threads, {:.2} s",
        a.out.display(),
        report.samples,
        report.covered,
        report.pixels,
        report.lights,
        replaced,
        camera.width(),
        camera.height(),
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

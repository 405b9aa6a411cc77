//! `rrf render`: a path-traced reference image, or with `--model` the
//! real-time image a renderer makes from the RRF (direct light plus the
//! model's indirect light).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use glam::Vec3;
use rrf::rrf_scene::{Image, Mode, PinholeCamera, PixelFilter, RenderSettings, SceneFile, render};
use rrf::{PointLight, RrfMode, render_rrf};

use crate::common::{Stdout, check_layout, check_output, load_model, load_scene, parse_vec3, progress_bar};
use crate::error::{CliError, CliResult, ResultExt};
use crate::trace::TraceArgs;

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ModeArg {
    Full,
    Direct,
    Indirect,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FilterArg {
    /// A uniform position in the pixel: the anti-aliased image.
    Box,
    /// The pixel centre: the radiance at the point an RRF render evaluates.
    Centre,
}

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Scene file: JSON (DESIGN §4), or Mitsuba 3 XML (`.xml`) with the RRF regions in a `NAME.rrf.json` sidecar.
    #[arg(long)]
    scene: PathBuf,
    /// Mitsuba scenes: replace each BSDF outside the supported subset by a two-sided diffuse of its
    /// nearest colour (listed on stderr) instead of failing.
    #[arg(long)]
    approximate: bool,
    /// Model file (from `rrf train`): render direct light plus the RRF's
    /// indirect light through pixel centres instead of path tracing
    /// (`--mode full` or `--mode indirect`; `--spp`, `--seed`, `--filter` and
    /// the path tracer options are then unused).
    #[arg(long)]
    model: Option<PathBuf>,
    /// With `--model`: evaluate the RRF term on the GPU (wgpu: Vulkan,
    /// Metal or DX12; Mesa's llvmpipe where there is no GPU). The G-buffer
    /// and the direct term stay on the CPU; the image matches the CPU
    /// render within 1e-4 relative.
    #[arg(long)]
    gpu: bool,
    /// A point light position `x,y,z`; repeat for several. Replaces the scene's lights.
    #[arg(long = "light", value_parser = parse_vec3, allow_hyphen_values = true)]
    lights: Vec<Vec3>,
    /// Radiant intensity `r,g,b` of the lights (default: the scene's first light's, else 1,1,1).
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    intensity: Option<Vec3>,
    /// Paths per pixel (at least 1).
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..))]
    spp: u32,
    /// What to render. With `--model`: `full` is direct + RRF indirect,
    /// `indirect` the RRF term alone; `direct` is refused (it uses no
    /// model: render it without `--model`).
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
    /// Where each path starts in its pixel (path tracing only): `centre`
    /// computes the quantity an RRF render (`--model`, one G-buffer sample
    /// per pixel) approximates, without edge anti-aliasing.
    #[arg(long, value_enum, default_value_t = FilterArg::Box)]
    filter: FilterArg,
    #[command(flatten)]
    trace: TraceArgs,
    /// Exposure multiplier for `.png` output.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// Output image: `.pfm` or `.exr` (linear float) or `.png` (sRGB tonemap), written atomically.
    #[arg(long)]
    out: PathBuf,
}

/// Fails unless `path` has an image extension this tool writes.
fn check_image_path(path: &Path) -> CliResult<()> {
    check_output("--out", path)?;
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("pfm" | "exr" | "png") => Ok(()),
        _ => Err(CliError::input(format!("--out {}: unknown image extension: use .pfm, .exr or .png", path.display()))),
    }
}

/// The scene with the command line's lights, and the camera at the
/// requested size. What it refuses (lights, sizes) is input.
fn setup(a: &RenderArgs, file: &mut SceneFile) -> CliResult<PinholeCamera> {
    let default_intensity = file.scene.lights().first().map_or(Vec3::ONE, |l| l.intensity);
    let intensity = a.intensity.unwrap_or(default_intensity);
    let lights: Vec<PointLight> = if a.lights.is_empty() {
        file.scene.lights().iter().map(|l| PointLight { intensity: a.intensity.unwrap_or(l.intensity), ..*l }).collect()
    } else {
        a.lights.iter().map(|&position| PointLight { position, intensity }).collect()
    };
    file.scene.set_lights(lights).or_input()?;
    file.camera.with_size(a.width.unwrap_or(file.camera.width()), a.height.unwrap_or(file.camera.height())).or_input()
}

/// Writes the image (the extension was checked up front, so a failure here
/// is the write's).
fn write_image(a: &RenderArgs, image: &Image) -> CliResult<()> {
    let ext = a.out.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    if ext == "png" { image.write_png(&a.out, a.exposure) } else { image.write(&a.out) }.or_run()
}

pub fn run(a: &RenderArgs) -> CliResult<Stdout> {
    check_image_path(&a.out)?;
    match &a.model {
        Some(model) => run_model(a, model),
        None if a.gpu => Err(CliError::input("--gpu evaluates a model on the GPU: it needs --model")),
        None => run_path_traced(a),
    }
}

fn run_path_traced(a: &RenderArgs) -> CliResult<Stdout> {
    let mut file = load_scene(&a.scene, a.approximate)?;
    let camera = setup(a, &mut file)?;
    let mode = match a.mode {
        ModeArg::Full => Mode::Full,
        ModeArg::Direct => Mode::Direct,
        ModeArg::Indirect => Mode::Indirect,
    };
    let tracer = a.trace.tracer(false)?;
    let filter = match a.filter {
        FilterArg::Box => PixelFilter::Box,
        FilterArg::Centre => PixelFilter::Centre,
    };
    let settings = RenderSettings { spp: a.spp, mode, seed: a.seed, tracer, filter };
    let pool = a.trace.threads.pool()?;
    let bar = progress_bar(u64::from(camera.height()), "rendering");
    let start = Instant::now();
    // Its only refusal, spp 0, is a clap error: a failure here is the run's.
    let image = pool.install(|| render(&file.scene, &camera, &settings, &|rows| bar.inc(u64::from(rows)))).or_run()?;
    let seconds = start.elapsed().as_secs_f64();
    bar.finish_and_clear();
    write_image(a, &image)?;
    let paths = f64::from(camera.width()) * f64::from(camera.height()) * f64::from(a.spp);
    let mut out = Stdout::default();
    out.line(format_args!(
        "{}: {}x{} {} spp, {:?}, {} threads, {:.3} s ({:.1} ns per path)",
        a.out.display(),
        camera.width(),
        camera.height(),
        a.spp,
        mode,
        pool.current_num_threads(),
        seconds,
        seconds * 1e9 / paths
    ));
    Ok(out)
}

fn run_model(a: &RenderArgs, model_path: &Path) -> CliResult<Stdout> {
    let mode = match a.mode {
        ModeArg::Full => RrfMode::Full,
        ModeArg::Indirect => RrfMode::Indirect,
        ModeArg::Direct => {
            return Err(CliError::input(
                "--mode direct uses no model: render it without --model (the path tracer's direct light)",
            ));
        }
    };
    let model = load_model(model_path)?;
    let mut file = load_scene(&a.scene, a.approximate)?;
    check_layout(&a.scene, file.scene.layout(), model_path, model.layout())?;
    let camera = setup(a, &mut file)?;
    let pool = a.trace.threads.pool()?;
    let (frame, device) = if a.gpu {
        render_gpu(&file.scene, &camera, &model, mode, &pool)?
    } else {
        // The layouts were checked above: a failure here is the run's.
        let frame = pool.install(|| render_rrf(&file.scene, &camera, &model, file.scene.lights(), mode)).or_run()?;
        (frame, "the CPU".to_owned())
    };
    write_image(a, &frame.image)?;
    let t = frame.timing;
    let mut out = Stdout::default();
    out.line(format_args!(
        "{}: {}x{} RRF {mode:?} on {device}, {} point light(s), {} threads, {:.2} ms (G-buffer {:.2} ms, direct {:.2} ms, RRF {:.2} ms)",
        a.out.display(),
        camera.width(),
        camera.height(),
        file.scene.lights().len(),
        pool.current_num_threads(),
        1e3 * t.total(),
        1e3 * t.gbuffer,
        1e3 * t.direct,
        1e3 * t.rrf
    ));
    out.line(format_args!("pixels without a model: {}", frame.missing));
    if frame.missing > 0 {
        let names: Vec<String> = (0u32..)
            .zip(file.scene.objects())
            .filter(|(id, _)| model.get(*id).is_none())
            .map(|(id, name)| format!("{id} ({name})"))
            .collect();
        out.line(format_args!("scene objects without a model (no indirect light): {}", names.join(", ")));
    }
    Ok(out)
}

/// The RRF render with the RRF term on the GPU, and the adapter's name.
/// The model's `tanh` is rrf-core's rational (`Tanh::Fast`), the one the
/// CPU render uses for a loaded model. Every failure here (no adapter, a
/// device or a dispatch that fails) is the GPU's: a run-time failure.
#[cfg(feature = "gpu")]
fn render_gpu(
    scene: &rrf::rrf_scene::Scene,
    camera: &PinholeCamera,
    model: &rrf::SceneRrf,
    mode: RrfMode,
    pool: &rayon::ThreadPool,
) -> CliResult<(rrf::RrfFrame, String)> {
    let failed = |e: &dyn std::fmt::Display| CliError::run(format!("--gpu: {e}"));
    let (device, queue) = rrf::gpu::open_default_device().map_err(|e| failed(&e))?;
    let gpu = rrf::gpu::GpuRrf::new(&device, &queue, model, rrf::rrf_core::Tanh::Fast).map_err(|e| failed(&e))?;
    let frame = pool.install(|| render_rrf(scene, camera, &gpu, scene.lights(), mode)).map_err(|e| failed(&e))?;
    Ok((frame, format!("the GPU ({})", gpu.adapter_summary())))
}

/// Without the `gpu` feature `--gpu` is a usage error: this build cannot
/// do what was asked.
#[cfg(not(feature = "gpu"))]
fn render_gpu(
    _: &rrf::rrf_scene::Scene,
    _: &PinholeCamera,
    _: &rrf::SceneRrf,
    _: RrfMode,
    _: &rayon::ThreadPool,
) -> CliResult<(rrf::RrfFrame, String)> {
    Err(CliError::input(
        "--gpu: this rrf was built without GPU support; build it with the `gpu` feature: \
         cargo build --release -p rrf-cli --features gpu (or cargo install rrf-cli --features gpu)",
    ))
}

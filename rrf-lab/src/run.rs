//! The run: extraction, training, held-out renders and the error curve,
//! everything written under the output directory.

use std::path::Path;
use std::time::Instant;

use rand::SeedableRng;
use rrf::rrf_sampling::sphere::Marsaglia;
use rrf::rrf_scene::{
    ExtractReport, ExtractSettings, GBuffer, Image, InsideTest, Mode, PathTracer, PinholeCamera, PixelFilter,
    RenderSettings, Scene, SceneFile, SphereMethod, edge_pixels, extract_scene, extract_where, is_inside, relative_l2,
    render,
};
use rrf::{PointLight, RrfMode, SceneRrf, TrainReport, render_rrf, train_scene};

use crate::plot;
use crate::report::{OBJECT_SHARE, ObjectShare};
use crate::{CurvePoint, DemoConfig, DemoReport, HeldOut, LabError, Progress, RefineReport};

fn write_image(dir: &Path, name: &str, image: &Image, exposure: f32) -> Result<(), LabError> {
    image.write_exr(dir.join(format!("{name}.exr")))?;
    image.write_png(dir.join(format!("{name}.png")), exposure)?;
    Ok(())
}

/// The PNG exposure that maps the 95th percentile of the covered pixels'
/// brightest channel to 0.9.
fn exposure(image: &Image, mask: &[bool]) -> f32 {
    let mut v: Vec<f32> = image.pixels().iter().zip(mask).filter(|(_, m)| **m).map(|(p, _)| p.max_element()).collect();
    v.sort_by(f32::total_cmp);
    let p95 = v.get(v.len() * 95 / 100).copied().unwrap_or(1.0);
    if p95 > 0.0 { 0.9 / p95 } else { 1.0 }
}

/// A converged reference: the mean of two independent halves, and the
/// relative noise of that mean estimated from their difference; or the
/// stored reference of the same render with at least `spp` paths
/// ([`crate::stored`]) when `stored` says so and one exists. The last value
/// is `Some(spp)` of a stored one.
fn reference(
    scene: &Scene,
    camera: &PinholeCamera,
    (mode, filter): (Mode, PixelFilter),
    spp: u32,
    seed: u64,
    mask: &[bool],
    stored: Option<&Path>,
) -> Result<(Image, f64, f64, Option<u32>), LabError> {
    let t = Instant::now();
    if let Some(scene_file) = stored {
        let key = crate::stored::reference_key(scene, camera, scene.lights(), (mode, filter, PathTracer::default()));
        if let Some(s) = crate::stored::find_stored(scene_file, &key, spp, (camera.width(), camera.height()))? {
            return Ok((s.image, t.elapsed().as_secs_f64(), s.noise, Some(s.spp)));
        }
    }
    let (mean, noise) = render_reference(scene, camera, (mode, filter), spp, seed, mask)?;
    Ok((mean, t.elapsed().as_secs_f64(), noise, None))
}

/// A converged render of `spp` paths per pixel (the plain path tracer) as
/// the mean of two independent halves, and the relative noise of that mean
/// over `mask`, estimated from the halves' difference.
///
/// # Errors
/// As [`render`].
pub fn render_reference(
    scene: &Scene,
    camera: &PinholeCamera,
    (mode, filter): (Mode, PixelFilter),
    spp: u32,
    seed: u64,
    mask: &[bool],
) -> Result<(Image, f64), LabError> {
    let half = (spp / 2).max(1);
    let a = render(scene, camera, &RenderSettings { spp: half, mode, seed, filter, ..Default::default() }, &|_| {})?;
    let b = render(
        scene,
        camera,
        &RenderSettings { spp: half, mode, seed: seed ^ 0xABCD_EF01, filter, ..Default::default() },
        &|_| {},
    )?;
    let mean = Image::from_pixels(
        a.width(),
        a.height(),
        a.pixels().iter().zip(b.pixels()).map(|(x, y)| 0.5 * (*x + *y)).collect(),
    )?;
    // With per-half relative noise σ, ||a − b||/||b|| ≈ √2·σ while the
    // mean's noise is σ/√2: half the relative difference.
    let noise = relative_l2(&a, &b, Some(mask))? / 2.0;
    Ok((mean, noise))
}

/// The held-out configurations of `config`, named as the run's files are:
/// each light alone (`light0`, …), then the first two together
/// (`two_lights`).
#[must_use]
pub fn held_out_configurations(config: &DemoConfig) -> Vec<(String, Vec<PointLight>)> {
    let mut configurations: Vec<(String, Vec<PointLight>)> = config
        .lights
        .iter()
        .enumerate()
        .map(|(k, &position)| (format!("light{k}"), vec![PointLight { position, intensity: config.intensity }]))
        .collect();
    if config.lights.len() >= 2 {
        let two = config.lights[..2].iter().map(|&position| PointLight { position, intensity: config.intensity });
        configurations.push(("two_lights".into(), two.collect()));
    }
    configurations
}

/// The pixels every metric counts: covered, and not on an edge between two
/// objects (a path started there loses the directions that leave through
/// the other surface, `rrf_scene::edge_pixels`, so the pixel-centre
/// reference is wrong there, not the RRF).
#[must_use]
pub fn measured_pixels(scene: &Scene, camera: &PinholeCamera) -> Vec<bool> {
    let edges = edge_pixels(scene, camera, 1e-3);
    let covered = GBuffer::trace(scene, camera).coverage();
    covered.iter().zip(&edges).map(|(&c, &e)| c && !e).collect()
}

/// A held-out configuration's references.
struct References {
    /// Indirect light, paths from the pixel centres.
    indirect: Image,
    /// Its relative noise.
    noise: f64,
    /// Direct light at the pixel centres.
    direct: Image,
    /// Indirect light, box-filtered, and its relative noise.
    box_indirect: Image,
    box_noise: f64,
    /// Wall seconds of the indirect and direct references, and of the
    /// box-filtered one (rendered beside training, so longer than alone).
    seconds: f64,
    box_seconds: f64,
    /// The paths per pixel of the stored indirect references, when they
    /// were read rather than rendered.
    stored: Option<(u32, u32)>,
}

/// The references of the held-out configuration `index` lit by `lights`.
fn references(
    scene: &Scene,
    lights: &[PointLight],
    camera: &PinholeCamera,
    config: &DemoConfig,
    index: usize,
    mask: &[bool],
) -> Result<References, LabError> {
    let mut scene = scene.clone();
    scene.set_lights(lights.to_vec())?;
    let seed = config.seed.wrapping_add(1000 + index as u64);
    // The references start every path at the pixel centre, where the RRF
    // render evaluates direct light and the model; a box-filtered one adds
    // edge aliasing, which is not the model's error, so it is reported
    // beside it (`docs/experiments.md`, "Which reference").
    let centre = PixelFilter::Centre;
    let stored = config.stored_references.then_some(config.scene.as_path());
    let (indirect, t_ind, noise, stored_spp) =
        reference(&scene, camera, (Mode::Indirect, centre), config.reference_spp, seed, mask, stored)?;
    // Direct light from point lights at a fixed point is one shadow ray per
    // light, without sampling: one path per half is exact (the test
    // `centre_filter_starts_every_path_at_the_pixel_centre` checks it
    // against `direct_light`).
    let (direct, t_dir, _, _) = reference(&scene, camera, (Mode::Direct, centre), 2, seed, mask, None)?;
    // A quarter of the samples: this column is for comparison, and its own
    // noise is reported beside it.
    let box_spp = (config.reference_spp / 4).max(2);
    let (box_indirect, box_seconds, box_noise, box_stored) =
        reference(&scene, camera, (Mode::Indirect, PixelFilter::Box), box_spp, seed ^ 0xB0C5, mask, stored)?;
    let stored = stored_spp.zip(box_stored);
    Ok(References { indirect, noise, direct, box_indirect, box_noise, seconds: t_ind + t_dir, box_seconds, stored })
}

/// Runs the main job, writing everything under `out`.
///
/// # Errors
/// Any failure to read the scene, extract, train, render or write a file,
/// as a [`LabError`] naming what failed.
pub fn run(config: &DemoConfig, out: &Path, progress: &dyn Progress) -> Result<DemoReport, LabError> {
    let started = Instant::now();
    std::fs::create_dir_all(out).map_err(|source| rrf::CoreError::Io { path: out.to_owned(), source })?;
    let file = SceneFile::load(&config.scene)?;
    let mut rng = rand::rngs::StdRng::seed_from_u64(config.seed);
    for (k, &p) in config.lights.iter().enumerate() {
        if is_inside(&file.scene, p, &InsideTest::default(), &Marsaglia, &mut rng) {
            return Err(LabError::InvalidParameter {
                parameter: "lights",
                value: format!("light {k} at {:?}", p.to_array()),
                reason: "the held-out light lies inside closed geometry",
            });
        }
    }

    if let Some(r) = &config.refine {
        check_refine(r)?;
    }

    // 1. Extraction.
    let first_configs = match &config.refine {
        Some(r) => ((1.0 - r.fraction) * config.configs as f64).round().max(1.0) as usize,
        None => config.configs,
    };
    progress.start("extracting training samples", (first_configs * config.dirs) as u64);
    let settings = ExtractSettings {
        dirs: config.dirs,
        spp: config.extract_spp,
        seed: config.seed,
        tracer: PathTracer::default().with_light_connections(config.light_connections),
        design: config.design,
        ..Default::default()
    };
    let t = Instant::now();
    let (mut samples, extract_report): (_, ExtractReport) =
        extract_scene(&file, first_configs, SphereMethod::Marsaglia, &settings, &|n| progress.advance(n as u64))?;
    progress.finish();
    let top_up = match &config.object_minimum {
        Some(m) => Some(object_top_up(&file, m, &settings, &mut samples, progress)?),
        None => None,
    };
    let refine = match &config.refine {
        Some(r) => Some(second_pass(&file, config, r, &settings, &mut samples, t.elapsed().as_secs_f64(), progress)?),
        None => None,
    };
    let extract_seconds = t.elapsed().as_secs_f64();
    samples.write_csv(out.join("samples.csv"))?;

    // 3. Held-out configurations.
    let camera = file.camera.with_size(config.size.0, config.size.1)?;
    let mask = measured_pixels(&file.scene, &camera);
    let edge_count = edge_pixels(&file.scene, &camera, 1e-3).iter().filter(|&&e| e).count();
    let gbuffer = GBuffer::trace(&file.scene, &camera);
    let (objects, object_masks) = object_shares(&file.scene, &gbuffer, &mask);
    let configurations = held_out_configurations(config);

    // 2. Training (a Lambertian scene's samples say so, and the view
    // direction is left out: `rrf::ViewInput::Auto`), and beside it the
    // held-out references, which do not depend on the model: they fill the
    // cores that training leaves idle (docs/experiments.md, "Time").
    let mut train_config = config.train.clone();
    train_config.build.seed = config.seed;
    progress.start(
        "training the partitioned RRF (samples in finished leaves; the references render beside it)",
        samples.len() as u64,
    );
    let t = Instant::now();
    let (trained, references) = rayon::join(
        || train_scene(&samples, &train_config, &|n| progress.advance(n as u64)),
        || {
            configurations
                .iter()
                .enumerate()
                .map(|(index, (_, lights))| references(&file.scene, lights, &camera, config, index, &mask))
                .collect::<Result<Vec<_>, LabError>>()
        },
    );
    let train_and_references_seconds = t.elapsed().as_secs_f64();
    let (model, train_report): (SceneRrf, TrainReport) = trained?;
    let references = references?;
    progress.finish();
    model.save(out.join("model.rrf"))?;
    train_report.write_csv(out.join("leaves.csv"))?;

    progress.start("rendering held-out configurations", configurations.len() as u64);
    let mut held_out = Vec::new();
    let (mut curve, mut curve_connected) = (Vec::new(), Vec::new());
    let mut curve_seconds = 0.0;
    let references_seconds = references.iter().map(|r| r.seconds + r.box_seconds).sum();
    for (index, ((name, lights), r)) in configurations.iter().zip(references).enumerate() {
        let mut scene = file.scene.clone();
        scene.set_lights(lights.clone())?;
        let ref_full = Image::from_pixels(
            r.direct.width(),
            r.direct.height(),
            r.direct.pixels().iter().zip(r.indirect.pixels()).map(|(d, i)| *d + *i).collect(),
        )?;
        // Each RRF render traces its own G-buffer: its time is a frame's.
        let frame_full = render_rrf(&scene, &camera, &model, lights, RrfMode::Full)?;
        let frame_ind = render_rrf(&scene, &camera, &model, lights, RrfMode::Indirect)?;
        let rrf_seconds = frame_full.timing.total();
        let rrf_indirect_seconds = frame_ind.timing.total();
        let indirect_error = relative_l2(&frame_ind.image, &r.indirect, Some(&mask))?;
        let box_error = relative_l2(&frame_ind.image, &r.box_indirect, Some(&mask))?;
        let full_error = relative_l2(&frame_full.image, &ref_full, Some(&mask))?;
        let object_errors = object_masks
            .iter()
            .map(|m| relative_l2(&frame_ind.image, &r.indirect, Some(m)))
            .collect::<Result<Vec<_>, _>>()?;
        // One exposure per pair, from the reference, so that the two PNGs
        // of a pair compare directly.
        let (full_exposure, ind_exposure) = (exposure(&ref_full, &mask), exposure(&r.indirect, &mask));
        write_image(out, &format!("{name}_rrf_full"), &frame_full.image, full_exposure)?;
        write_image(out, &format!("{name}_rrf_indirect"), &frame_ind.image, ind_exposure)?;
        write_image(out, &format!("{name}_reference_full"), &ref_full, full_exposure)?;
        write_image(out, &format!("{name}_reference_indirect"), &r.indirect, ind_exposure)?;
        plot::false_colour(&frame_ind.image, &r.indirect, &mask, 0.5)?
            .write_png(out.join(format!("{name}_indirect_error.png")), 1.0)?;
        if index == 0 {
            // Timed alone, after training: the equal-error speed-up reads these times.
            let t = Instant::now();
            let plain = PathTracer::default();
            curve = error_curve(&scene, &camera, config, plain, &r.indirect, &mask)?;
            curve_connected =
                error_curve(&scene, &camera, config, plain.with_light_connections(true), &r.indirect, &mask)?;
            curve_seconds = t.elapsed().as_secs_f64();
        }
        held_out.push(HeldOut {
            name: name.clone(),
            lights: lights.clone(),
            rrf_seconds,
            rrf_indirect_seconds,
            reference_seconds: r.seconds,
            indirect_error,
            full_error,
            reference_noise: r.noise,
            box_indirect_error: box_error,
            box_reference_noise: r.box_noise,
            stored_reference: r.stored,
            missing_pixels: frame_full.missing,
            object_errors,
        });
        progress.advance(1);
    }
    progress.finish();

    let report = DemoReport {
        top_up,
        config: config.clone(),
        samples: samples.len(),
        extract: extract_report,
        extract_seconds,
        refine,
        train: train_report,
        held_out,
        curve,
        curve_connected,
        edge_pixels: edge_count,
        wall_seconds: started.elapsed().as_secs_f64(),
        references_seconds,
        train_and_references_seconds,
        curve_seconds,
        objects,
        measured_pixels: mask.iter().filter(|&&m| m).count(),
    };
    plot::error_against_time(&report, &out.join("error_vs_time.svg"))?;
    plot::training_trace(&report.train, &out.join("training_trace.svg"))?;
    report.write_markdown(&out.join("report.md"))?;
    Ok(report)
}

/// A [`crate::Refine`] the run can carry out, or the parameter it breaks.
fn check_refine(r: &crate::Refine) -> Result<(), LabError> {
    let bad = |parameter, value: String, reason| Err(LabError::InvalidParameter { parameter, value, reason });
    if !(r.fraction > 0.0 && r.fraction < 1.0) {
        return bad(
            "refine.fraction",
            r.fraction.to_string(),
            "the second pass's share must lie strictly between 0 and 1",
        );
    }
    if r.pilot_iterations == 0 {
        return bad("refine.pilot_iterations", "0".into(), "the pilot needs at least one iteration per fit");
    }
    if !(r.power.is_finite() && r.power >= 0.0) {
        return bad("refine.power", r.power.to_string(), "must be finite and at least 0");
    }
    Ok(())
}

/// The top-up of [`crate::ObjectMinimum`]: samples appended to `samples`
/// for every object below the minimum; returns what the pass did and its
/// seconds.
fn object_top_up(
    file: &SceneFile,
    minimum: &crate::ObjectMinimum,
    settings: &ExtractSettings,
    samples: &mut rrf::Dataset,
    progress: &dyn Progress,
) -> Result<crate::TopUpReport, LabError> {
    let mut counts = vec![0usize; file.scene.objects().len()];
    for i in 0..samples.len() {
        if let Some(c) = counts.get_mut(samples.object(i) as usize) {
            *c += 1;
        }
    }
    let quotas: Vec<usize> = counts.iter().map(|&c| minimum.samples.saturating_sub(c)).collect();
    let accept = |s: &rrf::rrf_core::data::Sample| {
        let object = s.object as usize;
        (quotas.get(object).copied().unwrap_or(0) > 0).then_some(object)
    };
    // Configurations of their own: not the first pass's again.
    let settings = ExtractSettings { seed: settings.seed.wrapping_add(1000), ..*settings };
    progress.start("topping up small objects", quotas.iter().sum::<usize>() as u64);
    let t = Instant::now();
    let (extra, pass) =
        extract_where(file, &quotas, &accept, &SphereMethod::Marsaglia, &settings, minimum.max_configurations, &|n| {
            progress.advance(n as u64)
        })?;
    progress.finish();
    samples.append(&extra)?;
    Ok(crate::TopUpReport { pass, quotas, seconds: t.elapsed().as_secs_f64() })
}

/// Samples where the error is ([`crate::Refine`]): a pilot model on the
/// first pass's `samples`, then a second pass of `refine.fraction` × the
/// samples a one-pass run would have (estimated from the first pass's
/// yield) where the pilot's leaves are worst, appended to `samples`.
fn second_pass(
    file: &SceneFile,
    config: &DemoConfig,
    refine: &crate::Refine,
    settings: &ExtractSettings,
    samples: &mut rrf::Dataset,
    first_seconds: f64,
    progress: &dyn Progress,
) -> Result<RefineReport, LabError> {
    let first_samples = samples.len();
    let mut pilot_config = crate::pilot_config(&config.train, refine.pilot_iterations);
    pilot_config.build.seed = config.seed;
    progress.start("pilot model (its leaves' errors choose where the second pass samples)", first_samples as u64);
    let t = Instant::now();
    let (pilot, _) = train_scene(samples, &pilot_config, &|n| progress.advance(n as u64))?;
    let pilot_seconds = t.elapsed().as_secs_f64();
    progress.finish();
    let first_share = 1.0 - refine.fraction;
    let budget = (refine.fraction / first_share * first_samples as f64).round() as usize;
    let targets = crate::refine_targets(&pilot, budget, refine.power);
    progress.start("second extraction pass (where the pilot's errors are)", budget as u64);
    let t = Instant::now();
    // Enough configurations for a leaf a hundred times rarer than average.
    let max_configurations = 100 * config.configs;
    let (extra, pass) =
        crate::refine_samples(file, &pilot, &targets, &SphereMethod::Marsaglia, settings, max_configurations, &|n| {
            progress.advance(n as u64)
        })?;
    let second_seconds = t.elapsed().as_secs_f64();
    progress.finish();
    samples.append(&extra)?;
    Ok(RefineReport {
        first_samples,
        first_seconds,
        pilot_seconds,
        second_seconds,
        pilot_leaves: pilot.leaf_count(),
        targets,
        pass,
    })
}

/// The objects that cover at least [`OBJECT_SHARE`] of the measured
/// pixels (`mask`), most first, and each one's pixel mask.
fn object_shares(scene: &Scene, gbuffer: &GBuffer, mask: &[bool]) -> (Vec<ObjectShare>, Vec<Vec<bool>>) {
    let ids: Vec<Option<u32>> =
        gbuffer.points().iter().zip(mask).map(|(p, &m)| p.as_ref().filter(|_| m).map(|sp| sp.object)).collect();
    let measured = ids.iter().flatten().count();
    let mut counts = vec![0usize; scene.objects().len()];
    for id in ids.iter().flatten() {
        counts[*id as usize] += 1;
    }
    let mut shares: Vec<ObjectShare> = counts
        .iter()
        .enumerate()
        .filter(|&(_, &n)| n > 0 && n as f64 >= OBJECT_SHARE * measured as f64)
        .map(|(id, &pixels)| ObjectShare { id: id as u32, name: scene.objects()[id].clone(), pixels })
        .collect();
    shares.sort_by(|a, b| b.pixels.cmp(&a.pixels).then(a.id.cmp(&b.id)));
    let masks = shares.iter().map(|o| ids.iter().map(|id| *id == Some(o.id)).collect()).collect();
    (shares, masks)
}

/// `tracer`'s indirect error against render time as spp doubles, paths
/// starting at the pixel centres like the reference's.
fn error_curve(
    scene: &Scene,
    camera: &PinholeCamera,
    config: &DemoConfig,
    tracer: PathTracer,
    reference: &Image,
    mask: &[bool],
) -> Result<Vec<CurvePoint>, LabError> {
    let mut points = Vec::new();
    let mut spp = 1;
    while spp <= config.curve_max_spp {
        let settings = RenderSettings {
            spp,
            mode: Mode::Indirect,
            seed: config.seed ^ 0x5EED,
            tracer,
            filter: PixelFilter::Centre,
        };
        let t = Instant::now();
        let image = render(scene, camera, &settings, &|_| {})?;
        let seconds = t.elapsed().as_secs_f64();
        points.push(CurvePoint { spp, seconds, error: relative_l2(&image, reference, Some(mask))? });
        spp *= 2;
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn exposure_maps_the_95th_percentile() {
        let img = Image::from_pixels(10, 10, (0..100).map(|i| Vec3::splat(i as f32)).collect()).unwrap();
        let e = exposure(&img, &[true; 100]);
        assert!((e * 95.0 - 0.9).abs() < 1e-6, "{e}");
        assert_eq!(exposure(&img, &[false; 100]), 0.9);
    }
}

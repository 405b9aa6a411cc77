//! Retrains the main job's model on the samples of a finished run, with one
//! setting changed, and measures it on that run's held-out references: a
//! training experiment without the extraction and the references.
//!
//! ```text
//! cargo run --release --example cornell_box -- --out out/s1 --seed 1
//! cargo run --release -p rrf-lab --example retrain -- --run out/s1 --seed 1 [changes]
//!   changes: --split-dims px,py,pz,nx,ny,nz  --holdout samples|lights  --ensemble K
//!            --min-split-lights N  --samples-per-weight N  --max-depth N  --threshold E
//!            --split-unfitted-above F (0: fit every node)  --weight-decay D  --max-fail N  --max-iterations N
//!            --validation-fraction F  --refit lights|never|always  --output-encoding cbrt|sqrt|linear
//!            --view keep|ignore (default ignore, as the main job for a Lambertian scene)
//!   --model PATH: load the model from PATH if it exists, else train it and save it there
//!   --seam-probe D: also the errors with every light moved ±D in height, and of their mean
//!   --forest F: two models of one network per leaf, one cut at the midpoints, one at the fraction F
//!            of each side (other seams, another seed), and the error of their mean image
//!   --refine F: a second extraction pass of F × the run's samples, shared among the leaves of the
//!            run's model (`DIR/model.rrf`, or `--pilot PATH`) in proportion to samples × error^P
//!            (`--refine-power P`, default 2; 0 spreads them evenly), then training on both passes;
//!            `--pilot-iterations N` trains that first model instead (one network per leaf, N
//!            iterations: `rrf_lab::pilot_config`); `--first-pass F` keeps the first F of the samples
//! ```
//!
//! With no change it gives the run's own held-out indirect errors (its
//! `samples.csv` holds the samples exactly), which is how to check it. The
//! scene must be the run's (default: the Cornell box) and Lambertian: the
//! sample file does not say what its material parameters mean, so the view
//! direction is left out as the main job does for Lambertian scenes (unless
//! `--view keep`).

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use rrf::rrf_core::model::OutputEncoding;
use rrf::rrf_scene::{ExtractSettings, Image, PathTracer, SceneFile, SphereMethod, relative_l2};
use rrf::rrf_train::mlp::{Holdout, Refit};
use rrf::{Dataset, PointLight, RrfMode, SceneRrf, ViewInput, render_rrf, train_scene};
use rrf_lab::{DemoConfig, measured_pixels, pilot_config, refine_samples, refine_targets};

fn value<'a>(args: &'a [String], i: &mut usize, flag: &str) -> Result<&'a str, String> {
    *i += 1;
    args.get(*i).map(String::as_str).ok_or_else(|| format!("{flag} needs a value"))
}

fn parse<T: std::str::FromStr>(s: &str, flag: &str) -> Result<T, String> {
    s.parse().map_err(|_| format!("{flag}: cannot read {s:?}"))
}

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
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut config = DemoConfig::default_preset(root.join("scenes/cornell/scene.json"));
    let mut dir = None;
    let mut changes = Vec::new();
    let mut model_path: Option<PathBuf> = None;
    let mut seam_probe: Option<f32> = None;
    let mut refine: Option<f64> = None;
    let mut forest: Option<f64> = None;
    let mut refine_power = 2.0;
    let mut pilot: Option<PathBuf> = None;
    let mut pilot_iterations: Option<usize> = None;
    let mut first_pass: Option<f64> = None;
    let mut view = ViewInput::Ignore;
    let mut i = 0;
    while i < args.len() {
        let flag = args[i].as_str();
        match flag {
            "--run" => dir = Some(PathBuf::from(value(&args, &mut i, flag)?)),
            "--scene" => config.scene = PathBuf::from(value(&args, &mut i, flag)?),
            "--seed" => config.seed = parse(value(&args, &mut i, flag)?, flag)?,
            "--split-dims" => {
                let layout = rrf::Layout::new(3).map_err(|e| e.to_string())?;
                let names = value(&args, &mut i, flag)?;
                config.train.build.split_dims = names
                    .split(',')
                    .map(|n| layout.column_index(n).ok_or_else(|| format!("{flag}: no column {n:?}")))
                    .collect::<Result<_, _>>()?;
                changes.push(format!("{flag} {names}"));
            }
            "--holdout" => {
                let h = value(&args, &mut i, flag)?;
                let holdout = match h {
                    "lights" => Holdout::Lights,
                    "samples" => Holdout::Samples,
                    _ => return Err(format!("{flag}: lights or samples, not {h:?}")),
                };
                config.train.leaf = config.train.leaf.clone().with_holdout(holdout);
                changes.push(format!("{flag} {h}"));
            }
            "--ensemble" => {
                let k = value(&args, &mut i, flag)?;
                config.train.leaf = config.train.leaf.clone().with_ensemble(parse(k, flag)?);
                changes.push(format!("{flag} {k}"));
            }
            "--min-split-lights" | "--samples-per-weight" | "--max-depth" | "--split-unfitted-above" => {
                let v = value(&args, &mut i, flag)?;
                let n: usize = parse(v, flag)?;
                match flag {
                    "--min-split-lights" => config.train.min_split_lights = n,
                    "--samples-per-weight" => config.train.samples_per_weight = n,
                    "--max-depth" => config.train.build.max_depth = n,
                    _ => config.train.split_unfitted_above = (n > 0).then_some(n),
                }
                changes.push(format!("{flag} {v}"));
            }
            "--validation-fraction" => {
                let v = value(&args, &mut i, flag)?;
                config.train.leaf = config.train.leaf.clone().with_validation_fraction(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            "--view" => {
                let v = value(&args, &mut i, flag)?;
                view = match v {
                    "keep" => ViewInput::Keep,
                    "ignore" => ViewInput::Ignore,
                    _ => return Err(format!("{flag}: keep or ignore, not {v:?}")),
                };
                changes.push(format!("{flag} {v}"));
            }
            "--refit" => {
                let v = value(&args, &mut i, flag)?;
                let refit = match v {
                    "lights" => Refit::Lights,
                    "never" => Refit::Never,
                    "always" => Refit::Always,
                    _ => return Err(format!("{flag}: lights, never or always, not {v:?}")),
                };
                config.train.leaf = config.train.leaf.clone().with_refit(refit);
                changes.push(format!("{flag} {v}"));
            }
            "--output-encoding" => {
                let v = value(&args, &mut i, flag)?;
                let encoding = match v {
                    "cbrt" => OutputEncoding::Cbrt,
                    "sqrt" => OutputEncoding::Sqrt,
                    "linear" => OutputEncoding::Linear,
                    _ => return Err(format!("{flag}: cbrt, sqrt or linear, not {v:?}")),
                };
                config.train.leaf = config.train.leaf.clone().with_output_encoding(encoding);
                changes.push(format!("{flag} {v}"));
            }
            "--weight-decay" => {
                let v = value(&args, &mut i, flag)?;
                config.train.leaf = config.train.leaf.clone().with_weight_decay(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            "--max-fail" => {
                let v = value(&args, &mut i, flag)?;
                let solver = config.train.leaf.solver().clone().with_max_fail(parse(v, flag)?);
                config.train.leaf = config.train.leaf.clone().with_solver(solver);
                changes.push(format!("{flag} {v}"));
            }
            "--max-iterations" => {
                let v = value(&args, &mut i, flag)?;
                let solver = config.train.leaf.solver().clone().with_max_iterations(parse(v, flag)?);
                config.train.leaf = config.train.leaf.clone().with_solver(solver);
                changes.push(format!("{flag} {v}"));
            }
            "--threshold" => {
                let v = value(&args, &mut i, flag)?;
                config.train.build.error_threshold = parse(v, flag)?;
                changes.push(format!("{flag} {v}"));
            }
            "--model" => model_path = Some(PathBuf::from(value(&args, &mut i, flag)?)),
            "--seam-probe" => seam_probe = Some(parse(value(&args, &mut i, flag)?, flag)?),
            "--forest" => {
                let v = value(&args, &mut i, flag)?;
                forest = Some(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            "--pilot" => pilot = Some(PathBuf::from(value(&args, &mut i, flag)?)),
            "--pilot-iterations" => {
                let v = value(&args, &mut i, flag)?;
                pilot_iterations = Some(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            "--first-pass" => {
                let v = value(&args, &mut i, flag)?;
                first_pass = Some(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            "--refine-power" => {
                let v = value(&args, &mut i, flag)?;
                refine_power = parse(v, flag)?;
                changes.push(format!("{flag} {v}"));
            }
            "--refine" => {
                let v = value(&args, &mut i, flag)?;
                refine = Some(parse(v, flag)?);
                changes.push(format!("{flag} {v}"));
            }
            _ => return Err(format!("unknown argument {flag:?} (see the example's header)")),
        }
        i += 1;
    }
    let dir = dir.ok_or("--run DIR (the --out of a cornell_box run) is required")?;
    let mut samples = Dataset::read_csv(dir.join("samples.csv")).map_err(|e| e.to_string())?;
    let file = SceneFile::load(&config.scene).map_err(|e| e.to_string())?;
    let mut train = config.train.clone();
    train.build.seed = config.seed;
    train.view = view;
    let all = samples.len();
    if let Some(f) = first_pass {
        let keep: Vec<usize> = (0..(f * all as f64).round() as usize).collect();
        samples = samples.subset(&keep).map_err(|e| e.to_string())?;
    }
    if let Some(fraction) = refine {
        let t = Instant::now();
        let first = match pilot_iterations {
            Some(n) => train_scene(&samples, &pilot_config(&train, n), &|_| {}).map_err(|e| e.to_string())?.0,
            None => {
                SceneRrf::load(pilot.clone().unwrap_or_else(|| dir.join("model.rrf"))).map_err(|e| e.to_string())?
            }
        };
        println!("first model: {} leaves, {:.1} s", first.leaf_count(), t.elapsed().as_secs_f64());
        let budget = (fraction * all as f64).round() as usize;
        let targets = refine_targets(&first, budget, refine_power);
        let settings = ExtractSettings {
            dirs: config.dirs,
            spp: config.extract_spp,
            seed: config.seed,
            tracer: PathTracer::default().with_light_connections(config.light_connections),
            ..Default::default()
        };
        let t = Instant::now();
        let (extra, report) =
            refine_samples(&file, &first, &targets, &SphereMethod::Marsaglia, &settings, 64 * config.configs, &|_| {})
                .map_err(|e| e.to_string())?;
        for (t, filled) in targets.iter().zip(&report.filled).filter(|(t, _)| t.quota > 0) {
            println!(
                "  object {} leaf {}: error {:.1} %, {} samples, +{} of {}",
                t.object,
                t.leaf,
                100.0 * t.error,
                t.samples,
                filled,
                t.quota
            );
        }
        println!(
            "second pass: {} samples in {:.1} s ({} configurations, {} candidates)",
            extra.len(),
            t.elapsed().as_secs_f64(),
            report.configurations,
            report.candidates
        );
        samples.append(&extra).map_err(|e| e.to_string())?;
    }
    let t = Instant::now();
    let second = match forest {
        Some(at) => {
            train.leaf = train.leaf.clone().with_ensemble(1);
            let mut other = train.clone();
            other.build.split_at = at;
            other.build.seed = train.build.seed.wrapping_add(7);
            Some(train_scene(&samples, &other, &|_| {}).map_err(|e| e.to_string())?.0)
        }
        None => None,
    };
    let model = match &model_path {
        Some(p) if p.exists() => SceneRrf::load(p).map_err(|e| e.to_string())?,
        _ => {
            let (model, _) = train_scene(&samples, &train, &|_| {}).map_err(|e| e.to_string())?;
            if let Some(p) = &model_path {
                model.save(p).map_err(|e| e.to_string())?;
            }
            model
        }
    };
    let seconds = t.elapsed().as_secs_f64();

    let camera = file.camera.with_size(config.size.0, config.size.1).map_err(|e| e.to_string())?;
    let mask = measured_pixels(&file.scene, &camera);
    let light = |position| PointLight { position, intensity: config.intensity };
    let mut held: Vec<(String, Vec<PointLight>)> =
        config.lights.iter().enumerate().map(|(k, &p)| (format!("light{k}"), vec![light(p)])).collect();
    held.push(("two_lights".into(), config.lights[..2].iter().map(|&p| light(p)).collect()));
    let mut errors = Vec::new();
    for (name, lights) in &held {
        let reference =
            Image::read_exr(dir.join(format!("{name}_reference_indirect.exr"))).map_err(|e| e.to_string())?;
        let mut scene = file.scene.clone();
        scene.set_lights(lights.clone()).map_err(|e| e.to_string())?;
        let frame = render_rrf(&scene, &camera, &model, lights, RrfMode::Indirect).map_err(|e| e.to_string())?;
        let image = match &second {
            Some(other) => {
                let b = render_rrf(&scene, &camera, other, lights, RrfMode::Indirect).map_err(|e| e.to_string())?.image;
                let error = |img: &Image| relative_l2(img, &reference, Some(&mask)).map_err(|e| e.to_string());
                println!(
                    "  {name}: the midpoint tree {:.1} %, the other {:.1} %",
                    100.0 * error(&frame.image)?,
                    100.0 * error(&b)?
                );
                let pixels = frame.image.pixels().iter().zip(b.pixels()).map(|(x, y)| 0.5 * (*x + *y)).collect();
                Image::from_pixels(b.width(), b.height(), pixels).map_err(|e| e.to_string())?
            }
            None => frame.image.clone(),
        };
        errors.push(relative_l2(&image, &reference, Some(&mask)).map_err(|e| e.to_string())?);
        if let Some(d) = seam_probe {
            // The mean of the model's predictions with the lights moved ±d in height: on either
            // side of a light-height split plane near the light, a blend of the two leaves.
            let shifted = |sign: f32| -> Result<Image, String> {
                let moved: Vec<PointLight> = lights
                    .iter()
                    .map(|l| PointLight { position: l.position + rrf::glam::Vec3::Y * (sign * d), ..*l })
                    .collect();
                Ok(render_rrf(&scene, &camera, &model, &moved, RrfMode::Indirect).map_err(|e| e.to_string())?.image)
            };
            let (up, down) = (shifted(1.0)?, shifted(-1.0)?);
            let pixels = up.pixels().iter().zip(down.pixels()).map(|(a, b)| 0.5 * (*a + *b)).collect();
            let mean = Image::from_pixels(up.width(), up.height(), pixels).map_err(|e| e.to_string())?;
            let blended = relative_l2(&mean, &reference, Some(&mask)).map_err(|e| e.to_string())?;
            let e_up = relative_l2(&up, &reference, Some(&mask)).map_err(|e| e.to_string())?;
            let e_down = relative_l2(&down, &reference, Some(&mask)).map_err(|e| e.to_string())?;
            println!(
                "  {name}: +{d} {:.1} %, -{d} {:.1} %, their mean {:.1} %",
                100.0 * e_up,
                100.0 * e_down,
                100.0 * blended
            );
        }
    }
    let mean = errors.iter().sum::<f64>() / errors.len() as f64;
    let max = errors.iter().copied().fold(0.0, f64::max);
    let shown: Vec<String> = errors.iter().map(|e| format!("{:.1}", 100.0 * e)).collect();
    println!(
        "seed {} [{}]: indirect errors {} % (mean {:.1}, max {:.1}); {} leaves, training (or loading) {:.1} s",
        config.seed,
        if changes.is_empty() { "as the run".to_owned() } else { changes.join(" ") },
        shown.join(" / "),
        100.0 * mean,
        100.0 * max,
        model.leaf_count(),
        seconds
    );
    Ok(())
}

//! The few-light experiment (issue 20): samples shaped as a user's own
//! renderer produces them — one fixed camera, a few dozen light positions,
//! one sample per pixel — and how well each method predicts lights it was
//! not trained on.
//!
//! ```text
//! cargo run --release -p rrf-lab --example few_lights -- [--seed S] [--size W] [--spp K]
//!     [--held-out-spp H] [--lights 24] [--held-out 6] [--light-scale F] [--view auto|keep|ignore]
//!     [--no-ensemble] [--data-only] [--out DIR]
//! ```
//!
//! 1. `--lights` light positions from a Latin hypercube over the Cornell
//!    box's `light_region` (`rrf_scene::lhs_light_positions`), scaled about
//!    its centre by `--light-scale` (default 1), `--held-out`
//!    of them chosen inside the convex hull of the others
//!    ([`choose_held_out`]), so that predicting them is interpolation.
//! 2. Per-pixel samples (`rrf_scene::extract_pixels`) through the scene
//!    file's camera at `W`×`W` for every light, `K` paths each, with the
//!    variance of every target (the held-out lights again at `H` paths
//!    when `--held-out-spp` is given, so that their targets' own noise
//!    weighs less in the errors); `train.csv`, `heldout.csv`,
//!    `train_lights.csv` and `heldout_lights.csv` under `--out` (default
//!    `target/few_lights`). `--data-only` stops here.
//! 3. On the held-out rows, the relative L2 error of (a) the partitioned RRF
//!    trained as the main job trains (`rrf_lab::DemoConfig::default_preset`),
//!    (b) one 20-10 network on all training rows (ensembles of 1 and 2),
//!    (c) copying the same pixel's target under the nearest training light
//!    (`--no-ensemble` leaves out (b)'s ensemble of 2), (d) one 20-10
//!    network per object fitted for 100 iterations without early stopping;
//!    and the noise floor of the held-out targets, the error a perfect
//!    predictor shows against them. Overall and by held-out light, also in
//!    `results.md` under `--out`. `--view` sets what (a), (b) and (d) read
//!    in the view slot (`rrf::rrf_train::ViewInput`): `auto`, the default,
//!    the direction toward the camera's eye, computed from the position
//!    (every sample is seen from that eye: the model gets it as its view
//!    anchor); `keep` the file's `v`; `ignore` nothing
//!    (`docs/experiments.md`, "A view anchor for per-pixel data").
//!
//! Cost on the project's shared two-core machine: about 5 minutes at the
//! default size (92: 139 230 training rows; extraction 23 s, (a) 42 s, (b)
//! 34 s and 202 s), 3 minutes with `--light-scale 0.5`
//! (`docs/experiments.md`, "The few-light dataset").

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use rand::SeedableRng;
use rrf::glam::{DVec3, Vec3};
use rrf::rrf_core::EvalOptions;
use rrf::rrf_scene::{InsideTest, PixelSettings, Region, SceneFile, extract_pixels, lhs_light_positions};
use rrf::rrf_train::ViewInput;
use rrf::{Dataset, Layout, RelativeL2, train_scene};
use rrf_lab::DemoConfig;

/// The command line, with its defaults.
#[derive(Debug, Clone)]
struct Args {
    seed: u64,
    /// 92: 7 735 of its 8 464 pixels see the box, 139 230 training rows
    /// for 18 training lights.
    size: u32,
    /// 128 paths per sample: about 50 s of extraction on two cores (release
    /// build), 185 640 samples.
    spp: u32,
    /// Paths per held-out sample (0: as `spp`): the held-out targets are the
    /// measurement's reference, and their noise floor bounds every error.
    held_out_spp: u32,
    lights: usize,
    held_out: usize,
    /// The light region: the scene's `light_region` scaled about its centre
    /// by this factor (1: the whole region).
    light_scale: f32,
    /// Whether the networks of (a), (b) and (d) read the view direction.
    view: ViewInput,
    /// Leave out (b) with two averaged networks (the slowest method).
    no_ensemble: bool,
    data_only: bool,
    out: PathBuf,
}

impl Default for Args {
    fn default() -> Self {
        Self {
            seed: 1,
            size: 92,
            spp: 128,
            held_out_spp: 0,
            lights: 24,
            held_out: 6,
            light_scale: 1.0,
            view: ViewInput::Auto,
            no_ensemble: false,
            data_only: false,
            out: PathBuf::from("target/few_lights"),
        }
    }
}

fn parse_args(args: &[String]) -> Result<Args, String> {
    let mut a = Args::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let value = || it.clone().next().cloned().filter(|v| !v.starts_with("--"));
        let number = |v: Option<String>| -> Result<u64, String> {
            let v = v.ok_or_else(|| format!("{flag} needs a value"))?;
            v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"))
        };
        match flag.as_str() {
            "--seed" => a.seed = number(value())?,
            "--size" => a.size = u32::try_from(number(value())?).map_err(|e| format!("--size: {e}"))?,
            "--spp" => a.spp = u32::try_from(number(value())?).map_err(|e| format!("--spp: {e}"))?,
            "--held-out-spp" => {
                a.held_out_spp = u32::try_from(number(value())?).map_err(|e| format!("--held-out-spp: {e}"))?;
            }
            "--lights" => a.lights = number(value())? as usize,
            "--held-out" => a.held_out = number(value())? as usize,
            "--out" => a.out = PathBuf::from(value().ok_or("--out needs a value")?),
            "--light-scale" => {
                let v = value().ok_or("--light-scale needs a value")?;
                a.light_scale = v.parse().map_err(|e| format!("--light-scale {v}: {e}"))?;
                if !(a.light_scale > 0.0 && a.light_scale <= 1.0) {
                    return Err(format!("--light-scale {v}: must be in (0, 1]"));
                }
            }
            "--view" => {
                a.view = match value().as_deref() {
                    Some("auto") => ViewInput::Auto,
                    Some("keep") => ViewInput::Keep,
                    Some("ignore") => ViewInput::Ignore,
                    v => return Err(format!("--view: auto, keep or ignore, not {v:?}")),
                };
            }
            "--no-ensemble" => {
                a.no_ensemble = true;
                continue;
            }
            "--data-only" => {
                a.data_only = true;
                continue;
            }
            "--help" | "-h" => return Err(String::new()),
            other => return Err(format!("unknown argument {other}")),
        }
        it.next();
    }
    if a.size == 0 || a.spp == 0 {
        return Err("--size and --spp must be at least 1".into());
    }
    if a.held_out == 0 || a.held_out.saturating_add(4) > a.lights {
        return Err(format!(
            "--held-out {} of --lights {}: at least 1 held out and 4 kept (a hull in 3-D)",
            a.held_out, a.lights
        ));
    }
    Ok(a)
}

/// Whether `p` lies in the convex hull of `s` (its boundary included, to a
/// relative tolerance of 1e-12), by facets: `p` is outside `conv(S)` iff
/// some plane through three points of `S` has all of `S` on one side and
/// `p` strictly on the other (for `S` spanning 3-D, the planes of the
/// hull's facets are among these, and one of them separates any outside
/// point). `false` when `S` spans less than three dimensions (fewer than 4
/// points or all on one plane): its hull has no interior. O(|S|⁴).
fn in_hull(p: DVec3, s: &[DVec3]) -> bool {
    let scale = s.iter().fold(p.abs().max_element(), |m, q| m.max(q.abs().max_element())).max(f64::MIN_POSITIVE);
    let mut full_dimensional = false;
    for i in 0..s.len() {
        for j in i + 1..s.len() {
            for k in j + 1..s.len() {
                let normal = (s[j] - s[i]).cross(s[k] - s[i]);
                let length = normal.length();
                if length <= 1e-12 * scale * scale {
                    continue; // three points on a line
                }
                let eps = 1e-12 * length * scale;
                let side = |q: DVec3| normal.dot(q - s[i]);
                let (above, below) = s.iter().fold((false, false), |(a, b), &q| {
                    let d = side(q);
                    (a || d > eps, b || d < -eps)
                });
                full_dimensional |= above || below;
                if above && below {
                    continue; // not a supporting plane
                }
                let d = side(p);
                if (!above && d > eps) || (!below && d < -eps) {
                    return false;
                }
            }
        }
    }
    full_dimensional
}

/// Chooses `count` of `points` to hold out, each inside the convex hull of
/// the points kept ([`in_hull`]): greedily, in index order, a point joins
/// the held-out set when it and every point already held out lie inside the
/// hull of the points that would be left. The indices in the order chosen;
/// `None` when fewer than `count` can be chosen.
fn choose_held_out(points: &[DVec3], count: usize) -> Option<Vec<usize>> {
    let mut held: Vec<usize> = Vec::new();
    while held.len() < count {
        let next = (0..points.len()).filter(|i| !held.contains(i)).find(|&c| {
            let kept: Vec<DVec3> =
                (0..points.len()).filter(|i| *i != c && !held.contains(i)).map(|i| points[i]).collect();
            held.iter().chain([&c]).all(|&h| in_hull(points[h], &kept))
        })?;
        held.push(next);
    }
    Some(held)
}

/// One method's line of the table.
struct Row {
    method: String,
    /// Its predictions of the held-out rows.
    predicted: Vec<Vec3>,
    held_out: f64,
    train: Option<f64>,
    leaves: Option<usize>,
    seconds: f64,
}

/// A scene model trained on `train` with `config`, as a table row measured
/// on `heldout`, and its training report.
fn scene_model_row(
    method: &str,
    train: &Dataset,
    heldout: &Dataset,
    config: &rrf::TrainConfig,
) -> Result<(Row, rrf::TrainReport), Box<dyn std::error::Error>> {
    let t = Instant::now();
    let (model, report) = train_scene(train, config, &|_| {})?;
    let seconds = t.elapsed().as_secs_f64();
    let predicted = model.predict(heldout)?;
    let row = Row {
        method: method.into(),
        held_out: relative(&predicted, heldout),
        predicted,
        train: Some(relative(&model.predict(train)?, train)),
        leaves: Some(report.leaf_count()),
        seconds,
    };
    Ok((row, report))
}

fn relative(pred: &[Vec3], data: &Dataset) -> f64 {
    relative_in(pred, data, 0..data.len())
}

/// The relative L2 error over the rows `rows` of `data`.
fn relative_in(pred: &[Vec3], data: &Dataset, rows: std::ops::Range<usize>) -> f64 {
    let mut acc = RelativeL2::default();
    for i in rows {
        acc.add(pred[i], data.target_rgb(i).unwrap_or_default());
    }
    acc.value()
}

/// The noise floor of the rows `rows`: `sqrt(Σ var / Σ ||ref||²)`, the
/// relative L2 error of the exact values against the noisy targets (in
/// expectation), from each target's variance.
fn noise_floor(data: &Dataset, rows: std::ops::Range<usize>) -> f64 {
    let (mut var, mut norm) = (0.0f64, 0.0f64);
    for i in rows {
        var += f64::from(data.variance_rgb(i).map_or(0.0, |v| v.x + v.y + v.z));
        norm += data.target_rgb(i).unwrap_or_default().as_dvec3().length_squared();
    }
    (var / norm).sqrt()
}

/// Predictions of one network (a leaf) on every row of `data`.
fn predict_leaf(leaf: &rrf::Leaf, data: &Dataset) -> Result<Vec<Vec3>, rrf::CoreError> {
    let columns = data.input_columns();
    let mut raw = vec![0.0f32; columns.len()];
    (0..data.len())
        .map(|i| {
            for (r, c) in raw.iter_mut().zip(&columns) {
                *r = c[i];
            }
            leaf.eval_raw(EvalOptions::default(), &raw)
        })
        .collect()
}

/// Nearest-light copy: for every row of light `k` (rows `k·covered ..`),
/// the target of the same pixel under light `source(k)`, 0 where that row
/// is not the same surface point (a pixel not covered there; coverage is
/// the camera's, so it does not happen here, and this checks it).
fn copy_nearest(data: &Dataset, covered: usize, rows_of: &[usize], source: &[usize]) -> Vec<Vec3> {
    let column = |k: usize| data.input(Layout::POSITION + k).expect("a position column");
    let (x, y, z) = (column(0), column(1), column(2));
    let position = |i: usize| Vec3::new(x[i], y[i], z[i]);
    rows_of
        .iter()
        .zip(source)
        .flat_map(|(&k, &s)| {
            (0..covered).map(move |c| {
                let (row, from) = (k * covered + c, s * covered + c);
                if position(row) == position(from) { data.target_rgb(from).unwrap_or_default() } else { Vec3::ZERO }
            })
        })
        .collect()
}

/// The nearest of `candidates` (light indices) to light `k`.
fn nearest(lights: &[Vec3], k: usize, candidates: &[usize]) -> usize {
    let d = |j: &&usize| lights[**j].distance_squared(lights[k]);
    *candidates.iter().filter(|&&j| j != k).min_by(|a, b| d(a).total_cmp(&d(b))).expect("another light")
}

fn write_lights(path: &Path, lights: &[Vec3], indices: &[usize]) -> std::io::Result<()> {
    let mut text = String::from("light,x,y,z\n");
    for &k in indices {
        let l = lights[k];
        let _ = writeln!(text, "{k},{},{},{}", l.x, l.y, l.z);
    }
    std::fs::write(path, text)
}

fn run(a: &Args) -> Result<(), Box<dyn std::error::Error>> {
    let started = Instant::now();
    let scene_path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let file = SceneFile::load(scene_path)?;
    std::fs::create_dir_all(&a.out)?;

    // 1. Lights, and the held-out ones inside the hull of the others.
    let centre = (file.light_region.min + file.light_region.max) / 2.0;
    let half = (file.light_region.max - file.light_region.min) / 2.0 * a.light_scale;
    let region = Region::new("light_region", centre - half, centre + half)?;
    let (lights, replaced) = lhs_light_positions(&file.scene, &region, a.lights, &InsideTest::default(), a.seed)?;
    let points: Vec<DVec3> = lights.iter().map(|l| l.as_dvec3()).collect();
    let held: Vec<usize> = choose_held_out(&points, a.held_out).ok_or_else(|| {
        format!("fewer than {} of the {} lights lie inside the hull of the others", a.held_out, a.lights)
    })?;
    let mut held_sorted = held.clone();
    held_sorted.sort_unstable();
    let train_lights: Vec<usize> = (0..lights.len()).filter(|k| !held.contains(k)).collect();
    println!(
        "{} lights by LHS over light_region x {} ({:?} to {:?}; {replaced} inside the blocks replaced); held out \
         (inside the hull of the other {}): {held_sorted:?}",
        a.lights,
        a.light_scale,
        region.min.to_array(),
        region.max.to_array(),
        train_lights.len()
    );

    // 2. Per-pixel samples for every light.
    let camera = file.camera.with_size(a.size, a.size)?;
    let settings = PixelSettings { spp: a.spp, seed: a.seed, ..Default::default() };
    let t = Instant::now();
    let (data, report) = extract_pixels(&file.scene, &camera, &lights, &settings, &|_| {})?;
    let extract_seconds = t.elapsed().as_secs_f64();
    println!(
        "extraction: {} samples ({} of {} pixels covered x {} lights, {} paths each) in {extract_seconds:.1} s ({} cores \
         available)",
        report.samples,
        report.covered,
        report.pixels,
        report.lights,
        a.spp,
        std::thread::available_parallelism().map_or(1, usize::from)
    );
    let rows = |ks: &[usize]| -> Vec<usize> {
        ks.iter().flat_map(|&k| k * report.covered..(k + 1) * report.covered).collect()
    };
    let train = data.subset(&rows(&train_lights))?;
    let heldout = if a.held_out_spp == 0 || a.held_out_spp == a.spp {
        data.subset(&rows(&held_sorted))?
    } else {
        // The held-out lights again, at their own path count and seed.
        let held_lights: Vec<_> = held_sorted.iter().map(|&k| lights[k]).collect();
        let settings = PixelSettings { spp: a.held_out_spp, seed: a.seed ^ 0x4E1D, ..Default::default() };
        let t = Instant::now();
        let (h, _) = extract_pixels(&file.scene, &camera, &held_lights, &settings, &|_| {})?;
        println!("held-out targets: {} paths each, {:.1} s", a.held_out_spp, t.elapsed().as_secs_f64());
        h
    };
    train.write_csv(a.out.join("train.csv"))?;
    heldout.write_csv(a.out.join("heldout.csv"))?;
    write_lights(&a.out.join("train_lights.csv"), &lights, &train_lights)?;
    write_lights(&a.out.join("heldout_lights.csv"), &lights, &held_sorted)?;
    println!("{} training rows, {} held-out rows under {}", train.len(), heldout.len(), a.out.display());
    if a.data_only {
        return Ok(());
    }

    // The noise floor: what a perfect predictor's error against the noisy targets is.
    let floor = noise_floor(&heldout, 0..heldout.len());

    let mut table = Vec::new();

    // (a) The partitioned RRF, trained as the main job trains (its samples are seen from one
    // camera, so `--view auto` reads the direction toward its eye in place of v).
    let preset = DemoConfig::default_preset(scene_path);
    let mut config = preset.train.clone();
    config.build.seed = a.seed;
    config.view = a.view;
    eprintln!("training (a), the partitioned RRF ...");
    let (row, train_report) = scene_model_row("(a) partitioned RRF (main job's training)", &train, &heldout, &config)?;
    table.push(row);
    eprintln!("  {}", train_report.summary());

    // (b) One network on all training rows, reading what (a)'s networks read in the view slot.
    let (b_train, b_heldout) = match config.view_anchor(&train) {
        Some(eye) => (train.clone().with_view_anchor(eye)?, heldout.clone().with_view_anchor(eye)?),
        None => (train.clone(), heldout.clone()),
    };
    for members in if a.no_ensemble { &[1][..] } else { &[1, 2][..] } {
        let members = *members;
        let trainer = config.leaf_for(&b_train).with_hidden(&[20, 10]).with_ensemble(members);
        eprintln!("training (b), one 20-10 network, ensemble {members} ...");
        let t = Instant::now();
        let fit = trainer.train(&b_train, &mut rand::rngs::StdRng::seed_from_u64(a.seed))?;
        let seconds = t.elapsed().as_secs_f64();
        eprintln!(
            "  {} iterations, {}; train {:.4}, validation {:.4}",
            fit.report.iterations,
            fit.report.termination.name(),
            fit.train_error,
            fit.validation_error.unwrap_or(f64::NAN)
        );
        let predicted = predict_leaf(&fit.leaf, &b_heldout)?;
        table.push(Row {
            method: format!("(b) one 20-10 network, ensemble {members}"),
            held_out: relative(&predicted, &b_heldout),
            predicted,
            train: Some(relative(&predict_leaf(&fit.leaf, &b_train)?, &b_train)),
            leaves: Some(1),
            seconds,
        });
    }

    // (d) One network per object, fitted without early stopping: with few
    // lights, the error on the handful a fit would hold out is too noisy to
    // stop on (docs/experiments.md, "The few-light dataset with its lights
    // close together").
    let mut whole = config.clone();
    whole.build.max_depth = 0;
    let solver = whole.leaf.solver().clone().with_max_iterations(100);
    whole.leaf = whole.leaf.clone().with_ensemble(1).with_validation_fraction(0.0).with_solver(solver);
    eprintln!("training (d), one 20-10 network per object, 100 iterations, no early stopping ...");
    let (d_row, _) = scene_model_row("(d) one 20-10 network per object, no early stopping", &train, &heldout, &whole)?;

    // (c) Nearest-light copy. Its "training error" copies every training
    // light from its nearest other training light (leave one light out).
    let t = Instant::now();
    let source: Vec<usize> = held_sorted.iter().map(|&k| nearest(&lights, k, &train_lights)).collect();
    let copied = copy_nearest(&data, report.covered, &held_sorted, &source);
    let loo_source: Vec<usize> = train_lights.iter().map(|&k| nearest(&lights, k, &train_lights)).collect();
    let loo = copy_nearest(&data, report.covered, &train_lights, &loo_source);
    table.push(Row {
        method: "(c) nearest-light copy".into(),
        held_out: relative(&copied, &heldout),
        predicted: copied,
        train: Some(relative(&loo, &train)),
        leaves: None,
        seconds: t.elapsed().as_secs_f64(),
    });
    table.push(d_row);

    // The table.
    let mut text = String::new();
    let _ = writeln!(
        text,
        "held-out noise floor sqrt(sum var / sum |ref|^2) = {:.4} ({} held-out rows, {} paths per sample)\n",
        floor,
        heldout.len(),
        if a.held_out_spp == 0 { a.spp } else { a.held_out_spp }
    );
    let _ = writeln!(text, "| method | held-out error | without the noise floor | training error | leaves | seconds |");
    let _ = writeln!(text, "|---|---|---|---|---|---|");
    for r in &table {
        let denoised = (r.held_out * r.held_out - floor * floor).max(0.0).sqrt();
        let _ = writeln!(
            text,
            "| {} | {:.4} | {:.4} | {} | {} | {:.1} |",
            r.method,
            r.held_out,
            denoised,
            r.train.map_or("-".into(), |e| format!("{e:.4}")),
            r.leaves.map_or("-".into(), |n| n.to_string()),
            r.seconds
        );
    }
    // By held-out light: which lights the error comes from.
    let _ = writeln!(text, "\nBy held-out light (held-out error of each method, in the order above):\n");
    // "(a)", "(b) 1", "(b) 2", "(c)", "(d)": (b)'s ensemble size is its method's last word.
    let labels: Vec<String> = table
        .iter()
        .map(|r| {
            let first = r.method.split(' ').next().unwrap_or("");
            if first == "(b)" { format!("(b) {}", r.method.rsplit(' ').next().unwrap_or("")) } else { first.to_owned() }
        })
        .collect();
    let _ = writeln!(
        text,
        "| light | position | nearest training light (distance) | noise floor | {} |",
        labels.join(" | ")
    );
    let _ = writeln!(text, "|---|---|---|---|{}", "---|".repeat(labels.len()));
    for (j, (&k, &s)) in held_sorted.iter().zip(&source).enumerate() {
        let block = j * report.covered..(j + 1) * report.covered;
        let l = lights[k];
        let _ = write!(
            text,
            "| {k} | ({:.3}, {:.3}, {:.3}) | {s} ({:.3}) | {:.4} |",
            l.x,
            l.y,
            l.z,
            l.distance(lights[s]),
            noise_floor(&heldout, block.clone())
        );
        for r in &table {
            let _ = write!(text, " {:.4} |", relative_in(&r.predicted, &heldout, block.clone()));
        }
        text.push('\n');
    }
    let _ = writeln!(
        text,
        "\n(c)'s training error: each training light copied from its nearest other training light.\n\
         extraction {extract_seconds:.1} s, whole run {:.1} s.",
        started.elapsed().as_secs_f64()
    );
    let command = format!(
        "cargo run --release -p rrf-lab --example few_lights -- --seed {} --size {} --spp {} --held-out-spp {} --lights {} \
         --held-out {} --light-scale {} --view {}{} --out {}",
        a.seed,
        a.size,
        a.spp,
        a.held_out_spp,
        a.lights,
        a.held_out,
        a.light_scale,
        match a.view {
            ViewInput::Auto => "auto",
            ViewInput::Keep => "keep",
            ViewInput::Ignore => "ignore",
        },
        if a.no_ensemble { " --no-ensemble" } else { "" },
        a.out.display()
    );
    let _ = writeln!(text, "command: {command}");
    print!("\n{text}");
    std::fs::write(a.out.join("results.md"), text)?;
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a = match parse_args(&args) {
        Ok(a) => a,
        Err(e) if e.is_empty() => {
            println!(
                "cargo run --release -p rrf-lab --example few_lights -- [--seed S] [--size W] [--spp K] [--held-out-spp H] \
                 [--lights 24] [--held-out 6] [--light-scale F] [--view auto|keep|ignore] [--no-ensemble] [--data-only] \
                 [--out DIR]\ndefaults: {:?}",
                Args::default()
            );
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("error: {e} (try --help)");
            return ExitCode::from(2);
        }
    };
    match run(&a) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    fn cube() -> Vec<DVec3> {
        (0..8).map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64)).collect()
    }

    /// Whether `p` lies in the tetrahedron `t` (barycentric signs).
    fn in_tetrahedron(p: DVec3, t: [DVec3; 4]) -> bool {
        let det = |a: DVec3, b: DVec3, c: DVec3| a.dot(b.cross(c));
        let total = det(t[1] - t[0], t[2] - t[0], t[3] - t[0]);
        if total.abs() < 1e-12 {
            return false;
        }
        let w = [
            det(t[1] - p, t[2] - p, t[3] - p) / total,
            det(p - t[0], t[2] - t[0], t[3] - t[0]) / total,
            det(t[1] - t[0], p - t[0], t[3] - t[0]) / total,
            det(t[1] - t[0], t[2] - t[0], p - t[0]) / total,
        ];
        w.iter().all(|&x| x >= -1e-9)
    }

    #[test]
    fn hull_of_a_cube() {
        let s = cube();
        assert!(in_hull(DVec3::splat(0.5), &s));
        assert!(in_hull(DVec3::new(0.5, 0.5, 1.0), &s), "a point on a face is in the hull");
        assert!(in_hull(DVec3::ONE, &s), "and so is a corner");
        assert!(!in_hull(DVec3::new(0.5, 0.5, 1.0 + 1e-6), &s));
        assert!(!in_hull(DVec3::new(1.01, 1.01, 0.5), &s));
        assert!(!in_hull(DVec3::splat(-0.001), &s));
        // No interior: fewer than four points, or all on one plane.
        assert!(!in_hull(DVec3::ZERO, &s[..3]));
        let square: Vec<DVec3> = s.iter().copied().filter(|p| p.z == 0.0).collect();
        assert!(!in_hull(DVec3::new(0.5, 0.5, 0.0), &square));
    }

    /// Against Carathéodory: a point is in the hull of points in 3-D iff it
    /// is in a tetrahedron of four of them.
    #[test]
    fn hull_agrees_with_tetrahedra() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(5);
        let mut inside = 0;
        for _ in 0..40 {
            let s: Vec<DVec3> =
                (0..7).map(|_| DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0).collect();
            for _ in 0..20 {
                let p = DVec3::new(rng.random(), rng.random(), rng.random()) * 2.0 - 1.0;
                let n = s.len();
                let mut by_tetrahedra = false;
                for a in 0..n {
                    for b in a + 1..n {
                        for c in b + 1..n {
                            for d in c + 1..n {
                                by_tetrahedra |= in_tetrahedron(p, [s[a], s[b], s[c], s[d]]);
                            }
                        }
                    }
                }
                assert_eq!(in_hull(p, &s), by_tetrahedra, "{p} in {s:?}");
                inside += usize::from(by_tetrahedra);
            }
        }
        assert!(inside > 50 && inside < 750, "both cases are exercised: {inside} of 800 inside");
    }

    #[test]
    fn held_out_points_lie_inside_the_hull_of_the_kept() {
        let mut points = cube();
        points.insert(2, DVec3::new(0.2, 0.3, 0.4));
        points.push(DVec3::splat(0.5));
        points.push(DVec3::new(0.9, 0.1, 0.5));
        let held = choose_held_out(&points, 3).unwrap();
        assert_eq!(held, vec![2, 9, 10], "the interior points, in index order");
        let kept: Vec<DVec3> = (0..points.len()).filter(|i| !held.contains(i)).map(|i| points[i]).collect();
        assert!(held.iter().all(|&h| in_hull(points[h], &kept)));
        assert_eq!(choose_held_out(&points, 4), None, "a corner of the cube never lies inside the others' hull");
        // Random points: every choice is inside the final hull.
        let mut rng = rand::rngs::SmallRng::seed_from_u64(2);
        let points: Vec<DVec3> = (0..24).map(|_| DVec3::new(rng.random(), rng.random(), rng.random())).collect();
        let held = choose_held_out(&points, 6).unwrap();
        let kept: Vec<DVec3> = (0..24).filter(|i| !held.contains(i)).map(|i| points[i]).collect();
        assert_eq!(held.len(), 6);
        assert!(held.iter().all(|&h| in_hull(points[h], &kept)));
    }

    #[test]
    fn arguments_parse_with_defaults() {
        let a = parse_args(&[]).unwrap();
        assert_eq!((a.seed, a.size, a.spp, a.lights, a.held_out, a.light_scale), (1, 92, 128, 24, 6, 1.0));
        let args: Vec<String> = ["--size", "16", "--spp", "4", "--seed", "3", "--out", "x", "--light-scale", "0.5"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let a = parse_args(&args).unwrap();
        assert_eq!((a.seed, a.size, a.spp, a.out, a.light_scale), (3, 16, 4, PathBuf::from("x"), 0.5));
        assert_eq!(a.view, ViewInput::Auto);
        let a = parse_args(&["--view".to_owned(), "keep".to_owned()]).unwrap();
        assert_eq!(a.view, ViewInput::Keep);
        for bad in [
            &["--size"][..],
            &["--size", "0"],
            &["--held-out", "21"],
            &["--what"],
            &["--spp", "x"],
            &["--light-scale", "0"],
            &["--light-scale", "1.5"],
            &["--light-scale", "nan"],
            &["--view", "sideways"],
            &["--view"],
        ] {
            let args: Vec<String> = bad.iter().map(|s| s.to_string()).collect();
            assert!(parse_args(&args).is_err(), "{bad:?}");
        }
    }
}

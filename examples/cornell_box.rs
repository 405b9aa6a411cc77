//! The main job: the radiance-regression-function method end to end on the
//! Cornell box — extraction, partitioned training, held-out renders against
//! converged path-traced references, and the error-against-time report.
//!
//! ```text
//! cargo run --release --example cornell_box                      # default preset, a few minutes
//! cargo run --release --example cornell_box -- --preset quality  # better numbers, much longer
//! cargo run --release --example cornell_box -- --preset tiny     # seconds, for a smoke test
//! cargo run --release --example cornell_box -- --preset room    # the breakfast room, about 10 minutes
//!     [--scene scenes/cornell/scene.json] [--out out/cornell_box] [--seed 1] [--design plain|cd]
//! ```
//!
//! Everything goes under `out/cornell_box/` (see `report.md` there).

#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};
use rrf::rrf_scene::ConfigDesign;
use rrf_lab::{DemoConfig, Progress, run};

/// Progress bars with the time left, one per stage.
struct Bars(Mutex<Option<ProgressBar>>);

impl Progress for Bars {
    fn start(&self, stage: &str, total: u64) {
        let bar = if total == 0 {
            let b = ProgressBar::new_spinner();
            b.enable_steady_tick(Duration::from_millis(200));
            b.set_style(ProgressStyle::with_template("{spinner} {msg} ({elapsed})").expect("valid template"));
            b
        } else {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({elapsed}, {eta} left)")
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b
        };
        bar.set_message(stage.to_owned());
        *self.0.lock().expect("progress lock") = Some(bar);
    }
    fn advance(&self, n: u64) {
        if let Some(b) = self.0.lock().expect("progress lock").as_ref() {
            b.inc(n);
        }
    }
    fn finish(&self) {
        if let Some(b) = self.0.lock().expect("progress lock").take() {
            b.finish();
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut preset = "default".to_owned();
    let mut scene = None;
    let mut out = PathBuf::from("out/cornell_box");
    let mut seed = None;
    let mut design = None;
    let mut refine: Option<f64> = None;
    let mut render_references = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        // A flag's value: the next argument, unless it is missing or another flag.
        let Some(value) = (match a.as_str() {
            "--preset" | "--scene" | "--out" | "--seed" | "--design" | "--refine" => {
                it.next().filter(|v| !v.starts_with("--")).cloned()
            }
            _ => Some(String::new()),
        }) else {
            eprintln!("error: {a} needs a value (try --help)");
            return ExitCode::from(2);
        };
        match a.as_str() {
            "--preset" => preset = value,
            "--scene" => scene = Some(PathBuf::from(value)),
            "--out" => out = PathBuf::from(value),
            "--seed" => match value.parse::<u64>() {
                Ok(s) => seed = Some(s),
                Err(_) => {
                    eprintln!("error: --seed {value:?}: needs a whole number from 0 to {}", u64::MAX);
                    return ExitCode::from(2);
                }
            },
            "--refine" => match value.parse::<f64>() {
                Ok(f) if (0.0..1.0).contains(&f) => refine = Some(f),
                _ => {
                    eprintln!("error: --refine {value:?}: needs a fraction from 0 (one pass) to below 1");
                    return ExitCode::from(2);
                }
            },
            "--design" => match value.as_str() {
                "plain" => design = Some(ConfigDesign::Plain),
                "cd" => design = Some(ConfigDesign::CenteredDiscrepancy),
                _ => {
                    eprintln!("error: --design {value:?}: plain or cd");
                    return ExitCode::from(2);
                }
            },
            "--render-references" => render_references = true,
            "-h" | "--help" => {
                println!(
                    "cornell_box [--preset default|quality|tiny|room] [--scene SCENE.json] [--out DIR] [--seed N] [--design plain|cd] [--refine F] [--render-references]"
                );
                println!("  --seed N: seed of the design, extraction, training and references (default 1)");
                println!(
                    "  --design: the configurations' Latin hypercube, plain (default) or optimised for centred discrepancy"
                );
                println!(
                    "  --render-references: render the held-out references even where the scene's references/ holds them"
                );
                println!(
                    "  --refine F: the share of the samples a second extraction pass puts where a pilot model's errors are (0: one pass)"
                );
                return ExitCode::SUCCESS;
            }
            other => {
                eprintln!("error: unknown argument '{other}' (try --help)");
                return ExitCode::from(2);
            }
        }
    }
    // The room preset is made for the breakfast room; every other preset for the Cornell box.
    let default_scene =
        if preset == "room" { "/scenes/breakfast-room/scene.xml" } else { "/scenes/cornell/scene.json" };
    let scene = scene.unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(&default_scene[1..]));
    let Some(mut config) = DemoConfig::preset(&preset, &scene) else {
        eprintln!("error: unknown preset '{preset}' (default, quality, tiny or room)");
        return ExitCode::from(2);
    };
    if let Some(s) = seed {
        config.seed = s;
    }
    if let Some(d) = design {
        config.design = d;
    }
    if render_references {
        config.stored_references = false;
    }
    match refine {
        Some(0.0) => config.refine = None,
        Some(fraction) => {
            let pilot_iterations = config.refine.map_or(20, |r| r.pilot_iterations);
            let power = config.refine.map_or(2.0, |r| r.power);
            config.refine = Some(rrf_lab::Refine { fraction, pilot_iterations, power });
        }
        None => {}
    }
    println!(
        "RRF main job, {} preset, seed {}: {} configurations x {} directions x {} paths, {}x{} renders, references {} spp or more",
        config.name,
        config.seed,
        config.configs,
        config.dirs,
        config.extract_spp,
        config.size.0,
        config.size.1,
        config.reference_spp
    );
    match run(&config, &out, &Bars(Mutex::new(None))) {
        Ok(report) => {
            println!("{}", report.train.summary());
            println!("extraction {:.1} s, training {:.1} s", report.extract_seconds, report.train.wall_seconds);
            for h in &report.held_out {
                println!(
                    "{:>10}: indirect error {:5.1} %, full {:5.1} % (reference noise {:.1} %), against a box-filtered \
                     reference {:.1} %; RRF {:.4} s, {}",
                    h.name,
                    100.0 * h.indirect_error,
                    100.0 * h.full_error,
                    100.0 * h.reference_noise,
                    100.0 * h.box_indirect_error,
                    h.rrf_seconds,
                    match h.stored_reference {
                        Some((spp, _)) => format!("stored reference of {spp} paths"),
                        None => format!("reference {:.1} s beside training", h.reference_seconds),
                    }
                );
            }
            let show = |x: Option<f64>| x.map_or("not reached within the curve".into(), |x| format!("{x:.0}x"));
            let (plain, connected) = report.equal_error_speedups();
            println!(
                "equal-error speed-up over the path tracer: {} (plain), {} (with light connections)",
                show(plain),
                show(connected)
            );
            println!("wrote {} ({:.0} s in all)", out.join("report.md").display(), report.wall_seconds);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! Fits NIST StRD nonlinear regression problems from both start points and
//! grades each fit by its log relative error (LRE).
//!
//! ```text
//! cargo run --release -p rrf-train --example nist -- rrf-train/tests/data/nist
//! cargo run --release -p rrf-train --example nist -- path/to/MGH09.dat path/to/BoxBOD.dat
//! cargo run --release -p rrf-train --example nist -- --no-geodesic --damping=marquardt rrf-train/tests/data/nist
//! cargo run --release -p rrf-train --example nist -- --scale=6 rrf-train/tests/data/nist
//! ```
//!
//! Options change the solver from its defaults, for comparison;
//! `--scale=K` fits every problem with parameter `j` divided by
//! `10^(K·(−1)^j)` (its model rescaled to match), which a scale-invariant
//! method does not notice.
//!
//! One line per run: `problem start lre_params lre_rss iterations
//! evaluations termination`, then `solved N of M (min LRE >= 4), mean LRE X`
//! (the mean of the per-run minimum parameter LRE).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::path::PathBuf;
use std::process::ExitCode;

use rrf_train::nist::NistProblem;
use rrf_train::{Damping, GeodesicAcceleration, LevenbergMarquardt, Schedule};

fn files(args: &[String]) -> std::io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for a in args {
        let p = PathBuf::from(a);
        if p.is_dir() {
            let mut v: Vec<PathBuf> = std::fs::read_dir(&p)?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| f.extension().is_some_and(|x| x.eq_ignore_ascii_case("dat")))
                .collect();
            v.sort();
            out.extend(v);
        } else {
            out.push(p);
        }
    }
    Ok(out)
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let mut solver = LevenbergMarquardt::new();
    let mut scale_exponent = 0i32;
    for flag in args.iter().filter(|a| a.starts_with("--")) {
        if let Some(k) = flag.strip_prefix("--scale=") {
            let Ok(k) = k.parse() else {
                eprintln!("--scale takes an integer exponent, not {k}");
                return ExitCode::from(2);
            };
            scale_exponent = k;
            continue;
        }
        solver = match flag.as_str() {
            "--no-geodesic" => solver.with_geodesic_acceleration(None),
            "--no-fallback" => solver.with_fallback(None),
            "--geodesic" => solver.with_geodesic_acceleration(Some(GeodesicAcceleration::default())),
            "--damping=marquardt" => solver.with_damping(Damping::Marquardt { floor: 1e-12 }),
            "--damping=running-max" => solver.with_damping(Damping::RunningMax { floor: 1e-12 }),
            "--damping=levenberg" => solver.with_damping(Damping::Levenberg),
            "--schedule=nielsen" => solver.with_schedule(Schedule::Nielsen),
            "--schedule=trainlm" => solver.with_schedule(Schedule::TRAINLM),
            "--minpack" => LevenbergMarquardt::minpack(),
            other => {
                eprintln!("unknown option {other}");
                return ExitCode::from(2);
            }
        };
    }
    args.retain(|a| !a.starts_with("--"));
    if args.is_empty() {
        eprintln!(
            "usage: nist [--scale=K] [--minpack] [--[no-]geodesic] [--no-fallback] [--damping=marquardt|running-max|levenberg] [--schedule=nielsen|trainlm] DIR_OR_FILES..."
        );
        return ExitCode::from(2);
    }
    let paths = match files(&args) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::FAILURE;
        }
    };
    let (mut solved, mut runs, mut sum, mut min_lre) = (0, 0, 0.0, f64::INFINITY);
    println!(
        "{:<10} {:>5} {:>10} {:>7} {:>10} {:>11}  termination",
        "problem", "start", "lre_params", "lre_rss", "iterations", "evaluations"
    );
    for path in paths {
        let mut problem = match NistProblem::read(&path) {
            Ok(p) => p,
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::FAILURE;
            }
        };
        // Parameter j is multiplied by 10^(±K), alternating in sign.
        let scale: Vec<f64> = (0..problem.certified.len())
            .map(|j| 10f64.powi(if j % 2 == 0 { scale_exponent } else { -scale_exponent }))
            .collect();
        for start in 1..=2 {
            let o = match problem.fit_scaled(&solver, start, &scale) {
                Ok(o) => o,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            println!(
                "{:<10} {:>5} {:>10.1} {:>7.1} {:>10} {:>11}  {:?}",
                problem.name(),
                start,
                o.lre_params,
                o.lre_rss,
                o.report.iterations,
                o.report.evaluations,
                o.report.termination
            );
            runs += 1;
            sum += o.lre_params;
            min_lre = min_lre.min(o.lre_params);
            if o.lre_params >= 4.0 {
                solved += 1;
            }
        }
    }
    println!(
        "solved {solved} of {runs} (min LRE >= 4), mean LRE {:.2}, smallest LRE {min_lre:.1}",
        sum / runs.max(1) as f64
    );
    ExitCode::SUCCESS
}

//! Runs the Moré–Garbow–Hillstrom problems 1–35 from x₀, 10·x₀ and 100·x₀
//! (114 runs with the usual n variants) and counts those solved.
//!
//! ```text
//! cargo run --release -p rrf-train --example mgh
//! cargo run --release -p rrf-train --example mgh -- --no-geodesic --damping=marquardt
//! ```
//!
//! One line per run: `number name n m factor F F* solved iterations
//! evaluations termination`, then `solved N of M`, the number of runs that
//! ended with a NaN cost or a non-finite parameter (there must be none) and
//! the number whose start cannot be evaluated. Solved
//! means F within 4 correct digits of F*, or F ≤ 1e-4 where F* = 0
//! (`tests/data/mgh/README.md`, the criterion the scipy counts there use).
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::process::ExitCode;

use rrf_train::mgh::MghProblem;
use rrf_train::{Damping, LevenbergMarquardt, Schedule, Termination};

fn main() -> ExitCode {
    let mut solver = LevenbergMarquardt::new().with_max_evaluations(5000).with_max_iterations(5000);
    for flag in std::env::args().skip(1) {
        solver = match flag.as_str() {
            "--no-geodesic" => solver.with_geodesic_acceleration(None),
            "--no-fallback" => solver.with_fallback(None),
            "--damping=marquardt" => solver.with_damping(Damping::Marquardt { floor: 1e-12 }),
            "--damping=levenberg" => solver.with_damping(Damping::Levenberg),
            "--schedule=nielsen" => solver.with_schedule(Schedule::Nielsen),
            "--schedule=trainlm" => solver.with_schedule(Schedule::TRAINLM),
            "--minpack" => LevenbergMarquardt::minpack().with_max_evaluations(5000).with_max_iterations(5000),
            other => {
                eprintln!("unknown option {other}");
                eprintln!(
                    "usage: mgh [--minpack] [--no-geodesic] [--no-fallback] [--damping=marquardt|levenberg] [--schedule=nielsen|trainlm]"
                );
                return ExitCode::from(2);
            }
        };
    }
    let (mut solved, mut runs, mut nan, mut bad_start) = (0, 0, 0, 0);
    println!(
        "{:>2} {:<28} {:>2} {:>2} {:>6} {:>13} {:>13} {:>6} {:>5} {:>5}  termination",
        "#", "name", "n", "m", "factor", "F", "F*", "solved", "iter", "evals"
    );
    for mut p in MghProblem::catalogue() {
        for factor in [1.0, 10.0, 100.0] {
            let x0 = p.start(factor);
            let (x, report) = match solver.minimize(&mut p, &x0) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::FAILURE;
                }
            };
            let ok = p.solved(report.cost);
            if report.cost.is_nan() || x.iter().any(|v| !v.is_finite()) {
                nan += 1;
            }
            if report.termination == Termination::NonFiniteStart {
                bad_start += 1;
            }
            runs += 1;
            solved += usize::from(ok);
            println!(
                "{:>2} {:<28} {:>2} {:>2} {:>6} {:>13.6e} {:>13.6e} {:>6} {:>5} {:>5}  {:?}",
                p.number,
                p.name,
                p.n,
                p.m,
                factor,
                report.cost,
                p.minimum(),
                if ok { "yes" } else { "no" },
                report.iterations,
                report.evaluations,
                report.termination
            );
        }
    }
    println!(
        "solved {solved} of {runs}; runs ending with NaN or non-finite parameters: {nan}; runs whose start overflows: {bad_start}"
    );
    ExitCode::SUCCESS
}

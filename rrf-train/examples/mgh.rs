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
//!
//! `mgh --serve` instead answers requests on standard input, one per line,
//! so that another solver can run on exactly these problems
//! (`tools/train/mgh_scipy.py` runs scipy's MINPACK through it and prints
//! both counts): `list` (one line per problem: index, number, n, m, name),
//! `start I FACTOR`, `f I X…` (residuals), `j I X…` (Jacobian, row-major)
//! and `solved I F` (1 or 0, the criterion above); numbers are written so
//! that they read back to the same `f64`.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::io::{BufRead, Write};
use std::process::ExitCode;

use rrf_train::LeastSquaresProblem;
use rrf_train::mgh::MghProblem;
use rrf_train::nalgebra::DMatrix;
use rrf_train::{Damping, LevenbergMarquardt, Schedule, Termination, TrustRegion};

fn join(values: impl IntoIterator<Item = f64>) -> String {
    values.into_iter().map(|v| format!("{v:e}")).collect::<Vec<_>>().join(" ")
}

/// One request of `--serve`; `Err` is a message for a malformed request.
fn answer(problems: &mut [MghProblem], line: &str) -> Result<String, String> {
    let mut words = line.split_whitespace();
    let command = words.next().unwrap_or("");
    if command == "list" {
        let rows: Vec<String> =
            problems.iter().enumerate().map(|(i, p)| format!("{i} {} {} {} {}", p.number, p.n, p.m, p.name)).collect();
        return Ok(rows.join("\n") + "\nend");
    }
    let index: usize = words.next().and_then(|w| w.parse().ok()).ok_or("expected a problem index")?;
    let p = problems.get_mut(index).ok_or("no such problem")?;
    let numbers: Vec<f64> = words.map(str::parse).collect::<Result<_, _>>().map_err(|e| format!("{e}"))?;
    let x_for = |p: &MghProblem| {
        if numbers.len() == p.n { Ok(numbers.clone()) } else { Err(format!("expected {} values", p.n)) }
    };
    match command {
        "start" => Ok(join(p.start(*numbers.first().ok_or("expected a factor")?))),
        "f" => {
            let x = x_for(p)?;
            let mut e = vec![0.0; p.m];
            p.residuals(&x, &mut e);
            Ok(join(e))
        }
        "j" => {
            let x = x_for(p)?;
            let mut j = DMatrix::zeros(p.m, p.n);
            p.jacobian(&x, &mut j);
            Ok(join(j.transpose().iter().copied()))
        }
        "solved" => Ok(u8::from(p.solved(*numbers.first().ok_or("expected F")?)).to_string()),
        other => Err(format!("unknown request `{other}`")),
    }
}

fn serve() -> ExitCode {
    let mut problems = MghProblem::catalogue();
    let mut out = std::io::stdout().lock();
    for line in std::io::stdin().lock().lines() {
        let Ok(line) = line else { return ExitCode::FAILURE };
        let reply = answer(&mut problems, &line).unwrap_or_else(|e| format!("error {e}"));
        if writeln!(out, "{reply}").and_then(|()| out.flush()).is_err() {
            return ExitCode::FAILURE;
        }
    }
    ExitCode::SUCCESS
}

fn main() -> ExitCode {
    if std::env::args().nth(1).as_deref() == Some("--serve") {
        return serve();
    }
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
            "--svd" => LevenbergMarquardt::minpack()
                .with_trust_region(Some(TrustRegion::svd()))
                .with_max_evaluations(5000)
                .with_max_iterations(5000),
            other => {
                eprintln!("unknown option {other}");
                eprintln!(
                    "usage: mgh [--serve | [--minpack | --svd] [--no-geodesic] [--no-fallback] [--damping=marquardt|levenberg] [--schedule=nielsen|trainlm]]"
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

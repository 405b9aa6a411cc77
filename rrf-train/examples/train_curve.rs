//! Error against run time: trains the default 20-10 MLP on a fixed
//! synthetic regression problem with the RRF's input shape (15 inputs, 3
//! outputs, N = 10 × weights samples) with each λ schedule, from the same
//! split and initial weights, and writes the traces and a plot; then times
//! one LM iteration's parts against a dense matrix multiply in the same run.
//!
//! ```text
//! cargo run --release -p rrf-train --example train_curve
//! cargo run --release -p rrf-train --example train_curve -- --seconds 60 --out out/train_curve
//! ```
//!
//! Writes into the output folder (default `out/train_curve`):
//! - `trace.csv`: schedule, iteration, seconds, lambda, train_cost,
//!   validation_cost, validation_rmse (normalised units);
//! - `validation_error.svg`: validation RMSE against seconds, one line per
//!   schedule;
//! - `speed.csv`: the timings printed at the end;
//! - `problem.csv` and `initial_weights.csv`: the normalised training
//!   samples and initial weights, for `tools/train/scipy_lm.py`, which times
//!   `scipy.optimize.least_squares(method="lm")` on the same problem.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rrf_core::glam::Vec3;
use rrf_core::{
    Layout,
    data::{Dataset, Sample},
    model::Mlp,
};
use rrf_train::mlp::{MlpProblem, MlpTrainer, Samples, TrainedLeaf};
use rrf_train::nalgebra::{Cholesky, DMatrix};
use rrf_train::{LevenbergMarquardt, NormalEquations, NormalEquationsProblem, Schedule};

const SEED: u64 = 2013;

/// A smooth, light-transport-like target of all 15 RRF inputs: a falloff
/// from the light, a cosine with the normal, the albedo per channel, and
/// view-dependent terms.
fn synthetic(count: usize) -> Dataset {
    let mut rng = StdRng::seed_from_u64(SEED);
    let mut d = Dataset::new(Layout::new(3).expect("n_p = 3 is valid"), false);
    let unit = |rng: &mut StdRng| loop {
        let v = Vec3::new(rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
        if v.length_squared() > 0.01 && v.length_squared() <= 1.0 {
            break v.normalize();
        }
    };
    for _ in 0..count {
        let mut r = |lo: f32, hi: f32| rng.random_range(lo..=hi);
        let x_p = Vec3::new(r(-1.0, 1.0), r(-1.0, 1.0), r(-1.0, 1.0));
        let l = Vec3::new(r(-0.8, 0.8), r(0.5, 0.9), r(-0.8, 0.8));
        let a = vec![r(0.2, 0.9), r(0.2, 0.9), r(0.2, 0.9)];
        let v = unit(&mut rng);
        let n = unit(&mut rng);
        let to_light = l - x_p;
        let falloff = 1.0 / (to_light.length_squared() + 0.5);
        let cosine = 0.5 * (1.0 + n.dot(to_light.normalize()));
        let shade = cosine * falloff;
        let rgb = Vec3::new(
            a[0] * shade + 0.05 * (3.0 * x_p.x).sin() * v.z,
            a[1] * shade + 0.05 * (2.0 * x_p.y + v.x).cos(),
            a[2] * shade * (1.0 + 0.3 * n.y),
        );
        d.push(&Sample { object: 0, x_p, v, l, n, a, rgb, var: None }).expect("finite sample");
    }
    d
}

struct Args {
    seconds: f64,
    iterations: usize,
    out: PathBuf,
}

fn args() -> Result<Args, String> {
    let mut a = Args { seconds: 20.0, iterations: 300, out: PathBuf::from("out/train_curve") };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--seconds" => a.seconds = value()?.parse().map_err(|e| format!("--seconds: {e}"))?,
            "--iterations" => a.iterations = value()?.parse().map_err(|e| format!("--iterations: {e}"))?,
            "--out" => a.out = PathBuf::from(value()?),
            other => {
                return Err(format!(
                    "unknown option {other}; usage: train_curve [--seconds S] [--iterations N] [--out DIR]"
                ));
            }
        }
    }
    Ok(a)
}

fn rmse(cost: f64, samples: usize) -> f64 {
    (cost / (3 * samples) as f64).sqrt()
}

fn plot(path: &Path, fits: &[(&str, TrainedLeaf)]) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE)?;
    let n_val = fits[0].1.validation_indices.len();
    let points: Vec<Vec<(f64, f64)>> = fits
        .iter()
        .map(|(_, f)| {
            f.report.trace.iter().filter_map(|t| Some((t.seconds, rmse(t.validation_cost?, n_val)))).collect()
        })
        .collect();
    let all = points.iter().flatten();
    let (t_max, e_min, e_max) =
        all.fold((1e-3f64, f64::INFINITY, 0.0f64), |(t, lo, hi), &(s, e)| (t.max(s), lo.min(e), hi.max(e)));
    let mut chart = ChartBuilder::on(&root)
        .caption("20-10 MLP, 15 inputs, N = 10 x weights: validation RMSE against time", ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..t_max * 1.05, (e_min * 0.8..e_max * 1.2).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("seconds")
        .y_desc("validation RMSE (normalised)")
        .x_label_formatter(&|v| format!("{v:.1}"))
        .y_label_formatter(&|v| format!("{v:.3}"))
        .draw()?;
    let colours = [RED, BLUE, GREEN];
    for (((name, _), pts), colour) in fits.iter().zip(&points).zip(colours) {
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), colour.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
        chart.draw_series(pts.iter().map(|&p| Circle::new(p, 2, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// The normalised training samples of a fit, as the trainer built them.
fn training_samples(data: &Dataset, fit: &TrainedLeaf) -> Samples {
    let input = fit.leaf.input_normalisation();
    let output = fit.leaf.output_normalisation();
    let kept: Vec<usize> = fit.leaf.mask().kept().collect();
    let mut x = Vec::new();
    let mut y = Vec::new();
    for &i in &fit.train_indices {
        for (c, &k) in kept.iter().enumerate() {
            x.push(f64::from(input.apply(c, data.input(k).expect("column")[i]).expect("column")));
        }
        for c in 0..3 {
            y.push(f64::from(output.apply(c, data.target(c).expect("channel")[i]).expect("channel")));
        }
    }
    Samples::new(x, y, kept.len(), 3).expect("finite samples")
}

fn time<T>(reps: usize, mut f: impl FnMut() -> T) -> f64 {
    let start = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(f());
    }
    start.elapsed().as_secs_f64() / reps as f64
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let a = args()?;
    std::fs::create_dir_all(&a.out)?;
    let weights = Mlp::parameter_count(15, &Mlp::DEFAULT_HIDDEN, 3);
    let data = synthetic(10 * weights);
    println!("synthetic problem: {} samples, 15 inputs, 20-10-3 network, {weights} weights", data.len());
    let budget = Duration::from_secs_f64(a.seconds);
    let solvers = [
        ("marquardt", LevenbergMarquardt::new()),
        ("trainlm", LevenbergMarquardt::trainlm()),
        ("nielsen", LevenbergMarquardt::new().with_schedule(Schedule::Nielsen)),
    ];
    let mut fits = Vec::new();
    for (name, solver) in solvers {
        let bar = ProgressBar::new_spinner().with_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}")?);
        bar.set_message(format!("training with {name} (budget {:.0} s)", a.seconds));
        bar.enable_steady_tick(Duration::from_millis(200));
        let trainer = MlpTrainer::new().with_solver(solver.with_time_budget(budget).with_max_iterations(a.iterations));
        let fit = trainer.train(&data, &mut StdRng::seed_from_u64(SEED))?;
        bar.finish_and_clear();
        fits.push((name, fit));
    }

    let n_val = fits[0].1.validation_indices.len();
    let mut csv = String::from("schedule,iteration,seconds,lambda,train_cost,validation_cost,validation_rmse\n");
    println!(
        "\n{:<10} {:>5} {:>8} {:>9} {:>10} {:>10} {:>10}  termination",
        "schedule", "iter", "seconds", "s/iter", "val RMSE", "train relL2", "val relL2"
    );
    for (name, f) in &fits {
        for t in &f.report.trace {
            let v = t.validation_cost.unwrap_or(f64::NAN);
            writeln!(
                csv,
                "{name},{},{:.6},{:e},{:e},{:e},{:e}",
                t.iteration,
                t.seconds,
                t.lambda,
                t.cost,
                v,
                rmse(v, n_val)
            )?;
        }
        let secs = f.report.elapsed.as_secs_f64();
        println!(
            "{name:<10} {:>5} {secs:>8.2} {:>9.4} {:>10.5} {:>11.5} {:>10.5}  {:?}",
            f.report.iterations,
            secs / f.report.iterations.max(1) as f64,
            rmse(f.report.validation_cost.unwrap_or(f64::NAN), n_val),
            f.train_error,
            f.validation_error.unwrap_or(f64::NAN),
            f.report.termination
        );
    }
    std::fs::write(a.out.join("trace.csv"), csv)?;
    plot(&a.out.join("validation_error.svg"), &fits)?;

    // Export the problem for scipy (tools/train/scipy_lm.py).
    let fit = &fits[0].1;
    let samples = training_samples(&data, fit);
    let mut problem_csv = String::new();
    for i in 0..samples.len() {
        let row: Vec<String> =
            samples.input(i).into_iter().chain(samples.target(i)).map(|v| format!("{v:e}")).collect();
        writeln!(problem_csv, "{}", row.join(","))?;
    }
    std::fs::write(a.out.join("problem.csv"), problem_csv)?;
    let init: Vec<String> = fit.initial_parameters.iter().map(|v| format!("{v:e}")).collect();
    std::fs::write(a.out.join("initial_weights.csv"), init.join("\n") + "\n")?;

    // Speed: the parts of one LM iteration against a dense gemm of the same
    // shape, in this run.
    let rows = 3 * samples.len();
    let w = fit.network.parameter_count();
    let mut problem = MlpProblem::new(fit.network.clone(), samples, None)?;
    let mut ne = NormalEquations::zeros(w);
    let params = fit.parameters.clone();
    problem.normal_equations(&params, &mut ne);
    let threads = rayon::current_num_threads();
    let t_acc = time(5, || problem.normal_equations(&params, &mut ne));
    let single = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;
    let t_acc1 = single.install(|| time(5, || problem.normal_equations(&params, &mut ne)));
    let t_cost = time(5, || problem.cost(&params));
    let jt = DMatrix::from_fn(w, rows, |r, c| ((r * 31 + c * 17) % 1000) as f64 * 1e-3 - 0.5);
    let j = jt.transpose();
    let t_gemm = time(5, || &jt * &j);
    let mut damped = ne.jtj.clone();
    for i in 0..w {
        damped[(i, i)] *= 1.0 + 1e-3;
    }
    let t_solve = time(5, || Cholesky::new(damped.clone()).map(|c| c.solve(&ne.jte)));
    let flops = 2.0 * rows as f64 * (w * w) as f64;
    let gf = |t: f64| flops / t * 1e-9;
    let lm_iter = fits[0].1.report.elapsed.as_secs_f64() / fits[0].1.report.iterations.max(1) as f64;
    println!("\nOne LM iteration, J is {rows} x {w} (JᵀJ = {:.2} GFLOP as a dense product):", flops * 1e-9);
    println!("  nalgebra gemm J^T·J, 1 thread         {:>8.4} s  {:>6.2} GFLOP/s", t_gemm, gf(t_gemm));
    println!(
        "  JᵀJ + Jᵀe by blocks, 1 thread         {:>8.4} s  {:>6.2} GFLOP/s  ({:.2} of gemm)",
        t_acc1,
        gf(t_acc1),
        t_gemm / t_acc1
    );
    println!("  JᵀJ + Jᵀe by blocks, {threads} threads        {:>8.4} s  {:>6.2} GFLOP/s", t_acc, gf(t_acc));
    println!("  cost (forward pass), {threads} threads        {:>8.4} s", t_cost);
    println!("  damped Cholesky factor + solve        {:>8.4} s", t_solve);
    println!("  accumulation + solve                  {:>8.4} s", t_acc + t_solve);
    println!("  measured LM wall time per iteration   {:>8.4} s  (marquardt run: trials, validation, trace)", lm_iter);
    let speed = format!(
        "threads,rows,weights,gemm_1t_s,accumulate_1t_s,accumulate_s,cost_s,solve_s,lm_iteration_s\n{threads},{rows},{w},{t_gemm},{t_acc1},{t_acc},{t_cost},{t_solve},{lm_iter}\n"
    );
    std::fs::write(a.out.join("speed.csv"), speed)?;
    println!(
        "\nwrote {}/{{trace.csv, validation_error.svg, speed.csv, problem.csv, initial_weights.csv}}",
        a.out.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! The quality benchmark of issue 3: for (N, D) ∈ {(16,2), (64,6), (256,6),
//! (1024,9)} over 20 seeds, mean CD², mean minimum distance and median
//! generation time of plain, CD-optimised and maximin-optimised Latin
//! hypercubes, checked against the scipy / SMT targets; then nanoseconds per
//! direction of each sphere sampler beside `rand_distr::UnitSphere`, measured
//! in the same run, with two generators.
//!
//! Run: `cargo run --release -p rrf-sampling --example quality [-- --out quality.md]`
//!
//! The scipy and SMT columns are the targets (scipy 1.18 / SMT 2.15);
//! the scipy times beside them were measured on the development machine with
//! `tools/sampling/check.py baselines` (scipy 1.17.1), not in this run.

#![allow(clippy::print_stdout)]

use std::error::Error;
use std::fmt::Write as _;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use clap::Parser;
use glam::{DVec3, Vec3};
use indicatif::{ProgressBar, ProgressStyle};
use rand::distr::Distribution;
use rand::rngs::{StdRng, Xoshiro256PlusPlus};
use rand::{Rng, SeedableRng};
use rand_distr::UnitSphere;
use rrf_sampling::optimize::{CdOptimizer, MaximinOptimizer};
use rrf_sampling::sphere::{Cook, Marsaglia, Muller, SphereMap};
use rrf_sampling::{Design, LatinHypercube};

/// Print the design-quality and sphere-sampler tables of issue 3.
#[derive(Parser, Debug)]
struct Args {
    /// Seeds per design size.
    #[arg(long, default_value_t = 20)]
    seeds: u64,
    /// Directions per timing round.
    #[arg(long, default_value_t = 1_000_000)]
    samples: usize,
    /// Timing rounds per sampler (the fastest is reported).
    #[arg(long, default_value_t = 15)]
    rounds: usize,
    /// Skip the design table.
    #[arg(long)]
    no_designs: bool,
    /// Skip the sphere table.
    #[arg(long)]
    no_sphere: bool,
    /// Also write the tables as Markdown to this file.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One row of the targets table.
struct Row {
    n: usize,
    dims: usize,
    /// scipy `LatinHypercube(optimization="random-cd")`, mean CD² (issue 3).
    scipy_cd: f64,
    /// SMT `LHS(criterion="ese")`, mean minimum distance (issue 3).
    smt_ese: f64,
    /// Median time of scipy random-cd on the development machine (s).
    scipy_time: f64,
}

const ROWS: [Row; 4] = [
    Row { n: 16, dims: 2, scipy_cd: 1.90e-3, smt_ese: 0.214, scipy_time: 0.0318 },
    Row { n: 64, dims: 6, scipy_cd: 4.27e-3, smt_ese: 0.564, scipy_time: 0.2880 },
    Row { n: 256, dims: 6, scipy_cd: 7.15e-4, smt_ese: 0.378, scipy_time: 1.1462 },
    Row { n: 1024, dims: 9, scipy_cd: 8.04e-4, smt_ese: 0.455, scipy_time: 3.4266 },
];

#[derive(Default)]
struct Stats {
    cd: Vec<f64>,
    min_distance: Vec<f64>,
    time: Vec<f64>,
}

impl Stats {
    fn push(&mut self, design: &Design, time: Duration) {
        self.cd.push(design.centered_discrepancy());
        self.min_distance.push(design.min_distance().unwrap_or(f64::NAN));
        self.time.push(time.as_secs_f64());
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s.len() / 2;
    if s.len() % 2 == 1 { s[m] } else { 0.5 * (s[m - 1] + s[m]) }
}

fn bar(len: u64, msg: &'static str) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    pb.set_message(msg);
    pb
}

fn designs(args: &Args, md: &mut String) -> Result<bool, Box<dyn Error>> {
    let pb = bar(ROWS.len() as u64 * args.seeds, "designs");
    let mut all_met = true;
    let mut table = String::from(
        "| N×D | method | mean CD² | mean min distance | median time |\n| --- | --- | --- | --- | --- |\n",
    );
    let mut targets = String::from(
        "| N×D | CD-opt CD² | scipy random-cd CD² | CD² met | CD-opt time | scipy time (dev machine) | \
         maximin min distance | 0.95 × SMT ESE | maximin met |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for row in &ROWS {
        let lhs = LatinHypercube::unit(row.n, row.dims)?;
        let (mut plain, mut cd, mut mm) = (Stats::default(), Stats::default(), Stats::default());
        for seed in 0..args.seeds {
            // Each method starts from the same generator state.
            let t = Instant::now();
            let d = lhs.sample(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
            plain.push(&d, t.elapsed());

            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let t = Instant::now();
            let mut d = lhs.sample(&mut rng);
            CdOptimizer::new().optimize(&mut d, &mut rng);
            cd.push(&d, t.elapsed());

            let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
            let t = Instant::now();
            let mut d = lhs.sample(&mut rng);
            MaximinOptimizer::new().optimize(&mut d, &mut rng);
            mm.push(&d, t.elapsed());
            pb.inc(1);
        }
        let size = format!("{}×{}", row.n, row.dims);
        for (name, s) in [("LHS", &plain), ("CD-opt", &cd), ("maximin", &mm)] {
            writeln!(
                table,
                "| {size} | {name} | {:.3e} | {:.4} | {:.3} ms |",
                mean(&s.cd),
                mean(&s.min_distance),
                1e3 * median(&s.time)
            )?;
        }
        let cd_met = mean(&cd.cd) <= row.scipy_cd && median(&cd.time) <= row.scipy_time;
        let mm_met = mean(&mm.min_distance) >= 0.95 * row.smt_ese;
        all_met &= cd_met && mm_met;
        writeln!(
            targets,
            "| {size} | {:.3e} | {:.3e} | {} | {:.1} ms | {:.1} ms | {:.4} | {:.4} | {} |",
            mean(&cd.cd),
            row.scipy_cd,
            if cd_met { "yes" } else { "NO" },
            1e3 * median(&cd.time),
            1e3 * row.scipy_time,
            mean(&mm.min_distance),
            0.95 * row.smt_ese,
            if mm_met { "yes" } else { "NO" },
        )?;
    }
    pb.finish_and_clear();
    writeln!(md, "## Latin hypercube designs ({} seeds, Xoshiro256++)\n\n{table}\n{targets}", args.seeds)?;
    Ok(all_met)
}

/// Times `samples` draws of `f`, returning nanoseconds per draw.
fn time_rounds<R: Rng, F: FnMut(&mut R) -> f64>(rng: &mut R, samples: usize, mut f: F) -> f64 {
    let t = Instant::now();
    let mut acc = 0.0;
    for _ in 0..samples {
        acc += f(rng);
    }
    black_box(acc);
    t.elapsed().as_secs_f64() * 1e9 / samples as f64
}

fn sum3(v: Vec3) -> f64 {
    f64::from(v.x + v.y + v.z)
}

fn sum3d(v: DVec3) -> f64 {
    v.x + v.y + v.z
}

/// One timing round of every sampler with generator `R`.
fn sphere_round<R: Rng + SeedableRng>(samples: usize, round: u64) -> Vec<(&'static str, f64)> {
    let mut rng = R::seed_from_u64(round);
    let n = samples;
    vec![
        (
            "rand_distr::UnitSphere f64",
            time_rounds(&mut rng, n, |r| {
                let [x, y, z]: [f64; 3] = UnitSphere.sample(r);
                x + y + z
            }),
        ),
        (
            "rand_distr::UnitSphere f32",
            time_rounds(&mut rng, n, |r| {
                let [x, y, z]: [f32; 3] = UnitSphere.sample(r);
                f64::from(x + y + z)
            }),
        ),
        ("Marsaglia f64", time_rounds(&mut rng, n, |r| sum3d(Marsaglia.sample(r)))),
        ("Marsaglia f32", time_rounds(&mut rng, n, |r| sum3(Marsaglia.sample(r)))),
        ("Muller f64", time_rounds(&mut rng, n, |r| sum3d(Muller.sample(r)))),
        ("Muller f32", time_rounds(&mut rng, n, |r| sum3(Muller.sample(r)))),
        ("Cook f64", time_rounds(&mut rng, n, |r| sum3d(Cook.sample(r)))),
        ("Cook f32", time_rounds(&mut rng, n, |r| sum3(Cook.sample(r)))),
        ("SphereMap f64", time_rounds(&mut rng, n, |r| sum3d(SphereMap.sample(r)))),
        ("SphereMap f32", time_rounds(&mut rng, n, |r| sum3(SphereMap.sample(r)))),
    ]
}

fn sphere(args: &Args, md: &mut String) -> Result<bool, Box<dyn Error>> {
    let pb = bar(2 * args.rounds as u64, "sphere samplers");
    let mut xo: Vec<Vec<(&str, f64)>> = Vec::new();
    let mut sr: Vec<Vec<(&str, f64)>> = Vec::new();
    // Rounds interleave the generators and samplers so that a change of
    // machine load affects all of them alike.
    for round in 0..args.rounds as u64 {
        xo.push(sphere_round::<Xoshiro256PlusPlus>(args.samples, round));
        pb.inc(1);
        sr.push(sphere_round::<StdRng>(args.samples, round));
        pb.inc(1);
    }
    pb.finish_and_clear();
    // The fastest round: other work on the machine only ever adds time.
    let best = |rounds: &[Vec<(&str, f64)>]| -> Vec<f64> {
        (0..rounds[0].len()).map(|i| rounds.iter().map(|r| r[i].1).fold(f64::INFINITY, f64::min)).collect()
    };
    let (mx, ms) = (best(&xo), best(&sr));
    let mut table = String::from(
        "| sampler | ns/sample Xoshiro256++ | ratio to UnitSphere f64 | ns/sample StdRng | ratio to UnitSphere f64 |\n\
         | --- | --- | --- | --- | --- |\n",
    );
    for (i, (name, _)) in xo[0].iter().enumerate() {
        writeln!(table, "| {name} | {:.2} | {:.2} | {:.2} | {:.2} |", mx[i], mx[i] / mx[0], ms[i], ms[i] / ms[0])?;
    }
    let idx = |name: &str| xo[0].iter().position(|(n, _)| *n == name).unwrap_or(0);
    let mut met = true;
    let mut checks = String::from("| target | Xoshiro256++ | StdRng | met |\n| --- | --- | --- | --- |\n");
    for m in ["Marsaglia", "Muller"] {
        let i = idx(&format!("{m} f64"));
        let ok = mx[i] / mx[0] <= 1.2 && ms[i] / ms[0] <= 1.2;
        met &= ok;
        writeln!(
            checks,
            "| {m} f64 ≤ 1.2 × UnitSphere f64 | {:.2} | {:.2} | {} |",
            mx[i] / mx[0],
            ms[i] / ms[0],
            if ok { "yes" } else { "NO" }
        )?;
    }
    for m in ["Marsaglia", "Muller", "Cook", "SphereMap"] {
        let (i32_, i64_) = (idx(&format!("{m} f32")), idx(&format!("{m} f64")));
        let (rx, rs) = (mx[i32_] / mx[i64_], ms[i32_] / ms[i64_]);
        // "Not slower" with a 3 % allowance for timing noise on a shared machine.
        let ok = rx <= 1.03 && rs <= 1.03;
        met &= ok;
        writeln!(checks, "| {m} f32 / f64 ≤ 1 | {rx:.2} | {rs:.2} | {} |", if ok { "yes" } else { "NO" })?;
    }
    writeln!(
        md,
        "## Sphere samplers ({} directions × {} rounds, fastest round)\n\n{table}\n{checks}",
        args.samples, args.rounds
    )?;
    Ok(met)
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = Args::parse();
    let mut md = String::from("# rrf-sampling quality\n\n");
    let mut met = true;
    if !args.no_designs {
        met &= designs(&args, &mut md)?;
    }
    if !args.no_sphere {
        met &= sphere(&args, &mut md)?;
    }
    writeln!(md, "All targets met: {}", if met { "yes" } else { "NO" })?;
    print!("{md}");
    if let Some(path) = &args.out {
        let tmp = path.with_extension("md.tmp");
        std::fs::write(&tmp, &md)?;
        std::fs::rename(&tmp, path)?;
    }
    Ok(())
}

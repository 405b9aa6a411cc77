//! Writes uniform directions on the unit sphere as CSV (header `x,y,z`), so
//! that a sampler can be checked with other tools
//! (`tools/sampling/check.py sphere` tests them with scipy).
//!
//! Run: `cargo run --release -p rrf-sampling --example sphere -- --method marsaglia --n 100000 --seed 1 --out dirs.csv`

#![allow(clippy::print_stdout)]

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use glam::{DVec3, Vec3};
use rand::SeedableRng;
use rand::distr::Distribution;
use rand::rngs::Xoshiro256PlusPlus;
use rrf_sampling::sphere::{Cook, Marsaglia, Muller, SphereMap};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Method {
    /// Marsaglia 1972: a point of the unit disc.
    Marsaglia,
    /// Cook 1957: a point of the unit 4-ball as a quaternion.
    Cook,
    /// Muller 1959: three Gaussians, normalised.
    Muller,
    /// The closed-form map z = 1 − 2u, φ = 2πv.
    Map,
}

/// Write uniform directions on the unit sphere as CSV.
#[derive(Parser, Debug)]
struct Args {
    /// Sampling method.
    #[arg(long, value_enum, default_value_t = Method::Marsaglia)]
    method: Method,
    /// Number of directions.
    #[arg(long, default_value_t = 100_000)]
    n: usize,
    /// Seed of the Xoshiro256++ generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Sample in f32 (`glam::Vec3`) instead of f64 (`glam::DVec3`).
    #[arg(long)]
    f32: bool,
    /// Output CSV file.
    #[arg(long, default_value = "dirs.csv")]
    out: PathBuf,
}

fn draw<D>(dist: D, n: usize, f32: bool, rng: &mut Xoshiro256PlusPlus) -> Vec<DVec3>
where
    D: Distribution<Vec3> + Distribution<DVec3>,
{
    if f32 {
        (0..n).map(|_| Distribution::<Vec3>::sample(&dist, rng).as_dvec3()).collect()
    } else {
        (0..n).map(|_| Distribution::<DVec3>::sample(&dist, rng)).collect()
    }
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = Args::parse();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let dirs = match args.method {
        Method::Marsaglia => draw(Marsaglia, args.n, args.f32, &mut rng),
        Method::Cook => draw(Cook, args.n, args.f32, &mut rng),
        Method::Muller => draw(Muller, args.n, args.f32, &mut rng),
        Method::Map => draw(SphereMap, args.n, args.f32, &mut rng),
    };
    let tmp = args.out.with_extension("csv.tmp");
    let mut w = BufWriter::new(File::create(&tmp)?);
    writeln!(w, "x,y,z")?;
    for d in &dirs {
        writeln!(w, "{:?},{:?},{:?}", d.x, d.y, d.z)?;
    }
    w.into_inner()?.sync_all()?;
    std::fs::rename(&tmp, &args.out)?;
    let mean = dirs.iter().copied().sum::<DVec3>() / dirs.len().max(1) as f64;
    println!("wrote {} directions ({:?}) to {}", dirs.len(), args.method, args.out.display());
    println!("mean=[{:.5}, {:.5}, {:.5}]", mean.x, mean.y, mean.z);
    Ok(())
}

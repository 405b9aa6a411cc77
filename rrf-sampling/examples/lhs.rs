//! Writes a Latin hypercube design in the unit cube as CSV (header
//! `x0,…,x{D−1}`) and prints its quality metrics, so that the design can be
//! checked with other tools (`tools/sampling/check.py lhs` recomputes the
//! metrics with scipy).
//!
//! Run: `cargo run --release -p rrf-sampling --example lhs -- --n 64 --dims 6 --optimize cd --seed 3 --out points.csv`

#![allow(clippy::print_stdout)]

use std::error::Error;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

use clap::{Parser, ValueEnum};
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rrf_sampling::optimize::{CdOptimizer, MaximinOptimizer};
use rrf_sampling::{LatinHypercube, Placement};

#[derive(Clone, Copy, Debug, ValueEnum)]
enum Optimize {
    /// Plain Latin hypercube.
    None,
    /// Lower the centred L2 discrepancy (scipy's random-cd).
    Cd,
    /// Raise the minimum distance (SMT's ESE).
    Maximin,
}

/// Write a (possibly optimised) Latin hypercube design as CSV.
#[derive(Parser, Debug)]
struct Args {
    /// Number of points.
    #[arg(long, default_value_t = 64)]
    n: usize,
    /// Number of dimensions.
    #[arg(long, default_value_t = 6)]
    dims: usize,
    /// Optimisation of the design.
    #[arg(long, value_enum, default_value_t = Optimize::None)]
    optimize: Optimize,
    /// Put points at stratum centres instead of random positions.
    #[arg(long)]
    centred: bool,
    /// Seed of the Xoshiro256++ generator.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output CSV file.
    #[arg(long, default_value = "points.csv")]
    out: PathBuf,
}

fn main() -> Result<(), Box<dyn Error>> {
    let args = Args::parse();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(args.seed);
    let placement = if args.centred { Placement::Centred } else { Placement::Random };
    let mut design = LatinHypercube::unit(args.n, args.dims)?.with_placement(placement).sample(&mut rng);
    let report = match args.optimize {
        Optimize::None => None,
        Optimize::Cd => Some(CdOptimizer::new().optimize(&mut design, &mut rng)),
        Optimize::Maximin => Some(MaximinOptimizer::new().optimize(&mut design, &mut rng)),
    };

    // Write beside the target and rename, so a failed run leaves no partial file.
    let tmp = args.out.with_extension("csv.tmp");
    let mut w = BufWriter::new(File::create(&tmp)?);
    let header: Vec<String> = (0..args.dims).map(|j| format!("x{j}")).collect();
    writeln!(w, "{}", header.join(","))?;
    for row in design.unit_rows() {
        let cells: Vec<String> = row.iter().map(|x| format!("{x:?}")).collect();
        writeln!(w, "{}", cells.join(","))?;
    }
    w.into_inner()?.sync_all()?;
    std::fs::rename(&tmp, &args.out)?;

    println!("wrote {} points in {} dimensions to {}", args.n, args.dims, args.out.display());
    if let Some(r) = report {
        println!(
            "optimisation: {:?}, {} iterations, {} accepted, {:.3} ms, criterion {:.6e} -> {:.6e}",
            r.stop,
            r.iterations,
            r.accepted,
            r.elapsed.as_secs_f64() * 1e3,
            r.initial,
            r.best
        );
    }
    println!("latin_hypercube={}", design.is_latin_hypercube());
    println!("cd2={:?}", design.centered_discrepancy());
    println!("wd2={:?}", design.wrap_around_discrepancy());
    println!("min_distance={:?}", design.min_distance().unwrap_or(f64::NAN));
    println!("max_abs_correlation={:?}", design.max_abs_correlation().unwrap_or(f64::NAN));
    Ok(())
}

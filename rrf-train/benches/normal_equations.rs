//! JᵀJ/Jᵀe accumulation of the default 20-10 network (563 weights) against
//! a dense nalgebra gemm of the same shape, and the damped solve.
//!
//! ```text
//! cargo bench -p rrf-train --bench normal_equations
//! ```

use criterion::{Criterion, criterion_group, criterion_main};
use rrf_train::mlp::{MlpProblem, Network, Samples};
use rrf_train::nalgebra::{Cholesky, DMatrix};
use rrf_train::{NormalEquations, NormalEquationsProblem};

const SAMPLES: usize = 1024;

fn problem() -> (MlpProblem, Vec<f64>) {
    let net = Network::new(15, &[20, 10], 3).unwrap();
    let unit = |i: usize| ((i as f64 * 0.618_034).fract() * 2.0) - 1.0;
    let x: Vec<f64> = (0..SAMPLES * 15).map(unit).collect();
    let y: Vec<f64> = (0..SAMPLES * 3).map(|i| unit(i + 7)).collect();
    let p: Vec<f64> = (0..net.parameter_count()).map(|i| unit(i + 3)).collect();
    (MlpProblem::new(net, Samples::new(x, y, 15, 3).unwrap(), None).unwrap(), p)
}

fn bench(c: &mut Criterion) {
    let (mut problem, p) = problem();
    let w = p.len();
    let rows = 3 * SAMPLES;
    let mut g = c.benchmark_group(format!("J is {rows} x {w}"));
    let mut ne = NormalEquations::zeros(w);
    g.bench_function("backprop + blocked JᵀJ, Jᵀe (rayon)", |b| b.iter(|| problem.normal_equations(&p, &mut ne)));
    let jt = DMatrix::from_fn(w, rows, |r, c| ((r * 31 + c * 17) % 1000) as f64 * 1e-3 - 0.5);
    let j = jt.transpose();
    g.bench_function("nalgebra gemm Jᵀ·J (baseline)", |b| b.iter(|| &jt * &j));
    g.bench_function("nalgebra tr_mul (per-entry dot products)", |b| b.iter(|| j.tr_mul(&j)));
    problem.normal_equations(&p, &mut ne);
    let mut m = ne.jtj.clone();
    for i in 0..w {
        m[(i, i)] *= 1.001;
    }
    g.bench_function("Cholesky factor + solve", |b| b.iter(|| Cholesky::new(m.clone()).map(|c| c.solve(&ne.jte))));
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10);
    targets = bench
}
criterion_main!(benches);

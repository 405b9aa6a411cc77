//! Evaluation speed of one leaf, 15 → 20 → 10 → 3 (the paper's network on
//! the Lambertian layout): `Rrf::eval` one sample at a time against
//! `Rrf::eval_batch` over the same samples, with the fast and the exact
//! `tanh`, and the batch kernel on every instruction set the CPU has.
//! Criterion reports throughput in samples per second ("elem/s").
//!
//! Run: `cargo bench -p rrf-core --bench eval`. The example
//! `cargo run --release --example eval_speed` compares with GEMM and sgemm.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rrf_core::glam::Vec3;
use rrf_core::{
    EvalOptions, Isa, Layout, Rrf, Tanh,
    model::{InputMask, Leaf, MinMax, Mlp},
    rrf_kdtree::Aabb,
};

const SAMPLES: usize = 4096;

fn model() -> Rrf {
    let layout = Layout::new(3).unwrap();
    let dim = layout.dim();
    let n = Mlp::parameter_count(dim, &Mlp::DEFAULT_HIDDEN, 3);
    let params: Vec<f32> = (0..n).map(|i| ((i as f32) * 0.7).sin() * 0.6).collect();
    let mlp = Mlp::from_parameters(dim, &Mlp::DEFAULT_HIDDEN, 3, &params).unwrap();
    let leaf = Leaf::new(
        InputMask::all(layout),
        MinMax::from_ranges(&vec![-1.0; dim], &vec![1.0; dim]).unwrap(),
        MinMax::from_ranges(&[0.0; 3], &[1.0; 3]).unwrap(),
        mlp,
    )
    .unwrap();
    Rrf::single(layout, Aabb::new(vec![-1.0; dim], vec![1.0; dim]).unwrap(), leaf).unwrap()
}

fn columns(dim: usize) -> Vec<Vec<f32>> {
    (0..dim).map(|k| (0..SAMPLES).map(|i| ((i * dim + k) as f32 * 0.123).sin()).collect()).collect()
}

fn bench(c: &mut Criterion) {
    let cols = columns(15);
    let refs: Vec<&[f32]> = cols.iter().map(Vec::as_slice).collect();
    let mut out = vec![Vec3::ZERO; SAMPLES];
    let mut group = c.benchmark_group("eval_15_20_10_3");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for tanh in [Tanh::Fast, Tanh::Exact] {
        let rrf = model().with_options(EvalOptions { tanh, ..EvalOptions::default() });
        group.bench_function(format!("scalar_{tanh:?}"), |b| {
            b.iter(|| {
                for (i, o) in out.iter_mut().enumerate() {
                    let v = |k: usize| Vec3::new(refs[k][i], refs[k + 1][i], refs[k + 2][i]);
                    let a = [refs[12][i], refs[13][i], refs[14][i]];
                    *o = rrf.eval(v(0), v(3), v(6), v(9), black_box(&a));
                }
                black_box(&out);
            });
        });
        for isa in Isa::available() {
            let on_isa = rrf.clone().with_options(EvalOptions { isa, ..rrf.options() });
            group.bench_function(format!("batch_{tanh:?}_{isa:?}"), |b| {
                b.iter(|| {
                    on_isa.eval_batch(black_box(&refs), &mut out).unwrap();
                    black_box(&out);
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Nanoseconds per direction of each sphere sampler beside
//! `rand_distr::UnitSphere`, with a fast (Xoshiro256++) and a cryptographic
//! (`StdRng`, ChaCha12) generator, and the optimisers at the sizes of the
//! `quality` example.
//!
//! Run: `cargo bench -p rrf-sampling --bench sphere`

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use rand::distr::Distribution;
use rand::rngs::{StdRng, Xoshiro256PlusPlus};
use rand::{Rng, SeedableRng};
use rand_distr::UnitSphere;
use rrf_sampling::LatinHypercube;
use rrf_sampling::optimize::{CdOptimizer, MaximinOptimizer};
use rrf_sampling::sphere::{Cook, Marsaglia, Muller, SphereMap};

const BATCH: usize = 1024;

fn batch<R: Rng, F: FnMut(&mut R) -> f64>(rng: &mut R, mut f: F) -> f64 {
    let mut acc = 0.0;
    for _ in 0..BATCH {
        acc += f(rng);
    }
    acc
}

fn samplers<R: Rng + SeedableRng>(c: &mut Criterion, rng_name: &str) {
    let mut g = c.benchmark_group(format!("sphere/{rng_name}"));
    g.throughput(Throughput::Elements(BATCH as u64));
    let mut rng = R::seed_from_u64(1);
    g.bench_function("UnitSphere f64", |b| {
        b.iter(|| {
            batch(&mut rng, |r| {
                let [x, y, z]: [f64; 3] = UnitSphere.sample(r);
                x + y + z
            })
        })
    });
    macro_rules! both {
        ($name:literal, $dist:expr) => {
            g.bench_function(concat!($name, " f64"), |b| {
                b.iter(|| {
                    batch(&mut rng, |r| {
                        let v: DVec3 = $dist.sample(r);
                        v.x + v.y + v.z
                    })
                })
            });
            g.bench_function(concat!($name, " f32"), |b| {
                b.iter(|| {
                    batch(&mut rng, |r| {
                        let v: Vec3 = $dist.sample(r);
                        f64::from(v.x + v.y + v.z)
                    })
                })
            });
        };
    }
    both!("Marsaglia", Marsaglia);
    both!("Muller", Muller);
    both!("Cook", Cook);
    both!("SphereMap", SphereMap);
    g.finish();
}

fn sphere(c: &mut Criterion) {
    samplers::<Xoshiro256PlusPlus>(c, "xoshiro256pp");
    samplers::<StdRng>(c, "stdrng");
}

fn designs(c: &mut Criterion) {
    let mut g = c.benchmark_group("lhs");
    g.sample_size(10);
    for (n, d) in [(16, 2), (64, 6), (256, 6)] {
        let lhs = LatinHypercube::unit(n, d).expect("valid size");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let id = format!("{n}x{d}");
        g.bench_function(BenchmarkId::new("plain", &id), |b| b.iter(|| black_box(lhs.sample(&mut rng))));
        g.bench_function(BenchmarkId::new("cd", &id), |b| {
            b.iter(|| {
                let mut design = lhs.sample(&mut rng);
                CdOptimizer::new().optimize(&mut design, &mut rng)
            })
        });
        g.bench_function(BenchmarkId::new("maximin", &id), |b| {
            b.iter(|| {
                let mut design = lhs.sample(&mut rng);
                MaximinOptimizer::new().optimize(&mut design, &mut rng)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, sphere, designs);
criterion_main!(benches);

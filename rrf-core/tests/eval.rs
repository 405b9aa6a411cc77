//! Properties of evaluation: batch equals scalar bit for bit, results are
//! finite for any input, and the multi-light sum is the sum of single lights.

mod common;

use common::{Gen, dense_eval, random_ensemble, random_rrf};
use proptest::prelude::*;
use rrf_core::glam::Vec3;
use rrf_core::{Arithmetic, EvalOptions, Isa, Layout, PointLight, Rrf, Tanh};

fn raw_vec(g: &mut Gen, dim: usize) -> Vec<f32> {
    (0..dim).map(|_| g.range(-2.0, 2.0)).collect()
}

fn split(raw: &[f32]) -> (Vec3, Vec3, Vec3, Vec3, &[f32]) {
    let v = |k: usize| Vec3::from_slice(&raw[k..k + 3]);
    (v(0), v(3), v(6), v(9), &raw[12..])
}

/// Magnitudes that stress normalisation: ordinary, huge, tiny, infinite, NaN.
fn any_f32() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => -3.0f32..3.0,
        2 => prop::sample::select(vec![1e30f32, -1e30, 3.4e38, -3.4e38, 1e-30, -1e-30, 0.0, -0.0]),
        2 => any::<f32>(),
    ]
}

/// How [`samples`] places samples in input space.
#[derive(Debug, Clone, Copy)]
enum Spread {
    /// Independent: mostly a different leaf per sample (grouping).
    Scattered,
    /// Near one point: mostly one leaf (contiguous kernel runs).
    Clustered,
    /// Runs of 1 to 60 consecutive samples near one of four points, as in
    /// an image: chunks hold several leaves, each a mix of consecutive runs
    /// (loaded directly) and gaps (gathered).
    Runs,
}

/// Random samples as rows and as columns.
fn samples(rrf: &Rrf, seed: u64, len: usize, spread: Spread) -> (Vec<Vec<f32>>, Vec<Vec<f32>>) {
    let dim = rrf.layout().dim();
    let mut g = Gen::new(seed ^ 0x5555);
    let bases: Vec<Vec<f32>> = (0..4).map(|_| raw_vec(&mut g, dim)).collect();
    let near = |g: &mut Gen, b: usize| -> Vec<f32> { bases[b].iter().map(|&x| x + g.range(-0.01, 0.01)).collect() };
    let mut rows = Vec::with_capacity(len);
    while rows.len() < len {
        match spread {
            Spread::Scattered => rows.push(raw_vec(&mut g, dim)),
            Spread::Clustered => rows.push(near(&mut g, 0)),
            Spread::Runs => {
                let (b, run) = (g.below(4), 1 + g.below(60));
                for _ in 0..run.min(len - rows.len()) {
                    rows.push(near(&mut g, b));
                }
            }
        }
    }
    let columns: Vec<Vec<f32>> = (0..dim).map(|k| rows.iter().map(|r: &Vec<f32>| r[k]).collect()).collect();
    (rows, columns)
}

fn spread() -> impl Strategy<Value = Spread> {
    prop_oneof![Just(Spread::Scattered), Just(Spread::Clustered), Just(Spread::Runs)]
}

fn bits(v: Vec3) -> [u32; 3] {
    v.to_array().map(f32::to_bits)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// Every instruction set, both `tanh`s and both arithmetics: the batch
    /// kernel gives the scalar path's bits. Lengths up to 2100 cross the
    /// 1024-sample grouping chunks; depth-6 trees give up to 64 leaves.
    #[test]
    fn eval_batch_equals_eval_bit_for_bit(
        seed in any::<u64>(),
        n_p in 0usize..4,
        len in prop_oneof![0usize..70, 1000usize..2100],
        spread in spread(),
        exact in any::<bool>(),
        fused in any::<bool>(),
        depth in prop_oneof![0usize..4, Just(6)],
    ) {
        let tanh = if exact { Tanh::Exact } else { Tanh::Fast };
        let arithmetic = if fused { Arithmetic::Fused } else { Arithmetic::Separate };
        let options = EvalOptions { tanh, arithmetic, ..EvalOptions::default() };
        let rrf = random_rrf(seed, n_p, depth).with_options(options);
        let (rows, columns) = samples(&rrf, seed, len, spread);
        let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
        let want: Vec<[u32; 3]> = rows
            .iter()
            .map(|row| {
                let (x, v, l, n, a) = split(row);
                bits(rrf.eval(x, v, l, n, a))
            })
            .collect();
        for isa in Isa::available() {
            let mut out = vec![Vec3::NAN; len];
            rrf.clone().with_options(EvalOptions { isa, ..options }).eval_batch(&refs, &mut out).unwrap();
            for (i, (w, got)) in want.iter().zip(&out).enumerate() {
                prop_assert_eq!(*w, bits(*got), "{:?}, {:?}, sample {}", isa, arithmetic, i);
            }
        }
    }

    #[test]
    fn eval_lights_batch_equals_eval_lights(seed in any::<u64>(), len in 0usize..1100, k in 0usize..4) {
        let rrf = random_rrf(seed, 3, 3);
        let (rows, mut columns) = samples(&rrf, seed, len, Spread::Runs);
        for c in &mut columns[Layout::LIGHT..Layout::LIGHT + 3] {
            c.clear();
        }
        let mut g = Gen::new(seed);
        let lights: Vec<PointLight> = (0..k)
            .map(|_| PointLight {
                position: Vec3::new(g.range(-1.0, 1.0), g.range(-1.0, 1.0), g.range(-1.0, 1.0)),
                intensity: Vec3::new(g.range(0.0, 9.0), g.range(0.0, 9.0), g.range(0.0, 9.0)),
            })
            .collect();
        let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
        let mut out = vec![Vec3::NAN; len];
        rrf.eval_lights_batch(&refs, &lights, &mut out).unwrap();
        for (row, got) in rows.iter().zip(&out) {
            let (x, v, _, n, a) = split(row);
            prop_assert_eq!(bits(rrf.eval_lights(x, v, n, a, &lights)), bits(*got));
        }
    }

    #[test]
    fn eval_is_finite_for_any_input(seed in any::<u64>(), n_p in 0usize..4, raw in prop::collection::vec(any_f32(), 16)) {
        let rrf = random_rrf(seed, n_p, 3);
        let (x, v, l, n, a) = split(&raw);
        let y = rrf.eval(x, v, l, n, &a[..n_p.min(a.len())]);
        prop_assert!(y.is_finite(), "{:?} -> {:?}", raw, y);
        // A short or long parameter slice is padded or truncated, not a panic.
        prop_assert!(rrf.eval(x, v, l, n, &[]).is_finite());
        prop_assert!(rrf.eval(x, v, l, n, a).is_finite());
        let lights = [
            PointLight { position: l, intensity: Vec3::splat(1e30) },
            PointLight { position: -l, intensity: Vec3::new(-3e38, 3e38, 1.0) },
        ];
        prop_assert!(rrf.eval_lights(x, v, n, a, &lights).is_finite());
    }

    #[test]
    fn eval_lights_is_the_weighted_sum(seed in any::<u64>(), n_p in 0usize..4, k in 0usize..5) {
        let rrf = random_rrf(seed, n_p, 3);
        let mut g = Gen::new(seed.rotate_left(17));
        let raw = raw_vec(&mut g, rrf.layout().dim());
        let (x, v, _, n, a) = split(&raw);
        let lights: Vec<PointLight> = (0..k)
            .map(|_| PointLight {
                position: Vec3::new(g.range(-1.0, 1.0), g.range(-1.0, 1.0), g.range(-1.0, 1.0)),
                intensity: Vec3::new(g.range(0.0, 20.0), g.range(0.0, 20.0), g.range(0.0, 20.0)),
            })
            .collect();
        let mut want = [0.0f64; 3];
        for li in &lights {
            let phi = rrf.eval(x, v, li.position, n, a);
            for c in 0..3 {
                want[c] += f64::from(li.intensity[c]) * f64::from(phi[c]);
            }
        }
        let got = rrf.eval_lights(x, v, n, a, &lights);
        for c in 0..3 {
            prop_assert_eq!(got[c], want[c] as f32);
        }
        if let Some(first) = lights.first() {
            let unit = [PointLight { position: first.position, intensity: Vec3::ONE }];
            prop_assert_eq!(rrf.eval_lights(x, v, n, a, &unit), rrf.eval(x, v, first.position, n, a));
        }
    }
}

/// The bit-identity tests above run on every instruction set in
/// `Isa::available()`: on AArch64 that is NEON (the best) and the portable
/// lanes, on x86-64 SSE2 and what the CPU adds.
#[test]
#[allow(clippy::print_stderr)] // reports which instruction sets the tests above ran on
fn the_instruction_sets_of_the_target_are_available() {
    let available = Isa::available();
    eprintln!("instruction sets tested: {available:?}");
    assert_eq!(available.first(), Some(&Isa::best()));
    assert_eq!(available.last(), Some(&Isa::Portable));
    assert!(available.iter().all(|i| i.is_available()));
    #[cfg(target_arch = "aarch64")]
    assert_eq!(available, [Isa::Neon, Isa::Portable]);
    #[cfg(target_arch = "x86_64")]
    assert!(available.contains(&Isa::Sse2) && !Isa::Neon.is_available());
}

#[test]
fn nan_input_reads_as_the_low_end_of_the_range() {
    let rrf = random_rrf(7, 3, 0);
    let leaf = &rrf.tree().payloads()[0];
    let kept: Vec<usize> = leaf.mask().kept().collect();
    let mut low = vec![0.0f32; rrf.layout().dim()];
    for (i, &k) in kept.iter().enumerate() {
        low[k] = leaf.input_normalisation().range(i).unwrap().0;
    }
    let mut nan = low.clone();
    for &k in &kept {
        nan[k] = f32::NAN;
    }
    let (x, v, l, n, a) = split(&low);
    let want = rrf.eval(x, v, l, n, a);
    let (x, v, l, n, a) = split(&nan);
    assert_eq!(rrf.eval(x, v, l, n, a), want);
}

#[test]
fn inputs_outside_the_training_range_are_clamped_to_it() {
    let rrf = random_rrf(11, 2, 0);
    let leaf = &rrf.tree().payloads()[0];
    let dim = rrf.layout().dim();
    let mut edge = vec![0.0f32; dim];
    let mut beyond = vec![0.0f32; dim];
    for (i, k) in leaf.mask().kept().enumerate() {
        let (lo, _) = leaf.input_normalisation().range(i).unwrap();
        edge[k] = lo;
        beyond[k] = lo - 1e6;
    }
    let (x, v, l, n, a) = split(&edge);
    let at_edge = rrf.eval(x, v, l, n, a);
    let (x, v, l, n, a) = split(&beyond);
    assert_eq!(rrf.eval(x, v, l, n, a), at_edge);
    assert_eq!(leaf.eval_raw(rrf.options(), &beyond).unwrap(), at_edge);
    assert!(leaf.eval_raw(rrf.options(), &beyond[1..]).is_err());
}

#[test]
fn batch_rejects_bad_shapes() {
    let rrf = random_rrf(3, 1, 2);
    let col = vec![0.0f32; 4];
    let short = vec![0.0f32; 3];
    let mut cols: Vec<&[f32]> = vec![&col; rrf.layout().dim()];
    let mut out = vec![Vec3::ZERO; 4];
    assert!(rrf.eval_batch(&cols[1..], &mut out).is_err());
    cols[5] = &short;
    let e = rrf.eval_batch(&cols, &mut out).unwrap_err();
    assert!(e.to_string().contains("column 5"), "{e}");
    assert_eq!(rrf.layout(), Layout::new(1).unwrap());
}

/// Fast `tanh` changes the model's output by far less than 1e-5 relative
/// (over a batch, relative L2), on random networks of the paper's shape, in
/// either arithmetic; and the two arithmetics differ only by rounding
/// (amplified up to 3× by a cube-root leaf's decoding).
#[test]
#[allow(clippy::print_stderr)] // reports what it measured
fn fast_tanh_changes_outputs_by_less_than_1e_5() {
    let mut worst = 0.0f64;
    let mut arithmetic_change = 0.0f64;
    for seed in 0..40 {
        let rrf = random_rrf(seed, 3, 2);
        let (_, columns) = samples(&rrf, seed, 512, Spread::Scattered);
        let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
        let mut out = [vec![Vec3::ZERO; 512], vec![Vec3::ZERO; 512]];
        for (a, arithmetic) in [Arithmetic::Fused, Arithmetic::Separate].into_iter().enumerate() {
            let mut exact = vec![Vec3::ZERO; 512];
            let options = EvalOptions { arithmetic, ..EvalOptions::default() };
            rrf.clone()
                .with_options(EvalOptions { tanh: Tanh::Fast, ..options })
                .eval_batch(&refs, &mut out[a])
                .unwrap();
            rrf.clone()
                .with_options(EvalOptions { tanh: Tanh::Exact, ..options })
                .eval_batch(&refs, &mut exact)
                .unwrap();
            worst = worst.max(rrf_core::data::relative_l2(&out[a], &exact).unwrap());
        }
        arithmetic_change = arithmetic_change.max(rrf_core::data::relative_l2(&out[0], &out[1]).unwrap());
    }
    eprintln!("fast tanh: worst relative change {worst:e}; fused vs separate: {arithmetic_change:e}");
    assert!(worst < 1e-5, "worst relative change {worst:e}");
    // Below 1e-6 on the network's outputs; a cube-root leaf's decoding (z³) triples a relative change.
    assert!(arithmetic_change > 0.0 && arithmetic_change < 3e-6, "fused vs separate {arithmetic_change:e}");
}

/// The arithmetic is an evaluation setting: the native one by default and
/// after loading, not stored in the model file.
#[test]
fn arithmetic_defaults_to_native_and_is_not_saved() {
    let rrf = random_rrf(7, 3, 2);
    assert_eq!(rrf.options(), EvalOptions::default());
    let other = match Arithmetic::native() {
        Arithmetic::Fused => Arithmetic::Separate,
        Arithmetic::Separate => Arithmetic::Fused,
    };
    let saved =
        rrf_core::SceneRrf::single(rrf.clone().with_options(EvalOptions { arithmetic: other, ..rrf.options() }));
    let loaded = rrf_core::SceneRrf::from_bytes(&saved.to_bytes().unwrap(), "test").unwrap();
    let (_, loaded) = loaded.objects().next().unwrap();
    assert_eq!(loaded.options(), EvalOptions::default());
    assert_eq!(*loaded, rrf);
}

/// Averaged ensembles (block-diagonal hidden layers): the evaluators skip
/// the zero blocks and give, on every instruction set, both `tanh`s and
/// both arithmetics, the bits of adding every product.
#[test]
fn ensembles_skip_their_zero_blocks_with_the_bits_of_the_dense_sums() {
    use rrf_core::model::{InputMask, Leaf, MinMax};
    for seed in 0..40u64 {
        let mut g = Gen::new(seed);
        let layout = Layout::new(3).unwrap();
        let dim = layout.dim();
        let mlp = random_ensemble(&mut g, dim);
        let leaf = Leaf::new(
            InputMask::all(layout),
            MinMax::from_ranges(&vec![-1.5; dim], &vec![1.5; dim]).unwrap(),
            MinMax::from_ranges(&[0.0; 3], &[1.0; 3]).unwrap(),
            mlp,
        )
        .unwrap();
        let bounds = rrf_core::rrf_kdtree::Aabb::new(vec![-2.0; dim], vec![2.0; dim]).unwrap();
        let rrf = Rrf::single(layout, bounds, leaf.clone()).unwrap();
        let rows: Vec<Vec<f32>> = (0..300)
            .map(|i| {
                let mut r = raw_vec(&mut g, dim);
                if i % 50 == 7 {
                    r.fill(0.0); // inputs at the range's centre: many zero products
                }
                r
            })
            .collect();
        let columns: Vec<Vec<f32>> = (0..dim).map(|k| rows.iter().map(|r| r[k]).collect()).collect();
        let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
        for tanh in [Tanh::Fast, Tanh::Exact] {
            for arithmetic in [Arithmetic::Fused, Arithmetic::Separate] {
                let options = EvalOptions { tanh, arithmetic, ..EvalOptions::default() };
                let want: Vec<[u32; 3]> = rows.iter().map(|r| bits(dense_eval(&leaf, options, r))).collect();
                for (row, w) in rows.iter().zip(&want) {
                    let (x, v, l, n, a) = split(row);
                    assert_eq!(bits(rrf.clone().with_options(options).eval(x, v, l, n, a)), *w, "seed {seed}");
                }
                for isa in Isa::available() {
                    let mut out = vec![Vec3::NAN; rows.len()];
                    rrf.clone().with_options(EvalOptions { isa, ..options }).eval_batch(&refs, &mut out).unwrap();
                    let got: Vec<[u32; 3]> = out.into_iter().map(bits).collect();
                    assert_eq!(got, want, "seed {seed}, {isa:?}, {tanh:?}, {arithmetic:?}");
                }
            }
        }
    }
}

#[cfg(feature = "rayon")]
#[test]
fn parallel_batch_equals_serial() {
    let rrf = random_rrf(5, 3, 4);
    let (_, columns) = samples(&rrf, 5, 40_000, Spread::Scattered);
    let refs: Vec<&[f32]> = columns.iter().map(Vec::as_slice).collect();
    let mut serial = vec![Vec3::ZERO; 40_000];
    let mut par = vec![Vec3::NAN; 40_000];
    rrf.eval_batch(&refs, &mut serial).unwrap();
    rrf.eval_batch_par(&refs, &mut par).unwrap();
    assert!(serial.iter().zip(&par).all(|(a, b)| bits(*a) == bits(*b)));
}

//! Extreme inputs to training: targets over sixteen decades, constant
//! targets, duplicated samples, a leaf with fewer samples than weights, a
//! column constant in one leaf and not in another, non-finite values in the
//! binary sample form. (Non-finite values in the CSV form, with their line
//! and column, are `rrf-core/tests/csv.rs`; ten million samples in one leaf
//! are `tests/ten_million.rs`.) Each either trains to a finite model that
//! fits, or is an error that says why; none panics or yields a NaN.

use rrf_core::glam::Vec3;
use rrf_core::model::OutputEncoding;
use rrf_core::{
    Layout, SceneRrf,
    data::{Dataset, Sample, relative_l2},
};
use rrf_kdtree::BuildConfig;
use rrf_train::mlp::MlpTrainer;
use rrf_train::{LevenbergMarquardt, TrainConfig, TrainError, TrainReport, train_scene};

mod common;
use common::{Gen, random_dataset as samples};

/// Small networks, at most `depth` splits on the position, 40 iterations.
fn config(hidden: &[usize], min_samples: usize, depth: usize, encoding: OutputEncoding) -> TrainConfig {
    TrainConfig {
        build: BuildConfig {
            min_samples: Some(min_samples),
            max_depth: depth,
            split_dims: vec![0, 1, 2],
            seed: 3,
            ..BuildConfig::default()
        },
        split_unfitted_above: None,
        leaf: MlpTrainer::new()
            .with_hidden(hidden)
            .with_output_encoding(encoding)
            .with_solver(LevenbergMarquardt::new().with_fallback(None).with_max_iterations(40)),
        ..TrainConfig::default()
    }
}

fn train(data: &Dataset, config: &TrainConfig) -> Result<(SceneRrf, TrainReport), TrainError> {
    train_scene(data, config, &|_| {})
}

fn predictions(model: &SceneRrf, data: &Dataset) -> Vec<Vec3> {
    let p = model.predict(data).unwrap();
    assert!(p.iter().all(|c| c.is_finite()), "a prediction is not finite");
    p
}

fn targets(data: &Dataset) -> Vec<Vec3> {
    (0..data.len()).map(|i| data.target_rgb(i).unwrap()).collect()
}

/// Targets from 1e-8 to 1e8 in one file: `10^(8·x)` over the position.
/// Both encodings train to finite models within 5 % relative L2 (the
/// metric the brightest samples dominate); with the cube root every
/// prediction is non-negative and the top five decades are within 5 % each.
/// A squared-error fit, of the radiance or of its cube root, cannot be
/// relative over sixteen decades: measured here, the decade 1e-2 is off by
/// about 50 % and 1e-8 by a factor 1500 (absolute errors of 1e-5).
#[test]
fn targets_spanning_sixteen_decades() {
    let radiance = |s: &Sample| Vec3::splat(10f32.powf(8.0 * s.x_p.x));
    let data = samples(3000, 1, radiance);
    let held = samples(1000, 2, radiance);
    let (lo, hi) = targets(&data).iter().fold((f32::MAX, 0.0f32), |(lo, hi), c| (lo.min(c.x), hi.max(c.x)));
    assert!(lo < 1e-7 && hi > 1e7, "{lo} {hi}");
    for encoding in [OutputEncoding::Cbrt, OutputEncoding::Linear] {
        let (model, report) = train(&data, &config(&[8], 300, 2, encoding)).unwrap();
        assert!(report.leaves.iter().all(|l| l.validation_error.is_finite()), "{encoding:?}");
        let p = predictions(&model, &held);
        let t = targets(&held);
        if encoding == OutputEncoding::Cbrt {
            assert!(p.iter().all(|c| c.min_element() >= 0.0));
            // The error of each decade relative to that decade's scale.
            for decade in -8..8 {
                let (pd, td): (Vec<Vec3>, Vec<Vec3>) = p
                    .iter()
                    .zip(&t)
                    .filter(|(_, t)| t.x.log10().floor() as i32 == decade)
                    .map(|(a, b)| (*a, *b))
                    .unzip();
                let e = relative_l2(&pd, &td).unwrap();
                assert!(e.is_finite(), "decade 1e{decade}");
                if decade >= 3 {
                    assert!(e < 0.05, "decade 1e{decade}: {e}");
                }
            }
        }
        let e = relative_l2(&p, &t).unwrap();
        assert!(e < 0.05, "{encoding:?}: {e}");
    }
}

/// Every target the same: the output normalisation has a zero range, and
/// the model must give back the constant, not a NaN.
#[test]
fn constant_targets() {
    let c = Vec3::new(0.25, 0.5, 2.0);
    let data = samples(2000, 3, |_| c);
    for encoding in [OutputEncoding::Cbrt, OutputEncoding::Linear] {
        let (model, _) = train(&data, &config(&[6], 400, 1, encoding)).unwrap();
        for p in predictions(&model, &samples(200, 4, |_| c)) {
            assert!((p - c).abs().max_element() < 1e-4 * c.max_element(), "{encoding:?}: {p}");
        }
    }
}

/// One sample repeated: every input column is constant (all are dropped),
/// and the model is its target. A dataset with each sample twice trains to
/// the same quality as once.
#[test]
fn duplicate_samples() {
    let once = samples(1, 5, |s| Vec3::new(0.3 + s.a[0], 0.2, 0.1));
    let s = once.sample(0).unwrap();
    let mut same = Dataset::new(Layout::new(3).unwrap(), false);
    for _ in 0..1500 {
        same.push(&s).unwrap();
    }
    let (model, _) = train(&same, &config(&[6], 300, 2, OutputEncoding::Cbrt)).unwrap();
    let p = model.eval(0, s.x_p, s.v, s.l, s.n, &s.a).unwrap();
    assert!((p - s.rgb).abs().max_element() < 1e-4, "{p} against {}", s.rgb);

    let radiance = |s: &Sample| Vec3::splat(1.0 + 0.5 * (2.0 * s.x_p.x).sin() + 0.2 * s.l.y);
    let data = samples(1500, 6, radiance);
    let mut twice = data.clone();
    for i in 0..data.len() {
        twice.push(&data.sample(i).unwrap()).unwrap();
    }
    let held = samples(500, 7, radiance);
    let cfg = config(&[6], 300, 1, OutputEncoding::Cbrt);
    let e = |d: &Dataset| {
        let (m, _) = train(d, &cfg).unwrap();
        relative_l2(&predictions(&m, &held), &targets(&held)).unwrap()
    };
    let (e1, e2) = (e(&data), e(&twice));
    assert!(e1 < 0.02 && e2 < 0.02, "{e1} {e2}");
}

/// A leaf size below the network's weight count: the root of an object
/// that small is an error naming the counts; a split never makes a leaf
/// smaller than its network's weights (it stops instead), whatever
/// `min_samples` says.
#[test]
fn fewer_samples_than_weights() {
    let radiance = |s: &Sample| Vec3::splat(1.0 + 0.5 * s.x_p.x);
    // 8 hidden units on 15 inputs: 16·8 + 9·3 = 155 weights.
    let e = train(&samples(100, 8, radiance), &config(&[8], 10, 0, OutputEncoding::Cbrt)).unwrap_err();
    let text = e.to_string();
    assert!(text.contains("100 samples cannot determine") && text.contains("weights"), "{text}");
    let (model, report) = train(&samples(1000, 9, radiance), &config(&[8], 10, 6, OutputEncoding::Cbrt)).unwrap();
    assert!(
        report.leaves.iter().all(|l| l.samples >= 155),
        "{:?}",
        report.leaves.iter().map(|l| l.samples).collect::<Vec<_>>()
    );
    predictions(&model, &samples(100, 10, radiance));
}

/// `a0` constant where x < 0 and varying where x > 0: the leaf of x < 0
/// drops the column, the other reads it, and both fit.
#[test]
fn a_column_constant_in_one_leaf_and_not_in_another() {
    let mut g = Gen::new(11);
    let mut make = |n| {
        let mut d = Dataset::new(Layout::new(3).unwrap(), false);
        for _ in 0..n {
            let x_p = g.v3();
            let a0 = if x_p.x < 0.0 { 0.5 } else { g.unit() };
            let s = Sample {
                object: 0,
                x_p,
                v: g.v3(),
                l: g.v3(),
                n: g.v3(),
                a: vec![a0, 0.3, 0.3],
                rgb: Vec3::splat(0.5 + a0 + 0.3 * x_p.y),
                var: None,
            };
            d.push(&s).unwrap();
        }
        d
    };
    let data = make(3000);
    let held = make(1000);
    let mut cfg = config(&[6], 500, 1, OutputEncoding::Cbrt);
    cfg.build.split_dims = vec![0];
    cfg.build.error_threshold = 0.0;
    let (model, report) = train(&data, &cfg).unwrap();
    assert_eq!(report.leaves.len(), 2, "{:?}", report.leaves);
    let e = relative_l2(&predictions(&model, &held), &targets(&held)).unwrap();
    assert!(e < 0.02, "{e}");
    let rrf = model.get(0).unwrap();
    let masks: Vec<usize> = rrf.tree().payloads().iter().map(|l| l.mask().len()).collect();
    assert!(masks[0] != masks[1], "{masks:?}");
}

/// The binary sample form with a NaN target written into it: refused with
/// an error naming the file, never read as data.
#[test]
fn a_non_finite_value_in_the_binary_sample_form() {
    let data = samples(20, 12, |_| Vec3::new(0.125, 0.5, 0.75));
    let bytes = data.to_bytes().unwrap();
    let pattern = 0.125f32.to_le_bytes();
    let at = bytes.windows(4).position(|w| w == pattern).expect("a target's bytes");
    let mut bad = bytes.clone();
    bad[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = Dataset::from_bytes(&bad, "nan.bin").unwrap_err().to_string();
    assert!(e.contains("nan.bin"), "{e}");
}

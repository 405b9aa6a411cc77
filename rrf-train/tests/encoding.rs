//! The output encoding: networks fitted to a root of the radiance decode to
//! radiance, never negative; negative targets are refused with the sample
//! and column named.

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rrf_core::glam::Vec3;
use rrf_core::model::{Leaf, OutputEncoding};
use rrf_core::{
    EvalOptions, Layout,
    data::{Dataset, RelativeL2, Sample},
};
use rrf_train::mlp::MlpTrainer;
use rrf_train::{LevenbergMarquardt, TrainConfig, TrainError, train_scene};

/// A floor lit by point lights above it: a target of 0.05 to 2.5, bright
/// under the light and dim away from it.
fn lit_floor(samples: usize, object: u32, seed: u64) -> Vec<Sample> {
    let mut rng = StdRng::seed_from_u64(seed);
    (0..samples)
        .map(|_| {
            let l = Vec3::new(rng.random_range(-0.5..0.5), rng.random_range(-0.6..-0.2), rng.random_range(-0.5..0.5));
            let x_p = Vec3::new(rng.random_range(-1.0..1.0), -1.0, rng.random_range(-1.0..1.0));
            let d2 = (l - x_p).length_squared();
            let rgb = Vec3::new(0.05, 0.04, 0.03) + Vec3::new(1.0, 0.8, 0.6) * (0.1 / (0.05 + d2));
            Sample { object, x_p, v: Vec3::Y, l, n: Vec3::Y, a: vec![0.7; 3], rgb, var: None }
        })
        .collect()
}

fn dataset(samples: &[Sample]) -> Dataset {
    let mut d = Dataset::new(Layout::new(3).unwrap(), true);
    for s in samples {
        d.push(s).unwrap();
    }
    d
}

fn trainer() -> MlpTrainer {
    MlpTrainer::new().with_hidden(&[8]).with_solver(LevenbergMarquardt::new().with_max_iterations(40))
}

fn error_on(leaf: &Leaf, data: &Dataset) -> f64 {
    let mut acc = RelativeL2::default();
    let cols = data.input_columns();
    for i in 0..data.len() {
        let raw: Vec<f32> = cols.iter().map(|c| c[i]).collect();
        acc.add(leaf.eval_raw(EvalOptions::reference(), &raw).unwrap(), data.target_rgb(i).unwrap());
    }
    acc.value()
}

#[test]
fn the_defaults_are_linear_for_the_leaf_trainer_and_square_root_for_scenes() {
    assert_eq!(MlpTrainer::new().output_encoding(), OutputEncoding::Linear);
    assert_eq!(TrainConfig::default().leaf.output_encoding(), OutputEncoding::Cbrt);
}

/// The fitted network predicts the k-th root of the radiance: the leaf
/// raises to the k-th power what the same network and normalisation give
/// linearly, its outputs are never negative (far outside the training range
/// included), and its errors are measured on radiance.
#[test]
fn a_root_fit_decodes_to_radiance() {
    let data = dataset(&lit_floor(1500, 0, 1));
    let targets: Vec<f32> = (0..data.len()).map(|i| data.target_rgb(i).unwrap().x).collect();
    let lo = targets.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = targets.iter().copied().fold(0.0, f32::max);
    for (encoding, root) in [(OutputEncoding::Sqrt, 2.0f32), (OutputEncoding::Cbrt, 3.0)] {
        let fit = trainer().with_output_encoding(encoding).train(&data, &mut StdRng::seed_from_u64(2)).unwrap();
        let leaf = &fit.leaf;
        assert_eq!(leaf.output_encoding(), encoding);
        let linear = Leaf::new(
            leaf.mask().clone(),
            leaf.input_normalisation().clone(),
            leaf.output_normalisation().clone(),
            leaf.mlp().clone(),
        )
        .unwrap();
        // The output normalisation spans the roots of the targets.
        let x = leaf.output_normalisation();
        for (y, t) in [(-1.0, lo), (1.0, hi)] {
            let r = x.reverse(0, y).unwrap();
            assert!((r - t.powf(1.0 / root)).abs() < 1e-5, "{encoding:?}: {r} vs {t}^(1/{root})");
        }
        let mut rng = StdRng::seed_from_u64(3);
        let dim = data.layout().dim();
        for _ in 0..2000 {
            let raw: Vec<f32> = (0..dim).map(|_| rng.random_range(-30.0..30.0)).collect();
            let y = leaf.eval_raw(EvalOptions::reference(), &raw).unwrap();
            let z = linear.eval_raw(EvalOptions::reference(), &raw).unwrap().max(Vec3::ZERO);
            let power = if encoding == OutputEncoding::Sqrt { z * z } else { z * z * z };
            assert_eq!(y.to_array().map(f32::to_bits), power.to_array().map(f32::to_bits));
            assert!(y.min_element() >= 0.0);
        }
        // Errors are those of the decoded outputs against the radiance targets.
        let train = data.subset(&fit.train_indices).unwrap();
        assert_eq!(fit.train_error, error_on(leaf, &train));
        // Within reach of 8 units (a fit left in root units, not raised, would be 40 % off or more).
        assert!(fit.train_error < 0.1, "{encoding:?}: training error {}", fit.train_error);
        let unseen = dataset(&lit_floor(1000, 0, 4));
        assert!(error_on(leaf, &unseen) < 0.1, "{encoding:?}: error on new samples {}", error_on(leaf, &unseen));
    }
}

#[test]
fn negative_targets_are_refused_with_their_sample_and_column() {
    let mut samples = lit_floor(400, 0, 5);
    samples.extend(lit_floor(400, 1, 6));
    samples[613].rgb.z = -0.01;
    let data = dataset(&samples);
    let e =
        trainer().with_output_encoding(OutputEncoding::Cbrt).train(&data, &mut StdRng::seed_from_u64(1)).unwrap_err();
    assert!(matches!(e, TrainError::UnencodableTarget { sample: 613, column: "b", value } if value == -0.01), "{e}");
    assert!(e.to_string().contains("line 615 of a CSV sample file"), "{e}");
    // The whole run is refused before any leaf is fitted, naming the sample in the file (not in its object).
    let mut config = TrainConfig::default();
    config.build.min_samples = Some(200);
    config.leaf = trainer().with_output_encoding(OutputEncoding::Sqrt);
    let e = train_scene(&data, &config, &|_| {}).unwrap_err();
    assert!(matches!(e, TrainError::UnencodableTarget { sample: 613, column: "b", .. }), "{e}");
    // Linear fits take them.
    config.leaf = trainer();
    let (model, _) = train_scene(&data, &config, &|_| {}).unwrap();
    assert!(
        model.objects().all(|(_, r)| r.tree().payloads().iter().all(|l| l.output_encoding() == OutputEncoding::Linear))
    );
}

//! Partitioned training end to end with the Levenberg-Marquardt leaf fitter.

use rrf_core::glam::Vec3;
use rrf_core::{
    Layout, SceneRrf,
    data::{Dataset, Sample, relative_l2},
    model::{MaterialParam, OutputEncoding},
};
use rrf_kdtree::{BuildConfig, StopReason};
use rrf_train::mlp::MlpTrainer;
use rrf_train::{LevenbergMarquardt, TrainConfig, TrainError, TrainReport, train_scene};

mod common;
use common::{Gen, random_dataset};

/// A 15-input function (all inputs vary) whose radiance has a sharp
/// feature along x_p.x: too much for one small network, easy per half.
fn radiance(s: &Sample) -> Vec3 {
    let (x, y) = (s.x_p.x, s.x_p.y);
    let level = match (x < 0.0, y < 0.0) {
        (true, true) => 0.3,
        (true, false) => 1.5,
        (false, true) => 2.0,
        (false, false) => 0.7,
    };
    let step = level + 0.3 * (2.0 * x + y).sin();
    let light = 0.05 * s.l.y + 0.03 * s.n.x;
    Vec3::new(step + light, 0.8 * step + 0.02 * s.a[0], 0.5 * step + 0.1 * s.x_p.y)
}

fn dataset(n: usize, seed: u64) -> Dataset {
    random_dataset(n, seed, radiance)
}

/// A configuration of leaves of `hidden` units, at least `min_samples`
/// samples each, at most `max_depth` splits deep, LM iterations at most
/// `iterations`.
fn small(hidden: &[usize], min_samples: usize, max_depth: usize, iterations: usize, seed: u64) -> TrainConfig {
    TrainConfig {
        // The surface position only, every node fitted: the settings these tests were written for.
        build: BuildConfig {
            min_samples: Some(min_samples),
            max_depth,
            seed,
            split_dims: vec![0, 1, 2],
            ..BuildConfig::default()
        },
        split_unfitted_above: None,
        leaf: MlpTrainer::new()
            .with_hidden(hidden)
            .with_solver(LevenbergMarquardt::new().with_fallback(None).with_max_iterations(iterations)),
        ..TrainConfig::default()
    }
}

/// 2× the weights per leaf instead of 10× keeps the test within CI time.
fn config() -> TrainConfig {
    small(&[20, 10], 1200, 2, 60, 11)
}

/// Trains without progress reports.
fn train(data: &Dataset, config: &TrainConfig) -> Result<(SceneRrf, TrainReport), TrainError> {
    train_scene(data, config, &|_| {})
}

fn held_out_error(scene: &SceneRrf, data: &Dataset) -> f64 {
    let predicted = scene.predict(data).unwrap();
    let reference: Vec<Vec3> = (0..data.len()).map(|i| data.target_rgb(i).unwrap()).collect();
    relative_l2(&predicted, &reference).unwrap()
}

/// One 20-10 network cannot fit the function within 5 %; the partition can,
/// on held-out samples, and its report says so leaf by leaf.
#[test]
fn a_partition_fits_what_one_network_cannot() {
    let data = dataset(6000, 1);
    let held = dataset(2000, 2);

    let mut one = config();
    one.build.max_depth = 0;
    let (single, single_report) = train(&data, &one).unwrap();
    assert_eq!(single_report.leaf_count(), 1);
    assert_eq!(single_report.leaves[0].stop, StopReason::MaxDepth);
    assert!(single_report.leaves[0].validation_error > 0.05, "{:?}", single_report.leaves[0]);
    assert!(held_out_error(&single, &held) > 0.05);

    let settled = std::sync::atomic::AtomicUsize::new(0);
    let (scene, report) = train_scene(&data, &config(), &|n| {
        settled.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    // Progress: the finished leaves' samples add up to the dataset.
    assert_eq!(settled.into_inner(), data.len());
    assert!(report.leaf_count() > 1);
    for leaf in &report.leaves {
        assert_eq!(leaf.stop, StopReason::Converged, "{leaf:?}");
        assert!(leaf.train_error < 0.05 && leaf.validation_error < 0.05);
        assert!(leaf.samples >= 1200);
    }
    assert_eq!(report.converged_leaves(), report.leaf_count());
    assert_eq!(report.leaves.iter().map(|l| l.samples).sum::<usize>(), data.len());
    let err = held_out_error(&scene, &held);
    assert!(err < 0.05, "held-out relative error {err}");
    assert_eq!(report.weights, scene.n_params());
    assert_eq!(report.model_bytes, scene.to_bytes().unwrap().len());
    // The CSV has a header and one line per leaf.
    let mut csv = Vec::new();
    report.write_csv_to(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert!(text.starts_with(
        "object,leaf,depth,samples,train_error,validation_error,lm_iterations,termination,stop,seconds,\
         validation_samples,validation_lights,train_noise,validation_noise,budget_cut,refit_iterations,px_lo,px_hi"
    ));
    assert_eq!(text.lines().count(), report.leaf_count() + 1);
}

/// The same seed gives the same model file with 1 and with 2 threads.
#[test]
fn the_model_does_not_depend_on_the_thread_count() {
    let mut data = dataset(3000, 5);
    // A second object, so that per-object trees are covered too.
    let mut other = Dataset::new(Layout::new(3).unwrap(), true);
    let mut with_objects = Dataset::new(Layout::new(3).unwrap(), true);
    for i in 0..data.len() {
        let mut s = data.sample(i).unwrap();
        s.object = if i % 3 == 0 { 4 } else { 1 };
        with_objects.push(&s).unwrap();
        other.push(&s).unwrap();
    }
    data = with_objects;
    let config = small(&[5], 300, 3, 30, 3);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| train(&data, &config).unwrap())
    };
    let (a, ra) = run(1);
    let (b, rb) = run(2);
    assert_eq!(a.objects().map(|(id, _)| id).collect::<Vec<_>>(), vec![1, 4]);
    // The model keeps the dataset's names of its objects and parameters.
    let named = data
        .clone()
        .with_object_names([(1, "floor"), (4, "wall"), (7, "no samples")])
        .unwrap()
        .with_material_params(
            ["red", "green", "blue"]
                .iter()
                .enumerate()
                .map(|(k, c)| MaterialParam::new(format!("a{k}"), format!("albedo {c}")))
                .collect(),
        )
        .unwrap();
    let (m, _) = train(&named, &config).unwrap();
    assert_eq!(m.object_names().collect::<Vec<_>>(), vec![(1, "floor"), (4, "wall")]);
    assert_eq!(m.material_params(), named.material_params());
    let (unnamed, _) = run(1);
    assert_eq!(unnamed.object_names().count(), 0);
    assert!(ra.leaf_count() > 2, "{}", ra.summary());
    assert_eq!(a.to_bytes().unwrap(), b.to_bytes().unwrap());
    assert_eq!(ra.leaves.len(), rb.leaves.len());
    assert_eq!(other.len(), data.len());
}

#[test]
fn bad_input_is_an_error() {
    let empty = Dataset::new(Layout::new(3).unwrap(), false);
    assert!(matches!(
        train(&empty, &TrainConfig::default()),
        Err(TrainError::InvalidParameter { parameter: "dataset", .. })
    ));
    // One object too small for a network is an error (there is nothing to fall back beside). The
    // synthetic radiance goes below 0, which the default square-root encoding refuses first.
    let few = dataset(100, 1);
    assert!(matches!(train(&few, &TrainConfig::default()), Err(TrainError::UnencodableTarget { .. })));
    let linear = TrainConfig {
        leaf: TrainConfig::default().leaf.with_output_encoding(OutputEncoding::Linear),
        ..TrainConfig::default()
    };
    let e = train(&few, &linear).unwrap_err();
    assert!(matches!(e, TrainError::Build { object: 0, .. }), "{e}");
    assert!(e.to_string().contains("object 0"), "{e}");
    let bad = TrainConfig { samples_per_weight: 0, ..TrainConfig::default() };
    assert!(matches!(train(&few, &bad), Err(TrainError::InvalidParameter { parameter: "samples_per_weight", .. })));
    let mut bad = small(&[2], 100, 8, 5, 0);
    bad.build.split_dims = vec![40];
    assert!(train(&dataset(2_000, 3), &bad).unwrap_err().to_string().contains("split_dims"));
}

/// An object with fewer samples than a network has weights gets one leaf
/// predicting the mean of its targets, listed in the report, and the other
/// objects train as before.
#[test]
fn objects_too_small_for_a_network_get_their_mean() {
    let alone = dataset(2_000, 5);
    // The same samples as object 0 of a dataset with an object column.
    let mut data = Dataset::new(Layout::new(3).unwrap(), true);
    for i in 0..alone.len() {
        data.push(&alone.sample(i).unwrap()).unwrap();
    }
    let mut g = Gen::new(9);
    let mut sum = Vec3::ZERO;
    for k in 0..7 {
        let s = Sample { rgb: Vec3::new(0.1 * k as f32, 0.5, 2.0 + k as f32), ..g.sample(3) };
        sum += s.rgb;
        data.push(&s).unwrap();
    }
    let config = small(&[4], 400, 1, 20, 2);
    let (model, report) = train(&data, &config).unwrap();
    assert_eq!(report.constant_objects, vec![(3, 7)]);
    assert!(report.summary().contains("3 (7 samples)"), "{}", report.summary());
    assert!(report.leaves.iter().all(|l| l.object == 0));
    let mean = sum / 7.0;
    for p in [Vec3::ZERO, Vec3::splat(0.7), Vec3::new(-0.3, 0.9, 0.1)] {
        let rgb = model.eval(3, p, Vec3::Y, p, Vec3::X, &[0.2, 0.4, 0.6]).unwrap();
        assert!((rgb - mean).abs().max_element() < 1e-5 * mean.abs().max_element(), "{rgb} against {mean}");
    }
    // Object 0's model is the one it gets alone.
    let (model_alone, _) = train(&alone, &config).unwrap();
    let s = alone.sample(17).unwrap();
    assert_eq!(
        model.eval(0, s.x_p, s.v, s.l, s.n, &s.a).unwrap(),
        model_alone.eval(0, s.x_p, s.v, s.l, s.n, &s.a).unwrap()
    );
    // A single sample beside a trainable object is enough for its mean.
    let mut one = data.clone();
    let mut s = alone.sample(0).unwrap();
    s.object = 9;
    one.push(&s).unwrap();
    let (model, r) = train(&one, &config).unwrap();
    assert_eq!(r.constant_objects, vec![(3, 7), (9, 1)]);
    let rgb = model.eval(9, s.x_p, s.v, s.l, s.n, &s.a).unwrap();
    assert!((rgb - s.rgb).abs().max_element() < 1e-5 * s.rgb.abs().max_element().max(1e-3), "{rgb} against {}", s.rgb);
}

/// A spent time budget keeps the fits made so far as leaves.
#[test]
fn the_time_budget_stops_splitting() {
    let data = dataset(1500, 8);
    let mut config = small(&[3], 200, 8, 5, 0);
    config.build.time_budget = Some(std::time::Duration::ZERO);
    let (scene, report) = train(&data, &config).unwrap();
    assert_eq!(report.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::TimeBudget);
    assert_eq!(scene.leaf_count(), 1);
}

/// Ignored columns never reach a leaf's input mask, and the model is the
/// one trained on data where those columns are constant (which the trainer
/// drops too), weight for weight: the mask does what zeroing the data did.
#[test]
fn ignored_columns_are_not_inputs() {
    let data = dataset(1500, 9);
    let view = Layout::VIEW..Layout::VIEW + 3;
    let mut config = small(&[3], 300, 1, 5, 0);
    config.leaf = config.leaf.with_ignored_inputs(view.clone());
    let (scene, report) = train(&data, &config).unwrap();
    for (_, rrf) in scene.objects() {
        for leaf in rrf.tree().payloads() {
            assert!(leaf.mask().kept().all(|k| !view.contains(&k)));
            assert!(leaf.mask().kept().any(|k| k == 0));
        }
    }
    // The same samples with v constant, trained without ignoring anything.
    let mut constant = Dataset::new(data.layout(), false);
    for i in 0..data.len() {
        constant.push(&Sample { v: Vec3::Z, ..data.sample(i).unwrap() }).unwrap();
    }
    let (plain, plain_report) = train(&constant, &small(&[3], 300, 1, 5, 0)).unwrap();
    let leaves = |m: &SceneRrf| m.objects().flat_map(|(_, r)| r.tree().payloads().to_vec()).collect::<Vec<_>>();
    assert!(leaves(&scene).len() > 1);
    assert_eq!(leaves(&scene), leaves(&plain));
    let errors = |r: &TrainReport| r.leaves.iter().map(|l| (l.train_error, l.validation_error)).collect::<Vec<_>>();
    assert_eq!(errors(&report), errors(&plain_report));

    config.leaf = config.leaf.with_ignored_inputs([15]);
    let e = train(&data, &config).unwrap_err();
    assert!(matches!(e, TrainError::InvalidParameter { parameter: "ignored_inputs", .. }), "{e}");
}

/// `lights` light positions along x, `per_light` samples each, radiance
/// changing sharply with the light's x: a tree free to split on the light
/// does.
fn few_lights(lights: usize, per_light: usize) -> Dataset {
    let mut g = Gen::new(7);
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    for k in 0..lights {
        let l = Vec3::new(k as f32 / (lights - 1) as f32 * 4.0 - 2.0, 0.9, 0.1);
        for _ in 0..per_light {
            let x_p = Vec3::new(g.sym(), -1.0, g.sym());
            let level = if l.x < 0.0 { 0.3 } else { 1.2 };
            let rgb = Vec3::splat(level + 0.2 * (x_p.x * 2.0).sin());
            d.push(&Sample { object: 0, x_p, v: Vec3::Y, l, n: Vec3::Y, a: vec![0.5; 3], rgb, var: None }).unwrap();
        }
    }
    d
}

/// A split on a light coordinate must leave each child enough distinct
/// lights to hold some out; with fewer, the tree splits elsewhere.
#[test]
fn light_splits_keep_enough_lights_on_each_side() {
    let data = few_lights(8, 300);
    let mut config = small(&[4], 300, 2, 20, 1);
    config.build.split_dims = vec![0, 2, Layout::LIGHT];
    let light_splits = |config: &TrainConfig| {
        let (model, _) = train(&data, config).unwrap();
        let (_, rrf) = model.objects().next().unwrap();
        rrf.tree()
            .nodes()
            .iter()
            .filter(|n| matches!(n, rrf_kdtree::Node::Split { dim, .. } if *dim as usize == Layout::LIGHT))
            .count()
    };
    config.min_split_lights = 4;
    assert!(light_splits(&config) > 0, "the light's x is the longest side and the data need the split");
    config.min_split_lights = 5;
    assert_eq!(light_splits(&config), 0);
}

/// Leaves validated on whole lights are fitted again on all their samples,
/// and the report says for how many iterations; with random validation rows
/// none is.
#[test]
fn the_report_lists_the_refits_of_leaves_validated_on_whole_lights() {
    let data = few_lights(8, 300);
    let config = small(&[4], 300, 2, 20, 1);
    let (_, report) = train(&data, &config).unwrap();
    let refitted: Vec<_> = report.leaves.iter().filter(|l| l.refit_iterations.is_some()).collect();
    assert!(!refitted.is_empty(), "{:?}", report.leaves);
    for l in &refitted {
        assert!(l.validation_lights >= 1 && (1..=20).contains(&l.refit_iterations.unwrap()), "{l:?}");
    }
    let mut csv = Vec::new();
    report.write_csv_to(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    let column = text.lines().next().unwrap().split(',').position(|c| c == "refit_iterations").unwrap();
    let filled = text.lines().skip(1).filter(|l| !l.split(',').nth(column).unwrap().is_empty()).count();
    assert_eq!(filled, refitted.len());

    let mut random = config.clone();
    random.leaf = random.leaf.clone().with_holdout(rrf_train::mlp::Holdout::Samples);
    let (_, report) = train(&data, &random).unwrap();
    assert!(report.leaves.iter().all(|l| l.refit_iterations.is_none()));
}

/// The time budget bounds the wall time: fits in progress stop by it, and
/// the report names the leaves it cut short.
#[test]
fn the_time_budget_bounds_the_wall_time() {
    let data = dataset(6000, 5);
    let mut config = small(&[4], 600, 3, 100_000, 3);
    config.leaf = config.leaf.clone().with_solver(
        LevenbergMarquardt::new().with_fallback(None).with_max_iterations(100_000).with_gradient_tolerance(0.0),
    );
    config.leaf = config.leaf.clone().with_validation_fraction(0.0);
    config.build.time_budget = Some(std::time::Duration::from_millis(500));
    let start = std::time::Instant::now();
    let (_, report) = train(&data, &config).unwrap();
    let wall = start.elapsed().as_secs_f64();
    // Unbounded, each fit would run 100 000 iterations (minutes); the few
    // fits still due past the deadline get 3 iterations each.
    assert!(wall < 10.0, "{wall} s");
    assert!(report.budget_cut_leaves() >= 1, "{:?}", report.leaves);
    assert!(report.leaves.iter().any(|l| l.stop == StopReason::TimeBudget));
}

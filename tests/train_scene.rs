//! Partitioned training end to end with the Levenberg-Marquardt leaf fitter.

use rrf::glam::Vec3;
use rrf::rrf_kdtree::StopReason;
use rrf::rrf_train::LevenbergMarquardt;
use rrf::{Dataset, Layout, Sample, SceneRrf, TrainConfig, relative_l2, train_scene};

/// Uniform numbers from a seeded `rand` generator.
struct Gen(rand::rngs::StdRng);
impl Gen {
    fn new(seed: u64) -> Self {
        Gen(rand::SeedableRng::seed_from_u64(seed))
    }
    fn unit(&mut self) -> f32 {
        rand::RngExt::random(&mut self.0)
    }
    fn sym(&mut self) -> f32 {
        2.0 * self.unit() - 1.0
    }
    fn v3(&mut self) -> Vec3 {
        Vec3::new(self.sym(), self.sym(), self.sym())
    }
}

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
    let mut g = Gen::new(seed);
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    for _ in 0..n {
        let mut s = Sample {
            object: 0,
            x_p: g.v3(),
            v: g.v3(),
            l: g.v3(),
            n: g.v3(),
            a: vec![g.unit(), g.unit(), g.unit()],
            rgb: Vec3::ZERO,
            var: None,
        };
        s.rgb = radiance(&s);
        d.push(&s).unwrap();
    }
    d
}

fn config() -> TrainConfig {
    TrainConfig {
        hidden: vec![20, 10],
        // 2× the weights per leaf instead of 10× keeps the test within CI time.
        min_samples: Some(1200),
        max_depth: 2,
        solver: LevenbergMarquardt::new().with_fallback(None).with_max_iterations(60),
        seed: 11,
        ..TrainConfig::default()
    }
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

    let (single, single_report) = train_scene(&data, &TrainConfig { max_depth: 0, ..config() }).unwrap();
    assert_eq!(single_report.leaf_count(), 1);
    assert_eq!(single_report.leaves[0].stop, StopReason::MaxDepth);
    assert!(single_report.leaves[0].validation_error > 0.05, "{:?}", single_report.leaves[0]);
    assert!(held_out_error(&single, &held) > 0.05);

    let (scene, report) = train_scene(&data, &config()).unwrap();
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
        "object,leaf,depth,samples,train_error,validation_error,lm_iterations,termination,stop,seconds,px_lo,px_hi"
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
    let config = TrainConfig {
        hidden: vec![5],
        min_samples: Some(300),
        max_depth: 3,
        solver: LevenbergMarquardt::new().with_fallback(None).with_max_iterations(30),
        seed: 3,
        ..TrainConfig::default()
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| train_scene(&data, &config).unwrap())
    };
    let (a, ra) = run(1);
    let (b, rb) = run(2);
    assert_eq!(a.objects().map(|(id, _)| id).collect::<Vec<_>>(), vec![1, 4]);
    assert!(ra.leaf_count() > 2, "{}", ra.summary());
    assert_eq!(a.to_bytes().unwrap(), b.to_bytes().unwrap());
    assert_eq!(ra.leaves.len(), rb.leaves.len());
    assert_eq!(other.len(), data.len());
}

#[test]
fn bad_input_is_an_error() {
    let empty = Dataset::new(Layout::new(3).unwrap(), false);
    assert!(train_scene(&empty, &TrainConfig::default()).is_err());
    let small = dataset(100, 1);
    let e = train_scene(&small, &TrainConfig::default()).unwrap_err();
    assert!(e.to_string().contains("object 0"), "{e}");
    let bad = TrainConfig { samples_per_weight: 0, ..TrainConfig::default() };
    assert!(train_scene(&small, &bad).is_err());
    let bad = TrainConfig { split_dims: vec![40], ..TrainConfig::default() };
    assert!(train_scene(&dataset(20_000, 3), &TrainConfig { hidden: vec![2], ..bad }).is_err());
}

/// A spent time budget keeps the fits made so far as leaves.
#[test]
fn the_time_budget_stops_splitting() {
    let data = dataset(1500, 8);
    let config = TrainConfig {
        hidden: vec![3],
        min_samples: Some(200),
        time_budget: Some(std::time::Duration::ZERO),
        solver: LevenbergMarquardt::new().with_fallback(None).with_max_iterations(5),
        ..TrainConfig::default()
    };
    let (scene, report) = train_scene(&data, &config).unwrap();
    assert_eq!(report.leaf_count(), 1);
    assert_eq!(report.leaves[0].stop, StopReason::TimeBudget);
    assert_eq!(scene.leaf_count(), 1);
}

/// Ignored columns never reach a leaf's input mask.
#[test]
fn ignored_columns_are_not_inputs() {
    let data = dataset(1500, 9);
    let config = TrainConfig {
        hidden: vec![3],
        min_samples: Some(300),
        max_depth: 1,
        ignore_columns: vec![3, 4, 5],
        solver: LevenbergMarquardt::new().with_fallback(None).with_max_iterations(5),
        ..TrainConfig::default()
    };
    let (scene, _) = train_scene(&data, &config).unwrap();
    for (_, rrf) in scene.objects() {
        for leaf in rrf.tree().payloads() {
            assert!(leaf.mask().kept().all(|k| !(3..6).contains(&k)));
            assert!(leaf.mask().kept().any(|k| k == 0));
        }
    }
    let bad = TrainConfig { ignore_columns: vec![15], ..config };
    assert!(train_scene(&data, &bad).is_err());
}

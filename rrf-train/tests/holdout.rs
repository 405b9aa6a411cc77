//! Validation held out by light, the noise floor of noisy targets and the
//! fit deadline.

use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rrf_core::glam::{DVec3, Vec3};
use rrf_core::{
    Layout,
    data::{Dataset, Sample},
};
use rrf_train::mlp::{Holdout, ITERATIONS_PAST_DEADLINE, MlpTrainer, Refit, TrainWarning, light_ids, noise_floor};
use rrf_train::{LevenbergMarquardt, Termination};

/// `lights` light positions with `per_light` samples each: a smooth target
/// of the surface and light positions, with `var` recorded when given (and
/// noise of that variance added to the target).
fn lit_dataset(lights: usize, per_light: usize, var: Option<f32>, seed: u64) -> Dataset {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    if var.is_some() {
        d = d.with_variance([Vec::new(), Vec::new(), Vec::new()]).unwrap();
    }
    for _ in 0..lights {
        let l = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(0.5..1.0), rng.random_range(-1.0..1.0));
        for _ in 0..per_light {
            let x_p = Vec3::new(rng.random_range(-1.0..1.0), -1.0, rng.random_range(-1.0..1.0));
            let d2 = (l - x_p).length_squared();
            let clean = Vec3::splat(0.2 + 0.5 / (1.0 + d2));
            let noise = var.map_or(0.0, |v| v.sqrt() * (rng.random::<f32>() - 0.5) * 12f32.sqrt());
            let rgb = clean + Vec3::splat(noise);
            let sample =
                Sample { object: 0, x_p, v: Vec3::Y, l, n: Vec3::Y, a: vec![0.7; 3], rgb, var: var.map(Vec3::splat) };
            d.push(&sample).unwrap();
        }
    }
    d
}

fn small_trainer() -> MlpTrainer {
    MlpTrainer::new().with_hidden(&[6]).with_solver(LevenbergMarquardt::new().with_max_iterations(20))
}

#[test]
fn validation_holds_whole_lights_out() {
    let data = lit_dataset(20, 50, None, 1);
    let (ids, count) = light_ids(&data);
    assert_eq!(count, 20);
    let fit = small_trainer().train(&data, &mut StdRng::seed_from_u64(2)).unwrap();
    let lights_of = |idx: &[usize]| {
        let mut l: Vec<u32> = idx.iter().map(|&i| ids[i]).collect();
        l.sort_unstable();
        l.dedup();
        l
    };
    let (train, val) = (lights_of(&fit.train_indices), lights_of(&fit.validation_indices));
    assert!(train.iter().all(|l| !val.contains(l)), "a light on both sides: {train:?} {val:?}");
    // 30 % of 20 lights of equal size: exactly 6 held out.
    assert_eq!((val.len(), fit.validation_lights, fit.validation_indices.len()), (6, 6, 300));
    assert!(fit.warnings.is_empty(), "{:?}", fit.warnings);

    // At random, almost every light is on both sides.
    let fit = small_trainer().with_holdout(Holdout::Samples).train(&data, &mut StdRng::seed_from_u64(2)).unwrap();
    let (train, val) = (lights_of(&fit.train_indices), lights_of(&fit.validation_indices));
    assert!(val.iter().filter(|l| train.contains(l)).count() >= 15);
    assert_eq!(fit.validation_indices.len(), 300);
}

/// `Holdout::Auto` (the default) holds lights out where each has many
/// samples and draws rows at random where lights are many with a few
/// samples each, exactly as `Holdout::Samples` does.
#[test]
fn auto_holds_lights_out_only_where_each_light_has_many_samples() {
    let few = lit_dataset(20, 50, None, 1);
    let auto = small_trainer().train(&few, &mut StdRng::seed_from_u64(2)).unwrap();
    let lights = small_trainer().with_holdout(Holdout::Lights).train(&few, &mut StdRng::seed_from_u64(2)).unwrap();
    assert_eq!(auto.validation_indices, lights.validation_indices);
    let many = lit_dataset(250, 4, None, 1);
    let auto = small_trainer().train(&many, &mut StdRng::seed_from_u64(2)).unwrap();
    let samples = small_trainer().with_holdout(Holdout::Samples).train(&many, &mut StdRng::seed_from_u64(2)).unwrap();
    assert_eq!(auto.validation_indices, samples.validation_indices);
    assert_eq!(auto.leaf, samples.leaf);
    assert_eq!(small_trainer().holdout(), Holdout::Auto);
}

#[test]
fn few_lights_fall_back_to_random_samples_with_a_warning_and_one_light_without() {
    let data = lit_dataset(3, 200, None, 3);
    let fit = small_trainer().train(&data, &mut StdRng::seed_from_u64(0)).unwrap();
    assert_eq!(fit.warnings, vec![TrainWarning::FewLights { lights: 3 }]);
    assert_eq!(fit.validation_indices.len(), 180);
    assert_eq!(fit.validation_lights, 3);
    let one = lit_dataset(1, 600, None, 3);
    let fit = small_trainer().train(&one, &mut StdRng::seed_from_u64(0)).unwrap();
    assert!(fit.warnings.is_empty(), "{:?}", fit.warnings);
}

#[test]
fn the_noise_floor_is_the_error_of_the_clean_function() {
    // Uniform noise of variance 0.01 per channel: the error of the clean
    // function against the noisy targets is what the floor predicts.
    let var = 0.01f32;
    let data = lit_dataset(10, 400, Some(var), 4);
    let all: Vec<usize> = (0..data.len()).collect();
    let floor = noise_floor(&data, &all).unwrap();
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for i in 0..data.len() {
        let s = data.sample(i).unwrap();
        let y = s.rgb.as_dvec3();
        let f = f64::from(0.2 + 0.5 / (1.0 + (s.l - s.x_p).length_squared()));
        num += (y - DVec3::splat(f)).length_squared();
        den += y.length_squared();
    }
    let measured = (num / den).sqrt();
    // 4000 × 3 independent noise values: the measured ratio is within 5 %
    // of its expectation far beyond 6σ (σ ≈ 1 % here).
    assert!((measured / floor - 1.0).abs() < 0.05, "measured {measured}, floor {floor}");
    assert_eq!(noise_floor(&lit_dataset(10, 400, None, 4), &all), None);

    let fit = small_trainer().train(&data, &mut StdRng::seed_from_u64(0)).unwrap();
    let (t, v) = (fit.train_noise.unwrap(), fit.validation_noise.unwrap());
    assert!((t / floor - 1.0).abs() < 0.1 && (v / floor - 1.0).abs() < 0.1, "{t} {v} {floor}");
}

#[test]
fn a_passed_deadline_leaves_a_few_iterations_and_says_so() {
    let data = lit_dataset(10, 100, None, 5);
    let trainer = MlpTrainer::new()
        .with_hidden(&[6])
        .with_ensemble(2)
        .with_solver(LevenbergMarquardt::new().with_max_iterations(200).with_gradient_tolerance(0.0))
        .with_deadline(Some(Instant::now()));
    let fit = trainer.train(&data, &mut StdRng::seed_from_u64(0)).unwrap();
    assert!(fit.warnings.contains(&TrainWarning::DeadlineReached));
    assert!(fit.member_reports.iter().all(|r| r.iterations <= ITERATIONS_PAST_DEADLINE), "{:?}", fit.member_reports);
    assert!(fit.member_reports.iter().all(|r| r.termination == Termination::MaxIterations));

    // A deadline in the future stops the solver by it.
    let trainer = trainer.with_deadline(Some(Instant::now() + Duration::from_millis(1)));
    let fit = trainer.train(&data, &mut StdRng::seed_from_u64(0)).unwrap();
    assert!(fit.warnings.contains(&TrainWarning::DeadlineReached));
    assert!(
        fit.member_reports
            .iter()
            .all(|r| r.iterations <= ITERATIONS_PAST_DEADLINE || r.termination == Termination::TimeBudget)
    );
}

/// Relative L2 error of a fitted leaf on `data` (the reference evaluation).
fn error_on(leaf: &rrf_core::model::Leaf, data: &Dataset) -> f64 {
    let mut acc = rrf_core::data::RelativeL2::default();
    let cols = data.input_columns();
    for i in 0..data.len() {
        let raw: Vec<f32> = cols.iter().map(|c| c[i]).collect();
        acc.add(leaf.eval_raw(rrf_core::EvalOptions::reference(), &raw).unwrap(), data.target_rgb(i).unwrap());
    }
    acc.value()
}

/// With whole lights held out, the kept network is fitted again on every
/// sample for the iterations early stopping chose, from the same initial
/// weights; the validation error stays the first fit's, and on lights
/// neither fit saw the refitted network is the better one.
#[test]
fn a_fit_validated_on_whole_lights_is_repeated_on_every_sample() {
    let data = lit_dataset(12, 60, None, 3);
    let trainer = MlpTrainer::new().with_hidden(&[8]).with_solver(LevenbergMarquardt::new().with_max_iterations(40));
    let refit = trainer.train(&data, &mut StdRng::seed_from_u64(4)).unwrap();
    let never = trainer.clone().with_refit(Refit::Never).train(&data, &mut StdRng::seed_from_u64(4)).unwrap();
    assert_eq!(refit.validation_indices, never.validation_indices);
    assert_eq!(refit.validation_error, never.validation_error);
    assert_eq!(refit.initial_parameters, never.initial_parameters);
    assert!(never.refit_reports.is_empty());
    let kept = match never.report.termination {
        Termination::ValidationStop { best_iteration } => best_iteration,
        _ => never.report.iterations,
    };
    assert_eq!(refit.refit_reports.len(), 1);
    assert_eq!(refit.refit_reports[0].iterations, kept.max(1));
    assert_ne!(refit.parameters, never.parameters);
    let unseen = lit_dataset(8, 60, None, 99);
    let (e_refit, e_never) = (error_on(&refit.leaf, &unseen), error_on(&never.leaf, &unseen));
    assert!(e_refit < e_never, "unseen lights: refit {e_refit:.4}, without {e_never:.4}");
}

/// Where validation rows are drawn at random (many lights, a few samples
/// each: the main job's design) nothing is refitted and the fit is the same
/// to the bit as without refits.
#[test]
fn random_validation_rows_are_not_refitted() {
    let many = lit_dataset(250, 4, None, 1);
    let auto = small_trainer().train(&many, &mut StdRng::seed_from_u64(2)).unwrap();
    let never = small_trainer().with_refit(Refit::Never).train(&many, &mut StdRng::seed_from_u64(2)).unwrap();
    assert!(auto.refit_reports.is_empty());
    assert_eq!(auto.parameters, never.parameters);
    let always = small_trainer().with_refit(Refit::Always).train(&many, &mut StdRng::seed_from_u64(2)).unwrap();
    assert_eq!(always.refit_reports.len(), 1);
    assert_eq!(always.validation_error, never.validation_error);
}

/// The held-out lights are drawn from those inside the box of all the
/// lights first: a corner light would measure extrapolation, which is not
/// what a model trained on a light region is asked for.
#[test]
fn held_out_lights_are_inside_the_others_box() {
    let data = lit_dataset(20, 50, None, 5);
    let (ids, count) = light_ids(&data);
    let cols: Vec<&[f32]> = (Layout::LIGHT..Layout::LIGHT + 3).map(|k| data.input(k).unwrap()).collect();
    let mut first = vec![usize::MAX; count];
    for (i, &g) in ids.iter().enumerate().rev() {
        first[g as usize] = i;
    }
    let (lo, hi) = (0..3)
        .map(|c| {
            first.iter().map(|&i| cols[c][i]).fold((f32::INFINITY, f32::NEG_INFINITY), |(l, h), x| (l.min(x), h.max(x)))
        })
        .fold((Vec::new(), Vec::new()), |(mut l, mut h), (a, b)| {
            l.push(a);
            h.push(b);
            (l, h)
        });
    let inner = |g: u32| (0..3).all(|c| lo[c] < cols[c][first[g as usize]] && cols[c][first[g as usize]] < hi[c]);
    let inner_count = (0..count as u32).filter(|&g| inner(g)).count();
    assert!(inner_count >= 6 && inner_count < count, "{inner_count} inner lights of {count}");
    for seed in 0..8 {
        let fit = small_trainer().train(&data, &mut StdRng::seed_from_u64(seed)).unwrap();
        assert_eq!(fit.validation_lights, 6);
        assert!(fit.validation_indices.iter().all(|&i| inner(ids[i])), "seed {seed}: a corner light held out");
    }
}

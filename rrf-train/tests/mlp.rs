//! MLP training: teacher networks are recovered, the runtime leaf agrees
//! with the f64 training network, early stopping, determinism, stiff cases.

use proptest::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use rrf_core::glam::Vec3;
use rrf_core::{
    Layout,
    data::{Dataset, Sample},
};
use rrf_train::mlp::{Initialisation, MlpProblem, MlpTrainer, Network, Samples, TrainWarning};
use rrf_train::{LevenbergMarquardt, NormalEquationsProblem, Schedule, Termination, TrainError};

/// `count` samples of a teacher network with inputs uniform in [−1, 1].
fn teacher_samples(net: &Network, teacher: &[f64], count: usize, rng: &mut StdRng) -> Samples {
    let mut x = Vec::new();
    let mut y = Vec::new();
    for _ in 0..count {
        let xi: Vec<f64> = (0..net.n_in()).map(|_| rng.random_range(-1.0..=1.0)).collect();
        y.extend(net.eval(teacher, &xi).unwrap());
        x.extend(xi);
    }
    Samples::new(x, y, net.n_in(), net.n_out()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, rng_seed: proptest::test_runner::RngSeed::Fixed(42), ..ProptestConfig::default() })]

    /// Random teacher networks (2–4 inputs, one hidden layer of 2–5 units,
    /// 1–3 outputs): from the teacher's weights perturbed by up to ±0.1,
    /// every schedule drives the cost to zero (the known optimum) and the
    /// student reproduces the teacher (for these 24 seeded cases; not for
    /// every teacher: see `nearly_unidentifiable_teacher_ends_gracefully`).
    #[test]
    fn students_recover_random_teachers(seed in any::<u64>(), n_in in 2usize..5, h in 2usize..6, n_out in 1usize..4, which in 0usize..3) {
        let mut rng = StdRng::seed_from_u64(seed);
        let net = Network::new(n_in, &[h], n_out).unwrap();
        let teacher: Vec<f64> = (0..net.parameter_count()).map(|_| rng.random_range(-1.0..=1.0)).collect();
        let train = teacher_samples(&net, &teacher, 20 * net.parameter_count(), &mut rng);
        let start: Vec<f64> = teacher.iter().map(|w| w + rng.random_range(-0.1..=0.1)).collect();
        let solver = [LevenbergMarquardt::new(), LevenbergMarquardt::trainlm(), LevenbergMarquardt::new().with_schedule(Schedule::Nielsen)][which].clone();
        let mut problem = MlpProblem::new(net.clone(), train, None).unwrap().with_block_samples(17).unwrap();
        let initial_cost = problem.cost(&start);
        let (p, report) = solver.minimize_streaming(&mut problem, &start).unwrap();
        prop_assert!(report.cost <= 1e-20 * initial_cost.max(1.0), "{:?}: cost {} from {initial_cost}", report.termination, report.cost);
        let probe = [0.3; 4];
        let (a, b) = (net.eval(&p, &probe[..n_in]).unwrap(), net.eval(&teacher, &probe[..n_in]).unwrap());
        for (u, v) in a.iter().zip(&b) {
            prop_assert!((u - v).abs() < 1e-8, "{u} vs {v}");
        }
    }
}

/// A teacher that the property above does not cover, found by running it
/// with many more cases: one hidden unit reaches the output with weight
/// 0.031, so its input weights are barely identified and the cost has a
/// long, nearly flat, curved valley instead of an isolated zero. Marquardt's
/// schedule creeps along it (steps with λ below 1e-6 overshoot and are
/// rejected) and wanders 0.55 from the teacher. What the solver owes the
/// user there: a monotone descent, nine orders of magnitude of cost, and an
/// honest `MaxIterations` report rather than a claim of convergence; the
/// default fallback chain then gets to the zero.
#[test]
fn nearly_unidentifiable_teacher_ends_gracefully() {
    let (seed, n_in, h, n_out) = (15_207_023_248_551_503_907_u64, 2, 4, 1);
    let mut rng = StdRng::seed_from_u64(seed);
    let net = Network::new(n_in, &[h], n_out).unwrap();
    let teacher: Vec<f64> = (0..net.parameter_count()).map(|_| rng.random_range(-1.0..=1.0)).collect();
    // Output-layer weights follow the hidden layer's 4 × (2 + 1) parameters.
    assert!((teacher[13] - 0.031).abs() < 1e-3, "{}", teacher[13]);
    let train = teacher_samples(&net, &teacher, 20 * net.parameter_count(), &mut rng);
    let start: Vec<f64> = teacher.iter().map(|w| w + rng.random_range(-0.1..=0.1)).collect();
    let mut problem = MlpProblem::new(net, train, None).unwrap().with_block_samples(17).unwrap();
    let initial = problem.cost(&start);
    let schedule = LevenbergMarquardt::new().with_fallback(None);
    let (_, report) = schedule.minimize_streaming(&mut problem, &start).unwrap();
    assert_eq!(report.termination, Termination::MaxIterations);
    assert!(report.cost < 1e-8 * initial, "cost {} from {initial}", report.cost);
    assert!(report.trace.windows(2).all(|w| w[1].cost <= w[0].cost), "the accepted costs must not rise");
    // The default chain tries Levenberg damping after the iteration limit
    // (the streaming form skips the trust region), which reaches the zero.
    let (_, chained) = LevenbergMarquardt::new().minimize_streaming(&mut problem, &start).unwrap();
    assert!(chained.fallback_used && chained.was_successful(), "{:?}", chained.termination);
    assert!(chained.cost < 1e-20 * initial, "{} from {initial}", chained.cost);
}

/// An RRF-shaped dataset: 15 raw inputs (n_p = 3), of which the light and
/// the material are constant, and a smooth RGB target.
fn rrf_dataset(count: usize, seed: u64) -> Dataset {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    for _ in 0..count {
        let mut r = || rng.random_range(-1.0f32..=1.0);
        let x_p = Vec3::new(r(), r(), r());
        let v = Vec3::new(r(), r(), 1.0).normalize();
        let n = Vec3::new(r(), 1.0, r()).normalize();
        let s = (2.0 * x_p.x).sin() * v.z + 0.5 * n.x * x_p.y;
        let rgb = Vec3::new(0.6 + 0.3 * s, 0.5 + 0.2 * (x_p.z * n.z), 0.4 + 0.1 * s * s);
        d.push(&Sample { object: 0, x_p, v, l: Vec3::new(0.0, 0.9, 0.0), n, a: vec![0.7, 0.7, 0.7], rgb, var: None })
            .unwrap();
    }
    d
}

#[test]
fn trained_leaf_matches_the_f64_network_and_drops_constant_columns() {
    let data = rrf_dataset(1000, 3);
    let trainer = MlpTrainer::new().with_hidden(&[8]).with_solver(LevenbergMarquardt::new().with_max_iterations(25));
    let fit = trainer.train(&data, &mut StdRng::seed_from_u64(11)).unwrap();
    // l (3 columns) and a (3 columns) are constant: 9 of 15 inputs remain.
    assert_eq!(fit.leaf.mask().kept().collect::<Vec<_>>(), vec![0, 1, 2, 3, 4, 5, 9, 10, 11]);
    assert_eq!(fit.network.parameter_count(), 10 * 8 + 9 * 3);
    assert_eq!((fit.train_indices.len(), fit.validation_indices.len()), (700, 300));
    assert!(fit.warnings.is_empty());
    assert!(
        fit.train_error < 0.1 && fit.validation_error.unwrap() < 0.1,
        "{} {:?}",
        fit.train_error,
        fit.validation_error
    );
    // The runtime leaf (f32) against the f64 training network, per sample:
    // within 2e-6 of the output range (f32 rounding of ~100 weights and of
    // the arithmetic; measured ~3e-7).
    let cols = data.input_columns();
    let input = fit.leaf.input_normalisation();
    let output = fit.leaf.output_normalisation();
    let kept: Vec<usize> = fit.leaf.mask().kept().collect();
    let mut worst = 0.0f64;
    for i in 0..data.len() {
        let raw: Vec<f32> = cols.iter().map(|c| c[i]).collect();
        let y32 = fit.leaf.eval_raw(rrf_core::EvalOptions::reference(), &raw).unwrap().to_array();
        let x: Vec<f64> = kept.iter().enumerate().map(|(c, &k)| f64::from(input.apply(c, raw[k]).unwrap())).collect();
        let y64 = fit.network.eval(&fit.parameters, &x).unwrap();
        for c in 0..3 {
            let (gain, offset) = (f64::from(output.gain()[c]), f64::from(output.xoffset()[c]));
            let range = 2.0 / gain;
            let expected = (y64[c] + 1.0) / gain + offset;
            worst = worst.max((f64::from(y32[c]) - expected).abs() / range);
        }
    }
    assert!(worst < 2e-6, "worst relative disagreement {worst:e}");
}

#[test]
fn training_is_deterministic_for_a_seed_whatever_the_thread_count() {
    let data = rrf_dataset(700, 5);
    let trainer = MlpTrainer::new()
        .with_hidden(&[6])
        .with_block_samples(32)
        .with_solver(LevenbergMarquardt::new().with_max_iterations(15));
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| trainer.train(&data, &mut StdRng::seed_from_u64(9)).unwrap())
    };
    let one = run(1);
    let four = run(4);
    assert_eq!(one.parameters, four.parameters);
    assert_eq!(
        one.report.trace.iter().map(|t| t.cost).collect::<Vec<_>>(),
        four.report.trace.iter().map(|t| t.cost).collect::<Vec<_>>()
    );
    let other_seed = trainer.train(&data, &mut StdRng::seed_from_u64(10)).unwrap();
    assert_ne!(one.parameters, other_seed.parameters);
}

#[test]
fn too_few_samples_are_refused_and_few_are_warned() {
    let trainer = MlpTrainer::new(); // 20-10 network
    let small = rrf_dataset(100, 1);
    // 9 inputs kept: (9+1)·20 + 21·10 + 11·3 = 443 weights.
    match trainer.train(&small, &mut StdRng::seed_from_u64(0)) {
        Err(TrainError::TooFewSamples { samples: 100, weights: 443 }) => {}
        other => panic!("{other:?}"),
    }
    let empty = Dataset::new(Layout::new(3).unwrap(), false);
    assert!(matches!(
        trainer.train(&empty, &mut StdRng::seed_from_u64(0)),
        Err(TrainError::TooFewSamples { samples: 0, .. })
    ));
    let few = rrf_dataset(200, 1);
    let fit = MlpTrainer::new()
        .with_hidden(&[4])
        .with_solver(LevenbergMarquardt::new().with_max_iterations(3))
        .train(&few, &mut StdRng::seed_from_u64(0))
        .unwrap();
    assert_eq!(fit.warnings, vec![TrainWarning::FewSamples { samples: 200, weights: 10 * 4 + 5 * 3 }]);
    for bad in [MlpTrainer::new().with_validation_fraction(1.0), MlpTrainer::new().with_restarts(0)] {
        assert!(matches!(bad.train(&few, &mut StdRng::seed_from_u64(0)), Err(TrainError::InvalidParameter { .. })));
    }
}

/// A noisy teacher and an oversized student: validation starts rising
/// while training keeps falling.
fn overfitting_problem() -> MlpProblem {
    let mut rng = StdRng::seed_from_u64(77);
    let teacher_net = Network::new(2, &[2], 1).unwrap();
    let teacher: Vec<f64> = (0..teacher_net.parameter_count()).map(|_| rng.random_range(-1.0..=1.0)).collect();
    let noisy = |count: usize, rng: &mut StdRng| {
        let s = teacher_samples(&teacher_net, &teacher, count, rng);
        let x: Vec<f64> = (0..count).flat_map(|i| s.input(i).to_vec()).collect();
        let y: Vec<f64> = (0..count).map(|i| s.target(i)[0] + 0.3 * rng.random_range(-1.0..=1.0)).collect();
        Samples::new(x, y, 2, 1).unwrap()
    };
    let train = noisy(80, &mut rng);
    let validation = noisy(80, &mut rng);
    MlpProblem::new(Network::new(2, &[12], 1).unwrap(), train, Some(validation)).unwrap()
}

#[test]
fn early_stopping_returns_the_best_validation_weights() {
    let mut problem = overfitting_problem();
    let start = Initialisation::Uniform.draw(problem.network(), &mut StdRng::seed_from_u64(1));
    let (p, report) =
        LevenbergMarquardt::new().with_max_iterations(500).minimize_streaming(&mut problem, &start).unwrap();
    let Termination::ValidationStop { best_iteration } = report.termination else {
        panic!("expected early stopping, got {:?}", report.termination);
    };
    let best = report.trace.iter().filter_map(|t| t.validation_cost).fold(f64::INFINITY, f64::min);
    assert_eq!(report.trace[best_iteration].validation_cost, Some(best));
    assert_eq!(report.validation_cost, Some(best));
    assert_eq!(problem.validation_cost(&p), Some(best));
    assert_eq!(problem.cost(&p), report.cost);
    // Training went on past the best-validation point and kept improving.
    assert!(report.trace.last().unwrap().cost < report.cost);
}

#[test]
fn every_schedule_decreases_the_training_cost_on_accepted_steps() {
    for solver in [
        LevenbergMarquardt::new(),
        LevenbergMarquardt::trainlm(),
        LevenbergMarquardt::new().with_schedule(Schedule::Nielsen),
    ] {
        let mut problem = overfitting_problem();
        let start = Initialisation::NguyenWidrow.draw(problem.network(), &mut StdRng::seed_from_u64(2));
        let (_, report) = solver
            .clone()
            .with_max_fail(1000)
            .with_max_iterations(80)
            .minimize_streaming(&mut problem, &start)
            .unwrap();
        assert!(report.trace.len() > 10);
        for w in report.trace.windows(2) {
            assert!(w[1].cost < w[0].cost, "{:?}: {} then {}", solver.schedule(), w[0].cost, w[1].cost);
        }
    }
}

#[test]
fn saturated_units_end_finite_and_honest() {
    let mut problem = overfitting_problem();
    // Weights ×50: most hidden units sit at tanh = ±1 (exactly, in f64, for
    // |z| > 19), so their Jacobian columns vanish.
    let start: Vec<f64> = Initialisation::Uniform
        .draw(problem.network(), &mut StdRng::seed_from_u64(3))
        .iter()
        .map(|w| 50.0 * w)
        .collect();
    for solver in [LevenbergMarquardt::new(), LevenbergMarquardt::trainlm()] {
        let (p, report) = solver.with_max_iterations(200).minimize_streaming(&mut problem, &start).unwrap();
        assert!(p.iter().all(|w| w.is_finite()));
        assert!(report.cost.is_finite() && report.cost <= report.initial_cost);
        assert_ne!(report.termination, Termination::NonFiniteStart);
        if let Termination::Converged(_) = report.termination {
            panic!("saturated start should not claim convergence here: {:?}", report.termination);
        }
    }
}

#[test]
fn weight_decay_shrinks_the_weights_and_restarts_keep_the_best() {
    let data = rrf_dataset(400, 8);
    let base = MlpTrainer::new().with_hidden(&[6]).with_solver(LevenbergMarquardt::new().with_max_iterations(15));
    let norm = |p: &[f64]| p.iter().map(|w| w * w).sum::<f64>();
    let plain = base.clone().train(&data, &mut StdRng::seed_from_u64(4)).unwrap();
    let decayed = base.clone().with_weight_decay(0.1).train(&data, &mut StdRng::seed_from_u64(4)).unwrap();
    assert!(norm(&decayed.parameters) < norm(&plain.parameters));
    let multi = base.with_restarts(3).train(&data, &mut StdRng::seed_from_u64(4)).unwrap();
    assert_eq!(multi.restart_costs.len(), 3);
    // The first restart is the single run (same draws); the kept one is no
    // worse on validation.
    assert_eq!(multi.restart_costs[0], plain.report.cost);
    assert!(multi.report.validation_cost.unwrap() <= plain.report.validation_cost.unwrap());
}

/// `rrf_dataset`'s function with Gaussian noise of 0.05 on every target
/// (about 10 % of their spread).
fn noisy_dataset(count: usize, seed: u64) -> Dataset {
    let clean = rrf_dataset(count, seed);
    let mut rng = StdRng::seed_from_u64(seed ^ 0x0153);
    let mut noisy = Dataset::new(clean.layout(), false);
    for i in 0..clean.len() {
        let mut s = clean.sample(i).unwrap();
        let mut e = || 0.05 * (rng.random::<f32>() + rng.random::<f32>() + rng.random::<f32>() - 1.5) * 2.0;
        s.rgb += Vec3::new(e(), e(), e());
        noisy.push(&s).unwrap();
    }
    noisy
}

#[test]
fn an_ensemble_leaf_is_the_mean_of_its_members_and_no_worse_than_them_on_average() {
    let data = noisy_dataset(1200, 21);
    let base = MlpTrainer::new().with_hidden(&[6, 4]).with_solver(LevenbergMarquardt::new().with_max_iterations(40));
    let single = base.clone().train(&data, &mut StdRng::seed_from_u64(5)).unwrap();
    let ens = base.clone().with_ensemble(3).train(&data, &mut StdRng::seed_from_u64(5)).unwrap();
    // Same split and, for the first member, the same draws as the single fit.
    assert_eq!(ens.validation_indices, single.validation_indices);
    assert_eq!(ens.member_reports.len(), 3);
    assert_eq!(ens.member_parameters[0], single.parameters);
    assert_eq!((ens.report.cost, ens.report.iterations), (single.report.cost, single.report.iterations));
    assert_eq!(ens.network.hidden(), &[18, 12]);
    assert_eq!(ens.leaf.mlp().hidden(), vec![18, 12]);
    // The runtime leaf evaluates the mean of the members (f32 rounding:
    // within 1e-5 of the output range), and by convexity of the squared
    // error its error against the noise-free function is at most the
    // members' root-mean-square error (a guarantee, not a statistic).
    let clean = rrf_dataset(1200, 21);
    let member_net = Network::new(ens.leaf.mask().len(), &[6, 4], 3).unwrap();
    let cols = data.input_columns();
    let (input, output) = (ens.leaf.input_normalisation(), ens.leaf.output_normalisation());
    let kept: Vec<usize> = ens.leaf.mask().kept().collect();
    let (mut ens_se, mut member_se, mut norm, mut worst) = (0.0, [0.0f64; 3], 0.0, 0.0f64);
    for i in 0..data.len() {
        let raw: Vec<f32> = cols.iter().map(|c| c[i]).collect();
        let y = ens.leaf.eval_raw(rrf_core::EvalOptions::reference(), &raw).unwrap().to_array();
        let truth = clean.target_rgb(i).unwrap().to_array();
        let x: Vec<f64> = kept.iter().enumerate().map(|(c, &k)| f64::from(input.apply(c, raw[k]).unwrap())).collect();
        let outs: Vec<Vec<f64>> = ens.member_parameters.iter().map(|p| member_net.eval(p, &x).unwrap()).collect();
        for c in 0..3 {
            let (gain, offset) = (f64::from(output.gain()[c]), f64::from(output.xoffset()[c]));
            let raw_out = |v: f64| (v + 1.0) / gain + offset;
            let mean = outs.iter().map(|o| raw_out(o[c])).sum::<f64>() / 3.0;
            worst = worst.max((f64::from(y[c]) - mean).abs() * gain / 2.0);
            ens_se += (f64::from(y[c]) - f64::from(truth[c])).powi(2);
            for (m, o) in outs.iter().enumerate() {
                member_se[m] += (raw_out(o[c]) - f64::from(truth[c])).powi(2);
            }
            norm += f64::from(truth[c]).powi(2);
        }
    }
    assert!(worst < 1e-5, "merged leaf vs mean of members: {worst:e}");
    let members_rms = (member_se.iter().sum::<f64>() / 3.0 / norm).sqrt();
    let ens_err = (ens_se / norm).sqrt();
    assert!(ens_err <= members_rms + 1e-6, "ensemble {ens_err} vs members {members_rms}");
    // Members from different draws differ, so the mean is a new function.
    assert_ne!(ens.member_parameters[1], ens.member_parameters[0]);
    assert!(matches!(
        base.clone().with_ensemble(0).train(&data, &mut StdRng::seed_from_u64(5)),
        Err(TrainError::InvalidParameter { parameter: "ensemble", .. })
    ));
    // Too wide, absurdly many (a product that would overflow), or many
    // members of a network without hidden layers: refused, not a panic.
    for (hidden, members) in [(vec![100], 2), (vec![20], 1usize << 62), (vec![], 1usize << 40)] {
        assert!(matches!(
            MlpTrainer::new().with_hidden(&hidden).with_ensemble(members).train(&data, &mut StdRng::seed_from_u64(5)),
            Err(TrainError::InvalidParameter { parameter: "ensemble", .. })
        ));
    }
}

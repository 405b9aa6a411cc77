//! Properties of the Levenberg-Marquardt solver: convergence on random
//! well-posed problems, stiff and degenerate cases, schedules, early
//! stopping, configuration errors.

use std::cell::RefCell;

use proptest::prelude::*;
use rrf_train::nalgebra::{DMatrix, DVector};
use rrf_train::nist::NistProblem;
use rrf_train::{
    Convergence, Damping, LeastSquaresProblem, LevenbergMarquardt, NormalEquations, NormalEquationsProblem, Schedule,
    Termination, TrainError, TrustRegion, numerical_jacobian,
};

type Residuals = Box<dyn Fn(&[f64], &mut [f64])>;
type Jacobian = Box<dyn Fn(&[f64], &mut DMatrix<f64>)>;

/// A problem from closures.
struct Fns {
    n: usize,
    m: usize,
    e: Residuals,
    j: Jacobian,
}

impl LeastSquaresProblem for Fns {
    fn parameter_count(&self) -> usize {
        self.n
    }
    fn residual_count(&self) -> usize {
        self.m
    }
    fn residuals(&mut self, p: &[f64], e: &mut [f64]) {
        (self.e)(p, e);
    }
    fn jacobian(&mut self, p: &[f64], j: &mut DMatrix<f64>) {
        (self.j)(p, j);
    }
}

fn linear(a: DMatrix<f64>, b: DVector<f64>) -> Fns {
    let (m, n) = a.shape();
    let a2 = a.clone();
    Fns {
        n,
        m,
        e: Box::new(move |p, e| {
            let r = &a * DVector::from_column_slice(p) - &b;
            e.copy_from_slice(r.as_slice());
        }),
        j: Box::new(move |_, j| j.copy_from(&a2)),
    }
}

/// Rosenbrock's valley as residuals, scaled: parameters by `sp`, residuals by `sr`.
fn rosenbrock(sp: f64, sr: f64) -> Fns {
    Fns {
        n: 2,
        m: 2,
        e: Box::new(move |p, e| {
            let (x, y) = (p[0] / sp, p[1] / sp);
            e[0] = sr * 10.0 * (y - x * x);
            e[1] = sr * (1.0 - x);
        }),
        j: Box::new(move |p, j| {
            let x = p[0] / sp;
            j[(0, 0)] = sr * -20.0 * x / sp;
            j[(0, 1)] = sr * 10.0 / sp;
            j[(1, 0)] = -sr / sp;
            j[(1, 1)] = 0.0;
        }),
    }
}

fn finite(p: &[f64]) -> bool {
    p.iter().all(|x| x.is_finite())
}

/// Deterministic values in [-1, 1] from a seed.
fn values(seed: u64, n: usize) -> Vec<f64> {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    (0..n)
        .map(|_| {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, rng_seed: proptest::test_runner::RngSeed::Fixed(7), ..ProptestConfig::default() })]

    /// Random linear least squares with full column rank (A = Q·diag·R-ish
    /// through a diagonal boost): every schedule reaches the minimiser that
    /// nalgebra's SVD gives, to 1e-8 relative.
    #[test]
    fn linear_least_squares_reach_the_known_optimum(seed in any::<u64>(), n in 1usize..7, extra in 0usize..20, which in 0usize..3) {
        let m = n + extra;
        let mut a = DMatrix::from_column_slice(m, n, &values(seed, m * n));
        for i in 0..n {
            a[(i, i)] += 3.0;
        }
        let b = DVector::from_column_slice(&values(seed ^ 0xABCD, m));
        let expected = a.clone().svd(true, true).solve(&b, 1e-14).unwrap();
        let schedule = [Schedule::default(), Schedule::Nielsen, Schedule::TRAINLM][which];
        let solver = LevenbergMarquardt::new().with_schedule(schedule);
        let x0 = values(seed ^ 0x1234, n).iter().map(|v| 10.0 * v).collect::<Vec<_>>();
        let (p, report) = solver.minimize(&mut linear(a, b), &x0).unwrap();
        prop_assert!(report.was_successful(), "{:?}", report.termination);
        for (got, want) in p.iter().zip(expected.iter()) {
            prop_assert!((got - want).abs() <= 1e-8 * want.abs().max(1.0), "{got} vs {want}");
        }
    }
}

#[test]
fn extreme_scaling_of_parameters_and_residuals() {
    for (sp, sr) in [(1e8, 1.0), (1e-8, 1.0), (1.0, 1e8), (1.0, 1e-8), (1e8, 1e-8), (1e-8, 1e8)] {
        let mut problem = rosenbrock(sp, sr);
        let (p, report) = LevenbergMarquardt::new().minimize(&mut problem, &[-1.2 * sp, sp]).unwrap();
        assert!(finite(&p));
        assert!(report.was_successful(), "scales {sp:e} {sr:e}: {:?}", report.termination);
        assert!((p[0] / sp - 1.0).abs() < 1e-8 && (p[1] / sp - 1.0).abs() < 1e-8, "scales {sp:e} {sr:e}: {p:?}");
    }
}

#[test]
fn rank_deficient_jacobian_from_a_duplicated_parameter() {
    // y = (p0 + p1)·t: only the sum is determined.
    let t: Vec<f64> = (0..8).map(|i| i as f64).collect();
    let t2 = t.clone();
    let mut problem = Fns {
        n: 2,
        m: 8,
        e: Box::new(move |p, e| {
            for (ei, ti) in e.iter_mut().zip(&t) {
                *ei = (p[0] + p[1]) * ti - 3.0 * ti - 0.1 * (ti * 1.7).sin();
            }
        }),
        j: Box::new(move |_, j| {
            for (i, ti) in t2.iter().enumerate() {
                j[(i, 0)] = *ti;
                j[(i, 1)] = *ti;
            }
        }),
    };
    for damping in [Damping::default(), Damping::Marquardt { floor: 1e-12 }, Damping::Levenberg] {
        let (p, report) = LevenbergMarquardt::new().with_damping(damping).minimize(&mut problem, &[5.0, -7.0]).unwrap();
        assert!(finite(&p));
        assert!(report.was_successful(), "{damping:?}: {:?}", report.termination);
        let lsq = {
            let (num, den) = (0..8).fold((0.0, 0.0), |(n, d), i| {
                let t = i as f64;
                (n + t * (3.0 * t + 0.1 * (t * 1.7).sin()), d + t * t)
            });
            num / den
        };
        assert!((p[0] + p[1] - lsq).abs() < 1e-10, "{p:?}");
    }
}

#[test]
fn zero_residual_problem_reaches_the_goal() {
    let mut problem = rosenbrock(1.0, 1.0);
    let (p, report) = LevenbergMarquardt::new().minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert!(report.cost < 1e-25, "{}", report.cost);
    assert!(matches!(report.termination, Termination::Converged(_)), "{:?}", report.termination);
    assert!((p[0] - 1.0).abs() < 1e-12);
    // Starting at the solution: cost exactly 0 stops at once.
    let (q, report) = LevenbergMarquardt::new().minimize(&mut problem, &[1.0, 1.0]).unwrap();
    assert_eq!(report.termination, Termination::Converged(Convergence::Goal));
    assert_eq!((q, report.iterations), (vec![1.0, 1.0], 0));
}

#[test]
fn nan_residuals_for_some_trials_are_rejected_steps() {
    // e = sqrt(p)·t − y: NaN for p < 0, and the first Gauss-Newton step from
    // p = 0.01 toward a large negative target overshoots below zero.
    let mut problem = Fns {
        n: 1,
        m: 3,
        e: Box::new(|p, e| {
            for (i, ei) in e.iter_mut().enumerate() {
                let t = (i + 1) as f64;
                *ei = p[0].sqrt() * t - 0.05 * t;
            }
        }),
        j: Box::new(|p, j| {
            for i in 0..3 {
                j[(i, 0)] = (i + 1) as f64 * 0.5 / p[0].sqrt();
            }
        }),
    };
    for solver in [
        LevenbergMarquardt::new(),
        LevenbergMarquardt::trainlm(),
        LevenbergMarquardt::new().with_geodesic_acceleration(None),
    ] {
        let (p, report) = solver.minimize(&mut problem, &[4.0]).unwrap();
        assert!(finite(&p), "{p:?}");
        assert!(report.was_successful(), "{:?}", report.termination);
        assert!((p[0] - 0.0025).abs() < 1e-10, "{p:?}");
    }
    // NaN at the start is reported, not an error.
    let (p, report) = LevenbergMarquardt::new().minimize(&mut problem, &[-1.0]).unwrap();
    assert_eq!(report.termination, Termination::NonFiniteStart);
    assert_eq!(p, vec![-1.0]);
}

#[test]
fn a_plateau_is_not_reported_as_convergence() {
    // BoxBOD from start 1 with plain Marquardt scaling and no geodesic
    // acceleration runs onto the plateau b2 → ∞ and stalls; the default
    // solver gets out.
    let mut problem = NistProblem::read(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist/BoxBOD.dat")).unwrap();
    let plain =
        LevenbergMarquardt::new().with_damping(Damping::Marquardt { floor: 1e-12 }).with_geodesic_acceleration(None);
    for lambda in [1e-3, 1.0, 1e3, 1e6] {
        let o = problem.fit(&plain.clone().with_lambda(lambda), 1).unwrap();
        assert!(finite(&o.params));
        if o.lre_params < 4.0 {
            assert!(!o.report.was_successful(), "λ0 = {lambda}: {:?} at {:?}", o.report.termination, o.params);
        }
    }
    let o = problem.fit(&LevenbergMarquardt::new(), 1).unwrap();
    assert!(o.report.was_successful() && o.lre_params >= 9.0, "{:?} {}", o.report.termination, o.lre_params);
}

#[test]
fn every_schedule_decreases_the_cost_on_accepted_steps() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/nist/");
    let schedules = [Schedule::default(), Schedule::Nielsen, Schedule::TRAINLM];
    let dampings = [Damping::default(), Damping::Marquardt { floor: 1e-12 }, Damping::Levenberg];
    for name in ["MGH09", "Thurber", "Eckerle4", "BoxBOD"] {
        let mut problem = NistProblem::read(format!("{dir}{name}.dat")).unwrap();
        for schedule in schedules {
            for damping in dampings {
                for start in 1..=2 {
                    let solver = LevenbergMarquardt::new()
                        .with_schedule(schedule)
                        .with_damping(damping)
                        .with_max_iterations(300)
                        .with_fallback(None);
                    let o = problem.fit(&solver, start).unwrap();
                    let t = &o.report.trace;
                    assert_eq!(t.len(), o.report.iterations + 1);
                    for w in t.windows(2) {
                        assert!(
                            w[1].cost < w[0].cost,
                            "{name} {schedule:?} {damping:?}: {} then {}",
                            w[0].cost,
                            w[1].cost
                        );
                        assert!(w[1].seconds >= w[0].seconds && w[1].lambda > 0.0);
                    }
                    assert!(finite(&o.params));
                    // Polishing moves only within rounding noise of the cost.
                    assert!(o.report.cost <= t.last().unwrap().cost * (1.0 + 1e-9));
                }
            }
        }
    }
}

/// Rosenbrock with a validation cost `x²`: the path from x = −1.2 to the
/// minimum at x = 1 passes x = 0, where validation is best.
struct WithValidation {
    inner: Fns,
    seen: RefCell<Vec<(Vec<f64>, f64)>>,
}

impl LeastSquaresProblem for WithValidation {
    fn parameter_count(&self) -> usize {
        2
    }
    fn residual_count(&self) -> usize {
        2
    }
    fn residuals(&mut self, p: &[f64], e: &mut [f64]) {
        self.inner.residuals(p, e);
    }
    fn jacobian(&mut self, p: &[f64], j: &mut DMatrix<f64>) {
        self.inner.jacobian(p, j);
    }
    fn validation_cost(&mut self, p: &[f64]) -> Option<f64> {
        let v = p[0] * p[0];
        self.seen.borrow_mut().push((p.to_vec(), v));
        Some(v)
    }
}

#[test]
fn early_stopping_returns_the_best_validation_parameters() {
    let mut problem = WithValidation { inner: rosenbrock(1.0, 1.0), seen: RefCell::new(Vec::new()) };
    let solver = LevenbergMarquardt::new().with_max_fail(2).with_schedule(Schedule::Nielsen).with_lambda(10.0);
    let (p, report) = solver.minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    let seen = problem.seen.borrow();
    let (best_p, best_v) = seen.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert!(matches!(report.termination, Termination::ValidationStop { .. }), "{:?}", report.termination);
    assert!(report.was_successful());
    assert_eq!(&p, best_p);
    assert_eq!(report.validation_cost, Some(*best_v));
    let Termination::ValidationStop { best_iteration } = report.termination else { unreachable!() };
    assert_eq!(report.trace[best_iteration].validation_cost, Some(*best_v));
    assert_eq!(report.iterations, best_iteration + 2);
    // The training cost reported is the one at the returned parameters.
    assert_eq!(report.cost, report.trace[best_iteration].cost);
}

#[test]
fn limits_end_the_fit_honestly() {
    let mut problem = rosenbrock(1.0, 1.0);
    let (p, r) = LevenbergMarquardt::new().with_max_iterations(2).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert_eq!((r.termination, r.iterations), (Termination::MaxIterations, 2));
    assert!(!r.was_successful() && finite(&p));
    let (_, r) = LevenbergMarquardt::new().with_max_evaluations(3).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert_eq!(r.termination, Termination::MaxEvaluations);
    let (_, r) = LevenbergMarquardt::new()
        .with_time_budget(std::time::Duration::ZERO)
        .minimize(&mut problem, &[-1.2, 1.0])
        .unwrap();
    assert_eq!(r.termination, Termination::TimeBudget);
    let (_, r) = LevenbergMarquardt::new().with_goal(1.0).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert_eq!(r.termination, Termination::Converged(Convergence::Goal));
    assert!(r.cost <= 1.0);
    // A Jacobian of the wrong sign: no step can decrease the cost.
    let mut wrong = rosenbrock(1.0, 1.0);
    wrong.j = Box::new(|p, j| {
        j[(0, 0)] = 20.0 * p[0];
        j[(0, 1)] = -10.0;
        j[(1, 0)] = 1.0;
        j[(1, 1)] = 0.0;
    });
    let (p, r) = LevenbergMarquardt::new().with_lambda_max(1e6).minimize(&mut wrong, &[-1.2, 1.0]).unwrap();
    assert!(
        matches!(r.termination, Termination::LambdaOverflow { .. } | Termination::Stalled { .. }),
        "{:?}",
        r.termination
    );
    assert!(!r.was_successful());
    assert_eq!(p, vec![-1.2, 1.0]);
}

#[test]
fn invalid_configuration_and_input_are_errors() {
    let mut problem = rosenbrock(1.0, 1.0);
    let bad = [
        LevenbergMarquardt::new().with_lambda(0.0),
        LevenbergMarquardt::new().with_lambda(f64::NAN),
        LevenbergMarquardt::new().with_lambda(10.0).with_lambda_max(1.0),
        LevenbergMarquardt::new().with_schedule(Schedule::Marquardt { nu: 1.0 }),
        LevenbergMarquardt::new().with_schedule(Schedule::Trainlm { decrease: 1.5, increase: 10.0 }),
        LevenbergMarquardt::new().with_damping(Damping::Marquardt { floor: 0.0 }),
        LevenbergMarquardt::new().with_max_fail(0),
        LevenbergMarquardt::new().with_gradient_tolerance(-1.0),
        LevenbergMarquardt::new().with_max_evaluations(0),
        LevenbergMarquardt::new().with_trust_region(Some(TrustRegion { factor: 0.0, ..TrustRegion::default() })),
        LevenbergMarquardt::new().with_trust_region(Some(TrustRegion { ftol: f64::NAN, ..TrustRegion::default() })),
        LevenbergMarquardt::new().with_fallback(Some(LevenbergMarquardt::minpack().with_lambda(-1.0))),
    ];
    for s in bad {
        assert!(matches!(s.minimize(&mut problem, &[0.0, 0.0]), Err(TrainError::InvalidParameter { .. })), "{s:?}");
    }
    let s = LevenbergMarquardt::new();
    assert!(matches!(
        s.minimize(&mut problem, &[0.0]),
        Err(TrainError::DimensionMismatch { expected: 2, found: 1, .. })
    ));
    assert!(matches!(s.minimize(&mut problem, &[0.0, f64::INFINITY]), Err(TrainError::NonFinite { index: 1, .. })));
}

#[test]
fn numerical_jacobian_checks_an_analytic_one() {
    let mut problem = rosenbrock(3.0, 2.0);
    let p = [0.7, -0.4];
    let num = numerical_jacobian(&mut problem, &p).unwrap();
    let mut ana = DMatrix::zeros(2, 2);
    problem.jacobian(&p, &mut ana);
    assert!((num - ana).abs().max() < 1e-8);
}

#[test]
fn the_fallback_restarts_a_stuck_fit_within_the_same_budget() {
    use rrf_train::mgh::MghProblem;
    // Box 3-D from 10·x₀: the default method ends on a plateau (an
    // underflowed exponential), Levenberg damping gets to the zero minimum.
    let mut p = MghProblem::catalogue().into_iter().find(|p| p.number == 12).unwrap();
    let x0 = p.start(10.0);
    let solver = LevenbergMarquardt::new().with_max_evaluations(4000);
    let (_, alone) = solver.clone().with_fallback(None).minimize(&mut p, &x0).unwrap();
    assert!(!alone.was_successful() && !p.solved(alone.cost), "{:?} {}", alone.termination, alone.cost);
    let (x, r) = solver.minimize(&mut p, &x0).unwrap();
    assert!(r.fallback_used && r.was_successful() && p.solved(r.cost), "{:?} {}", r.termination, r.cost);
    assert!(r.evaluations <= 4000 && r.evaluations > r.trace.len());
    assert!((x[0] - 1.0).abs() < 1e-6 && (x[1] - 10.0).abs() < 1e-5 && (x[2] - 1.0).abs() < 1e-6, "{x:?}");
    // A fit that succeeds first time never runs the fallback.
    let (_, r) = solver.minimize(&mut rosenbrock(1.0, 1.0), &[-1.2, 1.0]).unwrap();
    assert!(!r.fallback_used);
}

/// A dense problem seen through the streaming form.
struct AsStreaming<P>(P);

impl<P: LeastSquaresProblem> NormalEquationsProblem for AsStreaming<P> {
    fn parameter_count(&self) -> usize {
        self.0.parameter_count()
    }
    fn cost(&mut self, p: &[f64]) -> f64 {
        let mut e = vec![0.0; self.0.residual_count()];
        self.0.residuals(p, &mut e);
        e.iter().map(|v| v * v).sum()
    }
    fn normal_equations(&mut self, p: &[f64], ne: &mut NormalEquations) {
        let (m, n) = (self.0.residual_count(), self.0.parameter_count());
        let mut e = vec![0.0; m];
        let mut j = DMatrix::zeros(m, n);
        self.0.residuals(p, &mut e);
        self.0.jacobian(p, &mut j);
        ne.clear();
        ne.add_block(&j.transpose(), &e);
    }
}

#[test]
fn minpack_s_trust_region_does_not_see_the_units_of_the_parameters() {
    let mut iterations = Vec::new();
    for sp in [1e-8, 1.0, 1e8] {
        let mut problem = rosenbrock(sp, 1.0);
        let (p, r) = LevenbergMarquardt::minpack().minimize(&mut problem, &[-1.2 * sp, sp]).unwrap();
        assert!(r.was_successful(), "{sp:e}: {:?}", r.termination);
        assert!((p[0] / sp - 1.0).abs() < 1e-8 && (p[1] / sp - 1.0).abs() < 1e-8, "{sp:e}: {p:?}");
        iterations.push(r.iterations);
    }
    // Moré's scaling by the column norms makes the iterates the same up to rounding.
    assert!(iterations.iter().all(|&i| i.abs_diff(iterations[1]) <= 1), "{iterations:?}");
}

#[test]
fn the_trust_region_needs_a_jacobian_and_the_streaming_form_skips_it() {
    use rrf_train::mgh::MghProblem;
    // Box 3-D from 10·x₀ again: on the streaming form the chain is the
    // schedule, then Levenberg, exactly as without the trust-region stage.
    let p = MghProblem::catalogue().into_iter().find(|p| p.number == 12).unwrap();
    let x0 = p.start(10.0);
    let mut streaming = AsStreaming(p);
    let chain = LevenbergMarquardt::new().with_max_evaluations(4000);
    let two = chain.clone().with_fallback(Some(LevenbergMarquardt::levenberg_fallback()));
    let (x1, r1) = chain.minimize_streaming(&mut streaming, &x0).unwrap();
    let (x2, r2) = two.minimize_streaming(&mut streaming, &x0).unwrap();
    assert_eq!(x1, x2);
    assert_eq!((r1.termination, r1.evaluations, r1.fallback_used), (r2.termination, r2.evaluations, true));
    // A trust-region solver given a streaming problem runs the schedule.
    let (_, r) =
        LevenbergMarquardt::minpack().minimize_streaming(&mut AsStreaming(rosenbrock(1.0, 1.0)), &[-1.2, 1.0]).unwrap();
    assert!(r.was_successful() && r.lambda > 0.0, "{:?}", r.termination);
}

#[test]
fn a_start_whose_cost_overflows_goes_to_the_trust_region() {
    // e = (x − 1)·1e200: finite residuals whose sum of squares overflows at
    // the start; MINPACK's norms are scaled, so it can start from there.
    let mut problem = Fns {
        n: 1,
        m: 2,
        e: Box::new(|p, e| {
            e[0] = (p[0] - 1.0) * 1e200;
            e[1] = (p[0] - 1.0) * 1e200;
        }),
        j: Box::new(|_, j| {
            j[(0, 0)] = 1e200;
            j[(1, 0)] = 1e200;
        }),
    };
    let (_, alone) = LevenbergMarquardt::new().with_fallback(None).minimize(&mut problem, &[3.0]).unwrap();
    assert_eq!(alone.termination, Termination::NonFiniteStart);
    let (p, r) = LevenbergMarquardt::new().minimize(&mut problem, &[3.0]).unwrap();
    assert!(r.fallback_used && r.was_successful(), "{:?}", r.termination);
    assert!((p[0] - 1.0).abs() < 1e-12, "{p:?}");
}

/// The unscaled SVD trust region alone reports as the other methods do:
/// it converges on Rosenbrock, returns the best validation point, keeps its
/// limits, and refuses a start whose sum of squares overflows.
#[test]
fn the_svd_trust_region_reports_as_the_other_methods() {
    let svd = || LevenbergMarquardt::minpack().with_trust_region(Some(TrustRegion::svd()));
    let (p, r) = svd().minimize(&mut rosenbrock(1.0, 1.0), &[-1.2, 1.0]).unwrap();
    assert!(r.was_successful(), "{:?}", r.termination);
    assert!((p[0] - 1.0).abs() < 1e-10 && (p[1] - 1.0).abs() < 1e-10, "{p:?}");
    assert_eq!(r.trace.len(), r.iterations + 1);
    assert!(r.trace.windows(2).all(|w| w[1].cost < w[0].cost), "only decreases are accepted");

    let mut problem = WithValidation { inner: rosenbrock(1.0, 1.0), seen: RefCell::new(Vec::new()) };
    let (p, r) = svd().with_max_fail(2).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    let seen = problem.seen.borrow();
    let (best_p, best_v) = seen.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
    assert!(matches!(r.termination, Termination::ValidationStop { .. }), "{:?}", r.termination);
    assert_eq!((&p, r.validation_cost), (best_p, Some(*best_v)));

    let mut problem = rosenbrock(1.0, 1.0);
    let (_, r) = svd().with_max_iterations(2).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert_eq!((r.termination, r.iterations), (Termination::MaxIterations, 2));
    let (_, r) = svd().with_max_evaluations(3).minimize(&mut problem, &[-1.2, 1.0]).unwrap();
    assert_eq!((r.termination, r.evaluations), (Termination::MaxEvaluations, 3));

    let mut overflow =
        Fns { n: 1, m: 2, e: Box::new(|p, e| e.fill((p[0] - 1.0) * 1e200)), j: Box::new(|_, j| j.fill(1e200)) };
    let (p, r) = svd().minimize(&mut overflow, &[3.0]).unwrap();
    assert_eq!((r.termination, p), (Termination::NonFiniteStart, vec![3.0]));
}

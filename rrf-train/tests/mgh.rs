//! All 114 Moré–Garbow–Hillstrom runs (problems 1–35 from x₀, 10·x₀,
//! 100·x₀ with the usual n variants), as the `mgh` example runs them.

use rrf_train::mgh::MghProblem;
use rrf_train::{LevenbergMarquardt, TrustRegion};

#[test]
fn at_least_105_of_114_runs_are_solved_and_none_ends_in_nan() {
    let solver = LevenbergMarquardt::new().with_max_evaluations(5000).with_max_iterations(5000);
    let mut solved = 0;
    let mut runs = 0;
    for mut p in MghProblem::catalogue() {
        for factor in [1.0, 10.0, 100.0] {
            let x0 = p.start(factor);
            let (x, report) = solver.minimize(&mut p, &x0).unwrap();
            assert!(x.iter().all(|v| v.is_finite()), "{} x{factor}: {x:?}", p.name);
            assert!(!report.cost.is_nan(), "{} x{factor}", p.name);
            assert!(report.evaluations <= 5000 + 1, "{} x{factor}: {}", p.name, report.evaluations);
            // A claimed convergence is a real one: at a known minimum.
            if report.was_successful() {
                assert!(
                    p.minima.iter().any(|&f| (report.cost - f).abs() <= 1e-4 * f.max(1.0)),
                    "{} x{factor}: {:?} at F = {}",
                    p.name,
                    report.termination,
                    report.cost
                );
            }
            solved += usize::from(p.solved(report.cost));
            runs += 1;
        }
    }
    assert_eq!(runs, 114);
    assert!(solved >= 105, "solved {solved} of 114");
}

/// Meyer from 100·x₀ (NIST's MGH10 from its start 1): parameters five
/// decades apart. The schedule runs out of evaluations on it; the trust
/// region of the fallback chain (MINPACK's method) solves it.
#[test]
fn meyer_from_a_hundred_times_the_start_is_solved_by_the_trust_region() {
    let mut p = MghProblem::catalogue().into_iter().find(|p| p.number == 10).unwrap();
    let x0 = p.start(100.0);
    let solver = LevenbergMarquardt::new().with_max_evaluations(5000).with_max_iterations(5000);
    let (_, alone) = solver.clone().with_fallback(None).minimize(&mut p, &x0).unwrap();
    assert!(!p.solved(alone.cost), "the schedule alone: F = {}", alone.cost);
    let (x, r) = solver.minimize(&mut p, &x0).unwrap();
    assert!(r.fallback_used && r.was_successful() && p.solved(r.cost), "{:?} F = {}", r.termination, r.cost);
    assert!(r.evaluations <= 5001, "{}", r.evaluations);
    assert!((x[1] - 6181.346346).abs() < 1e-3, "{x:?}");
    let (_, minpack) = LevenbergMarquardt::minpack().minimize(&mut p, &x0).unwrap();
    assert!(p.solved(minpack.cost) && minpack.evaluations < 400, "{:?} {}", minpack.termination, minpack.evaluations);
}

/// Beale and Box 3-D from 100·x₀: the schedule, MINPACK and Levenberg's
/// damping all end away from the minimum (Beale in the valley to 0.452 at
/// infinity, Box at 0.0756 with a column underflowed); the unscaled region
/// with the SVD step, last in the chain, reaches 0 from the same start.
#[test]
fn beale_and_box_from_a_hundred_times_the_start_are_solved_by_the_unscaled_region() {
    for number in [5, 12] {
        let mut p = MghProblem::catalogue().into_iter().find(|p| p.number == number).unwrap();
        let x0 = p.start(100.0);
        let minpack = LevenbergMarquardt::minpack().with_max_evaluations(5000).with_max_iterations(5000);
        let (_, r) = minpack.minimize(&mut p, &x0).unwrap();
        assert!(!p.solved(r.cost), "{}: MINPACK alone F = {}", p.name, r.cost);
        let (_, r) = minpack.clone().with_trust_region(Some(TrustRegion::svd())).minimize(&mut p, &x0).unwrap();
        assert!(
            r.was_successful() && p.solved(r.cost) && r.evaluations < 100,
            "{}: {:?} F = {}",
            p.name,
            r.termination,
            r.cost
        );
        let solver = LevenbergMarquardt::new().with_max_evaluations(5000).with_max_iterations(5000);
        let (x, r) = solver.minimize(&mut p, &x0).unwrap();
        assert!(r.fallback_used && p.solved(r.cost), "{}: {:?} F = {}", p.name, r.termination, r.cost);
        assert!(r.evaluations <= 5001 && x.iter().all(|v| v.is_finite()), "{}", p.name);
    }
}

//! All 114 Moré–Garbow–Hillstrom runs (problems 1–35 from x₀, 10·x₀,
//! 100·x₀ with the usual n variants), as the `mgh` example runs them.

use rrf_train::LevenbergMarquardt;
use rrf_train::mgh::MghProblem;

#[test]
fn at_least_100_of_114_runs_are_solved_and_none_ends_in_nan() {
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
    assert!(solved >= 100, "solved {solved} of 114");
}

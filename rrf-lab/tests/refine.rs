//! Samples where the error is, at the tiny size: the second pass spends its
//! samples on the pilot's worst leaves, chosen without the held-out set.

mod common;

use rrf_lab::{DemoConfig, Quiet, Refine, run};

fn tiny_refined() -> DemoConfig {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let mut c = DemoConfig::tiny(scene);
    c.refine = Some(Refine { fraction: 0.25, pilot_iterations: 5, power: 2.0 });
    // The references do not enter training; a few paths keep the test short.
    c.reference_spp = 16;
    c.curve_max_spp = 4;
    c
}

#[test]
fn the_second_pass_goes_where_the_pilot_errs_and_never_reads_the_held_out_set() {
    let config = tiny_refined();
    let dir = std::env::temp_dir().join(format!("rrf-refine-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let report = run(&config, &dir.join("a"), &Quiet).unwrap();
    let r = report.refine.as_ref().expect("a refined run reports its second pass");

    // The first pass is 3/4 of the configurations; the second adds a third
    // of its samples (a quarter of a one-pass run's), every quota filled.
    let budget: usize = r.targets.iter().map(|t| t.quota).sum();
    let expected = r.first_samples as f64 / 3.0;
    assert!((budget as f64 - expected).abs() <= r.targets.len() as f64, "{budget} against {expected}");
    assert_eq!(r.pass.filled, r.targets.iter().map(|t| t.quota).collect::<Vec<_>>());
    assert_eq!(report.samples, r.first_samples + r.pass.samples());
    assert_eq!(r.pilot_leaves, r.targets.len());
    // Quotas follow samples × error²: the leaf of the largest such product
    // gets the largest quota.
    let weight = |t: &rrf_lab::RefineTarget| t.error * t.error * t.samples as f64;
    let heaviest = r.targets.iter().max_by(|a, b| weight(a).total_cmp(&weight(b))).unwrap();
    assert_eq!(heaviest.quota, r.targets.iter().map(|t| t.quota).max().unwrap());
    assert!(r.targets.iter().all(|t| t.error.is_finite() && t.error >= 0.0));
    let md = std::fs::read_to_string(dir.join("a/report.md")).unwrap();
    assert!(md.contains("second pass"), "report.md says what the second pass did");

    common::assert_independent_of_held_out_lights(&config, &dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_second_pass_that_cannot_be_carried_out_is_refused_by_name() {
    let dir = std::env::temp_dir().join(format!("rrf-refine-bad-{}", std::process::id()));
    for (refine, parameter) in [
        (Refine { fraction: 1.0, pilot_iterations: 5, power: 2.0 }, "refine.fraction"),
        (Refine { fraction: f64::NAN, pilot_iterations: 5, power: 2.0 }, "refine.fraction"),
        (Refine { fraction: 0.25, pilot_iterations: 0, power: 2.0 }, "refine.pilot_iterations"),
        (Refine { fraction: 0.25, pilot_iterations: 5, power: -1.0 }, "refine.power"),
    ] {
        let mut c = tiny_refined();
        c.refine = Some(refine);
        let err = run(&c, &dir, &Quiet).unwrap_err();
        assert!(matches!(err, rrf_lab::LabError::InvalidParameter { parameter: p, .. } if p == parameter), "{err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

//! A minimum of samples per object, at the tiny size: every object below
//! it gets more samples at its own visible points, the counts add up, and
//! the held-out set is never read.

mod common;

use std::collections::HashMap;

use rrf_lab::{DemoConfig, ObjectMinimum, Quiet, run};

fn tiny_with_minimum(samples: usize) -> DemoConfig {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let mut c = DemoConfig::tiny(scene);
    c.object_minimum = Some(ObjectMinimum { samples, max_configurations: 20_000 });
    // The references do not enter training; a few paths keep the test short.
    c.reference_spp = 16;
    c.curve_max_spp = 4;
    c
}

/// Samples per object in a run's `samples.csv`.
fn counts(csv: &std::path::Path) -> HashMap<u32, usize> {
    let text = std::fs::read_to_string(csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header.iter().position(|h| *h == "object").expect("an object column");
    let mut counts = HashMap::new();
    for line in lines {
        let object: u32 = line.split(',').nth(col).unwrap().parse().unwrap();
        *counts.entry(object).or_insert(0) += 1;
    }
    counts
}

#[test]
fn small_objects_are_topped_up_without_reading_the_held_out_set() {
    let dir = std::env::temp_dir().join(format!("rrf-object-minimum-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let plain = {
        let mut c = tiny_with_minimum(0);
        c.object_minimum = None;
        run(&c, &dir.join("plain"), &Quiet).unwrap()
    };
    let before = counts(&dir.join("plain/samples.csv"));
    // A minimum above the smallest object's count and below the largest's.
    let (fewest, most) = (*before.values().min().unwrap(), *before.values().max().unwrap());
    assert!(fewest < most, "the tiny run's objects differ in samples: {before:?}");
    let minimum = (fewest + most) / 2;
    let config = tiny_with_minimum(minimum);
    let report = run(&config, &dir.join("a"), &Quiet).unwrap();
    let t = report.top_up.as_ref().expect("a run with a minimum reports its top-up");
    let after = counts(&dir.join("a/samples.csv"));

    // The first pass is the plain run's; the top-up adds what it reports,
    // only to objects below the minimum, and brings each to the minimum
    // (the Cornell box's objects are all easily seen).
    assert_eq!(report.samples, plain.samples + t.pass.samples());
    for (object, &n) in &before {
        let object_quota = t.quotas[*object as usize];
        assert_eq!(object_quota, minimum.saturating_sub(n), "object {object}");
        assert_eq!(after[object], n.max(minimum), "object {object}: {n} before, minimum {minimum}");
    }
    assert!(t.quotas.iter().any(|&q| q > 0));
    let md = std::fs::read_to_string(dir.join("a/report.md")).unwrap();
    assert!(md.contains("small objects topped up"), "report.md says what the top-up did");

    common::assert_independent_of_held_out_lights(&config, &dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The model file: exact round trips, atomic saves, and damaged files that
//! give errors, never panics.

mod common;

use common::random_scene;
use proptest::prelude::*;
use rrf_core::{
    CoreError, EvalOptions, SceneRrf, Tanh,
    data::Dataset,
    format::FormatProblem,
    model::{LeafStats, MaterialParam},
};

fn tmp_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("rrf-core-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn problem(e: CoreError) -> FormatProblem {
    match e {
        CoreError::Format { problem, .. } => problem,
        other => panic!("expected a format error, got {other}"),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn round_trip_is_exact(
        seed in any::<u64>(),
        n_p in 0usize..4,
        objects in 1u32..4,
        named in any::<bool>(),
        stats in any::<bool>(),
    ) {
        let scene = random_scene(seed, n_p, objects);
        let scene = if named { common::with_random_metadata(scene, seed) } else { scene };
        let scene = if stats { common::with_random_stats(scene, seed) } else { scene };
        let bytes = scene.to_bytes().unwrap();
        let back = SceneRrf::from_bytes(&bytes, "mem").unwrap();
        // PartialEq on f32 would accept -0.0 == 0.0; compare encodings too.
        prop_assert_eq!(&back, &scene);
        prop_assert_eq!(back.to_bytes().unwrap(), bytes);
        // PartialEq on f64 would accept -0.0 == 0.0 too; compare the bits.
        for (id, _) in scene.objects() {
            let bits = |m: &SceneRrf| m.leaf_stats(id).map(|s| s.iter().map(stats_bits).collect::<Vec<_>>());
            prop_assert_eq!(bits(&back), bits(&scene));
        }
    }

    #[test]
    fn random_byte_flips_are_errors(seed in any::<u64>(), flips in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..6)) {
        let bytes = random_scene(seed, 2, 2).to_bytes().unwrap();
        let mut bad = bytes.clone();
        for (i, x) in flips {
            let at = i.index(bad.len());
            bad[at] ^= x;
        }
        prop_assume!(bad != bytes);
        prop_assert!(SceneRrf::from_bytes(&bad, "mem").is_err());
    }
}

/// A leaf's statistics with its floats as bits.
fn stats_bits(s: &LeafStats) -> (u64, u64, u64, Option<u64>, Option<u64>, String, bool) {
    (
        s.samples,
        s.validation_samples,
        s.train_error.to_bits(),
        s.validation_error.map(f64::to_bits),
        s.noise_floor.map(f64::to_bits),
        s.stop.clone(),
        s.budget_cut,
    )
}

/// Statistics for a leaf of `samples` samples.
fn stats(samples: u64, validation: Option<(u64, f64, Option<f64>)>, stop: &str) -> LeafStats {
    LeafStats {
        samples,
        validation_samples: validation.map_or(0, |v| v.0),
        train_error: 0.0125,
        validation_error: validation.map(|v| v.1),
        noise_floor: validation.and_then(|v| v.2),
        stop: stop.to_owned(),
        budget_cut: stop == "TimeBudget",
    }
}

#[test]
fn leaf_stats_round_trip_with_their_exact_values() {
    let scene = random_scene(11, 2, 3);
    let leaves: Vec<usize> = scene.objects().map(|(_, r)| r.tree().leaf_count()).collect();
    let ids: Vec<u32> = scene.objects().map(|(id, _)| id).collect();
    let kinds = [
        stats(1000, Some((250, 0.03, Some(0.01))), "Converged"),
        stats(7, Some((1, -0.0, None)), "MaxDepth"),
        stats(0, None, "MinSamples"),
        stats(u64::MAX, Some((u64::MAX, f64::MAX, Some(f64::MIN_POSITIVE / 2.0))), "TimeBudget"),
    ];
    let first: Vec<LeafStats> = (0..leaves[0]).map(|k| kinds[k % kinds.len()].clone()).collect();
    let last: Vec<LeafStats> = (0..leaves[2]).map(|k| kinds[(k + 1) % kinds.len()].clone()).collect();
    // Object ids[1] has no statistics.
    let with =
        scene.clone().with_leaf_stats(ids[2], last.clone()).unwrap().with_leaf_stats(ids[0], first.clone()).unwrap();
    let back = SceneRrf::from_bytes(&with.to_bytes().unwrap(), "mem").unwrap();
    assert_eq!(back, with);
    assert_ne!(back, scene);
    for (id, want) in [(ids[0], Some(&first)), (ids[1], None), (ids[2], Some(&last))] {
        let got = back.leaf_stats(id);
        assert_eq!(
            got.map(|s| s.iter().map(stats_bits).collect::<Vec<_>>()),
            want.map(|s| s.iter().map(stats_bits).collect())
        );
    }
    assert_eq!(back.leaf_stats(1000), None);
    // The same model without statistics is the same bytes as before.
    assert_eq!(SceneRrf::from_bytes(&scene.to_bytes().unwrap(), "mem").unwrap().leaf_stats(ids[0]), None);
    // Replacing an object's statistics.
    let again = back.with_leaf_stats(ids[0], last.iter().cycle().take(leaves[0]).cloned().collect()).unwrap();
    assert_eq!(again.leaf_stats(ids[0]).unwrap()[0], last[0]);
    assert_eq!(again.leaf_stats(ids[2]).unwrap(), &last[..]);
}

#[test]
fn leaf_stats_are_validated() {
    let scene = random_scene(12, 1, 2);
    let (id, rrf) = scene.objects().nth(1).unwrap();
    let n = rrf.tree().leaf_count();
    let good = vec![stats(10, Some((2, 0.5, Some(0.25))), "Converged"); n];
    let e = scene.clone().with_leaf_stats(77, good.clone()).unwrap_err();
    assert!(matches!(e, CoreError::UnknownObject { object: 77 }), "{e}");
    let e = scene.clone().with_leaf_stats(id, vec![good[0].clone(); n + 1]).unwrap_err();
    assert_eq!(e.to_string(), format!("leaf statistics of object {id} (one per leaf): expected {n}, found {}", n + 1));
    let bad = |k: usize, f: fn(&mut LeafStats)| {
        let mut v = good.clone();
        f(&mut v[k]);
        scene.clone().with_leaf_stats(id, v).unwrap_err()
    };
    let last = n - 1;
    for (f, field) in [
        ((|s| s.train_error = f64::NAN) as fn(&mut LeafStats), "train_error"),
        (|s| s.train_error = f64::INFINITY, "train_error"),
        (|s| s.train_error = -0.5, "train_error"),
        (|s| s.validation_error = Some(f64::NAN), "validation_error"),
        (|s| s.noise_floor = Some(f64::NEG_INFINITY), "noise_floor"),
        (|s| s.validation_samples = 11, "validation_samples"),
        (|s| s.validation_samples = 0, "validation_error"),
        (|s| s.stop = String::new(), "stop"),
        (|s| s.stop = "Max depth".into(), "stop"),
        (|s| s.stop = "y".repeat(33), "stop"),
    ] {
        let e = bad(last, f);
        assert!(
            matches!(&e, CoreError::InvalidLeafStats { object, leaf, field: fd, .. } if *object == id && *leaf == last && *fd == field),
            "{e}"
        );
        assert!(e.to_string().starts_with(&format!("leaf statistics of object {id}, leaf {last}: {field}: ")), "{e}");
    }
    assert!(bad(0, |s| s.train_error = f64::NAN).to_string().contains("NaN"));
    // The statistics survive the other builders.
    let with = scene.with_leaf_stats(id, good.clone()).unwrap();
    let with = with.with_options(EvalOptions { tanh: Tanh::Exact, ..EvalOptions::default() });
    let with = common::with_random_metadata(with, 3);
    assert_eq!(with.leaf_stats(id), Some(&good[..]));
    assert_eq!(SceneRrf::from_bytes(&with.to_bytes().unwrap(), "mem").unwrap().leaf_stats(id), Some(&good[..]));
}

#[test]
fn every_truncation_of_a_file_with_stats_is_an_error() {
    let scene = common::with_random_stats(random_scene(42, 3, 2), 1);
    assert!(scene.objects().any(|(id, _)| scene.leaf_stats(id).is_some()));
    let bytes = scene.to_bytes().unwrap();
    assert_eq!(SceneRrf::from_bytes(&bytes, "mem").unwrap(), scene);
    for len in 0..bytes.len() {
        let p = problem(SceneRrf::from_bytes(&bytes[..len], "mem").unwrap_err());
        assert!(
            matches!(
                p,
                FormatProblem::Length { .. } | FormatProblem::WrongMagic { .. } | FormatProblem::TooShort { .. }
            ),
            "len {len}: {p}"
        );
    }
}

#[test]
fn every_truncation_is_an_error() {
    let bytes = random_scene(42, 3, 2).to_bytes().unwrap();
    for len in 0..bytes.len() {
        let e = SceneRrf::from_bytes(&bytes[..len], "mem").unwrap_err();
        let p = problem(e);
        assert!(
            matches!(
                p,
                FormatProblem::Length { .. } | FormatProblem::WrongMagic { .. } | FormatProblem::TooShort { .. }
            ),
            "len {len}: {p}"
        );
    }
}

#[test]
fn corrupted_header_fields_are_named() {
    let good = random_scene(1, 3, 1).to_bytes().unwrap();
    let mut b = good.clone();
    b[0] = b'X';
    assert!(matches!(problem(SceneRrf::from_bytes(&b, "m").unwrap_err()), FormatProblem::WrongMagic { .. }));
    let mut b = good.clone();
    b[8..12].copy_from_slice(&3u32.to_le_bytes());
    assert_eq!(
        problem(SceneRrf::from_bytes(&b, "m").unwrap_err()),
        FormatProblem::UnsupportedVersion { found: 3, supported: 2 }
    );
    let mut b = good.clone();
    b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(problem(SceneRrf::from_bytes(&b, "m").unwrap_err()), FormatProblem::Length { .. }));
    // The checksum covers everything before it, the header included.
    for at in [12, 30, good.len() - 5, good.len() - 1] {
        let mut b = good.clone();
        b[at] ^= 1;
        assert!(matches!(problem(SceneRrf::from_bytes(&b, "m").unwrap_err()), FormatProblem::Checksum { .. }), "{at}");
    }
    // A binary sample file is not a model file, and text is not either.
    let samples = common::random_dataset(1, 3, 5, None).to_bytes().unwrap();
    assert!(matches!(problem(SceneRrf::from_bytes(&samples, "m").unwrap_err()), FormatProblem::WrongMagic { .. }));
    assert!(matches!(
        problem(SceneRrf::from_bytes(b"px,py,pz\n1,2,3\n", "m").unwrap_err()),
        FormatProblem::WrongMagic { .. }
    ));
}

#[test]
fn sample_files_round_trip_with_variance_and_metadata() {
    for (seed, objects) in [(1, None), (2, Some(3)), (3, Some(1))] {
        let d = common::random_dataset(seed, 2, 40, objects);
        let d = common::with_random_variance(d, seed);
        let d = d.with_object_names([(0, "floor"), (3, "wall")]).unwrap();
        let d = d.with_material_params(vec![MaterialParam::new("k", "gloss"), MaterialParam::new("a1", "")]).unwrap();
        let bytes = d.to_bytes().unwrap();
        let back = Dataset::from_bytes(&bytes, "mem").unwrap();
        assert_eq!(back, d);
        assert_eq!(back.to_bytes().unwrap(), bytes);
        for len in 0..bytes.len() {
            assert!(Dataset::from_bytes(&bytes[..len], "mem").is_err(), "len {len}");
        }
    }
    let empty = Dataset::new(rrf_core::Layout::new(0).unwrap(), false);
    assert_eq!(Dataset::from_bytes(&empty.to_bytes().unwrap(), "mem").unwrap(), empty);
}

#[test]
fn save_and_load_files() {
    let dir = tmp_dir("save");
    let path = dir.join("model.rrf");
    let scene = random_scene(5, 3, 3);
    scene.save(&path).unwrap();
    assert_eq!(SceneRrf::load(&path).unwrap(), scene);
    // No temporary files are left behind.
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert_eq!(names, vec!["model.rrf".to_owned()]);
    // Overwriting replaces the content.
    let other = random_scene(6, 3, 1);
    other.save(&path).unwrap();
    assert_eq!(SceneRrf::load(&path).unwrap(), other);
    // Errors name the file.
    let missing = dir.join("missing.rrf");
    let e = SceneRrf::load(&missing).unwrap_err();
    assert!(matches!(e, CoreError::Io { .. }) && e.to_string().contains("missing.rrf"), "{e}");
    let e = scene.save(dir.join("no-such-dir").join("m.rrf")).unwrap_err();
    assert!(e.to_string().contains("no-such-dir"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_failed_save_keeps_the_old_file() {
    let dir = tmp_dir("failed-save");
    let good = dir.join("good.rrf");
    let scene = random_scene(8, 1, 1);
    scene.save(&good).unwrap();
    // Renaming a file over a non-empty directory fails after the temporary
    // file is written: the directory and the temporary's removal are checked.
    let blocked = dir.join("blocked");
    std::fs::create_dir(&blocked).unwrap();
    std::fs::write(blocked.join("keep"), b"x").unwrap();
    assert!(scene.save(&blocked).is_err());
    assert!(blocked.join("keep").exists());
    let leftovers = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().contains(".tmp-"))
        .count();
    assert_eq!(leftovers, 0);
    assert_eq!(SceneRrf::load(&good).unwrap(), scene);
    std::fs::remove_dir_all(&dir).unwrap();
}

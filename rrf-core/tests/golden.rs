//! The golden files of `tests/data/golden/`, written by
//! `cargo run -p rrf-core --example write_golden -- rrf-core/tests/data/golden`
//! from the values of `tests/common/golden.rs` (the format-1 files by the
//! format-1 writer, before format 2 replaced it).
//!
//! These tests only read the golden files, never write them. A golden file
//! that no longer matches means the format changed: that takes a new format
//! version (docs/model-format.md), not a regenerated file.
//!
//! The helpers `split` and `join` transcribe the container layout of
//! docs/model-format.md independently of the library, so that sections can
//! be added, removed and edited with a valid checksum.

mod common;

use std::path::PathBuf;

use common::golden;
use proptest::prelude::*;
use rrf_core::glam::Vec3;
use rrf_core::{
    Arithmetic, CoreError, EvalOptions, Rrf, SceneRrf, Tanh,
    data::Dataset,
    format::FormatProblem,
    model::{LeafStats, MaterialParam, OutputEncoding},
};

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden").join(name)
}

fn read(name: &str) -> Vec<u8> {
    std::fs::read(path(name)).unwrap()
}

fn problem(e: CoreError) -> FormatProblem {
    match e {
        CoreError::Format { problem, .. } => problem,
        other => panic!("expected a format error, got {other}"),
    }
}

/// CRC-32 as zlib, bit by bit (not the library's table).
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= u32::from(b);
        for _ in 0..8 {
            c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
        }
    }
    !c
}

type Sections = Vec<([u8; 4], Vec<u8>)>;

/// The sections of a valid format-2 file.
fn split(file: &[u8]) -> Sections {
    assert_eq!(u32::from_le_bytes(file[8..12].try_into().unwrap()), 2);
    let len = u64::from_le_bytes(file[16..24].try_into().unwrap()) as usize;
    assert_eq!(file.len(), 24 + len + 4);
    let mut out = Vec::new();
    let mut at = 24;
    while at < 24 + len {
        let tag: [u8; 4] = file[at..at + 4].try_into().unwrap();
        let n = u64::from_le_bytes(file[at + 4..at + 12].try_into().unwrap()) as usize;
        out.push((tag, file[at + 12..at + 12 + n].to_vec()));
        at += 12 + n;
    }
    out
}

/// A format-2 file from its magic and sections.
fn join(magic: &[u8; 8], sections: &Sections) -> Vec<u8> {
    let mut b = magic.to_vec();
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&0u32.to_le_bytes());
    let len: usize = sections.iter().map(|(_, s)| 12 + s.len()).sum();
    b.extend_from_slice(&(len as u64).to_le_bytes());
    for (tag, body) in sections {
        b.extend_from_slice(tag);
        b.extend_from_slice(&(body.len() as u64).to_le_bytes());
        b.extend_from_slice(body);
    }
    let crc = crc32(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

/// `file` with `new` written at `at` and the checksum recomputed.
fn patch(file: &[u8], at: usize, new: &[u8]) -> Vec<u8> {
    let mut b = file[..file.len() - 4].to_vec();
    b[at..at + new.len()].copy_from_slice(new);
    let crc = crc32(&b);
    b.extend_from_slice(&crc.to_le_bytes());
    b
}

fn model(bytes: &[u8]) -> Result<SceneRrf, CoreError> {
    SceneRrf::from_bytes(bytes, "golden")
}

/// Every golden sample evaluated by `scene` in every setting, as bits.
fn eval_bits(scene: &SceneRrf) -> Vec<u32> {
    let data = golden::samples();
    let mut out = Vec::new();
    for tanh in [Tanh::Exact, Tanh::Fast] {
        for arithmetic in [Arithmetic::Separate, Arithmetic::Fused] {
            for i in 0..data.len() {
                let s = data.sample(i).unwrap();
                let rrf = scene.get(s.object).unwrap().clone().with_options(EvalOptions {
                    tanh,
                    arithmetic,
                    ..EvalOptions::default()
                });
                out.extend(rrf.eval(s.x_p, s.v, s.l, s.n, &s.a).to_array().map(f32::to_bits));
            }
        }
    }
    out
}

#[test]
fn model_v2_is_the_golden_model_byte_for_byte() {
    assert_eq!(golden::scene().to_bytes().unwrap(), read("model-v2.rrf"));
    assert_eq!(golden::tiny_scene().to_bytes().unwrap(), read("tiny-v2.rrf"));
    // The test-side transcription of the layout agrees.
    let file = read("model-v2.rrf");
    let sections = split(&file);
    let tags: Vec<&[u8]> = sections.iter().map(|(t, _)| &t[..]).collect();
    assert_eq!(tags, [&b"LAYT"[..], b"onam", b"OBJT", b"OBJT"]);
    assert_eq!(join(b"RRFMODEL", &sections), file);
}

#[test]
fn model_v2_reads_back_to_the_same_values() {
    let scene = SceneRrf::load(path("model-v2.rrf")).unwrap();
    assert_eq!(scene, golden::scene());
    assert_eq!(scene.object_name(golden::WALL), Some("mur du fond — back wall"));
    assert_eq!(scene.material_params()[0], MaterialParam::new("albedo_r", "diffuse albedo, red (linear, 0..1)"));
    assert_eq!(scene.get(golden::FLOOR).unwrap().tree().leaf_count(), 2);
    assert_eq!(eval_bits(&scene), eval_bits(&golden::scene()));
}

#[test]
fn the_worked_example_evaluates_as_documented() {
    let tiny = SceneRrf::load(path("tiny-v2.rrf")).unwrap();
    assert_eq!(tiny, golden::tiny_scene());
    let rrf = tiny.get(7).unwrap().clone().with_options(EvalOptions { tanh: Tanh::Exact, ..EvalOptions::default() });
    let rgb = rrf.eval(Vec3::new(0.5, 0.0, 0.0), Vec3::Z, Vec3::Y, Vec3::Y, &[0.3]);
    // docs/model-format.md, "Worked example": h = tanh(2·0.5 + 0.5).
    let h = 1.5f64.tanh();
    let expected = [(0.25 + 0.5 * h + 1.0) / 2.0, (0.5 - 0.25 * h + 1.0) / 4.0, h + 1.0];
    for c in 0..3 {
        assert!((f64::from(rgb[c]) - expected[c]).abs() < 1e-6, "{c}: {} vs {}", rgb[c], expected[c]);
    }
    // Outside the training range px is clamped: px = 7 reads as px = 1.
    let far = rrf.eval(Vec3::new(7.0, 0.0, 0.0), Vec3::Z, Vec3::Y, Vec3::Y, &[0.3]);
    assert_eq!(far, rrf.eval(Vec3::X, Vec3::Z, Vec3::Y, Vec3::Y, &[0.3]));
}

#[test]
fn samples_v2_and_csv_are_the_golden_samples() {
    let samples = golden::samples();
    assert_eq!(samples.to_bytes().unwrap(), read("samples-v2.bin"));
    assert_eq!(Dataset::load_bin(path("samples-v2.bin")).unwrap(), samples);
    let sections = split(&read("samples-v2.bin"));
    let tags: Vec<&[u8]> = sections.iter().map(|(t, _)| &t[..]).collect();
    assert_eq!(tags, [&b"LAYT"[..], b"onam", b"DATA", b"OBJS", b"vari"]);
    let mut csv = Vec::new();
    samples.write_csv_to(&mut csv).unwrap();
    assert_eq!(csv, read("samples.csv"));
    // The CSV has no metadata.
    let back = Dataset::read_csv(path("samples.csv")).unwrap();
    assert_eq!(back.object_names().len(), 0);
    let back = back.with_object_names(golden::object_names()).unwrap();
    assert_eq!(back.with_material_params(golden::material_params()).unwrap(), samples);
}

/// `expected-eval.csv` is what an independent reader compares with. It
/// depends on the platform's `tanhf`, so it is compared within 1e-6 here.
#[test]
fn expected_evaluation_is_within_1e_6() {
    let text = String::from_utf8(read("expected-eval.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("object,r,g,b"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect();
    let computed = golden::expected_eval();
    assert_eq!(rows.len(), computed.len());
    for (i, (row, (object, rgb))) in rows.iter().zip(&computed).enumerate() {
        assert_eq!(row[0], f64::from(*object));
        for c in 0..3 {
            let (want, got) = (row[1 + c], f64::from(rgb[c]));
            assert!((want - got).abs() <= 1e-6 * (1.0 + want.abs()), "sample {i} channel {c}: {got} vs {want}");
        }
    }
    // Some samples are outside their leaf's ranges, and the tie on the
    // split goes above: samples 0 and 1 (px = 0.25) use the second leaf,
    // sample 2 (the f32 below) the first.
    let floor = golden::scene();
    let tree = floor.get(golden::FLOOR).unwrap().tree();
    let leaf_of = |i: usize| {
        let s = golden::sample(i);
        let mut raw = vec![s.x_p.x, s.x_p.y, s.x_p.z, s.v.x, s.v.y, s.v.z, s.l.x, s.l.y, s.l.z, s.n.x, s.n.y, s.n.z];
        raw.extend(s.a);
        tree.find_index(&raw).unwrap()
    };
    assert_eq!([leaf_of(0), leaf_of(1), leaf_of(2), leaf_of(3)], [1, 1, 0, 0]);
}

#[test]
fn format_1_files_load() {
    let v1 = SceneRrf::load(path("model-v1.rrf")).unwrap();
    assert_eq!(v1, golden::scene_plain());
    assert_eq!(
        v1.material_params(),
        &[MaterialParam::default_for(0), MaterialParam::default_for(1), MaterialParam::default_for(2)]
    );
    // The same model as format 2, without the metadata format 1 lacks.
    assert_eq!(eval_bits(&v1), eval_bits(&golden::scene()));
    let v1 = v1.with_object_names(golden::object_names()).unwrap();
    assert_eq!(v1.with_material_params(golden::material_params()).unwrap(), golden::scene());
    assert_eq!(Dataset::load_bin(path("samples-v1.bin")).unwrap(), golden::samples_plain());
}

#[test]
fn damaged_format_1_files_are_named_errors() {
    let good = read("model-v1.rrf");
    let mut b = good.clone();
    b[12..16].copy_from_slice(&4u32.to_le_bytes());
    assert_eq!(problem(model(&b).unwrap_err()), FormatProblem::LayoutMismatch { header: 4, payload: 3 });
    let mut b = good.clone();
    b[16..24].copy_from_slice(&u64::MAX.to_le_bytes());
    assert!(matches!(problem(model(&b).unwrap_err()), FormatProblem::Length { .. }));
    let mut b = good.clone();
    b[30] = 1;
    assert_eq!(problem(model(&b).unwrap_err()), FormatProblem::Reserved);
    let mut b = good.clone();
    let last = b.len() - 1;
    b[last] ^= 1;
    assert!(matches!(problem(model(&b).unwrap_err()), FormatProblem::Checksum { .. }));
    for len in 0..good.len() {
        assert!(model(&good[..len]).is_err(), "len {len}");
    }
    // A payload that passes the checksum but claims a huge vector fails
    // without reserving memory for it: the payload starts with the layout
    // (u32 n_p), then the object vector's u64 length.
    let mut payload = good[32..].to_vec();
    payload[4..12].copy_from_slice(&(u64::MAX / 2).to_le_bytes());
    let mut b = good[..32].to_vec();
    b[24..28].copy_from_slice(&crc32(&payload).to_le_bytes());
    b.extend_from_slice(&payload);
    assert!(matches!(problem(model(&b).unwrap_err()), FormatProblem::Payload { .. }));
    let samples = read("samples-v1.bin");
    for len in 0..samples.len() {
        assert!(Dataset::from_bytes(&samples[..len], "golden").is_err(), "len {len}");
    }
}

#[test]
fn every_truncation_is_an_error_not_a_panic() {
    for name in ["model-v2.rrf", "tiny-v2.rrf"] {
        let file = read(name);
        for len in 0..file.len() {
            assert!(model(&file[..len]).is_err(), "{name}: len {len}");
        }
    }
    let file = read("samples-v2.bin");
    for len in 0..file.len() {
        assert!(Dataset::from_bytes(&file[..len], "golden").is_err(), "len {len}");
    }
}

#[test]
fn a_flipped_byte_anywhere_is_an_error() {
    let file = read("model-v2.rrf");
    let samples = read("samples-v2.bin");
    for at in 0..file.len() {
        for mask in [0x01u8, 0x80, 0xFF] {
            let mut b = file.clone();
            b[at] ^= mask;
            assert!(model(&b).is_err(), "byte {at} ^ {mask:#x}");
        }
    }
    for at in 0..samples.len() {
        let mut b = samples.clone();
        b[at] ^= 0x10;
        assert!(Dataset::from_bytes(&b, "golden").is_err(), "byte {at}");
    }
}

#[test]
fn unknown_optional_sections_are_skipped() {
    let file = read("model-v2.rrf");
    let sections = split(&file);
    for at in 0..=sections.len() {
        let mut s = sections.clone();
        s.insert(at, (*b"xtra", b"a later version's optional data".to_vec()));
        s.insert(at, (*b"z9Q0", Vec::new()));
        assert_eq!(model(&join(b"RRFMODEL", &s)).unwrap(), golden::scene(), "at {at}");
    }
    // Sections may come in any order, as long as objects increase.
    let mut s = sections.clone();
    s.rotate_left(1);
    assert_eq!(model(&join(b"RRFMODEL", &s)).unwrap(), golden::scene());
    let mut s = split(&read("samples-v2.bin"));
    s.insert(3, (*b"note", b"skip me".to_vec()));
    s.reverse();
    assert_eq!(Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap(), golden::samples());
}

#[test]
fn unknown_required_sections_are_refused() {
    let sections = split(&read("model-v2.rrf"));
    let mut s = sections.clone();
    s.insert(1, (*b"XTRA", vec![1, 2, 3]));
    let e = model(&join(b"RRFMODEL", &s)).unwrap_err();
    let offset = 24 + 12 + sections[0].1.len() as u64;
    assert_eq!(problem(e), FormatProblem::UnknownRequiredSection { tag: "XTRA".into(), offset });
    // A model section in a sample file is unknown there, and required.
    let mut s = split(&read("samples-v2.bin"));
    s.push(sections[2].clone());
    let e = Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap_err();
    assert!(matches!(problem(e), FormatProblem::UnknownRequiredSection { .. }));
}

#[test]
fn section_rules_are_enforced() {
    let sections = split(&read("model-v2.rrf"));
    let mut s = sections.clone();
    s.push(sections[0].clone());
    assert!(matches!(problem(model(&join(b"RRFMODEL", &s)).unwrap_err()), FormatProblem::DuplicateSection { .. }));
    let mut s = sections.clone();
    s.push(sections[1].clone());
    assert!(matches!(problem(model(&join(b"RRFMODEL", &s)).unwrap_err()), FormatProblem::DuplicateSection { .. }));
    let s = sections[1..].to_vec();
    assert_eq!(problem(model(&join(b"RRFMODEL", &s)).unwrap_err()), FormatProblem::MissingSection { tag: "LAYT" });
    // Objects out of order, and the same object twice.
    let mut s = sections.clone();
    s.swap(2, 3);
    let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
    assert!(matches!(&p, FormatProblem::Invalid { section, .. } if section == "OBJT #1"), "{p}");
    let mut s = sections.clone();
    s[3] = s[2].clone();
    assert!(model(&join(b"RRFMODEL", &s)).is_err());
    // A known section with bytes after its last field.
    let mut s = sections.clone();
    s[0].1.push(0);
    let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
    assert!(matches!(p, FormatProblem::TrailingBytes { count: 1, .. }), "{p}");
    // No objects is a valid (empty) model; no names is valid too.
    let s = vec![sections[0].clone()];
    let empty = model(&join(b"RRFMODEL", &s)).unwrap();
    assert_eq!(empty.objects().len(), 0);
    assert_eq!(empty.material_params(), golden::material_params());
    let s = vec![sections[0].clone(), sections[2].clone()];
    assert_eq!(model(&join(b"RRFMODEL", &s)).unwrap().object_name(golden::FLOOR), None);
    // Samples: DATA is required, OBJS and vari must agree on the count.
    let samples = split(&read("samples-v2.bin"));
    let s: Sections = samples.iter().filter(|(t, _)| t != b"DATA").cloned().collect();
    let e = Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap_err();
    assert_eq!(problem(e), FormatProblem::MissingSection { tag: "DATA" });
    let mut s = samples.clone();
    s[3].1[0] ^= 1; // OBJS's sample count
    let p = problem(Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap_err());
    assert!(
        matches!(&p, FormatProblem::Invalid { section, field, offset, .. } if section == "OBJS" && field == "sample count" && *offset > 24),
        "{p}"
    );
    // Without OBJS and vari the samples have no objects and no variance.
    let s: Sections = samples.iter().filter(|(t, _)| t != b"OBJS" && t != b"vari").cloned().collect();
    let d = Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap();
    assert!(d.objects().is_none() && !d.has_variance());
    // A negative variance.
    let mut s = samples.clone();
    s[4].1[8 + 3] = 0xBF; // var_r of sample 0 becomes negative (sign bit)
    s[4].1[8 + 2] = 0x80;
    let p = problem(Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap_err());
    assert!(matches!(&p, FormatProblem::Invalid { section, .. } if section == "vari"), "{p}");
}

/// Statistics for the golden model's leaves: the floor's two leaves, one
/// with everything and one without validation, and the wall's leaf with a
/// validation error but no noise floor.
fn golden_stats() -> [(u32, Vec<LeafStats>); 2] {
    let floor = vec![
        LeafStats {
            samples: 1200,
            validation_samples: 240,
            train_error: 0.0125,
            validation_error: Some(0.02),
            noise_floor: Some(0.0075),
            stop: "Converged".into(),
            budget_cut: false,
        },
        LeafStats {
            samples: 90,
            validation_samples: 0,
            train_error: 0.25,
            validation_error: None,
            noise_floor: None,
            stop: "MinSamples".into(),
            budget_cut: false,
        },
    ];
    let wall = vec![LeafStats {
        samples: 3,
        validation_samples: 1,
        train_error: 0.0,
        validation_error: Some(1.5),
        noise_floor: None,
        stop: "TimeBudget".into(),
        budget_cut: true,
    }];
    [(golden::FLOOR, floor), (golden::WALL, wall)]
}

fn golden_with_stats() -> SceneRrf {
    golden_stats().into_iter().fold(golden::scene(), |s, (id, v)| s.with_leaf_stats(id, v).unwrap())
}

/// An `lsta` body decoded from the layout of docs/model-format.md alone.
fn decode_lsta(body: &[u8]) -> (u32, Vec<LeafStats>) {
    let u32_at = |at: usize| u32::from_le_bytes(body[at..at + 4].try_into().unwrap());
    let u64_at = |at: usize| u64::from_le_bytes(body[at..at + 8].try_into().unwrap());
    let (id, count) = (u32_at(0), u32_at(4));
    let mut at = 8;
    let mut out = Vec::new();
    for _ in 0..count {
        let flags = u32_at(at + 16);
        assert_eq!(flags & !7, 0);
        let value = |offset: usize, bit: u32| {
            let x = f64::from_bits(u64_at(at + offset));
            if flags & bit != 0 {
                Some(x)
            } else {
                assert_eq!(x.to_bits(), 0);
                None
            }
        };
        let n = u32_at(at + 44) as usize;
        out.push(LeafStats {
            samples: u64_at(at),
            validation_samples: u64_at(at + 8),
            train_error: f64::from_bits(u64_at(at + 20)),
            validation_error: value(28, 1),
            noise_floor: value(36, 2),
            stop: std::str::from_utf8(&body[at + 48..at + 48 + n]).unwrap().to_owned(),
            budget_cut: flags & 4 != 0,
        });
        at += 48 + n;
    }
    assert_eq!(at, body.len());
    (id, out)
}

#[test]
fn models_without_stats_are_the_golden_bytes() {
    let golden = read("model-v2.rrf");
    let scene = SceneRrf::load(path("model-v2.rrf")).unwrap();
    assert!(scene.objects().all(|(id, _)| scene.leaf_stats(id).is_none()));
    assert_eq!(scene.to_bytes().unwrap(), golden);
    let tiny = SceneRrf::load(path("tiny-v2.rrf")).unwrap();
    assert_eq!(tiny.leaf_stats(7), None);
    assert_eq!(tiny.to_bytes().unwrap(), read("tiny-v2.rrf"));
    assert_eq!(SceneRrf::load(path("model-v1.rrf")).unwrap().leaf_stats(golden::FLOOR), None);
}

/// The statistics are one `lsta` section per object that has them, after
/// the sections of the model without them, which are unchanged.
#[test]
fn leaf_stats_are_lsta_sections_after_the_unchanged_model() {
    let with = golden_with_stats();
    let file = with.to_bytes().unwrap();
    let sections = split(&file);
    let golden = split(&read("model-v2.rrf"));
    assert_eq!(sections[..4], golden[..]);
    let tags: Vec<&[u8]> = sections[4..].iter().map(|(t, _)| &t[..]).collect();
    assert_eq!(tags, [&b"lsta"[..], b"lsta"]);
    for ((_, body), (id, stats)) in sections[4..].iter().zip(golden_stats()) {
        assert_eq!(decode_lsta(body), (id, stats));
    }
    let back = model(&file).unwrap();
    assert_eq!(back, with);
    assert_eq!(back.leaf_stats(golden::WALL).unwrap()[0].validation_error, Some(1.5));
    assert_eq!(back.leaf_stats(golden::FLOOR).unwrap()[1].noise_floor, None);
    // Evaluation does not change.
    assert_eq!(eval_bits(&back), eval_bits(&golden::scene()));
}

/// The `lsta` example of docs/model-format.md, Part 4.
#[test]
fn the_worked_lsta_example_is_what_the_writer_writes() {
    let stats = LeafStats {
        samples: 1000,
        validation_samples: 200,
        train_error: 0.015625,
        validation_error: Some(0.03125),
        noise_floor: Some(0.0078125),
        stop: "TimeBudget".into(),
        budget_cut: true,
    };
    let file = golden::tiny_scene().with_leaf_stats(7, vec![stats.clone()]).unwrap().to_bytes().unwrap();
    let sections = split(&file);
    assert_eq!(sections[..3], split(&read("tiny-v2.rrf"))[..]);
    let mut section = b"lsta".to_vec();
    section.extend_from_slice(&(sections[3].1.len() as u64).to_le_bytes());
    section.extend_from_slice(&sections[3].1);
    let hex: Vec<String> = section.iter().map(|b| format!("{b:02x}")).collect();
    let documented = "6c 73 74 61 42 00 00 00 00 00 00 00 07 00 00 00 \
                      01 00 00 00 e8 03 00 00 00 00 00 00 c8 00 00 00 \
                      00 00 00 00 07 00 00 00 00 00 00 00 00 00 90 3f \
                      00 00 00 00 00 00 a0 3f 00 00 00 00 00 00 80 3f \
                      0a 00 00 00 54 69 6d 65 42 75 64 67 65 74";
    assert_eq!(hex.join(" "), documented.split_whitespace().collect::<Vec<_>>().join(" "));
    assert_eq!(file.len(), 339 + section.len());
    assert_eq!(decode_lsta(&sections[3].1), (7, vec![stats]));
}

/// A reader that does not know `lsta` (a lower-case, optional tag) reads
/// the model without its statistics: the section renamed to a tag no
/// reader knows, or removed, gives the golden model.
#[test]
fn lsta_is_optional_and_skipped_by_readers_that_do_not_know_it() {
    let sections = split(&golden_with_stats().to_bytes().unwrap());
    let mut renamed = sections.clone();
    for s in &mut renamed[4..] {
        s.0 = *b"lstz";
    }
    assert_eq!(model(&join(b"RRFMODEL", &renamed)).unwrap(), golden::scene());
    assert_eq!(model(&join(b"RRFMODEL", &sections[..4].to_vec())).unwrap(), golden::scene());
    // The golden model's bytes plus one lsta section: only that object has
    // statistics; sections may come in any order.
    let plain = split(&read("model-v2.rrf"));
    for at in 0..=plain.len() {
        let mut s = plain.clone();
        s.insert(at, sections[5].clone());
        let m = model(&join(b"RRFMODEL", &s)).unwrap();
        assert_eq!(m.leaf_stats(golden::WALL), Some(&golden_stats()[1].1[..]), "at {at}");
        assert_eq!(m.leaf_stats(golden::FLOOR), None);
    }
    // A sample file does not know lsta: it is skipped there.
    let mut s = split(&read("samples-v2.bin"));
    s.insert(2, sections[4].clone());
    assert_eq!(Dataset::from_bytes(&join(b"RRFSAMPL", &s), "golden").unwrap(), golden::samples());
}

#[test]
fn lsta_rules_are_enforced() {
    let sections = split(&golden_with_stats().to_bytes().unwrap());
    let (floor, wall) = (sections[4].clone(), sections[5].clone());
    let base = sections[..4].to_vec();
    let fails = |extra: &[([u8; 4], Vec<u8>)]| {
        let mut s = base.clone();
        s.extend_from_slice(extra);
        problem(model(&join(b"RRFMODEL", &s)).unwrap_err())
    };
    let invalid = |p: &FormatProblem, sec: &str, fld: &str| matches!(p, FormatProblem::Invalid { section, field, .. } if section == sec && field == fld);
    // Ids must increase from section to section, so an object appears once.
    let p = fails(&[wall.clone(), floor.clone()]);
    assert!(invalid(&p, "lsta #1", "object id"), "{p}");
    let p = fails(&[floor.clone(), floor.clone()]);
    assert!(invalid(&p, "lsta #1", "object id"), "{p}");
    // An object without OBJT.
    let mut other = wall.clone();
    other.1[..4].copy_from_slice(&9u32.to_le_bytes());
    let p = fails(&[other]);
    assert!(invalid(&p, "lsta #0 (object 9)", "object id") && p.to_string().contains("no OBJT"), "{p}");
    // A leaf count that is not the object's.
    for count in [0u32, 1, 3, u32::MAX] {
        let mut b = floor.clone();
        b.1[4..8].copy_from_slice(&count.to_le_bytes());
        let p = fails(&[b]);
        assert!(invalid(&p, "lsta #0 (object 2)", "leaf count"), "{count}: {p}");
        assert!(p.to_string().contains(&format!("{count}, but object 2 has 2 leaves")), "{p}");
    }
    // Record fields (floor's leaf 0 starts at body offset 8).
    let record = 8;
    let edits: [(usize, &[u8], &str); 10] = [
        (16, &8u32.to_le_bytes(), "leaf 0, flags"),
        (16, &1u32.to_le_bytes(), "leaf 0, noise floor"), // noise floor present but flag cleared
        (20, &f64::NAN.to_le_bytes(), "leaf 0, train error"),
        (20, &(-1.0f64).to_le_bytes(), "leaf 0, train error"),
        (28, &f64::INFINITY.to_le_bytes(), "leaf 0, validation error"),
        (36, &f64::NAN.to_le_bytes(), "leaf 0, noise floor"),
        (8, &1201u64.to_le_bytes(), "leaf 0, validation samples"),
        (8, &0u64.to_le_bytes(), "leaf 0, validation error"),
        (48, b"Con erged", "leaf 0, stop"),
        (48, b"Conv\xc3\xa9ged", "leaf 0, stop"),
    ];
    for (at, bytes, field) in edits {
        let mut b = floor.clone();
        b.1[record + at..record + at + bytes.len()].copy_from_slice(bytes);
        let p = fails(&[b]);
        assert!(invalid(&p, "lsta #0 (object 2)", field), "{field}: {p}");
    }
    // An absent value whose bytes are not zero (leaf 1 has no validation).
    let leaf1 = record + 48 + "Converged".len();
    let mut b = floor.clone();
    b.1[leaf1 + 28] = 1;
    let p = fails(&[b]);
    assert!(invalid(&p, "lsta #0 (object 2)", "leaf 1, validation error"), "{p}");
    // A stop text longer than 32 bytes, before its bytes are read.
    let mut b = floor.clone();
    b.1[record + 44..record + 48].copy_from_slice(&33u32.to_le_bytes());
    let p = fails(&[b]);
    assert!(invalid(&p, "lsta #0 (object 2)", "leaf 0, stop"), "{p}");
    // Bytes left over.
    let mut b = wall.clone();
    b.1.push(0);
    assert!(matches!(fails(&[b]), FormatProblem::TrailingBytes { .. }));
    // Every truncation of the body, inside a valid container, is an error
    // naming the section.
    for (tag, body) in [&floor, &wall] {
        for len in 0..body.len() {
            let p = fails(&[(*tag, body[..len].to_vec())]);
            let named = match &p {
                FormatProblem::Truncated { section, .. } | FormatProblem::Invalid { section, .. } => {
                    section.starts_with("lsta #0")
                }
                _ => false,
            };
            assert!(named, "len {len}: {p}");
        }
    }
}

/// Offsets in `tiny-v2.rrf`, from the worked example in
/// docs/model-format.md.
mod tiny {
    /// `OBJT`'s node count.
    pub const NODE_COUNT: usize = 207;
    /// The first node's kind.
    pub const NODE_KIND: usize = 211;
    /// The leaf's kept-column count.
    pub const KEPT_COUNT: usize = 235;
    /// The leaf's input gain.
    pub const INPUT_GAIN: usize = 247;
    /// Layer 0's activation, inputs and weight.
    pub const LAYER0_ACTIVATION: usize = 279;
    pub const LAYER0_WEIGHT: usize = 291;
    /// Layer 1's activation and output count.
    pub const LAYER1_ACTIVATION: usize = 299;
    pub const LAYER1_OUTPUTS: usize = 307;
    /// `LAYT`'s n_p and the first name's length.
    pub const N_P: usize = 36;
    pub const NAME_LEN: usize = 40;
    /// The `OBJT` section's length field.
    pub const OBJT_LENGTH: usize = 87;
}

#[test]
fn the_worked_example_offsets_are_right() {
    let file = read("tiny-v2.rrf");
    let u32_at = |at: usize| u32::from_le_bytes(file[at..at + 4].try_into().unwrap());
    assert_eq!(file.len(), 339);
    assert_eq!(u32_at(tiny::N_P), 1);
    assert_eq!(u32_at(tiny::NODE_COUNT), 1);
    assert_eq!(u32_at(tiny::NODE_KIND), 0);
    assert_eq!(u32_at(tiny::KEPT_COUNT), 1);
    assert_eq!(f32::from_bits(u32_at(tiny::INPUT_GAIN)), 1.0);
    assert_eq!(u32_at(tiny::LAYER0_ACTIVATION), 1);
    assert_eq!(f32::from_bits(u32_at(tiny::LAYER0_WEIGHT)), 2.0);
    assert_eq!(u32_at(tiny::LAYER1_ACTIVATION), 0);
    assert_eq!(u32_at(tiny::LAYER1_OUTPUTS), 3);
    assert_eq!(u32_at(tiny::OBJT_LENGTH), 240);
}

#[test]
fn lying_counts_with_a_valid_checksum_are_errors_without_allocation() {
    let file = read("tiny-v2.rrf");
    let fails = |at: usize, new: &[u8]| problem(model(&patch(&file, at, new)).unwrap_err());
    for (at, field) in [(tiny::NODE_COUNT, "nodes"), (tiny::KEPT_COUNT, "leaf 0, kept columns")] {
        let p = fails(at, &u32::MAX.to_le_bytes());
        assert!(matches!(&p, FormatProblem::Truncated { field: f, .. } if f == field), "{p}");
    }
    let p = fails(tiny::LAYER1_OUTPUTS, &128u32.to_le_bytes());
    assert!(
        matches!(&p, FormatProblem::Truncated { field, needed: 512, .. } if field == "leaf 0, layer 1 weights"),
        "{p}"
    );
    let p = fails(tiny::LAYER1_OUTPUTS, &u32::MAX.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, .. } if field == "leaf 0, layer 1 widths"), "{p}");
    let p = fails(tiny::NAME_LEN, &u32::MAX.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { section, .. } if section == "LAYT"), "{p}");
    let p = fails(tiny::OBJT_LENGTH, &u64::MAX.to_le_bytes());
    assert!(matches!(p, FormatProblem::SectionHeader { offset: 83, .. }), "{p}");
    // A layer of u32::MAX inputs and no outputs claims no weight bytes.
    let mut widths = u32::MAX.to_le_bytes().to_vec();
    widths.extend_from_slice(&0u32.to_le_bytes());
    let p = fails(tiny::LAYER0_ACTIVATION + 4, &widths);
    assert!(
        matches!(&p, FormatProblem::Invalid { field, offset: 283, .. } if field == "leaf 0, layer 0 widths"),
        "{p}"
    );
    let p = fails(tiny::N_P, &1000u32.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, offset: 36, .. } if field == "n_p"), "{p}");
    let samples = read("samples-v2.bin");
    let data_at = {
        let s = split(&samples);
        24 + s.iter().take_while(|(t, _)| t != b"DATA").map(|(_, b)| 12 + b.len()).sum::<usize>() + 12
    };
    let e = Dataset::from_bytes(&patch(&samples, data_at, &u64::MAX.to_le_bytes()), "golden").unwrap_err();
    assert!(matches!(problem(e), FormatProblem::Truncated { .. }));
}

#[test]
fn activations_are_recorded_and_checked() {
    let file = read("tiny-v2.rrf");
    let e = model(&patch(&file, tiny::LAYER0_ACTIVATION, &7u32.to_le_bytes())).unwrap_err();
    assert_eq!(
        e.to_string(),
        "golden: section OBJT #0 (object 7), leaf 0, layer 0 activation at byte 279: activation code 7 is not one \
         this build can evaluate (0 = identity, 1 = tanh)"
    );
    // Known codes in an arrangement this version does not evaluate.
    for (at, code) in [(tiny::LAYER0_ACTIVATION, 0u32), (tiny::LAYER1_ACTIVATION, 1)] {
        let p = problem(model(&patch(&file, at, &code.to_le_bytes())).unwrap_err());
        assert!(
            matches!(&p, FormatProblem::Invalid { reason, offset, .. } if reason.contains("identity output") && *offset == at as u64),
            "{p}"
        );
    }
}

#[test]
fn invalid_values_name_their_section_and_field() {
    let file = read("tiny-v2.rrf");
    let fails = |at: usize, new: &[u8]| problem(model(&patch(&file, at, new)).unwrap_err());
    let p = fails(tiny::INPUT_GAIN, &0f32.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, .. } if field == "leaf 0, input normalisation"), "{p}");
    let p = fails(tiny::LAYER0_WEIGHT, &f32::NAN.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, .. } if field == "leaf 0, layer 0 weights"), "{p}");
    let p = fails(tiny::NODE_KIND, &2u32.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, offset: 211, .. } if field == "node 0"), "{p}");
    let p = fails(tiny::NODE_KIND + 8, &1u32.to_le_bytes());
    assert!(matches!(&p, FormatProblem::Invalid { field, .. } if field == "node 0"), "{p}");
    // The golden model's split: a dimension past the layout, a NaN value.
    let sections = split(&read("model-v2.rrf"));
    let split_record = 4 + 4 + 2 * 15 * 4 + 4;
    for (offset, value) in [(4, 15u32), (8, f32::NAN.to_bits())] {
        let mut s = sections.clone();
        s[2].1[split_record + offset..split_record + offset + 4].copy_from_slice(&value.to_le_bytes());
        let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
        assert!(
            matches!(&p, FormatProblem::Invalid { section, field, .. } if section == "OBJT #0 (object 2)" && field == "nodes"),
            "{p}"
        );
    }
    // Names with control characters, and names that are not UTF-8.
    let mut s = sections.clone();
    let name_at = 4 + 4 + 4; // onam: count, id, length
    s[1].1[name_at] = b'\n';
    let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
    assert!(
        matches!(&p, FormatProblem::Invalid { section, field, .. } if section == "onam" && field == "name 0, name"),
        "{p}"
    );
    s[1].1[name_at] = 0xFF;
    assert!(model(&join(b"RRFMODEL", &s)).is_err());
    // A layout that does not match a model's dimension.
    let mut s = sections;
    s[0].1[..4].copy_from_slice(&2u32.to_le_bytes());
    assert!(model(&join(b"RRFMODEL", &s)).is_err());
}

/// The golden files with random bytes changed after the header and the
/// checksum recomputed, so that the decoders (not the checksum) meet the
/// damage: they must return, with an error or a valid value, never panic.
fn damaged(file: &[u8], edits: &[(prop::sample::Index, u8)]) -> Vec<u8> {
    let mut b = file.to_vec();
    for (i, x) in edits {
        let at = 24 + i.index(b.len() - 28);
        b[at] = *x;
    }
    patch(&b, 0, &b[..4])
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn damage_under_a_valid_checksum_never_panics(
        which in 0usize..4,
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..6),
    ) {
        let file = match which {
            3 => golden_with_stats().to_bytes().unwrap(),
            _ => read(["tiny-v2.rrf", "model-v2.rrf", "samples-v2.bin"][which]),
        };
        let bad = damaged(&file, &edits);
        if which == 2 {
            let _ = Dataset::from_bytes(&bad, "fuzz");
        } else if let Ok(m) = model(&bad) {
            // Whatever decodes is a valid model that evaluates to finite values.
            for (_, rrf) in m.objects() {
                prop_assert!(rrf.eval(Vec3::ONE, Vec3::Y, Vec3::Y, Vec3::Y, &[0.5; 3]).is_finite());
            }
        }
    }
}

/// The golden model with the floor's leaf 1 decoding its outputs by
/// squaring and the wall's one leaf by cubing.
fn golden_with_root_leaves() -> SceneRrf {
    let scene = golden::scene();
    let objects: Vec<(u32, Rrf)> = scene
        .objects()
        .map(|(id, rrf)| {
            let mut tree = rrf.tree().clone();
            let (k, encoding) = if id == golden::FLOOR { (1, OutputEncoding::Sqrt) } else { (0, OutputEncoding::Cbrt) };
            let leaf = &mut tree.payloads_mut()[k];
            *leaf = leaf.clone().with_output_encoding(encoding).unwrap();
            (id, Rrf::new(rrf.layout(), tree).unwrap())
        })
        .collect();
    SceneRrf::new(scene.layout(), objects)
        .unwrap()
        .with_object_names(golden::object_names())
        .unwrap()
        .with_material_params(golden::material_params())
        .unwrap()
}

#[test]
fn output_encodings_are_written_only_where_a_leaf_is_not_linear() {
    let linear = read("model-v2.rrf");
    assert!(split(&linear).iter().all(|(tag, _)| tag != b"OENC"));
    let scene = golden_with_root_leaves();
    let bytes = scene.to_bytes().unwrap();
    let sections = split(&bytes);
    let oenc: Vec<Vec<u32>> = sections
        .iter()
        .filter(|(tag, _)| tag == b"OENC")
        .map(|(_, body)| body.chunks_exact(4).map(|c| u32::from_le_bytes(c.try_into().unwrap())).collect())
        .collect();
    assert_eq!(oenc, [vec![golden::FLOOR, 2, 0, 1], vec![golden::WALL, 1, 2]]);
    let back = model(&bytes).unwrap();
    assert_eq!(back, scene);
    // Every other section is the linear model's, byte for byte.
    let others: Sections = sections.iter().filter(|(tag, _)| tag != b"OENC").cloned().collect();
    assert_eq!(others, split(&linear));
    // The root leaves evaluate to max(u, 0)² and max(u, 0)³ of the linear leaf's u, in every setting.
    let data = golden::samples();
    let linear = golden::scene();
    let mut negative = 0;
    for tanh in [Tanh::Exact, Tanh::Fast] {
        for arithmetic in [Arithmetic::Separate, Arithmetic::Fused] {
            let options = EvalOptions { tanh, arithmetic, ..EvalOptions::default() };
            for i in 0..data.len() {
                let s = data.sample(i).unwrap();
                let lin = linear.get(s.object).unwrap().clone().with_options(options);
                let enc = back.get(s.object).unwrap().clone().with_options(options);
                let u = lin.eval(s.x_p, s.v, s.l, s.n, &s.a);
                let y = enc.eval(s.x_p, s.v, s.l, s.n, &s.a);
                let z = u.max(Vec3::ZERO);
                let expected = if s.object == golden::WALL {
                    z * z * z
                } else if s.x_p.x >= golden::SPLIT_VALUE {
                    z * z
                } else {
                    u
                };
                negative += usize::from(expected != u && u.min_element() < 0.0);
                assert_eq!(y.to_array().map(f32::to_bits), expected.to_array().map(f32::to_bits), "sample {i}");
                // The batch evaluation decodes the same bits.
                let raw: Vec<f32> = [s.x_p.to_array(), s.v.to_array(), s.l.to_array(), s.n.to_array()]
                    .concat()
                    .into_iter()
                    .chain(s.a.iter().copied())
                    .collect();
                let columns: Vec<&[f32]> = raw.iter().map(std::slice::from_ref).collect();
                let mut batch = [Vec3::ZERO];
                enc.eval_batch(&columns, &mut batch).unwrap();
                assert_eq!(batch[0].to_array().map(f32::to_bits), y.to_array().map(f32::to_bits), "sample {i}");
            }
        }
    }
    assert!(negative > 0, "no sample of the root leaves has a negative linear output: max(u, 0) is untested");
}

#[test]
fn damaged_output_encodings_are_named_errors() {
    let bytes = golden_with_root_leaves().to_bytes().unwrap();
    let sections = split(&bytes);
    // The floor's section (the wall's stays as written).
    let at = sections.iter().position(|(tag, _)| tag == b"OENC").unwrap();
    let with = |body: Vec<u32>| {
        let mut s = sections.clone();
        s[at].1 = body.iter().flat_map(|w| w.to_le_bytes()).collect();
        model(&join(b"RRFMODEL", &s))
    };
    let invalid = |body: Vec<u32>, want_section: &str, want_field: &str| {
        let p = problem(with(body.clone()).unwrap_err());
        assert!(
            matches!(&p, FormatProblem::Invalid { section, field, .. } if section == want_section && field == want_field),
            "{body:?}: {p}"
        );
        p.to_string()
    };
    let floor = golden::FLOOR;
    let s = format!("OENC #0 (object {floor})");
    assert!(invalid(vec![floor, 2, 0, 3], &s, "leaf 1 encoding").contains("not 0 (linear), 1 (square root) or 2"));
    assert!(invalid(vec![floor, 3, 0, 1, 1], &s, "leaf count").contains("has 2 leaves"));
    assert!(invalid(vec![99, 2, 0, 1], "OENC #0 (object 99)", "object id").contains("no OBJT"));
    let p = problem(with(vec![floor, 2, 0, 1, 7]).unwrap_err());
    assert!(matches!(p, FormatProblem::TrailingBytes { count: 4, .. }), "{p}");
    let p = problem(with(vec![floor, 2, 0]).unwrap_err());
    assert!(p.to_string().contains("leaf 1 encoding"), "{p}");
    // Two sections for one object.
    let mut s = sections.clone();
    s.insert(at, s[at].clone());
    let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
    assert!(
        matches!(&p, FormatProblem::Invalid { section, field, .. } if section == "OENC #1" && field == "object id"),
        "{p}"
    );
    // All the floor's leaves linear, written out: the same as without the floor's section.
    let mut s = sections.clone();
    s.remove(at);
    assert_eq!(with(vec![floor, 2, 0, 0]).unwrap(), model(&join(b"RRFMODEL", &s)).unwrap());
}

/// The golden model with the floor's view input taken from an anchor.
const ANCHOR: Vec3 = Vec3::new(0.25, 1.5, 3.75);

fn golden_with_anchor() -> SceneRrf {
    golden::scene().with_view_anchor(golden::FLOOR, Some(ANCHOR)).unwrap()
}

/// The raw input columns of `n` samples cycling through the golden ones,
/// positions shifted a little per cycle (more than one 1024-sample chunk).
fn anchored_columns(n: usize) -> (Vec<Vec<f32>>, Vec<u32>) {
    let data = golden::samples();
    let mut columns = vec![Vec::new(); data.layout().dim()];
    let mut objects = Vec::new();
    for i in 0..n {
        let s = data.sample(i % data.len()).unwrap();
        let shift = (i / data.len()) as f32 * 1e-3;
        let raw = [(s.x_p + Vec3::splat(shift)).to_array(), s.v.to_array(), s.l.to_array(), s.n.to_array()].concat();
        for (c, x) in columns.iter_mut().zip(raw.into_iter().chain(s.a.iter().copied())) {
            c.push(x);
        }
        objects.push(s.object);
    }
    (columns, objects)
}

#[test]
fn view_anchors_are_vanc_sections_after_the_unchanged_model() {
    let plain = golden::scene();
    let scene = golden_with_anchor();
    let bytes = scene.to_bytes().unwrap();
    let sections = split(&bytes);
    let vanc: Vec<&Vec<u8>> = sections.iter().filter(|(tag, _)| tag == b"VANC").map(|(_, b)| b).collect();
    let mut want = golden::FLOOR.to_le_bytes().to_vec();
    want.extend(ANCHOR.to_array().iter().flat_map(|x| x.to_le_bytes()));
    assert_eq!(vanc, [&want]);
    let others: Sections = sections.iter().filter(|(tag, _)| tag != b"VANC").cloned().collect();
    assert_eq!(others, split(&read("model-v2.rrf")));
    let back = model(&bytes).unwrap();
    assert_eq!(back, scene);
    assert_eq!(back.get(golden::FLOOR).unwrap().view_anchor(), Some(ANCHOR));
    assert_eq!(back.get(golden::WALL).unwrap().view_anchor(), None);
    // The anchored object reads the direction toward the anchor whatever `v` it is given; the other reads `v`.
    let data = golden::samples();
    let mut differ = 0;
    for i in 0..data.len() {
        let s = data.sample(i).unwrap();
        let anchored = back.eval(s.object, s.x_p, s.v, s.l, s.n, &s.a).unwrap();
        let other_v = back.eval(s.object, s.x_p, -s.v, s.l, s.n, &s.a).unwrap();
        let v = if s.object == golden::FLOOR { rrf_core::anchored_view(ANCHOR, s.x_p) } else { s.v };
        let expected = plain.eval(s.object, s.x_p, v, s.l, s.n, &s.a).unwrap();
        assert_eq!(anchored.to_array().map(f32::to_bits), expected.to_array().map(f32::to_bits), "sample {i}");
        if s.object == golden::FLOOR {
            assert_eq!(other_v, anchored, "sample {i}");
            differ += usize::from(expected != plain.eval(s.object, s.x_p, s.v, s.l, s.n, &s.a).unwrap());
        }
    }
    assert!(differ > 0, "the floor's networks do not read the view columns: the anchor is untested");
}

#[test]
fn anchored_batches_are_the_single_evaluations_bit_for_bit() {
    let scene = golden_with_anchor();
    let floor = scene.get(golden::FLOOR).unwrap();
    let (columns, objects) = anchored_columns(2500);
    let rows: Vec<usize> = (0..objects.len()).filter(|&i| objects[i] == golden::FLOOR).collect();
    let floor_cols: Vec<Vec<f32>> = columns.iter().map(|c| rows.iter().map(|&i| c[i]).collect()).collect();
    assert!(rows.len() > 1024);
    let lights = [
        rrf_core::PointLight { position: Vec3::new(0.1, 0.9, -0.2), intensity: Vec3::new(1.0, 2.0, 0.5) },
        rrf_core::PointLight { position: Vec3::new(-0.4, 0.5, 0.3), intensity: Vec3::splat(3.0) },
    ];
    for tanh in [Tanh::Exact, Tanh::Fast] {
        let rrf = floor.clone().with_options(EvalOptions { tanh, ..EvalOptions::default() });
        let refs: Vec<&[f32]> = floor_cols.iter().map(Vec::as_slice).collect();
        let mut batch = vec![Vec3::ZERO; rows.len()];
        rrf.eval_batch(&refs, &mut batch).unwrap();
        let mut lit = vec![Vec3::ZERO; rows.len()];
        rrf.eval_lights_batch(&refs, &lights, &mut lit).unwrap();
        #[cfg(feature = "rayon")]
        let par = {
            let mut par = vec![Vec3::ZERO; rows.len()];
            rrf.eval_batch_par(&refs, &mut par).unwrap();
            par
        };
        for i in 0..rows.len() {
            let v3 = |k: usize| Vec3::new(refs[k][i], refs[k + 1][i], refs[k + 2][i]);
            let a: Vec<f32> = (12..refs.len()).map(|k| refs[k][i]).collect();
            let one = rrf.eval(v3(0), v3(3), v3(6), v3(9), &a);
            assert_eq!(batch[i].to_array().map(f32::to_bits), one.to_array().map(f32::to_bits), "row {i}");
            #[cfg(feature = "rayon")]
            assert_eq!(par[i].to_array().map(f32::to_bits), one.to_array().map(f32::to_bits), "row {i}");
            let sum = rrf.eval_lights(v3(0), v3(3), v3(9), &a, &lights);
            assert_eq!(lit[i].to_array().map(f32::to_bits), sum.to_array().map(f32::to_bits), "row {i}");
        }
    }
}

#[test]
fn damaged_view_anchors_are_named_errors() {
    let bytes = golden_with_anchor().to_bytes().unwrap();
    let sections = split(&bytes);
    let at = sections.iter().position(|(tag, _)| tag == b"VANC").unwrap();
    let with = |body: Vec<u8>| {
        let mut s = sections.clone();
        s[at].1 = body;
        model(&join(b"RRFMODEL", &s))
    };
    let body = |id: u32, c: [f32; 3]| -> Vec<u8> {
        id.to_le_bytes().into_iter().chain(c.iter().flat_map(|x| x.to_le_bytes())).collect()
    };
    let floor = golden::FLOOR;
    let p = problem(with(body(floor, [0.0, f32::NAN, 1.0])).unwrap_err());
    assert!(
        matches!(&p, FormatProblem::Invalid { section, field, .. } if section == &format!("VANC #0 (object {floor})") && field == "anchor"),
        "{p}"
    );
    assert!(p.to_string().contains("coordinate 1"), "{p}");
    let p = problem(with(body(99, [0.0; 3])).unwrap_err());
    assert!(p.to_string().contains("no OBJT"), "{p}");
    let mut long = body(floor, [0.0; 3]);
    long.extend([0; 4]);
    assert!(matches!(problem(with(long).unwrap_err()), FormatProblem::TrailingBytes { count: 4, .. }));
    let p = problem(with(body(floor, [0.0; 3])[..12].to_vec()).unwrap_err());
    assert!(p.to_string().contains("anchor"), "{p}");
    // Two sections for one object.
    let mut s = sections.clone();
    s.insert(at, s[at].clone());
    let p = problem(model(&join(b"RRFMODEL", &s)).unwrap_err());
    assert!(
        matches!(&p, FormatProblem::Invalid { section, field, .. } if section == "VANC #1" && field == "object id"),
        "{p}"
    );
    // An anchor that is not finite is refused by the API too.
    assert!(matches!(
        golden::scene().with_view_anchor(floor, Some(Vec3::new(f32::INFINITY, 0.0, 0.0))),
        Err(CoreError::NonFinite { .. })
    ));
    assert!(matches!(golden::scene().with_view_anchor(7, None), Err(CoreError::UnknownObject { object: 7 })));
}

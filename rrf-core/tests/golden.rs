//! The golden files of `tests/data/golden/`, written by
//! `cargo run -p rrf-core --example write_golden -- rrf-core/tests/data/golden`
//! from the values of `tests/common/golden.rs`.
//!
//! These tests only read the golden files, never write them. A golden file
//! that no longer matches means the format changed: that takes a new format
//! version (docs/model-format.md), not a regenerated file.

mod common;

use std::path::PathBuf;

use common::golden;
use rrf_core::{Dataset, SceneRrf};

fn path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden").join(name)
}

#[test]
fn format_1_model_loads() {
    assert_eq!(SceneRrf::load(path("model-v1.rrf")).unwrap(), golden::scene_plain());
}

#[test]
fn format_1_samples_load() {
    assert_eq!(Dataset::load_bin(path("samples-v1.bin")).unwrap(), golden::samples_plain());
}

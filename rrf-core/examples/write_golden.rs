//! Writes the format-2 golden files of `rrf-core/tests/data/golden/` from
//! the fixed values of `tests/common/golden.rs`:
//!
//! ```text
//! cargo run -p rrf-core --example write_golden -- rrf-core/tests/data/golden
//! ```
//!
//! - `model-v2.rrf`: the golden model with its metadata;
//! - `samples-v2.bin`: the golden samples with objects, variance and
//!   metadata; `samples.csv`: the same samples as CSV (no metadata);
//! - `expected-eval.csv`: the model's evaluation of every sample (exact
//!   `tanh`, separate multiply-adds), for independent readers to compare
//!   with;
//! - `tiny-v2.rrf`: the worked example of docs/model-format.md.
//!
//! `model-v1.rrf` and `samples-v1.bin` were written by the format-1 writer
//! (this example at commit ffa7822, before format 2 replaced that writer)
//! and are not written again: no writer of format 1 is left.
//!
//! The tests never write these files; they compare them with what the same
//! values encode to. A changed golden file takes a format version bump
//! (docs/model-format.md).

#![allow(clippy::print_stdout)]

#[path = "../tests/common/golden.rs"]
mod golden;

use std::path::PathBuf;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).ok_or("usage: write_golden DIR")?);
    std::fs::create_dir_all(&dir)?;
    let wrote = |name: &str| println!("wrote {}", dir.join(name).display());
    golden::scene().save(dir.join("model-v2.rrf"))?;
    wrote("model-v2.rrf");
    golden::samples().save_bin(dir.join("samples-v2.bin"))?;
    wrote("samples-v2.bin");
    golden::samples().write_csv(dir.join("samples.csv"))?;
    wrote("samples.csv");
    rrf_core::format::write_atomically(&dir.join("expected-eval.csv"), |f| {
        std::io::Write::write_all(f, golden::expected_eval_csv(&golden::expected_eval()).as_bytes())
    })?;
    wrote("expected-eval.csv");
    golden::tiny_scene().save(dir.join("tiny-v2.rrf"))?;
    wrote("tiny-v2.rrf");
    Ok(())
}

//! Writes the golden files of `rrf-core/tests/data/golden/` from the fixed
//! values of `tests/common/golden.rs`:
//!
//! ```text
//! cargo run -p rrf-core --example write_golden -- rrf-core/tests/data/golden
//! ```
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
    let model = dir.join("model-v1.rrf");
    golden::scene_plain().save(&model)?;
    println!("wrote {}", model.display());
    let samples = dir.join("samples-v1.bin");
    golden::samples_plain().save_bin(&samples)?;
    println!("wrote {}", samples.display());
    Ok(())
}

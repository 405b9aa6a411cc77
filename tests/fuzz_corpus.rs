//! Replays every fuzz input kept in the repository through its parser, on
//! the stable toolchain: the minimised corpora (`fuzz/corpus/<target>/`)
//! and every input that once crashed a target (`fuzz/crashes/<target>/`).
//! A parser that panics (or a decoded model that does not round-trip) on
//! any of them fails here, so CI catches a regression without a fuzzer.
//! The fuzz targets themselves (`fuzz/`, nightly) run the same functions.

#[path = "../fuzz/harness.rs"]
mod harness;

use std::path::Path;

fn inputs(dir: &Path) -> Vec<std::path::PathBuf> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Vec::new() };
    let mut files: Vec<_> = entries.map(|e| e.expect("corpus entry").path()).filter(|p| p.is_file()).collect();
    files.sort();
    files
}

#[test]
fn every_kept_fuzz_input_is_refused_or_read_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut failures = Vec::new();
    for (name, run) in harness::TARGETS {
        let corpus = inputs(&root.join("corpus").join(name));
        assert!(!corpus.is_empty(), "no corpus for fuzz target {name}");
        for path in corpus.iter().chain(&inputs(&root.join("crashes").join(name))) {
            let data = std::fs::read(path).expect("corpus file");
            if std::panic::catch_unwind(|| run(&data)).is_err() {
                failures.push(path.display().to_string());
            }
        }
    }
    assert!(failures.is_empty(), "parsers panicked on: {failures:#?}");
}

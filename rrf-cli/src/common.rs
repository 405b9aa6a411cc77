//! What the subcommands share: value parsers, progress display, the thread
//! pool, reading inputs with one-line errors (all of them input errors,
//! exit status 2), and what a subcommand prints on stdout.

use std::fmt::Display;
use std::fs::File;
use std::io::Read;
use std::path::Path;
use std::time::Duration;

use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use rrf::rrf_core::{MAX_WIDTH, format};
use rrf::rrf_scene::SceneFile;
use rrf::{Dataset, Layout, SceneRrf};
use serde::Serialize;

use crate::error::{CliError, CliResult, ResultExt};

/// Worker-thread option shared by every subcommand that computes.
#[derive(clap::Args)]
pub struct ThreadArgs {
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

impl ThreadArgs {
    /// The rayon pool to run the work on. Failing to start its threads is a
    /// run-time failure.
    pub fn pool(&self) -> CliResult<rayon::ThreadPool> {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(n) = self.threads {
            b = b.num_threads(n);
        }
        b.build().map_err(|e| CliError::run(format!("thread pool: {e}")))
    }
}

/// `x,y,z` as a finite vector.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let v: Vec<f32> =
        s.split(',').map(|c| c.trim().parse::<f32>().map_err(|e| format!("{c:?}: {e}"))).collect::<Result<_, _>>()?;
    match v[..] {
        [x, y, z] if x.is_finite() && y.is_finite() && z.is_finite() => Ok(Vec3::new(x, y, z)),
        [_, _, _] => Err("components must be finite".into()),
        _ => Err(format!("expected three comma-separated numbers, got {}", v.len())),
    }
}

/// Hidden layer widths `20,10`: one or more positive integers.
pub fn parse_hidden(s: &str) -> Result<Vec<usize>, String> {
    s.split(',')
        .map(|c| match c.trim().parse::<usize>() {
            Ok(0) => Err("a layer needs at least one unit".to_owned()),
            Ok(n) if n > MAX_WIDTH => Err(format!("at most {MAX_WIDTH} units per layer (rrf_core::MAX_WIDTH)")),
            Ok(n) => Ok(n),
            Err(_) => Err(format!("{:?} is not a positive integer (expected widths like 20,10)", c.trim())),
        })
        .collect()
}

/// A finite number `>= 0`.
pub fn parse_non_negative(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        Ok(_) => Err("must be a finite number >= 0".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// A fraction in `[0, 1)`.
pub fn parse_fraction(s: &str) -> Result<f64, String> {
    match parse_non_negative(s)? {
        x if x < 1.0 => Ok(x),
        _ => Err("must be in [0, 1)".into()),
    }
}

/// A positive number of seconds.
pub fn parse_seconds(s: &str) -> Result<Duration, String> {
    match parse_non_negative(s)? {
        x if x > 0.0 => Duration::try_from_secs_f64(x).map_err(|e| e.to_string()),
        _ => Err("must be more than 0 seconds".into()),
    }
}

/// An integer `>= 1`.
pub fn parse_at_least_one(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be at least 1".into()),
        Ok(n) => Ok(n),
        Err(e) => Err(e.to_string()),
    }
}

/// A progress bar of `len` steps with elapsed time and ETA.
pub fn progress_bar(len: u64, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(len);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{what} [{{elapsed_precise}}] {{wide_bar}} {{pos}}/{{len}} (ETA {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A spinner with the elapsed time for work that reports no progress,
/// redrawn by its own thread.
pub fn spinner(message: String) -> ProgressBar {
    let bar = ProgressBar::new_spinner();
    bar.set_style(
        ProgressStyle::with_template("{spinner} [{elapsed_precise}] {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_spinner()),
    );
    bar.set_message(message);
    bar.enable_steady_tick(Duration::from_millis(200));
    bar
}

/// Fails early, before any long work, when `path` cannot be an output file:
/// its directory does not exist or it is a directory. (The write itself is
/// atomic either way; this only saves the user a wasted run.)
pub fn check_output(flag: &str, path: &Path) -> CliResult<()> {
    if path.is_dir() {
        return Err(CliError::input(format!("{flag} {}: is a directory", path.display())));
    }
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(CliError::input(format!("{flag} {}: directory {} does not exist", path.display(), dir.display())));
    }
    Ok(())
}

/// Fails when two file flags name the same file.
pub fn check_distinct(a: (&str, &Path), b: (&str, &Path)) -> CliResult<()> {
    if a.1 == b.1 {
        Err(CliError::input(format!("{} and {} name the same file {}", a.0, b.0, a.1.display())))
    } else {
        Ok(())
    }
}

/// The two forms of a sample file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleFormat {
    /// The CSV sample-file format.
    Csv,
    /// Its binary form.
    Binary,
}

/// The form `--out` asks for by its extension.
pub fn sample_format(path: &Path) -> CliResult<SampleFormat> {
    match path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).as_deref() {
        Some("csv") => Ok(SampleFormat::Csv),
        Some("bin") => Ok(SampleFormat::Binary),
        _ => Err(CliError::input(format!(
            "--out {}: unknown sample-file extension: use .csv (CSV) or .bin (binary)",
            path.display()
        ))),
    }
}

/// Reads a sample file: the CSV sample-file format, or its binary form
/// (recognised by its magic bytes). An empty file is an error, and so is a
/// model file given as samples.
pub fn read_samples(path: &Path) -> CliResult<Dataset> {
    let mut head = Vec::with_capacity(8);
    let _ = File::open(path).and_then(|f| f.take(8).read_to_end(&mut head));
    if head == format::MODEL_MAGIC {
        return Err(CliError::input(format!("{}: this is a model file, not a sample file", path.display())));
    }
    let binary = head == format::SAMPLES_MAGIC;
    let data = if binary { Dataset::load_bin(path) } else { Dataset::read_csv(path) }.or_input()?;
    if data.is_empty() {
        return Err(CliError::input(format!("{}: the file has no samples", path.display())));
    }
    Ok(data)
}

/// Fails unless a dataset and a model have the same material parameters.
pub fn check_layout(what: &Path, found: Layout, model: &Path, expected: Layout) -> CliResult<()> {
    if found == expected {
        Ok(())
    } else {
        Err(CliError::input(format!(
            "{}: {} material parameters (n_p), but the model {} has {}",
            what.display(),
            found.n_p(),
            model.display(),
            expected.n_p()
        )))
    }
}

/// Loads a model file.
pub fn load_model(path: &Path) -> CliResult<SceneRrf> {
    SceneRrf::load(path).or_input()
}

/// Writes one line to stderr. A failed write (stderr redirected to a full
/// disk) is ignored rather than a panic, so the exit status stays the run's.
pub fn stderr_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write;
    let _ = writeln!(std::io::stderr().lock(), "{line}");
}

/// Loads a scene file (with `approximate`, unsupported Mitsuba BSDFs
/// replaced by diffuse ones) and lists on stderr every replacement and the
/// skipped degenerate triangles.
pub fn load_scene(path: &Path, approximate: bool) -> CliResult<SceneFile> {
    let file = SceneFile::load_with(path, approximate).or_input()?;
    for s in &file.substitutions {
        stderr_line(format_args!("approximate: {s}"));
    }
    let skipped = file.scene.degenerate_triangles();
    if skipped > 0 {
        stderr_line(format_args!("warning: {}: {skipped} degenerate triangles skipped", path.display()));
    }
    Ok(file)
}

/// What a subcommand prints on stdout: `main` writes it once the
/// subcommand has succeeded (a failure to write it is a run-time failure,
/// exit status 1), so that stdout is either lines of text or, with
/// `--json`, exactly one JSON document.
#[derive(Debug, Default)]
pub struct Stdout(String);

impl Stdout {
    /// Appends one line.
    pub fn line(&mut self, line: impl Display) {
        self.0.push_str(&line.to_string());
        self.0.push('\n');
    }

    /// Stdout holding `value` as one pretty-printed JSON document. serde_json
    /// writes a non-finite number (an error of `inf`) as `null`.
    pub fn json(value: &impl Serialize) -> CliResult<Self> {
        let mut text = serde_json::to_string_pretty(value).map_err(|e| CliError::run(format!("JSON output: {e}")))?;
        text.push('\n');
        Ok(Stdout(text))
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        &self.0
    }
}

/// A JSON object whose keys keep the order given (columns in input order,
/// not alphabetically as a `BTreeMap` would have them).
#[derive(Debug, Default)]
pub struct OrderedMap<V>(pub Vec<(String, V)>);

impl<V: Serialize> Serialize for OrderedMap<V> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.0.iter().map(|(k, v)| (k, v)))
    }
}

/// A path as JSON shows it (lossy for paths that are not UTF-8).
pub fn path_string(path: &Path) -> String {
    path.display().to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hidden_widths_parse_and_reject_zero_and_junk() {
        assert_eq!(parse_hidden("20,10"), Ok(vec![20, 10]));
        assert_eq!(parse_hidden(" 4 "), Ok(vec![4]));
        assert!(parse_hidden("20,0").is_err());
        assert!(parse_hidden("20,,10").is_err());
        assert!(parse_hidden("a").is_err());
        assert!(parse_hidden("-3").is_err());
        assert_eq!(parse_hidden(&MAX_WIDTH.to_string()), Ok(vec![MAX_WIDTH]));
        assert!(parse_hidden(&format!("4,{}", MAX_WIDTH + 1)).is_err());
    }

    #[test]
    fn numbers_are_range_checked() {
        assert!(parse_non_negative("nan").is_err());
        assert!(parse_non_negative("-1").is_err());
        assert_eq!(parse_fraction("0.3"), Ok(0.3));
        assert!(parse_fraction("1").is_err());
        assert!(parse_seconds("0").is_err());
        assert_eq!(parse_seconds("1.5"), Ok(Duration::from_millis(1500)));
        assert!(parse_seconds("1e300").is_err());
        assert!(parse_at_least_one("0").is_err());
    }

    #[test]
    fn stdout_collects_lines_or_one_json_document() {
        let mut out = Stdout::default();
        out.line("a");
        out.line(format_args!("b {}", 1));
        assert_eq!(out.as_str(), "a\nb 1\n");
        #[derive(Serialize)]
        struct T {
            x: f64,
            y: f32,
        }
        let doc = Stdout::json(&T { x: f64::NAN, y: 0.1 }).unwrap();
        let v: serde_json::Value = serde_json::from_str(doc.as_str()).unwrap();
        assert_eq!(v, serde_json::json!({"x": null, "y": 0.1}));
        assert!(doc.as_str().contains("0.1\n") && !doc.as_str().contains("0.100000"), "f32 as its shortest form");
        let map = OrderedMap(vec![("py".to_owned(), 1), ("a0".to_owned(), 2)]);
        assert_eq!(serde_json::to_string(&map).unwrap(), r#"{"py":1,"a0":2}"#);
    }
}

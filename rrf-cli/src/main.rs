//! The `rrf` command-line tool: reference renders, training-sample
//! extraction, training, evaluation and inspection of models, and RRF
//! renders.
//!
//! ```text
//! rrf render --scene S.json [--light x,y,z]… [--intensity r,g,b] [--spp N]
//!            [--mode full|direct|indirect] [--width W --height H] [--seed s] --out IMG.{pfm,exr,png}
//! rrf render --scene S.json --model M.rrf [--gpu] [--mode full|indirect] … --out IMG
//! rrf extract --scene S.json --configs C --dirs D --spp K [--seed s] [--sphere marsaglia|cook|muller]
//!             [--light-connections on|off] --out samples.{csv,bin}
//! rrf extract --scene S.json --per-pixel (--lights N | --light x,y,z …) --spp K [--width W --height H]
//!             [--seed s] --out samples.{csv,bin}
//! rrf train --samples train.{csv,bin} --out M.rrf [--hidden 20,10] [--threshold 0.05] [--max-depth D]
//!           [--min-samples N] [--max-leaf-samples N] [--split-unfitted-above F] [--samples-per-weight N]
//!           [--split-dims px,py,…] [--view auto|keep|ignore] [--holdout lights|samples] [--min-split-lights N]
//!           [--ignore-columns vx,vy,vz] [--ensemble N] [--restarts N] [--schedule marquardt|trainlm|nielsen]
//!           [--time-budget SECONDS] [--seed s] [--report leaves.csv] [--json]
//!           (the defaults are the main job's training, rrf_train::TrainConfig::default())
//! rrf eval --model M.rrf --samples test.{csv,bin} [--out predictions.{csv,bin}] [--tanh fast|exact]
//!          [--arithmetic native|fused|separate] [--json]
//! rrf inspect M.rrf [--leaves] [--json]
//! ```
//!
//! Every failure prints one line, `error: …`, on stderr; output files are
//! written atomically and only once the work has succeeded, so a failed run
//! leaves no partial file (and an existing file at the output path as it
//! was).
//!
//! # Exit status
//!
//! | status | meaning |
//! |---|---|
//! | 0 | success |
//! | 1 | the run failed after its inputs were accepted: training failed (a fitted network the runtime model cannot hold), a render failed, writing an output file or stdout failed (a full disk), the GPU failed (no adapter, a lost device), threads could not be started |
//! | 2 | usage or input error, for the user to fix: a clap error (unknown flag, missing or invalid value), an invalid value found later (an unknown image or sample-file extension, `--split-dims` naming no column, `--mode direct` with `--model`, `--gpu` without `--model` or in a build without the `gpu` feature), an input file that cannot be read or parsed (a malformed CSV, a file that is not a model, a missing scene), a model and samples or a scene that do not fit together (other material parameters, an object without a model), an output path in a missing directory or naming an input, a network with more weights than a leaf has samples |
//!
//! The kinds are [`error::CliError`]'s `Input` (2) and `Run` (1); every
//! place that can fail chooses one.
//!
//! # JSON output
//!
//! `rrf eval`, `rrf inspect` and `rrf train` take `--json`: stdout is then
//! exactly one JSON document (pretty-printed; progress and warnings go to
//! stderr, and nothing is printed on stdout when the command fails).
//! Numbers that are not finite (a relative error of `inf` when every
//! reference is 0 and a prediction is not) are written as `null`, as
//! serde_json writes them, so the document is always valid JSON. `f32`
//! values (box bounds) are written in their shortest form that reads back to
//! the same `f32`. Paths are as given on the command line. Fields may be
//! added in later versions; those below keep their names and meanings.
//!
//! Each command's `--help` lists its document's fields (a test checks that
//! every field a document has is listed there): `rrf eval --help`,
//! `rrf inspect --help`, `rrf train --help`.
#![allow(clippy::print_stdout, clippy::print_stderr)]
// The arguments' doc comments are clap's help text, whose JSON schemas use brackets.
#![allow(rustdoc::broken_intra_doc_links)]

use std::io::Write;
use std::process::ExitCode;

use clap::error::ErrorKind;
use clap::{Parser, Subcommand};

mod common;
mod error;
mod eval;
mod inspect;
mod render;
mod trace;
mod train;

#[derive(Parser)]
#[command(
    name = "rrf",
    version,
    about = "Radiance regression functions: reference renders, training data, training, evaluation and RRF renders",
    after_help = EXIT_STATUS
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene with the path tracer (full, direct-only or indirect-only light), or with
    /// `--model` as a renderer would: direct light plus the RRF's indirect light.
    Render(render::RenderArgs),
    /// Extract training samples (x_p, v, l, n, a) -> indirect RGB into a sample file (CSV or binary).
    Extract(trace::ExtractArgs),
    /// Train a partitioned RRF (a kd-tree of small networks per object) on a sample file.
    Train(train::TrainArgs),
    /// Evaluate a model on a sample file: relative L2 error overall and per object.
    Eval(eval::EvalArgs),
    /// Describe a model file: layout, objects, leaves, weights, dropped input columns, bytes.
    Inspect(inspect::InspectArgs),
}

/// The exit statuses, as `rrf --help` ends.
const EXIT_STATUS: &str = "Exit status:
  0  success
  1  the run failed after its inputs were accepted (training or a render failed, writing an
     output file or stdout failed, the GPU failed)
  2  usage or input error: a bad flag or value, an input file that cannot be read or parsed,
     a model and samples or a scene that do not fit together, an output path in a missing
     directory, a network with more weights than a leaf has samples

Every failure prints one line `error: ...` on stderr and leaves no partial output file.
`rrf eval`, `rrf inspect` and `rrf train` take --json: one JSON document on stdout.";

/// Writes what a subcommand printed; a failure is a run-time failure.
fn print(out: &common::Stdout) -> Result<(), error::CliError> {
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_all(out.as_str().as_bytes())
        .and_then(|()| stdout.flush())
        .map_err(|e| error::CliError::run(format!("writing to stdout: {e}")))
}

/// A clap error as one line: its message without the usage and tips.
fn one_line(rendered: &str) -> String {
    let mut parts = Vec::new();
    for line in rendered.lines().map(str::trim) {
        if line.starts_with("Usage:") || line.starts_with("For more information") {
            break;
        }
        if !line.is_empty() && !line.starts_with("tip:") {
            parts.push(line);
        }
    }
    format!("{} (see --help)", parts.join(" "))
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => match e.kind() {
            ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => e.exit(),
            _ => {
                common::stderr_line(format_args!("{}", one_line(&e.render().to_string())));
                return ExitCode::from(error::CliError::INPUT_STATUS);
            }
        },
    };
    let result = match &cli.command {
        Command::Render(a) => render::run(a),
        Command::Extract(a) => trace::run_extract(a),
        Command::Train(a) => train::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Inspect(a) => inspect::run(a),
    };
    match result.and_then(|out| print(&out)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            common::stderr_line(format_args!("error: {}", e.message()));
            ExitCode::from(e.status())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::one_line;

    #[test]
    fn clap_errors_become_one_line() {
        let rendered = "error: the following required arguments were not provided:\n  --out <OUT>\n\n\
                        Usage: rrf train --samples <SAMPLES> --out <OUT>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "error: the following required arguments were not provided: --out <OUT> (see --help)"
        );
        let rendered = "error: unexpected argument '--foo' found\n\n  tip: to pass '--foo' as a value, use '-- --foo'\n\n\
                        Usage: rrf train [OPTIONS]\n";
        assert_eq!(one_line(rendered), "error: unexpected argument '--foo' found (see --help)");
    }
}

//! `rrf eval`: a model's relative L2 error on a sample file, and its
//! predictions as a sample file.

use std::path::PathBuf;
use std::time::Instant;

use clap::ValueEnum;
use rrf::rrf_core::{Arithmetic, EvalOptions, Tanh};
use rrf::{CoreError, Dataset, ErrorReport, SceneRrf};
use serde::Serialize;

use crate::common::{
    SampleFormat, Stdout, check_distinct, check_layout, check_output, load_model, path_string, read_samples,
    sample_format,
};
use crate::error::{CliError, CliResult, ResultExt};

/// The hidden layers' `tanh` at evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TanhArg {
    /// The platform's `tanhf`: the reference, what training measures its errors with.
    Exact,
    /// rrf-core's rational approximation (within 5.65e-7 of `tanh`): what a renderer uses.
    Fast,
}

/// How multiply-adds round at evaluation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ArithmeticArg {
    /// Fused where the CPU has FMA, separate elsewhere: what a loaded model does.
    Native,
    /// One rounding per multiply-add (IEEE fusedMultiplyAdd), the same bits on every CPU.
    Fused,
    /// A rounded multiply, then a rounded add: the same bits on every CPU.
    Separate,
}

impl ArithmeticArg {
    fn arithmetic(self) -> Arithmetic {
        match self {
            ArithmeticArg::Native => Arithmetic::native(),
            ArithmeticArg::Fused => Arithmetic::Fused,
            ArithmeticArg::Separate => Arithmetic::Separate,
        }
    }
}

fn arithmetic_name(a: Arithmetic) -> &'static str {
    match a {
        Arithmetic::Fused => "fused",
        Arithmetic::Separate => "separate",
    }
}

impl TanhArg {
    fn tanh(self) -> Tanh {
        match self {
            TanhArg::Exact => Tanh::Exact,
            TanhArg::Fast => Tanh::Fast,
        }
    }

    fn name(self) -> &'static str {
        match self {
            TanhArg::Exact => "exact",
            TanhArg::Fast => "fast",
        }
    }
}

#[derive(clap::Args)]
pub struct EvalArgs {
    /// Model file (from `rrf train`).
    #[arg(long)]
    model: PathBuf,
    /// Sample file with reference rgb (CSV in the sample-file format, or its binary form).
    #[arg(long)]
    samples: PathBuf,
    /// Write the predictions as a sample file (the same inputs and object ids, the model's rgb),
    /// atomically: `.csv` (every number in the shortest form that reads back to the same f32) or
    /// `.bin` (the binary form).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The hidden layers' tanh: `fast` is what a renderer evaluates (the default of a loaded
    /// model), `exact` the platform's tanhf (what training measures leaf errors with).
    #[arg(long, value_enum, default_value_t = TanhArg::Fast)]
    tanh: TanhArg,
    /// How multiply-adds round: `native` (fused where the CPU has FMA, the default of a loaded
    /// model), `fused` or `separate`; `--tanh exact --arithmetic separate` is the reference
    /// evaluation, the same bits on every machine with the same C library.
    #[arg(long, value_enum, default_value_t = ArithmeticArg::Native)]
    arithmetic: ArithmeticArg,
    /// Print one JSON document on stdout instead of text (its fields with --help).
    ///
    /// Fields:
    ///
    ///   samples            number of samples evaluated
    ///   relative_l2_error  sqrt(Σ|ŷ−y|²)/sqrt(Σ|y|²) over all of them
    ///   objects            [{object: id, samples: n, relative_l2_error: x}], by increasing id
    ///   tanh               "fast" or "exact" (--tanh)
    ///   arithmetic         "fused" or "separate" (--arithmetic, native resolved)
    ///   seconds            wall time of the predictions (one thread)
    ///   predictions        the --out path, or null
    ///
    /// An error that is not finite (every reference 0, some prediction not) is null.
    #[arg(long, verbatim_doc_comment)]
    json: bool,
}

/// The `--json` document of `rrf eval`.
#[derive(Serialize)]
struct EvalJson {
    samples: usize,
    relative_l2_error: f64,
    objects: Vec<ObjectError>,
    tanh: &'static str,
    arithmetic: &'static str,
    seconds: f64,
    predictions: Option<String>,
}

#[derive(Serialize)]
struct ObjectError {
    object: u32,
    samples: usize,
    relative_l2_error: f64,
}

/// `data` with its rgb replaced by `rgb`.
fn with_rgb(data: &Dataset, rgb: &[glam::Vec3]) -> CliResult<Dataset> {
    let inputs = data.input_columns().iter().map(|c| c.to_vec()).collect();
    let targets = [0, 1, 2].map(|c| rgb.iter().map(|p| p[c]).collect());
    Dataset::from_columns(data.layout(), inputs, targets, data.objects().map(<[u32]>::to_vec))
        .map_err(|e| CliError::run(format!("predictions: {e}")))
}

/// The model evaluating with `tanh` in `arithmetic`.
fn with_options(model: SceneRrf, tanh: Tanh, arithmetic: Arithmetic) -> SceneRrf {
    model.with_options(EvalOptions { tanh, arithmetic, ..EvalOptions::default() })
}

pub fn run(a: &EvalArgs) -> CliResult<Stdout> {
    if let Some(out) = &a.out {
        check_output("--out", out)?;
        sample_format(out)?;
        check_distinct(("--out", out), ("--samples", &a.samples))?;
        check_distinct(("--out", out), ("--model", &a.model))?;
    }
    let arithmetic = a.arithmetic.arithmetic();
    let model = with_options(load_model(&a.model)?, a.tanh.tanh(), arithmetic);
    let data = read_samples(&a.samples)?;
    check_layout(&a.samples, data.layout(), &a.model, model.layout())?;
    let start = Instant::now();
    // A sample of an object the model lacks, or another layout: the model
    // and the samples do not fit together.
    let predicted = model.predict(&data).map_err(|e| {
        let message = format!("{}: {e}", a.samples.display());
        match e {
            CoreError::UnknownObject { .. } | CoreError::DimensionMismatch { .. } => CliError::input(message),
            _ => CliError::run(message),
        }
    })?;
    let seconds = start.elapsed().as_secs_f64();
    let mut errors = ErrorReport::default();
    for (i, &p) in predicted.iter().enumerate() {
        if let Some(reference) = data.target_rgb(i) {
            errors.add(data.object(i), p, reference);
        }
    }
    if let Some(out) = &a.out {
        let predictions = with_rgb(&data, &predicted)?;
        match sample_format(out)? {
            SampleFormat::Csv => predictions.write_csv(out),
            SampleFormat::Binary => predictions.save_bin(out),
        }
        .or_run()?;
    }
    if a.json {
        return Stdout::json(&EvalJson {
            samples: errors.overall.count,
            relative_l2_error: errors.overall.value(),
            objects: errors
                .per_object
                .iter()
                .map(|(&object, e)| ObjectError { object, samples: e.count, relative_l2_error: e.value() })
                .collect(),
            tanh: a.tanh.name(),
            arithmetic: arithmetic_name(arithmetic),
            seconds,
            predictions: a.out.as_deref().map(path_string),
        });
    }
    let mut out = Stdout::default();
    out.line(format_args!("relative_l2_error: {:.6} ({} samples)", errors.overall.value(), errors.overall.count));
    for (id, e) in &errors.per_object {
        out.line(format_args!("object {id}: relative_l2_error: {:.6} ({} samples)", e.value(), e.count));
    }
    out.line(format_args!(
        "evaluated {} samples in {:.3} ms ({:.1} ns per sample, one thread, {} tanh, {} multiply-adds)",
        data.len(),
        1e3 * seconds,
        1e9 * seconds / data.len() as f64,
        a.tanh.name(),
        arithmetic_name(arithmetic)
    ));
    if let Some(path) = &a.out {
        out.line(format_args!("{}: {} predictions", path.display(), data.len()));
    }
    Ok(out)
}

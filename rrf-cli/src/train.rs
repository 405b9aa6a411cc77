//! `rrf train`: a sample file in, a partitioned model file out.

use std::collections::BTreeMap;
use std::fmt;
use std::path::PathBuf;
use std::time::Duration;

use clap::ValueEnum;
use rrf::rrf_core::model::OutputEncoding;
use rrf::rrf_kdtree::{BuildConfig, BuildError};
use rrf::rrf_train::Schedule;
use rrf::rrf_train::ViewInput;
use rrf::rrf_train::mlp::{Holdout, MlpTrainer, Refit, TrainWarning};
use rrf::{Dataset, LeafRow, Mlp, SceneRrf, TrainConfig, TrainError, TrainReport, train_scene};
use serde::Serialize;

use crate::common::{
    Stdout, ThreadArgs, check_distinct, check_output, parse_at_least_one, parse_fraction, parse_hidden,
    parse_non_negative, parse_seconds, path_string, progress_bar, read_samples, spinner,
};
use crate::error::{CliError, CliResult, ResultExt};

/// Hidden layer widths, shown as `20,10`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Widths(pub Vec<usize>);

impl fmt::Display for Widths {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let parts: Vec<String> = self.0.iter().map(usize::to_string).collect();
        f.write_str(&parts.join(","))
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ScheduleArg {
    /// Marquardt (1963): try λ/ν, then λ, else raise λ by ν = 10.
    Marquardt,
    /// MATLAB trainlm's μ factors: ×0.1 after success, ×10 after failure.
    Trainlm,
    /// Nielsen (1999): λ from the gain ratio.
    Nielsen,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum HoldoutArg {
    /// Whole lights where each light has many samples (16 or more on average: a few lights seen
    /// at many points), random samples where lights are many with a few samples each.
    Auto,
    /// Whole light positions: the validation error measures lights the fit has not seen.
    Lights,
    /// Samples drawn at random.
    Samples,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum RefitArg {
    /// Where the validation held whole lights out (a few lights: the kept network then learns
    /// from all of them).
    Lights,
    /// Never: the validation samples stay out of the kept weights.
    Never,
    /// After every fit with validation samples.
    Always,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum EncodingArg {
    /// The networks fit the cube root of the radiance and the model cubes their outputs (needs
    /// targets >= 0).
    Cbrt,
    /// The square root, squared back (needs targets >= 0).
    Sqrt,
    /// The networks fit the radiance itself (for targets that may be negative).
    Linear,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum ViewArg {
    /// The direction toward the eye where every sample was seen from one; else left out when every
    /// material parameter is a diffuse albedo (a Lambertian scene).
    Auto,
    /// Always read.
    Keep,
    /// Always left out.
    Ignore,
}

/// Every default below is `rrf_train::TrainConfig::default()`, the main job's tuned settings
/// (docs/experiments.md), so that training a user's samples gets the main job's quality.
#[derive(clap::Args)]
pub struct TrainArgs {
    /// Sample file: CSV in the sample-file format (`object?,px,…,nz,a0,…,r,g,b`) from `rrf extract` or any
    /// renderer, or its binary form.
    #[arg(long)]
    samples: PathBuf,
    /// Output model file, written atomically once training has succeeded.
    #[arg(long)]
    out: PathBuf,
    /// Hidden layer widths of every leaf network.
    #[arg(long, value_name = "WIDTHS", value_parser = |s: &str| parse_hidden(s).map(Widths),
          default_value_t = Widths(Mlp::DEFAULT_HIDDEN.to_vec()))]
    hidden: Widths,
    /// A leaf stops splitting when its training and validation relative L2 errors are both below this.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_non_negative, default_value_t = TrainConfig::default().build.error_threshold)]
    threshold: f64,
    /// Deepest kd-tree split level (0: one network per object).
    #[arg(long, default_value_t = TrainConfig::default().build.max_depth)]
    max_depth: usize,
    /// Fewest samples a leaf may have [default: --samples-per-weight × the weights of a leaf network
    /// that reads every input].
    #[arg(long, value_parser = parse_at_least_one)]
    min_samples: Option<usize>,
    /// Nodes with more samples than this are split without being fitted (their fits are wasted
    /// when targets are too noisy for nodes that large to reach --threshold) [default:
    /// --split-unfitted-above × the minimum leaf size].
    #[arg(long, value_parser = parse_at_least_one)]
    max_leaf_samples: Option<usize>,
    /// Without --max-leaf-samples, nodes above this many times the minimum leaf size are split
    /// unfitted (nodes that large never reached the threshold in the main job); 0 fits every node.
    #[arg(long, default_value_t = TrainConfig::default().split_unfitted_above.unwrap_or(0))]
    split_unfitted_above: usize,
    /// Samples per network weight for the default --min-samples.
    #[arg(long, value_parser = parse_at_least_one, default_value_t = TrainConfig::default().samples_per_weight)]
    samples_per_weight: usize,
    /// Input columns the kd-tree may split, by sample-file name (surface position, light position and
    /// normal: a block's faces get leaves of their own) [default: px,py,pz,lx,ly,lz,nx,ny,nz].
    #[arg(long, value_name = "COLUMNS", value_delimiter = ',')]
    split_dims: Option<Vec<String>>,
    /// Input columns the model must not depend on, by sample-file name (overrides --view)
    /// [default: none]
    #[arg(long, value_name = "COLUMNS", value_delimiter = ',')]
    ignore_columns: Option<Vec<String>>,
    /// Whether the networks read the view direction vx,vy,vz: `auto`, where every sample was seen
    /// from one eye (per-pixel samples of one camera), reads the direction toward that eye, computed
    /// from the position, in place of the given one (the model records the eye: any camera may use
    /// it); otherwise `auto` leaves v out when every material parameter is a diffuse albedo (the
    /// radiance of a Lambertian surface does not depend on it), as the sample file's parameter
    /// meanings say.
    #[arg(long, value_enum, default_value_t = ViewArg::Auto)]
    view: ViewArg,
    /// How validation samples are held out: whole light positions make early stopping and the stop
    /// rule measure lights a fit has not seen (random samples over-fit a few lights); `auto` does so
    /// where lights are few and random samples measured better where they are many.
    #[arg(long, value_enum, default_value_t = HoldoutArg::Auto)]
    holdout: HoldoutArg,
    /// When a leaf's fit is repeated on all its samples, validation ones included, for the
    /// iterations early stopping chose (the validation error reported stays the first fit's).
    #[arg(long, value_enum, default_value_t = RefitArg::Lights)]
    refit: RefitArg,
    /// What the networks fit: a root of the radiance (the model file says which, and raises the
    /// outputs back to the power) or the radiance itself.
    #[arg(long, value_enum, default_value_t = EncodingArg::Cbrt)]
    output_encoding: EncodingArg,
    /// A split on a light coordinate must leave each child at least this many distinct lights.
    #[arg(long, default_value_t = TrainConfig::default().min_split_lights)]
    min_split_lights: usize,
    /// Damping schedule of each leaf's Levenberg-Marquardt solver (the damping matrix stays the
    /// default, Marquardt's scaling).
    #[arg(long, value_enum, default_value_t = ScheduleArg::Marquardt)]
    schedule: ScheduleArg,
    /// Most Levenberg-Marquardt iterations per leaf fit [default: 60, rrf_train::DEFAULT_MAX_ITERATIONS].
    #[arg(long, value_parser = parse_at_least_one)]
    max_iterations: Option<usize>,
    /// Validation failures in a row that end a leaf fit (early stopping's patience) [default: the
    /// solver's, 6].
    #[arg(long, value_parser = parse_at_least_one)]
    max_fail: Option<usize>,
    /// Fraction of each leaf's samples held out for validation (early stopping and the stop rule).
    #[arg(long, allow_negative_numbers = true, value_parser = parse_fraction, default_value_t = 0.3)]
    validation_fraction: f64,
    /// L2 weight decay.
    #[arg(long, allow_negative_numbers = true, value_parser = parse_non_negative, default_value_t = 0.0)]
    weight_decay: f64,
    /// Initial weight draws per leaf; the best is kept.
    #[arg(long, value_parser = parse_at_least_one, default_value_t = 1)]
    restarts: usize,
    /// Networks fitted per leaf (each the best of --restarts) and averaged
    /// into one network this many times as wide: less variance against
    /// noisy targets, for this many times the training.
    #[arg(long, value_parser = parse_at_least_one, default_value_t = TrainConfig::default().leaf.ensemble())]
    ensemble: usize,
    /// Wall-clock budget of the training in seconds: once spent, nodes stop splitting and running
    /// fits stop with their best weights so far (each network of a fit still due gets 3
    /// iterations); the report says which leaves it cut short (a run that hits it is not
    /// reproducible).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true, value_parser = parse_seconds)]
    time_budget: Option<Duration>,
    /// Seed of every random choice; the same seed gives the same model on any number of threads.
    #[arg(long, default_value_t = TrainConfig::default().build.seed)]
    seed: u64,
    /// Per-leaf report (CSV: object, leaf, depth, samples, errors, LM iterations, termination, stop
    /// reason, seconds, box), written atomically.
    #[arg(long)]
    report: Option<PathBuf>,
    #[command(flatten)]
    threads: ThreadArgs,
    /// Print one JSON document on stdout instead of text, once the model (and --report) are
    /// written (its fields with --help).
    ///
    /// Fields:
    ///
    ///   samples            samples in the file (training and validation)
    ///   leaves             leaves of all objects
    ///   converged_leaves   leaves whose training and validation errors, less their targets' noise
    ///                      floor in quadrature, are both below threshold
    ///   noise_floor_leaves leaves whose validation error is within 1.25x its noise floor (limited by
    ///                      the data, not the model); 0 without variance columns
    ///   budget_cut_leaves  leaves whose fit the time budget cut short
    ///   ignored_view       whether the networks left the view direction out
    ///   view_anchor        [x, y, z]: the eye every sample was seen from, whose direction the
    ///                      networks read in place of v (--view auto), or null
    ///   threshold          --threshold
    ///   weights            network weights in the model
    ///   model_bytes        size of the model file
    ///   nodes_fitted       kd-tree nodes fitted (the leaves, and inner nodes fitted before a split)
    ///   seconds            wall time of the training
    ///   relative_l2_error  of the model on all samples of the file
    ///   objects            [{object: id, samples, leaves, converged_leaves, depth, weights,
    ///                        relative_l2_error, worst_train_error, worst_validation_error}]
    ///                      by increasing id (the worst errors are over its leaves)
    ///   stop_reasons       {reason: leaves}; reasons: Converged, MaxDepth, MinSamples, TimeBudget
    ///                      (the stop column of --report), only those that occur
    ///   few_samples_leaves leaves with fewer than 8 samples per weight
    ///                      (rrf_train::mlp::SAMPLES_PER_WEIGHT: they may over-fit)
    ///   constant_objects   [{object: id, samples}]: objects with fewer samples than a network has
    ///                      weights, given one leaf predicting the mean of their targets
    ///   model              the --out path
    ///   report             the --report path, or null
    ///
    /// A number that is not finite is null.
    #[arg(long, verbatim_doc_comment)]
    json: bool,
}

/// The `--json` document of `rrf train`.
#[derive(Serialize)]
struct TrainJson {
    samples: usize,
    leaves: usize,
    converged_leaves: usize,
    noise_floor_leaves: usize,
    budget_cut_leaves: usize,
    ignored_view: bool,
    view_anchor: Option<[f32; 3]>,
    threshold: f64,
    weights: usize,
    model_bytes: usize,
    nodes_fitted: usize,
    seconds: f64,
    relative_l2_error: f64,
    objects: Vec<ObjectJson>,
    stop_reasons: BTreeMap<&'static str, usize>,
    few_samples_leaves: usize,
    constant_objects: Vec<ConstantJson>,
    model: String,
    report: Option<String>,
}

#[derive(Serialize)]
struct ConstantJson {
    object: u32,
    samples: usize,
}

#[derive(Serialize)]
struct ObjectJson {
    object: u32,
    samples: usize,
    leaves: usize,
    converged_leaves: usize,
    depth: usize,
    weights: usize,
    relative_l2_error: f64,
    worst_train_error: f64,
    worst_validation_error: f64,
}

/// Whether a training error is the user's to fix (exit status 2): the
/// settings are invalid, or the data cannot support the network asked for
/// (fewer samples in a leaf than its network has weights; the message says
/// how many; a negative target under the square-root encoding). Anything else failed while training ran on accepted inputs
/// (exit status 1): a fitted network that the runtime model cannot hold
/// (weights beyond f32, outputs beyond rrf-core's bound), numbers that
/// became non-finite, an inconsistent model.
fn is_input_error(e: &TrainError) -> bool {
    match e {
        TrainError::InvalidParameter { .. }
        | TrainError::TooFewSamples { .. }
        | TrainError::UnencodableTarget { .. } => true,
        TrainError::Build { source, .. } => match source.as_ref() {
            BuildError::Config { .. } | BuildError::Tree(_) => true,
            BuildError::Fit { source, .. } => is_input_error(source),
            _ => false,
        },
        _ => false,
    }
}

/// Trains on `pool` with a progress bar (elapsed time, ETA) of the samples
/// in finished leaves: `train_scene` reports each leaf's samples as it is
/// finished, from any thread, and they add up to `data.len()`. Returns the
/// result and where the bar ended.
fn train_with_progress(
    data: &Dataset,
    config: &TrainConfig,
    pool: &rayon::ThreadPool,
    label: &str,
) -> (Result<(SceneRrf, TrainReport), TrainError>, u64) {
    let bar = progress_bar(data.len() as u64, label);
    // Leaves can take long to finish: redraw the elapsed time meanwhile.
    bar.enable_steady_tick(Duration::from_millis(500));
    let result = pool.install(|| train_scene(data, config, &|n| bar.inc(n as u64)));
    bar.finish_and_clear();
    (result, bar.position())
}

impl TrainArgs {
    /// The training configuration, with the split columns resolved against
    /// the dataset's layout.
    fn config(&self, data: &Dataset) -> CliResult<TrainConfig> {
        let defaults = TrainConfig::default();
        let layout = data.layout();
        let columns = |flag: &str, names: &[String]| -> CliResult<Vec<usize>> {
            names
                .iter()
                .map(|n| {
                    layout.column_index(n.trim()).ok_or_else(|| {
                        let last = layout.column_name(layout.dim() - 1).unwrap_or_default();
                        CliError::input(format!(
                            "{flag}: {n:?} is not an input column of {} (px,py,pz,vx,…,nz,a0..{last})",
                            self.samples.display()
                        ))
                    })
                })
                .collect()
        };
        let split_dims = match &self.split_dims {
            None => defaults.build.split_dims.clone(),
            Some(names) => columns("--split-dims", names)?,
        };
        let ignored = match &self.ignore_columns {
            None => Vec::new(),
            Some(names) => columns("--ignore-columns", names)?,
        };
        let schedule = match self.schedule {
            ScheduleArg::Marquardt => Schedule::default(),
            ScheduleArg::Trainlm => Schedule::TRAINLM,
            ScheduleArg::Nielsen => Schedule::Nielsen,
        };
        let mut solver = defaults.leaf.solver().clone().with_schedule(schedule);
        if let Some(n) = self.max_iterations {
            solver = solver.with_max_iterations(n);
        }
        if let Some(n) = self.max_fail {
            solver = solver.with_max_fail(n);
        }
        Ok(TrainConfig {
            split_unfitted_above: (self.split_unfitted_above > 0).then_some(self.split_unfitted_above),
            min_split_lights: self.min_split_lights,
            view: match self.view {
                ViewArg::Auto => ViewInput::Auto,
                ViewArg::Keep => ViewInput::Keep,
                ViewArg::Ignore => ViewInput::Ignore,
            },
            build: BuildConfig {
                error_threshold: self.threshold,
                max_depth: self.max_depth,
                min_samples: self.min_samples,
                max_leaf_samples: self.max_leaf_samples,
                split_dims,
                time_budget: self.time_budget,
                seed: self.seed,
                ..BuildConfig::default()
            },
            leaf: MlpTrainer::new()
                .with_hidden(&self.hidden.0)
                .with_solver(solver)
                .with_validation_fraction(self.validation_fraction)
                .with_weight_decay(self.weight_decay)
                .with_restarts(self.restarts)
                .with_ensemble(self.ensemble)
                .with_holdout(match self.holdout {
                    HoldoutArg::Auto => Holdout::Auto,
                    HoldoutArg::Lights => Holdout::Lights,
                    HoldoutArg::Samples => Holdout::Samples,
                })
                .with_refit(match self.refit {
                    RefitArg::Lights => Refit::Lights,
                    RefitArg::Never => Refit::Never,
                    RefitArg::Always => Refit::Always,
                })
                .with_output_encoding(match self.output_encoding {
                    EncodingArg::Cbrt => OutputEncoding::Cbrt,
                    EncodingArg::Sqrt => OutputEncoding::Sqrt,
                    EncodingArg::Linear => OutputEncoding::Linear,
                })
                .with_ignored_inputs(ignored),
            samples_per_weight: self.samples_per_weight,
        })
    }
}

pub fn run(a: &TrainArgs) -> CliResult<Stdout> {
    check_output("--out", &a.out)?;
    check_distinct(("--out", &a.out), ("--samples", &a.samples))?;
    if let Some(report) = &a.report {
        check_output("--report", report)?;
        check_distinct(("--report", report), ("--out", &a.out))?;
        check_distinct(("--report", report), ("--samples", &a.samples))?;
    }
    let reading = spinner(format!("reading {}", a.samples.display()));
    let data = read_samples(&a.samples);
    reading.finish_and_clear();
    let data = data?;
    let config = a.config(&data)?;
    let objects = data.indices_by_object().len();
    let pool = a.threads.pool()?;
    let budget = a.time_budget.map_or(String::new(), |b| format!(", time budget {:.0} s", b.as_secs_f64()));
    let label = format!(
        "training {objects} objects, hidden {}, {} threads{budget} (samples in finished leaves)",
        a.hidden,
        pool.current_num_threads()
    );
    let (result, _) = train_with_progress(&data, &config, &pool, &label);
    let (model, report) = result.map_err(|e| {
        let message = format!("{}: {e}", a.samples.display());
        if is_input_error(&e) { CliError::input(message) } else { CliError::run(message) }
    })?;
    let errors = model.evaluate(&data).or_run()?;
    model.save(&a.out).or_run()?;
    if let Some(path) = &a.report {
        report
            .write_csv(path)
            .map_err(|e| CliError::run(format!("{e} (the model was saved to {})", a.out.display())))?;
    }
    let few = report.leaves.iter().filter(|l| l.warnings.iter().any(|w| matches!(w, TrainWarning::FewSamples { .. })));
    let few = few.count();
    if few > 0 {
        crate::common::stderr_line(format_args!(
            "warning: {few} leaves have fewer than {} samples per weight and may over-fit",
            rrf::rrf_train::mlp::SAMPLES_PER_WEIGHT
        ));
    }

    let mut by_object: BTreeMap<u32, Vec<&LeafRow>> = BTreeMap::new();
    for leaf in &report.leaves {
        by_object.entry(leaf.object).or_default().push(leaf);
    }
    let mut stops: BTreeMap<&'static str, usize> = BTreeMap::new();
    for leaf in &report.leaves {
        *stops.entry(leaf.stop.name()).or_default() += 1;
    }
    let mut object_rows = Vec::new();
    for (id, rrf) in model.objects() {
        let leaves = by_object.get(&id).map_or(&[][..], Vec::as_slice);
        let worst = |f: fn(&LeafRow) -> f64| leaves.iter().map(|l| f(l)).fold(0.0, f64::max);
        object_rows.push(ObjectJson {
            object: id,
            samples: leaves.iter().map(|l| l.samples).sum::<usize>()
                + report.constant_objects.iter().filter(|(o, _)| *o == id).map(|(_, n)| n).sum::<usize>(),
            leaves: rrf.tree().leaf_count(),
            converged_leaves: leaves.iter().filter(|l| l.stop.converged()).count(),
            depth: rrf.tree().depth(),
            weights: rrf.n_params(),
            relative_l2_error: errors.per_object.get(&id).map_or(0.0, |e| e.value()),
            worst_train_error: worst(|l| l.train_error),
            worst_validation_error: worst(|l| l.validation_error),
        });
    }
    if a.json {
        return Stdout::json(&TrainJson {
            samples: report.samples,
            leaves: report.leaf_count(),
            converged_leaves: report.converged_leaves(),
            noise_floor_leaves: report.leaves.iter().filter(|l| l.at_noise_floor()).count(),
            budget_cut_leaves: report.budget_cut_leaves(),
            ignored_view: report.ignored_view,
            view_anchor: report.view_anchor.map(|c| c.to_array()),
            threshold: report.error_threshold,
            weights: report.weights,
            model_bytes: report.model_bytes,
            nodes_fitted: report.nodes_fitted,
            seconds: report.wall_seconds,
            relative_l2_error: errors.overall.value(),
            objects: object_rows,
            stop_reasons: stops,
            few_samples_leaves: few,
            constant_objects: report
                .constant_objects
                .iter()
                .map(|&(object, samples)| ConstantJson { object, samples })
                .collect(),
            model: path_string(&a.out),
            report: a.report.as_deref().map(path_string),
        });
    }

    let mut out = Stdout::default();
    out.line(report.summary());
    for o in &object_rows {
        if report.constant_objects.iter().any(|(id, _)| *id == o.object) {
            out.line(format_args!(
                "object {}: too few samples for a network ({}): one leaf predicting their mean; relative_l2_error: {:.4}",
                o.object, o.samples, o.relative_l2_error
            ));
            continue;
        }
        out.line(format_args!(
            "object {}: {} leaves ({} below {}), depth {}, {} weights, {} samples; worst leaf: train {:.4}, \
             validation {:.4}; relative_l2_error: {:.4}",
            o.object,
            o.leaves,
            o.converged_leaves,
            a.threshold,
            o.depth,
            o.weights,
            o.samples,
            o.worst_train_error,
            o.worst_validation_error,
            o.relative_l2_error
        ));
    }
    let stops: Vec<String> = stops.iter().map(|(k, n)| format!("{k} {n}")).collect();
    out.line(format_args!("leaves stopped by: {}", stops.join(", ")));
    out.line(format_args!(
        "relative_l2_error: {:.6} (all {} training and validation samples)",
        errors.overall.value(),
        data.len()
    ));
    out.line(format_args!("{}: {} bytes", a.out.display(), report.model_bytes));
    if let Some(path) = &a.report {
        out.line(format_args!("{}: {} leaves", path.display(), report.leaf_count()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use rrf::glam::Vec3;
    use rrf::{Layout, Sample};

    use super::*;

    #[test]
    fn the_training_bar_ends_at_every_sample() {
        let mut data = Dataset::new(Layout::new(1).unwrap(), true);
        for object in 0..2u32 {
            for i in 0..150 {
                let x = i as f32 / 75.0 - 1.0;
                let rgb = Vec3::splat(0.1 + 0.05 * x * x);
                let s = Sample {
                    object,
                    x_p: Vec3::new(x, 0.0, 0.3 * x),
                    v: Vec3::Y,
                    l: Vec3::Y,
                    n: Vec3::Y,
                    a: vec![0.5],
                    rgb,
                    var: None,
                };
                data.push(&s).unwrap();
            }
        }
        let mut config = TrainConfig::default();
        config.leaf = config.leaf.with_hidden(&[2]);
        config.build.min_samples = Some(40);
        config.build.max_depth = 1;
        config.build.error_threshold = 0.0;
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let (result, position) = train_with_progress(&data, &config, &pool, "test");
        let (_, report) = result.unwrap();
        assert_eq!(report.leaf_count(), 4, "every object split once");
        assert_eq!(position, data.len() as u64);
    }
}

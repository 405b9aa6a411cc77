//! `rrf inspect`: what a model file holds.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rrf::rrf_core::model::{LeafStats, OutputEncoding};
use rrf::rrf_kdtree::LeafInfo;
use rrf::{Layout, Leaf, Rrf};
use serde::Serialize;

use crate::common::{OrderedMap, Stdout, load_model, path_string};
use crate::error::{CliError, CliResult};

#[derive(clap::Args)]
pub struct InspectArgs {
    /// Model file (from `rrf train`).
    model: PathBuf,
    /// Also list every leaf: depth, inputs, weights, dropped columns, the box of its split sides and, when the model
    /// records them, its training statistics: training and validation errors, noise floor, why it was not split,
    /// samples.
    #[arg(long)]
    leaves: bool,
    /// Print one JSON document on stdout instead of text (its fields with --help).
    ///
    /// Fields:
    ///
    ///   file             the model path as given
    ///   bytes            its size
    ///   layout           {n_p: material parameters, inputs: [column names, in input order],
    ///                     params: [{name, meaning}] of the material parameters a0.. (meaning "" when
    ///                     the model does not say)}
    ///   leaves, weights  totals over all objects
    ///   dropped_columns  {column: number of leaves (of all objects) that do not read it}
    ///   objects          [{object: id, name: the object's name or null, leaves, depth: deepest leaf, weights,
    ///                      hidden: [{widths: [hidden layer widths], leaves: how many have them}],
    ///                      dropped_columns: {column: number of its leaves that do not read it},
    ///                      root_leaves: how many of its leaves fit a root of the radiance,
    ///                      view_anchor: [x, y, z] where its networks read the direction toward this
    ///                      point in place of the caller's v (trained on samples of one eye), else null,
    ///                      leaf_list: [...] with --leaves, else absent}], by increasing id
    ///   leaf_list        [{payload: leaf index, depth, inputs: columns read (count), weights,
    ///                      hidden: [widths], dropped_columns: [names],
    ///                      output_encoding: "linear", "sqrt" or "cbrt" (the network fits the square or
    ///                      cube root of the radiance, the model raises its outputs to the power),
    ///                      box: {column: [lo, hi]} for every column a split bounds, clipped to the
    ///                      object's training box; {} for a leaf without splits,
    ///                      and what training measured there (all null when the model does not record it):
    ///                      samples: training and validation samples together, validation_samples,
    ///                      train_error, validation_error: relative L2 errors (0.02 = 2 %; validation_error
    ///                      null when not measured), noise_floor: the relative L2 error a perfect model would
    ///                      show against the validation targets' noise (null without variance),
    ///                      stop: why the leaf was not split (e.g. "Converged", "MaxDepth", "MinSamples",
    ///                      "TimeBudget"), budget_cut: whether the time budget stopped its fit early}]
    #[arg(long, verbatim_doc_comment)]
    json: bool,
}

/// The `--json` document of `rrf inspect`.
#[derive(Serialize)]
struct InspectJson {
    file: String,
    bytes: u64,
    layout: LayoutJson,
    leaves: usize,
    weights: usize,
    dropped_columns: OrderedMap<usize>,
    objects: Vec<ObjectJson>,
}

#[derive(Serialize)]
struct LayoutJson {
    n_p: usize,
    inputs: Vec<String>,
    params: Vec<ParamJson>,
}

#[derive(Serialize)]
struct ParamJson {
    name: String,
    meaning: String,
}

#[derive(Serialize)]
struct ObjectJson {
    object: u32,
    name: Option<String>,
    leaves: usize,
    depth: usize,
    weights: usize,
    hidden: Vec<HiddenJson>,
    dropped_columns: OrderedMap<usize>,
    root_leaves: usize,
    view_anchor: Option<[f32; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    leaf_list: Option<Vec<LeafJson>>,
}

#[derive(Serialize)]
struct HiddenJson {
    widths: Vec<usize>,
    leaves: usize,
}

#[derive(Serialize)]
struct LeafJson {
    payload: usize,
    depth: usize,
    inputs: usize,
    weights: usize,
    hidden: Vec<usize>,
    dropped_columns: Vec<String>,
    output_encoding: &'static str,
    #[serde(rename = "box")]
    bounds: OrderedMap<[f32; 2]>,
    samples: Option<u64>,
    validation_samples: Option<u64>,
    train_error: Option<f64>,
    validation_error: Option<f64>,
    noise_floor: Option<f64>,
    stop: Option<String>,
    budget_cut: Option<bool>,
}

/// The dropped (constant, left out of the network's input) columns of each
/// leaf, in payload order.
fn dropped(rrf: &Rrf) -> Vec<Vec<usize>> {
    let dim = rrf.layout().dim();
    rrf.tree()
        .payloads()
        .iter()
        .map(|leaf| {
            let mut kept = vec![false; dim];
            for k in leaf.mask().kept() {
                kept[k] = true;
            }
            (0..dim).filter(|&k| !kept[k]).collect()
        })
        .collect()
}

fn name(layout: Layout, k: usize) -> String {
    layout.column_name(k).unwrap_or_else(|| format!("x{k}"))
}

/// How many of the leaves `dropped` drop each column, by column index.
fn drop_counts(dropped: &[Vec<usize>]) -> BTreeMap<usize, usize> {
    let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
    for k in dropped.iter().flatten() {
        *counts.entry(*k).or_default() += 1;
    }
    counts
}

/// The counts of [`drop_counts`] by column name, in input order.
fn named_counts(layout: Layout, dropped: &[Vec<usize>]) -> OrderedMap<usize> {
    OrderedMap(drop_counts(dropped).into_iter().map(|(k, n)| (name(layout, k), n)).collect())
}

/// `a0 3/3, lz 1/3`: how many of `leaves` leaves drop each column.
fn summarise(layout: Layout, dropped: &[Vec<usize>]) -> String {
    let counts = drop_counts(dropped);
    if counts.is_empty() {
        return "none".into();
    }
    let parts: Vec<String> =
        counts.iter().map(|(&k, &n)| format!("{} {n}/{}", name(layout, k), dropped.len())).collect();
    parts.join(", ")
}

/// How many leaves have each list of hidden widths.
fn hidden_counts(rrf: &Rrf) -> BTreeMap<Vec<usize>, usize> {
    let mut counts: BTreeMap<Vec<usize>, usize> = BTreeMap::new();
    for leaf in rrf.tree().payloads() {
        *counts.entry(leaf.mlp().hidden()).or_default() += 1;
    }
    counts
}

/// `20,10` or `20,10 (3 leaves), 8 (1 leaf)` when leaves differ.
fn hidden_summary(rrf: &Rrf) -> String {
    let counts = hidden_counts(rrf);
    let widths = |h: &[usize]| h.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    if counts.len() == 1 {
        return counts.keys().next().map_or_else(String::new, |h| widths(h));
    }
    counts.iter().map(|(h, n)| format!("{} ({n} leaves)", widths(h))).collect::<Vec<_>>().join(", ")
}

/// The sides of a leaf's cell that splits bound, clipped to the tree's
/// box: `(column, lo, hi)`.
fn split_sides(rrf: &Rrf, info: &LeafInfo) -> Vec<(usize, f32, f32)> {
    let tree = rrf.tree();
    let Some(cut) = info.cell.clip(tree.bounds()) else { return Vec::new() };
    (0..rrf.layout().dim())
        .filter(|&d| info.cell.lo[d].is_finite() || info.cell.hi[d].is_finite())
        .map(|d| (d, cut.min()[d], cut.max()[d]))
        .collect()
}

fn leaf_json(rrf: &Rrf, info: &LeafInfo, leaf: &Leaf, dropped: &[usize], stats: Option<&LeafStats>) -> LeafJson {
    let layout = rrf.layout();
    LeafJson {
        payload: info.payload,
        depth: info.depth,
        inputs: leaf.mask().len(),
        weights: leaf.mlp().n_params(),
        hidden: leaf.mlp().hidden(),
        dropped_columns: dropped.iter().map(|&k| name(layout, k)).collect(),
        output_encoding: encoding_name(leaf.output_encoding()),
        bounds: OrderedMap(split_sides(rrf, info).into_iter().map(|(d, lo, hi)| (name(layout, d), [lo, hi])).collect()),
        samples: stats.map(|s| s.samples),
        validation_samples: stats.map(|s| s.validation_samples),
        train_error: stats.map(|s| s.train_error),
        validation_error: stats.and_then(|s| s.validation_error),
        noise_floor: stats.and_then(|s| s.noise_floor),
        stop: stats.map(|s| s.stop.clone()),
        budget_cut: stats.map(|s| s.budget_cut),
    }
}

/// The `--json` name of an output encoding.
fn encoding_name(e: OutputEncoding) -> &'static str {
    match e {
        OutputEncoding::Sqrt => "sqrt",
        OutputEncoding::Cbrt => "cbrt",
        _ => "linear",
    }
}

/// How many of an object's leaves fit a root of the radiance.
fn root_leaves(rrf: &Rrf) -> usize {
    rrf.tree().payloads().iter().filter(|l| l.output_encoding() != OutputEncoding::Linear).count()
}

/// The encodings of an object's leaves, for the text output.
fn encoding_summary(rrf: &Rrf) -> String {
    let mut counts = BTreeMap::<&str, usize>::new();
    for leaf in rrf.tree().payloads() {
        *counts.entry(encoding_name(leaf.output_encoding())).or_default() += 1;
    }
    match counts.len() {
        1 => counts.into_keys().next().unwrap_or_default().to_owned(),
        _ => counts.iter().map(|(k, n)| format!("{k} ×{n}")).collect::<Vec<_>>().join(" "),
    }
}

/// A relative error as a percentage, `none` when absent.
fn percent(e: Option<f64>) -> String {
    e.map_or_else(|| "none".into(), |e| format!("{:.2}%", 100.0 * e))
}

/// `, train 1.25%, validation 2.00%, noise floor 0.75%, stop Converged,
/// 1200 samples (240 validation)`: the end of a leaf's text line, empty
/// when the model has no statistics.
fn stats_text(stats: Option<&LeafStats>) -> String {
    let Some(s) = stats else { return String::new() };
    format!(
        ", train {}, validation {}, noise floor {}, stop {}{}, {} samples ({} validation)",
        percent(Some(s.train_error)),
        percent(s.validation_error),
        percent(s.noise_floor),
        s.stop,
        if s.budget_cut { " (budget cut)" } else { "" },
        s.samples,
        s.validation_samples
    )
}

pub fn run(a: &InspectArgs) -> CliResult<Stdout> {
    let model = load_model(&a.model)?;
    let bytes = std::fs::metadata(&a.model).map_err(|e| CliError::input(format!("{}: {e}", a.model.display())))?.len();
    let layout = model.layout();
    let columns: Vec<String> = (0..layout.dim()).map(|k| name(layout, k)).collect();
    let mut out = Stdout::default();
    out.line(format_args!("{}: {bytes} bytes", a.model.display()));
    out.line(format_args!("layout: n_p = {}, {} inputs: {}", layout.n_p(), layout.dim(), columns.join(",")));
    let params: Vec<String> = model
        .material_params()
        .iter()
        .map(|p| if p.meaning.is_empty() { p.name.clone() } else { format!("{} ({})", p.name, p.meaning) })
        .collect();
    out.line(format_args!(
        "material parameters: {}",
        if params.is_empty() { "none".into() } else { params.join(", ") }
    ));
    out.line(format_args!(
        "objects: {}, leaves: {}, weights: {}",
        model.objects().len(),
        model.leaf_count(),
        model.n_params()
    ));
    let mut all_dropped = Vec::new();
    let mut objects = Vec::new();
    for (id, rrf) in model.objects() {
        let tree = rrf.tree();
        let dropped = dropped(rrf);
        let named = model.object_name(id).map_or(String::new(), |n| format!(" ({n})"));
        let anchor = rrf.view_anchor().map_or(String::new(), |c| {
            let [x, y, z] = c.to_array();
            format!(", view input: the direction toward ({x}, {y}, {z}), not the caller's v")
        });
        out.line(format_args!(
            "object {id}{named}: {} leaves, depth {}, {} weights, hidden {}, outputs {}, dropped columns: {}{anchor}",
            tree.leaf_count(),
            tree.depth(),
            rrf.n_params(),
            hidden_summary(rrf),
            encoding_summary(rrf),
            summarise(layout, &dropped)
        ));
        let mut leaf_list = Vec::new();
        if a.leaves {
            let stats = model.leaf_stats(id);
            for info in tree.leaves() {
                let leaf = &tree.payloads()[info.payload];
                let stats = stats.and_then(|s| s.get(info.payload));
                leaf_list.push(leaf_json(rrf, &info, leaf, &dropped[info.payload], stats));
                let sides: Vec<String> = split_sides(rrf, &info)
                    .into_iter()
                    .map(|(d, lo, hi)| format!("{} [{lo:.4}, {hi:.4}]", name(layout, d)))
                    .collect();
                let names: Vec<String> = dropped[info.payload].iter().map(|&k| name(layout, k)).collect();
                out.line(format_args!(
                    "  leaf {}: depth {}, {} inputs, {} weights, outputs {}, dropped: {}, box: {}{}",
                    info.payload,
                    info.depth,
                    leaf.mask().len(),
                    leaf.mlp().n_params(),
                    encoding_name(leaf.output_encoding()),
                    if names.is_empty() { "none".into() } else { names.join(",") },
                    if sides.is_empty() { "the object's box".into() } else { sides.join(" ") },
                    stats_text(stats)
                ));
            }
        }
        objects.push(ObjectJson {
            object: id,
            name: model.object_name(id).map(str::to_owned),
            leaves: tree.leaf_count(),
            depth: tree.depth(),
            weights: rrf.n_params(),
            hidden: hidden_counts(rrf).into_iter().map(|(widths, leaves)| HiddenJson { widths, leaves }).collect(),
            dropped_columns: named_counts(layout, &dropped),
            root_leaves: root_leaves(rrf),
            view_anchor: rrf.view_anchor().map(|c| c.to_array()),
            leaf_list: a.leaves.then_some(leaf_list),
        });
        all_dropped.extend(dropped);
    }
    out.line(format_args!(
        "dropped columns over all {} leaves: {}",
        all_dropped.len(),
        summarise(layout, &all_dropped)
    ));
    if a.json {
        return Stdout::json(&InspectJson {
            file: path_string(&a.model),
            bytes,
            layout: LayoutJson {
                n_p: layout.n_p(),
                inputs: columns,
                params: model
                    .material_params()
                    .iter()
                    .map(|p| ParamJson { name: p.name.clone(), meaning: p.meaning.clone() })
                    .collect(),
            },
            leaves: model.leaf_count(),
            weights: model.n_params(),
            dropped_columns: named_counts(layout, &all_dropped),
            objects,
        });
    }
    Ok(out)
}

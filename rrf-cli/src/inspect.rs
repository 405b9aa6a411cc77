//! `rrf inspect`: what a model file holds.

use std::collections::BTreeMap;
use std::path::PathBuf;

use rrf::{Layout, Rrf};

use crate::common::{Stdout, load_model};
use crate::error::{CliError, CliResult};

#[derive(clap::Args)]
pub struct InspectArgs {
    /// Model file (from `rrf train`).
    model: PathBuf,
    /// Also list every leaf: depth, inputs, weights, dropped columns and the box of its split sides.
    #[arg(long)]
    leaves: bool,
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

/// `a0 3/3, lz 1/3`: how many of `leaves` leaves drop each column.
fn summarise(layout: Layout, dropped: &[Vec<usize>]) -> String {
    let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
    for k in dropped.iter().flatten() {
        *counts.entry(*k).or_default() += 1;
    }
    if counts.is_empty() {
        return "none".into();
    }
    let parts: Vec<String> =
        counts.iter().map(|(&k, &n)| format!("{} {n}/{}", name(layout, k), dropped.len())).collect();
    parts.join(", ")
}

/// `20,10` or `20,10 (3 leaves), 8 (1 leaf)` when leaves differ.
fn hidden_summary(rrf: &Rrf) -> String {
    let mut counts: BTreeMap<Vec<usize>, usize> = BTreeMap::new();
    for leaf in rrf.tree().payloads() {
        *counts.entry(leaf.mlp().hidden()).or_default() += 1;
    }
    let widths = |h: &[usize]| h.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    if counts.len() == 1 {
        return counts.keys().next().map_or_else(String::new, |h| widths(h));
    }
    counts.iter().map(|(h, n)| format!("{} ({n} leaves)", widths(h))).collect::<Vec<_>>().join(", ")
}

pub fn run(a: &InspectArgs) -> CliResult<Stdout> {
    let model = load_model(&a.model)?;
    let bytes = std::fs::metadata(&a.model).map_err(|e| CliError::input(format!("{}: {e}", a.model.display())))?.len();
    let layout = model.layout();
    let columns: Vec<String> = (0..layout.dim()).map(|k| name(layout, k)).collect();
    let mut out = Stdout::default();
    out.line(format_args!("{}: {bytes} bytes", a.model.display()));
    out.line(format_args!("layout: n_p = {}, {} inputs: {}", layout.n_p(), layout.dim(), columns.join(",")));
    out.line(format_args!(
        "objects: {}, leaves: {}, weights: {}",
        model.objects().len(),
        model.leaf_count(),
        model.n_params()
    ));
    let mut all_dropped = Vec::new();
    for (id, rrf) in model.objects() {
        let tree = rrf.tree();
        let dropped = dropped(rrf);
        out.line(format_args!(
            "object {id}: {} leaves, depth {}, {} weights, hidden {}, dropped columns: {}",
            tree.leaf_count(),
            tree.depth(),
            rrf.n_params(),
            hidden_summary(rrf),
            summarise(layout, &dropped)
        ));
        if a.leaves {
            for info in tree.leaves() {
                let leaf = &tree.payloads()[info.payload];
                let cut = info.cell.clip(tree.bounds());
                let sides: Vec<String> = (0..layout.dim())
                    .filter(|&d| info.cell.lo[d].is_finite() || info.cell.hi[d].is_finite())
                    .filter_map(|d| {
                        cut.as_ref().map(|b| format!("{} [{:.4}, {:.4}]", name(layout, d), b.min()[d], b.max()[d]))
                    })
                    .collect();
                let names: Vec<String> = dropped[info.payload].iter().map(|&k| name(layout, k)).collect();
                out.line(format_args!(
                    "  leaf {}: depth {}, {} inputs, {} weights, dropped: {}, box: {}",
                    info.payload,
                    info.depth,
                    leaf.mask().len(),
                    leaf.mlp().n_params(),
                    if names.is_empty() { "none".into() } else { names.join(",") },
                    if sides.is_empty() { "the object's box".into() } else { sides.join(" ") }
                ));
            }
        }
        all_dropped.extend(dropped);
    }
    out.line(format_args!(
        "dropped columns over all {} leaves: {}",
        all_dropped.len(),
        summarise(layout, &all_dropped)
    ));
    Ok(out)
}

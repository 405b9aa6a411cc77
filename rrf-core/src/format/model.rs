//! The model file's sections: `LAYT`, `onam`, one `OBJT` per object, one
//! `OENC` per object with a leaf whose outputs are not linear, one `VANC`
//! per object with a view anchor, and one `lsta` per object with training
//! statistics.

use rrf_kdtree::{Aabb, KdTree, Node};

use super::bytes::{Reader, Writer};
use super::{
    Activation, MODEL, TAG_LAYOUT, TAG_LEAF_STATS, TAG_OBJECT, TAG_OBJECT_NAMES, TAG_OUTPUT_ENCODING, TAG_VIEW_ANCHOR,
    at_most_one, begin, exactly_one, finish, payload, sections, shared,
};
use crate::error::FormatProblem;
use crate::layout::InputMask;
use crate::leaf::{Leaf, OutputEncoding};
use crate::minmax::MinMax;
use crate::mlp::Dense;
use crate::mlp::Mlp;
use crate::stats::{LeafStats, MAX_STOP_BYTES};
use crate::{Layout, MAX_WIDTH, Result, Rrf, SceneRrf};

/// Node kinds in `OBJT`.
const NODE_LEAF: u32 = 0;
const NODE_SPLIT: u32 = 1;
/// Size of a node record.
const NODE_BYTES: u64 = 20;

/// The flag bits of an `lsta` record: which optional values it holds, and
/// the budget cut.
const STATS_VALIDATION_ERROR: u32 = 1;
const STATS_NOISE_FLOOR: u32 = 2;
const STATS_BUDGET_CUT: u32 = 4;
const STATS_FLAGS: u32 = STATS_VALIDATION_ERROR | STATS_NOISE_FLOOR | STATS_BUDGET_CUT;
/// Offsets of the fields in an `lsta` record.
const STATS_FLAGS_AT: u64 = 16;
const STATS_VALIDATION_ERROR_AT: u64 = 28;
const STATS_NOISE_FLOOR_AT: u64 = 36;

/// The model as a format-2 file.
pub(crate) fn encode_scene(scene: &SceneRrf) -> Vec<u8> {
    let mut w = begin(MODEL);
    shared::write_layout(&mut w, scene.layout(), scene.material_params());
    shared::write_names(&mut w, scene.object_names());
    for (id, rrf) in scene.objects() {
        let at = w.begin_section(&TAG_OBJECT);
        write_object(&mut w, id, rrf);
        w.end_section(at);
    }
    for (id, rrf) in scene.objects() {
        let leaves = rrf.tree().payloads();
        if leaves.iter().any(|l| l.output_encoding() != OutputEncoding::Linear) {
            // `OENC`: `u32` object id, `u32` leaf count, one `u32` code per leaf.
            let at = w.begin_section(&TAG_OUTPUT_ENCODING);
            w.u32(id);
            w.count(leaves.len());
            for leaf in leaves {
                w.u32(leaf.output_encoding().code());
            }
            w.end_section(at);
        }
    }
    for (id, rrf) in scene.objects() {
        if let Some(anchor) = rrf.view_anchor() {
            // `VANC`: `u32` object id, the anchor's three `f32` coordinates.
            let at = w.begin_section(&TAG_VIEW_ANCHOR);
            w.u32(id);
            w.f32s(&anchor.to_array());
            w.end_section(at);
        }
    }
    for (id, stats) in scene.all_leaf_stats() {
        let at = w.begin_section(&TAG_LEAF_STATS);
        write_stats(&mut w, id, stats);
        w.end_section(at);
    }
    finish(w)
}

/// `lsta`: `u32` object id, `u32` leaf count, then one record per leaf.
fn write_stats(w: &mut Writer, id: u32, stats: &[LeafStats]) {
    w.u32(id);
    w.count(stats.len());
    for s in stats {
        w.u64(s.samples);
        w.u64(s.validation_samples);
        let mut flags = 0;
        for (set, bit) in [
            (s.validation_error.is_some(), STATS_VALIDATION_ERROR),
            (s.noise_floor.is_some(), STATS_NOISE_FLOOR),
            (s.budget_cut, STATS_BUDGET_CUT),
        ] {
            if set {
                flags |= bit;
            }
        }
        w.u32(flags);
        w.f64(s.train_error);
        // An absent value is stored as 8 zero bytes.
        w.f64(s.validation_error.unwrap_or(0.0));
        w.f64(s.noise_floor.unwrap_or(0.0));
        w.text(&s.stop);
    }
}

fn write_object(w: &mut Writer, id: u32, rrf: &Rrf) {
    let tree = rrf.tree();
    w.u32(id);
    w.count(tree.dim());
    w.f32s(tree.bounds().min());
    w.f32s(tree.bounds().max());
    w.count(tree.nodes().len());
    for node in tree.nodes() {
        match *node {
            Node::Split { dim, value, below, above } => {
                w.u32(NODE_SPLIT);
                w.u32(dim);
                w.f32(value);
                w.u32(below);
                w.u32(above);
            }
            Node::Leaf { payload } => {
                w.u32(NODE_LEAF);
                w.u32(payload);
                w.u32(0);
                w.u32(0);
                w.u32(0);
            }
        }
    }
    w.count(tree.payloads().len());
    for leaf in tree.payloads() {
        write_leaf(w, leaf);
    }
}

fn write_leaf(w: &mut Writer, leaf: &Leaf) {
    w.count(leaf.mask().len());
    for k in leaf.mask().kept() {
        w.count(k);
    }
    w.f32s(leaf.input_normalisation().xoffset());
    w.f32s(leaf.input_normalisation().gain());
    w.f32s(leaf.output_normalisation().xoffset());
    w.f32s(leaf.output_normalisation().gain());
    let layers = leaf.mlp().layers();
    w.count(layers.len());
    for (i, layer) in layers.iter().enumerate() {
        let activation = if i + 1 < layers.len() { Activation::Tanh } else { Activation::Identity };
        w.u32(activation.code());
        w.count(layer.n_in());
        w.count(layer.n_out());
        w.f32s(&layer.weights_row_major());
        w.f32s(layer.bias());
    }
}

/// A model from format-2 bytes.
pub(crate) fn decode_scene(bytes: &[u8], origin: &str) -> Result<SceneRrf> {
    let all = sections(
        MODEL,
        bytes,
        origin,
        &[TAG_LAYOUT, TAG_OBJECT_NAMES, TAG_OBJECT, TAG_OUTPUT_ENCODING, TAG_VIEW_ANCHOR, TAG_LEAF_STATS],
    )?;
    let (layout, params) = shared::read_layout(exactly_one(&all, TAG_LAYOUT, "LAYT", origin)?, origin)?;
    let names = match at_most_one(&all, TAG_OBJECT_NAMES, origin)? {
        Some(s) => shared::read_names(s, origin)?,
        None => Vec::new(),
    };
    let mut objects: Vec<(u32, Rrf)> = Vec::new();
    for (i, section) in all.iter().filter(|s| s.tag == TAG_OBJECT).enumerate() {
        let mut r = section.reader(origin, format!("OBJT #{i}"));
        let at = r.offset();
        let id = r.u32("object id")?;
        if let Some(&(last, _)) = objects.last()
            && id <= last
        {
            return Err(r.invalid(
                "object id",
                at,
                format!("object ids must increase from section to section, {id} follows {last}"),
            ));
        }
        r.section = format!("OBJT #{i} (object {id})");
        objects.push((id, read_object(&mut r, layout)?));
        r.finish()?;
    }
    read_encodings(&all, origin, layout, &mut objects)?;
    read_anchors(&all, origin, &mut objects)?;
    let mut stats: Vec<(u32, Vec<LeafStats>)> = Vec::new();
    let mut last_stats = None;
    for (i, section) in all.iter().filter(|s| s.tag == TAG_LEAF_STATS).enumerate() {
        let mut r = section.reader(origin, format!("lsta #{i}"));
        let (id, k) = object_header(&mut r, "lsta", i, &mut last_stats, &objects)?;
        let leaves = objects[k].1.tree().leaf_count();
        let count_at = r.offset();
        let count = r.u32("leaf count")?;
        if count as usize != leaves {
            return Err(r.invalid("leaf count", count_at, format!("{count}, but object {id} has {leaves} leaves")));
        }
        // `leaves` counts leaves that were read, so the reservation is bounded.
        let mut list = Vec::with_capacity(leaves);
        for leaf in 0..count {
            r.context = format!("leaf {leaf}, ");
            list.push(read_stats(&mut r)?);
        }
        r.context.clear();
        r.finish()?;
        stats.push((id, list));
    }
    // Ids increase, the layout is shared, and the metadata and the leaf
    // statistics (their objects and counts included) were validated as they
    // were read, so this does not fail.
    SceneRrf::new(layout, objects)
        .and_then(|s| s.with_object_names(names))
        .and_then(|s| s.with_material_params(params))
        .and_then(|s| stats.into_iter().try_fold(s, |s, (id, list)| s.with_leaf_stats(id, list)))
        .map_err(|e| payload(origin, e))
}

/// The object id that opens a per-object section (`OENC`, `VANC`, `lsta`),
/// validated: larger than the previous such section's (`last`, updated) and
/// naming an object with an `OBJT` section. Names the section by its object
/// from then on; returns the id and the object's index in `objects`.
fn object_header(
    r: &mut Reader<'_>,
    tag: &str,
    i: usize,
    last: &mut Option<u32>,
    objects: &[(u32, Rrf)],
) -> Result<(u32, usize)> {
    let at = r.offset();
    let id = r.u32("object id")?;
    if let Some(last) = *last
        && id <= last
    {
        return Err(r.invalid(
            "object id",
            at,
            format!("object ids must increase from section to section, {id} follows {last}"),
        ));
    }
    *last = Some(id);
    r.section = format!("{tag} #{i} (object {id})");
    let Ok(k) = objects.binary_search_by_key(&id, |(o, _)| *o) else {
        return Err(r.invalid("object id", at, format!("object {id} has no OBJT section")));
    };
    Ok((id, k))
}

/// Applies the `OENC` sections to the objects' leaves, validated (ids
/// increasing, each naming an object, one known code per leaf).
fn read_encodings(all: &[super::Section<'_>], origin: &str, layout: Layout, objects: &mut [(u32, Rrf)]) -> Result<()> {
    let mut last: Option<u32> = None;
    for (i, section) in all.iter().filter(|s| s.tag == TAG_OUTPUT_ENCODING).enumerate() {
        let mut r = section.reader(origin, format!("OENC #{i}"));
        let (id, k) = object_header(&mut r, "OENC", i, &mut last, objects)?;
        let mut tree = objects[k].1.tree().clone();
        let leaves = tree.leaf_count();
        let count_at = r.offset();
        let count = r.u32("leaf count")?;
        if count as usize != leaves {
            return Err(r.invalid("leaf count", count_at, format!("{count}, but object {id} has {leaves} leaves")));
        }
        for (j, leaf) in tree.payloads_mut().iter_mut().enumerate() {
            let at = r.offset();
            let field = format!("leaf {j} encoding");
            let code = r.u32(&field)?;
            let encoding = OutputEncoding::from_code(code).ok_or_else(|| {
                r.invalid(&field, at, format!("{code} is not 0 (linear), 1 (square root) or 2 (cube root)"))
            })?;
            *leaf = leaf.clone().with_output_encoding(encoding).map_err(|e| r.invalid(&field, at, e))?;
        }
        r.finish()?;
        objects[k].1 = Rrf::new(layout, tree).map_err(|e| payload(origin, e))?;
    }
    Ok(())
}

/// Applies the `VANC` sections to their objects, validated (ids
/// increasing, each naming an object, finite coordinates).
fn read_anchors(all: &[super::Section<'_>], origin: &str, objects: &mut [(u32, Rrf)]) -> Result<()> {
    let mut last: Option<u32> = None;
    for (i, section) in all.iter().filter(|s| s.tag == TAG_VIEW_ANCHOR).enumerate() {
        let mut r = section.reader(origin, format!("VANC #{i}"));
        let (_, k) = object_header(&mut r, "VANC", i, &mut last, objects)?;
        let at = r.offset();
        let c = r.f32s(3, "anchor")?;
        if let Some(axis) = c.iter().position(|x| !x.is_finite()) {
            return Err(r.invalid("anchor", at + 4 * axis as u64, format!("coordinate {axis} is {}", c[axis])));
        }
        r.finish()?;
        objects[k].1.set_view_anchor(Some(glam::Vec3::new(c[0], c[1], c[2]))).map_err(|e| payload(origin, e))?;
    }
    Ok(())
}

/// One `lsta` record, validated.
fn read_stats(r: &mut Reader<'_>) -> Result<LeafStats> {
    let at = r.offset();
    let samples = r.u64("samples")?;
    let validation_samples = r.u64("validation samples")?;
    let flags = r.u32("flags")?;
    let train_error = r.f64("train error")?;
    let validation_error = r.f64("validation error")?;
    let noise_floor = r.f64("noise floor")?;
    let stop = r.text(MAX_STOP_BYTES, "stop")?;
    if flags & !STATS_FLAGS != 0 {
        return Err(r.invalid("flags", at + STATS_FLAGS_AT, format!("{flags:#x}: bits 3 to 31 must be zero")));
    }
    let optional = |bit: u32, value: f64, field: &str, offset: u64| {
        if flags & bit != 0 {
            Ok(Some(value))
        } else if value.to_bits() == 0 {
            Ok(None)
        } else {
            Err(r.invalid(field, at + offset, "its flag is clear (no value), so its 8 bytes must be zero"))
        }
    };
    let stats = LeafStats {
        samples,
        validation_samples,
        train_error,
        validation_error: optional(
            STATS_VALIDATION_ERROR,
            validation_error,
            "validation error",
            STATS_VALIDATION_ERROR_AT,
        )?,
        noise_floor: optional(STATS_NOISE_FLOOR, noise_floor, "noise floor", STATS_NOISE_FLOOR_AT)?,
        stop,
        budget_cut: flags & STATS_BUDGET_CUT != 0,
    };
    stats.check().map_err(|(field, reason)| {
        let offset = match field {
            "samples" => 0,
            "validation_samples" => 8,
            "train_error" => 20,
            "validation_error" => STATS_VALIDATION_ERROR_AT,
            "noise_floor" => STATS_NOISE_FLOOR_AT,
            _ => 44,
        };
        r.invalid(&field.replace('_', " "), at + offset, reason)
    })?;
    Ok(stats)
}

fn read_object(r: &mut Reader<'_>, layout: Layout) -> Result<Rrf> {
    let at = r.offset();
    let dim = r.u32("dimension")?;
    if dim as usize != layout.dim() {
        return Err(r.invalid(
            "dimension",
            at,
            format!("{dim}, but the layout (n_p = {}) has {}", layout.n_p(), layout.dim()),
        ));
    }
    let at = r.offset();
    let min = r.f32s(u64::from(dim), "bounds min")?;
    let max = r.f32s(u64::from(dim), "bounds max")?;
    let bounds = Aabb::new(min, max).map_err(|e| r.invalid("bounds", at, e))?;
    let nodes_at = r.offset();
    let count = r.u32("node count")?;
    // Checked against the bytes left before anything is reserved.
    let records = r.u32s(u64::from(count) * (NODE_BYTES / 4), "nodes")?;
    let mut nodes = Vec::with_capacity(count as usize);
    for (i, rec) in records.chunks_exact(5).enumerate() {
        let node_at = nodes_at + 4 + i as u64 * NODE_BYTES;
        nodes.push(match rec[0] {
            NODE_SPLIT => Node::Split { dim: rec[1], value: f32::from_bits(rec[2]), below: rec[3], above: rec[4] },
            NODE_LEAF if rec[2..] == [0, 0, 0] => Node::Leaf { payload: rec[1] },
            NODE_LEAF => {
                return Err(r.invalid(&format!("node {i}"), node_at, "a leaf record's last 12 bytes must be zero"));
            }
            kind => {
                return Err(r.invalid(
                    &format!("node {i}"),
                    node_at,
                    format!("node kind {kind} is neither 0 (leaf) nor 1 (split)"),
                ));
            }
        });
    }
    let count = r.u32("leaf count")?;
    let mut leaves = Vec::new();
    for i in 0..count {
        r.context = format!("leaf {i}, ");
        leaves.push(read_leaf(r, layout)?);
    }
    r.context.clear();
    let tree = KdTree::from_nodes(bounds, nodes, leaves).map_err(|e| r.invalid("nodes", nodes_at, e))?;
    Rrf::new(layout, tree).map_err(|e| r.invalid("tree", nodes_at, e))
}

fn read_leaf(r: &mut Reader<'_>, layout: Layout) -> Result<Leaf> {
    let at = r.offset();
    let n = r.u32("kept column count")?;
    let kept = r.u32s(u64::from(n), "kept columns")?;
    let mask = InputMask::new(layout.dim(), kept.into_iter().map(|k| k as usize).collect())
        .map_err(|e| r.invalid("kept columns", at, e))?;
    let at = r.offset();
    let xoffset = r.f32s(u64::from(n), "input xoffset")?;
    let gain = r.f32s(u64::from(n), "input gain")?;
    let input = MinMax::new(xoffset, gain).map_err(|e| r.invalid("input normalisation", at, e))?;
    let at = r.offset();
    let xoffset = r.f32s(3, "output xoffset")?;
    let gain = r.f32s(3, "output gain")?;
    let output = MinMax::new(xoffset, gain).map_err(|e| r.invalid("output normalisation", at, e))?;
    let mlp_at = r.offset();
    let count = r.u32("layer count")?;
    let mut layers = Vec::new();
    for i in 0..count {
        let at = r.offset();
        let field = |name: &str| format!("layer {i} {name}");
        let code = r.u32(&field("activation"))?;
        let activation = Activation::from_code(code).ok_or_else(|| {
            r.fail(FormatProblem::UnknownActivation {
                section: r.section.clone(),
                field: format!("{}{}", r.context, field("activation")),
                offset: at,
                code,
            })
        })?;
        let expected = if i + 1 < count { Activation::Tanh } else { Activation::Identity };
        if activation != expected {
            return Err(r.invalid(
                &field("activation"),
                at,
                format!(
                    "{activation:?} on layer {i} of {count}: this version evaluates tanh hidden layers and an identity output layer"
                ),
            ));
        }
        let n_in = r.u32(&field("inputs"))?;
        let n_out = r.u32(&field("outputs"))?;
        // Checked before Dense::new, whose work grows with the widths.
        if n_in as usize > MAX_WIDTH || n_out == 0 || n_out as usize > MAX_WIDTH {
            return Err(r.invalid(
                &field("widths"),
                at + 4,
                format!("{n_in} → {n_out}: inputs must be in 0..={MAX_WIDTH}, outputs in 1..={MAX_WIDTH}"),
            ));
        }
        let weights = r.f32s(u64::from(n_in) * u64::from(n_out), &field("weights"))?;
        let bias = r.f32s(u64::from(n_out), &field("biases"))?;
        layers.push(
            Dense::new(n_in as usize, n_out as usize, weights, bias)
                .map_err(|e| r.invalid(&field("weights"), at, e))?,
        );
    }
    let mlp = Mlp::new(layers).map_err(|e| r.invalid("network", mlp_at, e))?;
    Leaf::new(mask, input, output, mlp).map_err(|e| r.invalid("leaf", mlp_at, e))
}

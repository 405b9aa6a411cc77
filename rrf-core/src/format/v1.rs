//! Format 1, read only: a 32-byte header, then a bincode-2 serde encoding of
//! what were then the internal structs.
//!
//! The structs are mirrored here, private and with exactly the old field
//! order, so that the internal types are free to change; the decoded values
//! are converted through the validating constructors, so a format-1 model is
//! as valid as a built one.
//!
//! | offset | size | field |
//! |-------:|-----:|-------|
//! | 0  | 8 | magic: `RRFMODEL` (model) or `RRFSAMPL` (samples) |
//! | 8  | 4 | format version (`u32`), 1 |
//! | 12 | 4 | `n_p` of the attribute layout (`u32`) |
//! | 16 | 8 | payload length in bytes (`u64`) |
//! | 24 | 4 | CRC-32 (IEEE, as `zlib.crc32`) of the payload (`u32`) |
//! | 28 | 4 | reserved, zero |
//! | 32 | … | payload: bincode 2 (serde), little-endian, fixed-width integers |
//!
//! In the payload, bincode's fixed-int encoding writes a struct as its
//! fields in declaration order, a `Vec` as a `u64` length then its elements,
//! an `f32` as its 4 IEEE bytes, an enum as a `u32` variant index then its
//! fields, and an `Option` as one byte (0/1) then the value. Decoding reads
//! from a slice of known length, and serde caps the memory it reserves ahead
//! for a sequence at 1 MiB whatever length a field claims.

use serde::Deserialize;
use serde::de::DeserializeOwned;

use super::payload;
use crate::crc32::crc32;
use crate::error::FormatProblem;
use crate::{CoreError, Result};

const HEADER_BYTES: usize = 32;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_little_endian().with_fixed_int_encoding()
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]])
}

/// Checks the header (magic and version already checked) and decodes the
/// payload; returns the header's `n_p` and the value.
fn decode<T: DeserializeOwned>(bytes: &[u8], origin: &str) -> Result<(u32, T)> {
    let fail = |problem| CoreError::Format { origin: origin.to_owned(), problem };
    if bytes.len() < HEADER_BYTES {
        return Err(fail(FormatProblem::TooShort { found: bytes.len() as u64, minimum: HEADER_BYTES as u64 }));
    }
    let n_p = u32_at(bytes, 12);
    let mut len = [0; 8];
    len.copy_from_slice(&bytes[16..24]);
    let expected = u64::from_le_bytes(len).saturating_add(HEADER_BYTES as u64);
    if expected != bytes.len() as u64 {
        return Err(fail(FormatProblem::Length { expected, found: bytes.len() as u64 }));
    }
    if u32_at(bytes, 28) != 0 {
        return Err(fail(FormatProblem::Reserved));
    }
    let body = &bytes[HEADER_BYTES..];
    let (stored, computed) = (u32_at(bytes, 24), crc32(body));
    if stored != computed {
        return Err(fail(FormatProblem::Checksum { stored, computed }));
    }
    let (value, used) = bincode::serde::decode_from_slice(body, config())
        .map_err(|e| fail(FormatProblem::Payload { reason: e.to_string() }))?;
    if used != body.len() {
        return Err(fail(FormatProblem::Payload {
            reason: format!("{} bytes follow the encoded value", body.len() - used),
        }));
    }
    Ok((n_p, value))
}

fn check_layout(header: u32, body: u32, origin: &str) -> Result<()> {
    if header == body {
        Ok(())
    } else {
        Err(CoreError::Format {
            origin: origin.to_owned(),
            problem: FormatProblem::LayoutMismatch { header, payload: body },
        })
    }
}

/// `SceneRrf` of format 1.
#[derive(Deserialize)]
struct Scene {
    layout: u32,
    objects: Vec<(u32, Rrf)>,
}

/// `Rrf` of format 1 (its evaluation settings were not stored).
#[derive(Deserialize)]
struct Rrf {
    layout: u32,
    tree: KdTree,
}

/// `rrf_kdtree::KdTree<Leaf>` of format 1.
#[derive(Deserialize)]
struct KdTree {
    dim: u32,
    bounds: Aabb,
    nodes: Vec<Node>,
    payloads: Vec<Leaf>,
}

/// `rrf_kdtree::Aabb` of format 1.
#[derive(Deserialize)]
struct Aabb {
    min: Vec<f32>,
    max: Vec<f32>,
}

/// `rrf_kdtree::Node` of format 1 (variant 0 split, 1 leaf).
#[derive(Deserialize)]
enum Node {
    Split { dim: u32, value: f32, below: u32, above: u32 },
    Leaf { payload: u32 },
}

/// `Leaf` of format 1.
#[derive(Deserialize)]
struct Leaf {
    mask: InputMask,
    input: MinMax,
    output: MinMax,
    mlp: Mlp,
}

/// `InputMask` of format 1.
#[derive(Deserialize)]
struct InputMask {
    dim: u16,
    kept: Vec<u16>,
}

/// `MinMax` of format 1.
#[derive(Deserialize)]
struct MinMax {
    xoffset: Vec<f32>,
    gain: Vec<f32>,
}

/// `Mlp` of format 1.
#[derive(Deserialize)]
struct Mlp {
    layers: Vec<Dense>,
}

/// `Dense` of format 1: weights input-major (`[k * n_out + j] = W[j][k]`).
#[derive(Deserialize)]
struct Dense {
    n_in: u16,
    n_out: u16,
    weights_by_input: Vec<f32>,
    bias: Vec<f32>,
}

/// `Dataset` of format 1.
#[derive(Deserialize)]
struct Dataset {
    layout: u32,
    inputs: Vec<Vec<f32>>,
    targets: [Vec<f32>; 3],
    objects: Option<Vec<u32>>,
}

fn layout(n_p: u32) -> Result<crate::Layout> {
    crate::Layout::new(n_p as usize)
}

impl Dense {
    fn convert(self) -> Result<crate::model::Dense> {
        let (n_in, n_out) = (usize::from(self.n_in), usize::from(self.n_out));
        // Transposed to the row-major order `Dense::new` takes; a wrong
        // length is passed through for `Dense::new` to report.
        let weights = if self.weights_by_input.len() == n_in * n_out {
            let mut w = Vec::with_capacity(n_in * n_out);
            for j in 0..n_out {
                w.extend((0..n_in).map(|k| self.weights_by_input[k * n_out + j]));
            }
            w
        } else {
            self.weights_by_input
        };
        crate::model::Dense::new(n_in, n_out, weights, self.bias)
    }
}

impl Leaf {
    fn convert(self) -> Result<crate::model::Leaf> {
        let mask = crate::model::InputMask::new(
            usize::from(self.mask.dim),
            self.mask.kept.into_iter().map(usize::from).collect(),
        )?;
        let input = crate::model::MinMax::new(self.input.xoffset, self.input.gain)?;
        let output = crate::model::MinMax::new(self.output.xoffset, self.output.gain)?;
        let layers = self.mlp.layers.into_iter().map(Dense::convert).collect::<Result<_>>()?;
        crate::model::Leaf::new(mask, input, output, crate::model::Mlp::new(layers)?)
    }
}

impl Rrf {
    fn convert(self) -> Result<crate::Rrf> {
        let t = self.tree;
        let bounds = rrf_kdtree::Aabb::new(t.bounds.min, t.bounds.max)?;
        let nodes = t
            .nodes
            .into_iter()
            .map(|n| match n {
                Node::Split { dim, value, below, above } => rrf_kdtree::Node::Split { dim, value, below, above },
                Node::Leaf { payload } => rrf_kdtree::Node::Leaf { payload },
            })
            .collect();
        let leaves = t.payloads.into_iter().map(Leaf::convert).collect::<Result<_>>()?;
        let tree = rrf_kdtree::KdTree::from_nodes(bounds, nodes, leaves)?;
        if tree.dim() != t.dim as usize {
            return Err(CoreError::DimensionMismatch {
                what: "kd-tree bounds".into(),
                expected: t.dim as usize,
                found: tree.dim(),
            });
        }
        crate::Rrf::new(layout(self.layout)?, tree)
    }
}

/// A model from format-1 bytes (magic and version already checked).
pub(crate) fn decode_scene_v1(bytes: &[u8], origin: &str) -> Result<crate::SceneRrf> {
    let (n_p, scene): (u32, Scene) = decode(bytes, origin)?;
    let convert = || -> Result<crate::SceneRrf> {
        let objects = scene.objects.into_iter().map(|(id, r)| Ok((id, r.convert()?))).collect::<Result<Vec<_>>>()?;
        crate::SceneRrf::new(layout(scene.layout)?, objects)
    };
    let model = convert().map_err(|e| payload(origin, e))?;
    check_layout(n_p, model.layout().n_p() as u32, origin)?;
    Ok(model)
}

/// Samples from format-1 bytes (magic and version already checked).
pub(crate) fn decode_dataset_v1(bytes: &[u8], origin: &str) -> Result<crate::data::Dataset> {
    let (n_p, d): (u32, Dataset) = decode(bytes, origin)?;
    let data = layout(d.layout)
        .and_then(|l| crate::data::Dataset::from_columns(l, d.inputs, d.targets, d.objects))
        .map_err(|e| payload(origin, e))?;
    check_layout(n_p, data.layout().n_p() as u32, origin)?;
    Ok(data)
}

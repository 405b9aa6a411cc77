//! The model as one storage buffer of `u32` words (layout in the parent
//! module's documentation, [`crate::WgslModel`]).

use rrf_kdtree::Node;

use crate::leaf::Leaf;
use crate::{CoreError, Result, SceneRrf};

/// `"RRFG"` read as a little-endian `u32`: the first word of every buffer.
pub const BUFFER_MAGIC: u32 = u32::from_le_bytes(*b"RRFG");
/// Version of the buffer layout; bumped on any change.
pub const BUFFER_VERSION: u32 = 3;
/// Words of the header.
pub(crate) const HEADER_WORDS: usize = 8;
/// Words per node in the node table.
pub(crate) const NODE_WORDS: usize = 4;
/// Words per entry of the object table.
pub(crate) const OBJECT_WORDS: usize = 2;
/// The `dim` word of a leaf node.
pub(crate) const LEAF_TAG: u32 = u32::MAX;
/// The most words a buffer may have: word indices must fit in a `u32`, and
/// no GPU binds more than 4 GiB in one storage buffer.
pub(crate) const MAX_WORDS: usize = 1 << 30;

/// What the generated source needs to know about a packed buffer.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Packed {
    pub words: Vec<u32>,
    pub objects: usize,
    pub object_table: usize,
    pub node_table: usize,
    pub nodes: usize,
    pub leaves: usize,
    /// The widest layer (inputs included) of any leaf, at least 3.
    pub max_width: usize,
    /// The deepest leaf of any tree (0 for single-leaf trees).
    pub max_depth: usize,
}

fn pad_to_vec4(words: &mut Vec<u32>) {
    words.resize(words.len().next_multiple_of(4), 0);
}

fn index(what: &str, i: usize) -> Result<u32> {
    if i < MAX_WORDS {
        Ok(i as u32)
    } else {
        Err(CoreError::InvalidModel {
            reason: format!("{what} {i} exceeds the GPU buffer limit of {MAX_WORDS} words (4 GiB)"),
        })
    }
}

/// Appends one leaf record (see the layout) and returns its word offset.
fn push_leaf(words: &mut Vec<u32>, leaf: &Leaf) -> Result<u32> {
    let start = index("leaf record offset", words.len())?;
    let n_in = leaf.mask().len();
    let layers = leaf.mlp().layers();
    words.extend_from_slice(&[n_in as u32, layers.len() as u32, leaf.output_encoding().code(), 0]);
    words.extend(leaf.mask().kept().map(|k| k as u32));
    let input = leaf.input_normalisation();
    for (&gain, &xoffset) in input.gain().iter().zip(input.xoffset()) {
        words.extend_from_slice(&[gain.to_bits(), xoffset.to_bits()]);
    }
    let output = leaf.output_normalisation();
    words.extend(output.gain().iter().map(|g| g.to_bits()));
    words.extend(output.xoffset().iter().map(|o| o.to_bits()));
    for layer in layers {
        words.extend_from_slice(&[layer.n_in() as u32, layer.n_out() as u32]);
        words.extend(layer.bias().iter().map(|b| b.to_bits()));
        words.extend((0..layer.n_out()).map(|j| {
            let [first, end] = layer.row_inputs(j);
            u32::from(first) | (u32::from(end) << 16)
        }));
        words.extend(layer.weights_row_major().iter().map(|w| w.to_bits()));
    }
    pad_to_vec4(words);
    Ok(start)
}

/// Packs every object's tree and leaves.
pub(crate) fn pack(model: &SceneRrf) -> Result<Packed> {
    let objects: Vec<_> = model.objects().collect();
    let total_nodes: usize = objects.iter().map(|(_, r)| r.tree().nodes().len()).sum();
    let object_table = HEADER_WORDS;
    let node_table = (object_table + OBJECT_WORDS * objects.len()).next_multiple_of(4);
    let first_leaf = node_table + NODE_WORDS * total_nodes;
    index("node table end", first_leaf)?;

    let mut words = vec![0u32; first_leaf];
    let (mut base, mut leaves, mut max_width, mut max_depth) = (0usize, 0usize, 3usize, 0usize);
    for (slot, (id, rrf)) in objects.iter().enumerate() {
        words[object_table + OBJECT_WORDS * slot] = *id;
        words[object_table + OBJECT_WORDS * slot + 1] = base as u32;
        let tree = rrf.tree();
        max_depth = max_depth.max(tree.depth());
        // Leaf records are appended in payload order; nodes then point to them.
        let mut record = Vec::with_capacity(tree.payloads().len());
        for leaf in tree.payloads() {
            let mlp = leaf.mlp();
            let widest = mlp.layers().iter().map(|l| l.n_out()).chain([mlp.n_in()]).max().unwrap_or(0);
            max_width = max_width.max(widest);
            record.push(push_leaf(&mut words, leaf)?);
        }
        leaves += record.len();
        for (k, node) in tree.nodes().iter().enumerate() {
            let at = node_table + NODE_WORDS * (base + k);
            let entry = match *node {
                Node::Split { dim, value, below, above } => {
                    [dim, value.to_bits(), (base + below as usize) as u32, (base + above as usize) as u32]
                }
                Node::Leaf { payload } => [LEAF_TAG, record[payload as usize], 0, 0],
            };
            words[at..at + NODE_WORDS].copy_from_slice(&entry);
        }
        base += tree.nodes().len();
    }
    let total = index("buffer length", words.len())?;
    words[..HEADER_WORDS].copy_from_slice(&[
        BUFFER_MAGIC,
        BUFFER_VERSION,
        model.layout().n_p() as u32,
        objects.len() as u32,
        object_table as u32,
        node_table as u32,
        first_leaf as u32,
        total,
    ]);
    Ok(Packed {
        words,
        objects: objects.len(),
        object_table,
        node_table,
        nodes: total_nodes,
        leaves,
        max_width,
        max_depth,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::layout::InputMask;
    use crate::minmax::MinMax;
    use crate::mlp::Mlp;
    use crate::{Layout, Rrf};
    use rrf_kdtree::Aabb;

    fn leaf(layout: Layout, kept: Vec<usize>, hidden: &[usize], seed: f32) -> Leaf {
        let n_in = kept.len();
        let mask = InputMask::new(layout.dim(), kept).unwrap();
        let input = MinMax::from_ranges(&vec![-1.0; n_in], &vec![3.0; n_in]).unwrap();
        let output = MinMax::from_ranges(&[0.0; 3], &[0.5, 1.0, 2.0]).unwrap();
        let n = Mlp::parameter_count(n_in, hidden, 3);
        let params: Vec<f32> = (0..n).map(|i| (i as f32 * seed).sin()).collect();
        Leaf::new(mask, input, output, Mlp::from_parameters(n_in, hidden, 3, &params).unwrap()).unwrap()
    }

    /// Decodes a buffer with the documented layout, as the shader does.
    fn read_leaf(words: &[u32], at: usize) -> (Vec<u32>, Vec<f32>, Vec<(u32, u32)>) {
        let f = |i: usize| f32::from_bits(words[i]);
        let (n_in, n_layers) = (words[at] as usize, words[at + 1] as usize);
        let mask = words[at + 4..at + 4 + n_in].to_vec();
        let mut norm: Vec<f32> = (0..2 * n_in + 6).map(|k| f(at + 4 + n_in + k)).collect();
        let mut cursor = at + 4 + 3 * n_in + 6;
        let mut shapes = Vec::new();
        for _ in 0..n_layers {
            let (i, o) = (words[cursor], words[cursor + 1]);
            shapes.push((i, o));
            norm.push(f(cursor + 2)); // first bias
            cursor += 2 + 2 * o as usize + (i * o) as usize;
        }
        (mask, norm, shapes)
    }

    #[test]
    fn layout_is_as_documented() {
        let layout = Layout::new(2).unwrap();
        let a = leaf(layout, vec![0, 4, 13], &[5, 4], 0.3);
        let b = leaf(layout, vec![1, 2], &[6], 0.7);
        let tree = rrf_kdtree::KdTree::from_partition(
            Aabb::new(vec![-1.0; 14], vec![1.0; 14]).unwrap(),
            rrf_kdtree::Partition::split(
                4,
                0.25,
                rrf_kdtree::Partition::Leaf(a.clone()),
                rrf_kdtree::Partition::Leaf(b),
            ),
        )
        .unwrap();
        let two = Rrf::new(layout, tree).unwrap();
        let one = Rrf::single(layout, Aabb::new(vec![-1.0; 14], vec![1.0; 14]).unwrap(), a.clone()).unwrap();
        let scene = SceneRrf::new(layout, [(7, two), (2, one)]).unwrap();
        let p = pack(&scene).unwrap();
        let w = &p.words;
        assert_eq!(w[..8], [BUFFER_MAGIC, BUFFER_VERSION, 2, 2, 8, 12, p.node_table as u32 + 16, w.len() as u32]);
        assert_eq!(w.len() % 4, 0, "16-byte multiple");
        assert_eq!((p.objects, p.nodes, p.leaves, p.max_width, p.max_depth), (2, 4, 3, 6, 1));
        // Objects sorted by id; object 2 (one node) first, then object 7's root at node 1.
        assert_eq!(w[8..12], [2, 0, 7, 1]);
        let node = |k: usize| &w[12 + 4 * k..16 + 4 * k];
        assert_eq!(node(0)[0], LEAF_TAG);
        assert_eq!(node(1), [4, 0.25f32.to_bits(), 2, 3]);
        assert_eq!((node(2)[0], node(3)[0]), (LEAF_TAG, LEAF_TAG));
        for k in [0, 2, 3] {
            assert_eq!(node(k)[1] % 4, 0, "leaf records start on a vec4");
        }
        let (mask, norm, shapes) = read_leaf(w, node(2)[1] as usize);
        assert_eq!(mask, [0, 4, 13]);
        assert_eq!(shapes, [(3, 5), (5, 4), (4, 3)]);
        let input = a.input_normalisation();
        assert_eq!(norm[..2], [input.gain()[0], input.xoffset()[0]]);
        assert_eq!(norm[6..9], a.output_normalisation().gain()[..]);
        assert_eq!(norm[9..12], a.output_normalisation().xoffset()[..]);
        assert_eq!(norm[12], a.mlp().layers()[0].bias()[0]);
        let (mask, _, shapes) = read_leaf(w, node(3)[1] as usize);
        assert_eq!((mask, shapes), (vec![1, 2], vec![(2, 6), (6, 3)]));
        // The biases are followed by each row's input span, first | end << 16
        // (row 0's first weight is sin(0) = 0, so it reads inputs 1..3; the
        // other rows all 3), then the weights, row-major.
        let at = node(0)[1] as usize + 4 + 3 * 3 + 6;
        assert_eq!(w[at + 2 + 5..at + 2 + 10], [1 | 3 << 16, 3 << 16, 3 << 16, 3 << 16, 3 << 16]);
        assert_eq!(f32::from_bits(w[at + 2 + 10]), a.mlp().layers()[0].weights_row_major()[0]);
        assert_eq!(f32::from_bits(w[at + 2 + 10 + 1]), a.mlp().layers()[0].weight(0, 1).unwrap());
    }

    #[test]
    fn an_empty_scene_packs_to_a_header() {
        let scene = SceneRrf::new(Layout::new(0).unwrap(), []).unwrap();
        let p = pack(&scene).unwrap();
        assert_eq!(p.words, [BUFFER_MAGIC, BUFFER_VERSION, 0, 0, 8, 8, 8, 8]);
    }
}

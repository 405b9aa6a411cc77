//! Serialisation round trips, and deserialisation validating like the
//! constructors do.

use proptest::prelude::*;
use rrf_kdtree::{Aabb, KdTree, KdTreeError, Node, Partition};
use serde::Serialize;

fn config() -> impl bincode::config::Config {
    bincode::config::standard().with_fixed_int_encoding()
}

fn encode<T: Serialize>(v: &T) -> Vec<u8> {
    bincode::serde::encode_to_vec(v, config()).unwrap()
}

fn decode(bytes: &[u8]) -> Result<KdTree<u16>, bincode::error::DecodeError> {
    bincode::serde::decode_from_slice(bytes, config()).map(|(t, _)| t)
}

fn sample_tree() -> KdTree<u16> {
    let b = Aabb::new(vec![-1.0, 0.0], vec![1.0, 2.0]).unwrap();
    KdTree::from_partition(
        b,
        Partition::split(
            1,
            1.0,
            Partition::Leaf(7),
            Partition::split(0, -0.25, Partition::Leaf(8), Partition::Leaf(9)),
        ),
    )
    .unwrap()
}

#[test]
fn round_trip_is_exact() {
    let t = sample_tree();
    assert_eq!(decode(&encode(&t)).unwrap(), t);
}

/// The raw shape of the serialised tree, used to write invalid trees.
#[derive(Serialize)]
struct RawTree {
    dim: u32,
    bounds: RawBox,
    nodes: Vec<Node>,
    payloads: Vec<u16>,
}
#[derive(Serialize)]
struct RawBox {
    min: Vec<f32>,
    max: Vec<f32>,
}

fn raw(nodes: Vec<Node>, payloads: Vec<u16>) -> RawTree {
    RawTree { dim: 2, bounds: RawBox { min: vec![0.0, 0.0], max: vec![1.0, 1.0] }, nodes, payloads }
}

#[test]
fn invalid_serialised_trees_are_rejected() {
    let cyclic = raw(vec![Node::Split { dim: 0, value: 0.5, below: 1, above: 0 }, Node::Leaf { payload: 0 }], vec![1]);
    let err = decode(&encode(&cyclic)).unwrap_err().to_string();
    assert!(err.contains("node 0"), "{err}");

    let mut bad_box = raw(vec![Node::Leaf { payload: 0 }], vec![1]);
    bad_box.bounds.max[1] = -1.0;
    let err = decode(&encode(&bad_box)).unwrap_err().to_string();
    assert!(err.contains("axis 1"), "{err}");

    let mut bad_dim = raw(vec![Node::Leaf { payload: 0 }], vec![1]);
    bad_dim.dim = 3;
    assert!(decode(&encode(&bad_dim)).is_err());

    let out_of_range = raw(vec![Node::Leaf { payload: 4 }], vec![1]);
    let err = decode(&encode(&out_of_range)).unwrap_err().to_string();
    assert!(err.contains("out of range"), "{err}");
    let _ = KdTreeError::ZeroDimension; // the error type is public
}

proptest! {
    #[test]
    fn corrupted_bytes_never_panic(flips in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 1..8)) {
        let mut bytes = encode(&sample_tree());
        for (i, x) in flips {
            let i = i.index(bytes.len());
            bytes[i] ^= x;
        }
        // Either a valid tree or an error; lookups on a decoded tree work.
        if let Ok(t) = decode(&bytes) {
            let _ = t.find(&vec![0.5; t.dim()]);
            prop_assert_eq!(t.leaves().len(), t.leaf_count());
        }
    }
}

/// Every truncation of a serialised tree is an error (all lengths, so no
/// sampling and no rejected cases).
#[test]
fn truncations_are_errors() {
    let bytes = encode(&sample_tree());
    for len in 0..bytes.len() {
        assert!(decode(&bytes[..len]).is_err(), "truncated to {len} of {} bytes", bytes.len());
    }
}

//! `KdTree::find` (and `find_indices_by`) against a linear scan over the leaf cells, on random trees
//! and points that include ties, points outside the root box, infinities and
//! NaN.

use proptest::prelude::*;
use rrf_kdtree::{Aabb, KdTree, Partition};

const DIM: usize = 3;

/// Coordinates on a coarse grid so that points often land exactly on splits.
fn grid_value() -> impl Strategy<Value = f32> {
    (-4i32..=8).prop_map(|k| k as f32 * 0.25)
}

fn partition() -> impl Strategy<Value = Partition<()>> {
    let leaf = Just(Partition::Leaf(()));
    leaf.prop_recursive(8, 64, 2, |inner| {
        (0..DIM, grid_value(), inner.clone(), inner)
            .prop_map(|(d, v, below, above)| Partition::split(d, v, below, above))
    })
}

fn coordinate() -> impl Strategy<Value = f32> {
    prop_oneof![
        4 => grid_value(),
        4 => -3.0f32..4.0,
        1 => Just(f32::INFINITY),
        1 => Just(f32::NEG_INFINITY),
        1 => Just(f32::NAN),
        1 => prop::num::f32::NORMAL,
    ]
}

fn unit_box() -> Aabb {
    Aabb::new(vec![0.0; DIM], vec![1.0; DIM]).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn find_equals_brute_force(
        part in partition(),
        points in prop::collection::vec(prop::collection::vec(coordinate(), DIM), 1..40),
    ) {
        let tree = KdTree::from_partition(unit_box(), part).unwrap();
        let tree = tree.map({
            let mut i = 0usize;
            move |()| { i += 1; i - 1 }
        });
        let leaves = tree.leaves();
        prop_assert_eq!(leaves.len(), tree.leaf_count());
        for p in &points {
            let containing: Vec<usize> = leaves
                .iter()
                .filter(|l| l.cell.contains(p))
                .map(|l| l.payload)
                .collect();
            prop_assert_eq!(containing.len(), 1, "cells must tile space; point {:?}", p);
            prop_assert_eq!(tree.find_index(p).unwrap(), containing[0]);
            prop_assert_eq!(*tree.find(p).unwrap(), containing[0]);
            prop_assert_eq!(tree.find_index_by(|d| p[d]), containing[0]);
        }
        // The lockstep lookup of many points (1..40 covers partial and
        // several groups of eight) finds the same leaves.
        let mut many = vec![u32::MAX; points.len()];
        tree.find_indices_by(&mut many, |s, d| points[s][d]);
        for (p, &m) in points.iter().zip(&many) {
            prop_assert_eq!(m as usize, tree.find_index(p).unwrap());
        }
    }

    #[test]
    fn points_inside_the_root_box_lie_in_their_clipped_leaf_box(
        part in partition(),
        points in prop::collection::vec(prop::collection::vec(0.0f32..=1.0, DIM), 1..40),
    ) {
        let tree = KdTree::from_partition(unit_box(), part).unwrap();
        let leaves = tree.leaves();
        for p in &points {
            let leaf = &leaves[tree.find_index(p).unwrap()];
            let clipped = leaf.cell.clip(tree.bounds());
            prop_assert!(clipped.is_some_and(|b| b.contains(p)), "{:?} not in {:?}", p, leaf.cell);
        }
    }
}

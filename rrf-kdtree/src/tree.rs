//! The flattened tree and its lookup.

use serde::{Deserialize, Serialize};

use crate::{Aabb, Cell, KdTreeError};

/// One node of the flattened tree.
///
/// Children always have larger indices than their parent (the constructors
/// produce pre-order, where `below == self + 1`), which makes every walk
/// terminate and lets validation run in one pass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Node {
    /// An inner node: points with `x[dim] < value` go to `below`, all others
    /// (`x[dim] >= value`, and NaN) go to `above`.
    Split {
        /// The dimension compared.
        dim: u32,
        /// The split coordinate (finite).
        value: f32,
        /// Index of the child for `x[dim] < value`.
        below: u32,
        /// Index of the child for `x[dim] >= value` or NaN.
        above: u32,
    },
    /// A leaf: the index of its payload.
    Leaf {
        /// Index into [`KdTree::payloads`].
        payload: u32,
    },
}

/// A kd-tree partition of `R^dim` with one payload per leaf.
///
/// # Lookup semantics
/// From the root, a split on dimension `d` at value `s` sends a point `x` to
/// its `below` child when `x[d] < s` and to its `above` child otherwise. So:
/// - a point exactly on a split goes **above** (leaf cells are half-open,
///   `[lo, hi)`);
/// - a point outside the root box goes to the leaf the same comparisons reach,
///   which is the leaf whose cell, extended to infinity across the root box's
///   outer faces, contains it (see [`Cell`]);
/// - a NaN coordinate fails every `<` test and goes above on every split on
///   its dimension; `±inf` are ordinary values.
///
/// Lookups allocate nothing and cannot fail once the tree exists: every
/// constructor, and deserialisation, validates the structure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawKdTree<P>", bound(deserialize = "P: Deserialize<'de>", serialize = "P: Serialize"))]
pub struct KdTree<P> {
    dim: u32,
    bounds: Aabb,
    nodes: Vec<Node>,
    payloads: Vec<P>,
}

/// The unvalidated serialised form.
#[derive(Deserialize)]
struct RawKdTree<P> {
    dim: u32,
    bounds: Aabb,
    nodes: Vec<Node>,
    payloads: Vec<P>,
}

impl<P> TryFrom<RawKdTree<P>> for KdTree<P> {
    type Error = KdTreeError;
    fn try_from(raw: RawKdTree<P>) -> Result<Self, Self::Error> {
        KdTree::from_nodes(raw.bounds, raw.nodes, raw.payloads).and_then(|t| {
            if t.dim == raw.dim {
                Ok(t)
            } else {
                Err(KdTreeError::DimensionMismatch {
                    what: "bounds",
                    expected: raw.dim as usize,
                    found: t.dim as usize,
                })
            }
        })
    }
}

/// A leaf of a tree with the region it covers, from [`KdTree::leaves`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeafInfo {
    /// Index of the leaf's payload.
    pub payload: usize,
    /// Number of splits between the root and the leaf.
    pub depth: usize,
    /// The region the lookup sends to this leaf.
    pub cell: Cell,
}

impl<P> KdTree<P> {
    /// A tree with a single leaf covering everything.
    #[must_use]
    pub fn single(bounds: Aabb, payload: P) -> Self {
        Self { dim: dim_u32(bounds.dim()), bounds, nodes: vec![Node::Leaf { payload: 0 }], payloads: vec![payload] }
    }

    /// A tree from its flattened form, validated.
    ///
    /// # Errors
    /// [`KdTreeError::SplitDimension`], [`KdTreeError::NonFiniteSplit`] or
    /// [`KdTreeError::Malformed`] naming the first bad node, and
    /// [`KdTreeError::TooLarge`] past `u32` indices.
    pub fn from_nodes(bounds: Aabb, nodes: Vec<Node>, payloads: Vec<P>) -> Result<Self, KdTreeError> {
        if nodes.len() > u32::MAX as usize {
            return Err(KdTreeError::TooLarge { nodes: nodes.len() });
        }
        let dims = bounds.dim();
        if nodes.is_empty() {
            return Err(KdTreeError::Malformed { node: 0, reason: "a tree needs at least one node" });
        }
        let mut has_parent = vec![false; nodes.len()];
        let mut payload_used = vec![false; payloads.len()];
        for (i, node) in nodes.iter().enumerate() {
            match *node {
                Node::Split { dim, value, below, above } => {
                    if dim as usize >= dims {
                        return Err(KdTreeError::SplitDimension { node: i, dim: dim as usize, dims });
                    }
                    if !value.is_finite() {
                        return Err(KdTreeError::NonFiniteSplit { node: i, value });
                    }
                    for child in [below as usize, above as usize] {
                        if child <= i || child >= nodes.len() {
                            return Err(KdTreeError::Malformed {
                                node: i,
                                reason: "a child index must be larger than its parent's and in range",
                            });
                        }
                        if std::mem::replace(&mut has_parent[child], true) {
                            return Err(KdTreeError::Malformed { node: child, reason: "the node has two parents" });
                        }
                    }
                }
                Node::Leaf { payload } => match payload_used.get_mut(payload as usize) {
                    None => {
                        return Err(KdTreeError::Malformed {
                            node: i,
                            reason: "the leaf's payload index is out of range",
                        });
                    }
                    Some(used) if *used => {
                        return Err(KdTreeError::Malformed {
                            node: i,
                            reason: "the leaf's payload is already used by another leaf",
                        });
                    }
                    Some(used) => *used = true,
                },
            }
        }
        // Every non-root node has a parent with a smaller index, so by
        // induction every node is reachable from the root.
        if let Some(orphan) = has_parent.iter().skip(1).position(|&p| !p) {
            return Err(KdTreeError::Malformed { node: orphan + 1, reason: "the node is not reachable from the root" });
        }
        if let Some(payload) = payload_used.iter().position(|&u| !u) {
            return Err(KdTreeError::UnusedPayload { payload });
        }
        Ok(Self { dim: dim_u32(dims), bounds, nodes, payloads })
    }

    /// Number of dimensions of the points.
    #[inline]
    #[must_use]
    pub fn dim(&self) -> usize {
        self.dim as usize
    }

    /// The root box the partition was made for.
    #[inline]
    #[must_use]
    pub fn bounds(&self) -> &Aabb {
        &self.bounds
    }

    /// The flattened nodes, root first.
    #[inline]
    #[must_use]
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The payloads, one per leaf.
    #[inline]
    #[must_use]
    pub fn payloads(&self) -> &[P] {
        &self.payloads
    }

    /// Mutable access to the payloads (the structure stays fixed).
    #[inline]
    pub fn payloads_mut(&mut self) -> &mut [P] {
        &mut self.payloads
    }

    /// Number of leaves.
    #[inline]
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.payloads.len()
    }

    /// Index of the payload of the leaf that `coord` reaches, where
    /// `coord(d)` gives the point's coordinate on dimension `d < dim()`.
    ///
    /// This is the allocation-free core of every lookup; use it when the point
    /// is not stored contiguously. See the type's documentation for ties,
    /// out-of-box points and NaN.
    #[inline]
    pub fn find_index_by(&self, coord: impl Fn(usize) -> f32) -> usize {
        let mut i = 0usize;
        loop {
            match self.nodes[i] {
                Node::Split { dim, value, below, above } => {
                    // A select rather than a branch: on scattered points the
                    // side is unpredictable, and a mispredicted branch per
                    // level costs more than the whole comparison.
                    i = [above, below][usize::from(coord(dim as usize) < value)] as usize;
                }
                Node::Leaf { payload } => return payload as usize,
            }
        }
    }

    /// [`KdTree::find_index_by`] for `out.len()` points at once: `out[s]`
    /// receives the payload index of point `s`, whose coordinate on
    /// dimension `d` is `coord(s, d)`. The same leaves as one lookup per
    /// point, found faster: eight points descend in lockstep, so their
    /// independent chains of dependent loads overlap instead of each
    /// lookup waiting on the last (`cargo run --release --example
    /// eval_speed` prints both on a 64-leaf tree). No allocation.
    pub fn find_indices_by(&self, out: &mut [u32], coord: impl Fn(usize, usize) -> f32) {
        const LANES: usize = 8;
        for (c, chunk) in out.chunks_mut(LANES).enumerate() {
            let base = c * LANES;
            let mut at = [0u32; LANES];
            loop {
                let mut moved = false;
                for (s, (i, o)) in at.iter_mut().zip(chunk.iter_mut()).enumerate() {
                    match self.nodes[*i as usize] {
                        Node::Split { dim, value, below, above } => {
                            *i = [above, below][usize::from(coord(base + s, dim as usize) < value)];
                            moved = true;
                        }
                        Node::Leaf { payload } => *o = payload,
                    }
                }
                if !moved {
                    break;
                }
            }
        }
    }

    /// Index of the payload of the leaf containing `point`.
    ///
    /// # Errors
    /// [`KdTreeError::DimensionMismatch`] when `point.len() != dim()`.
    #[inline]
    pub fn find_index(&self, point: &[f32]) -> Result<usize, KdTreeError> {
        self.check_point(point)?;
        Ok(self.find_index_by(|d| point[d]))
    }

    /// The payload of the leaf containing `point`.
    ///
    /// # Errors
    /// [`KdTreeError::DimensionMismatch`] when `point.len() != dim()`.
    #[inline]
    pub fn find(&self, point: &[f32]) -> Result<&P, KdTreeError> {
        self.find_index(point).map(|i| &self.payloads[i])
    }

    /// Every leaf with its depth and cell, in payload order.
    #[must_use]
    pub fn leaves(&self) -> Vec<LeafInfo> {
        let mut out: Vec<Option<LeafInfo>> = vec![None; self.payloads.len()];
        let mut stack = vec![(0usize, 0usize, Cell::everything(self.dim()))];
        while let Some((i, depth, cell)) = stack.pop() {
            match self.nodes[i] {
                Node::Split { dim, value, below, above } => {
                    let d = dim as usize;
                    let mut lower = cell.clone();
                    lower.hi[d] = lower.hi[d].min(value);
                    let mut upper = cell;
                    upper.lo[d] = upper.lo[d].max(value);
                    stack.push((above as usize, depth + 1, upper));
                    stack.push((below as usize, depth + 1, lower));
                }
                Node::Leaf { payload } => {
                    out[payload as usize] = Some(LeafInfo { payload: payload as usize, depth, cell });
                }
            }
        }
        // Validation guarantees every payload has exactly one leaf.
        out.into_iter().flatten().collect()
    }

    /// Depth of the deepest leaf (0 for a single leaf).
    #[must_use]
    pub fn depth(&self) -> usize {
        let mut depth = vec![0usize; self.nodes.len()];
        let mut max = 0;
        for (i, node) in self.nodes.iter().enumerate() {
            if let Node::Split { below, above, .. } = *node {
                depth[below as usize] = depth[i] + 1;
                depth[above as usize] = depth[i] + 1;
                max = max.max(depth[i] + 1);
            }
        }
        max
    }

    /// The same partition with every payload mapped through `f`.
    pub fn map<Q>(self, f: impl FnMut(P) -> Q) -> KdTree<Q> {
        KdTree {
            dim: self.dim,
            bounds: self.bounds,
            nodes: self.nodes,
            payloads: self.payloads.into_iter().map(f).collect(),
        }
    }

    /// The same partition with every payload mapped through a fallible `f`;
    /// the first error is returned.
    ///
    /// # Errors
    /// Whatever `f` returns.
    pub fn try_map<Q, E>(self, f: impl FnMut(P) -> Result<Q, E>) -> Result<KdTree<Q>, E> {
        Ok(KdTree {
            dim: self.dim,
            bounds: self.bounds,
            nodes: self.nodes,
            payloads: self.payloads.into_iter().map(f).collect::<Result<_, E>>()?,
        })
    }

    fn check_point(&self, point: &[f32]) -> Result<(), KdTreeError> {
        if point.len() == self.dim() {
            Ok(())
        } else {
            Err(KdTreeError::DimensionMismatch { what: "point", expected: self.dim(), found: point.len() })
        }
    }
}

/// Dimensions come from a validated [`Aabb`] whose corners are in memory, so
/// they fit a `u32` on every platform with less than 16 GiB per vector; the
/// saturation only guards the impossible case.
fn dim_u32(d: usize) -> u32 {
    u32::try_from(d).unwrap_or(u32::MAX)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(dim: usize) -> Aabb {
        Aabb::new(vec![0.0; dim], vec![1.0; dim]).unwrap()
    }

    fn two_leaves() -> Vec<Node> {
        vec![
            Node::Split { dim: 0, value: 0.5, below: 1, above: 2 },
            Node::Leaf { payload: 0 },
            Node::Leaf { payload: 1 },
        ]
    }

    #[test]
    fn tie_goes_above_and_outside_follows_comparisons() {
        let t = KdTree::from_nodes(unit(2), two_leaves(), vec!['a', 'b']).unwrap();
        assert_eq!(t.find(&[0.5, 0.0]), Ok(&'b'));
        assert_eq!(t.find(&[0.4999, 0.0]), Ok(&'a'));
        assert_eq!(t.find(&[-10.0, 7.0]), Ok(&'a'));
        assert_eq!(t.find(&[10.0, -7.0]), Ok(&'b'));
        assert_eq!(t.find(&[f32::NAN, 0.0]), Ok(&'b'));
        assert_eq!(t.find(&[f32::NEG_INFINITY, 0.0]), Ok(&'a'));
        assert!(matches!(t.find(&[0.0]), Err(KdTreeError::DimensionMismatch { expected: 2, found: 1, .. })));
    }

    #[test]
    fn malformed_flat_trees_are_rejected() {
        let bad_child = vec![Node::Split { dim: 0, value: 0.5, below: 0, above: 1 }, Node::Leaf { payload: 0 }];
        assert!(matches!(
            KdTree::from_nodes(unit(1), bad_child, vec![()]),
            Err(KdTreeError::Malformed { node: 0, .. })
        ));
        let shared_child = vec![Node::Split { dim: 0, value: 0.5, below: 1, above: 1 }, Node::Leaf { payload: 0 }];
        assert!(matches!(
            KdTree::from_nodes(unit(1), shared_child, vec![()]),
            Err(KdTreeError::Malformed { node: 1, .. })
        ));
        let mut orphan = two_leaves();
        orphan.push(Node::Leaf { payload: 2 });
        assert!(matches!(
            KdTree::from_nodes(unit(1), orphan, vec![(), (), ()]),
            Err(KdTreeError::Malformed { node: 3, .. })
        ));
        assert!(matches!(
            KdTree::from_nodes(unit(1), two_leaves(), vec![(), (), ()]),
            Err(KdTreeError::UnusedPayload { payload: 2 })
        ));
        assert!(matches!(
            KdTree::from_nodes(unit(1), two_leaves(), vec![()]),
            Err(KdTreeError::Malformed { node: 2, .. })
        ));
        let mut bad_dim = two_leaves();
        bad_dim[0] = Node::Split { dim: 3, value: 0.5, below: 1, above: 2 };
        assert_eq!(
            KdTree::from_nodes(unit(2), bad_dim, vec![(), ()]),
            Err(KdTreeError::SplitDimension { node: 0, dim: 3, dims: 2 })
        );
        let mut nan = two_leaves();
        nan[0] = Node::Split { dim: 0, value: f32::NAN, below: 1, above: 2 };
        assert!(matches!(
            KdTree::from_nodes(unit(1), nan, vec![(), ()]),
            Err(KdTreeError::NonFiniteSplit { node: 0, .. })
        ));
        assert!(matches!(KdTree::<()>::from_nodes(unit(1), vec![], vec![]), Err(KdTreeError::Malformed { .. })));
    }

    #[test]
    fn leaves_report_cells_and_depths() {
        let t = KdTree::from_nodes(unit(2), two_leaves(), vec![1, 2]).unwrap();
        let leaves = t.leaves();
        assert_eq!(leaves.len(), 2);
        assert_eq!(leaves[0].depth, 1);
        assert_eq!(leaves[0].cell.hi, vec![0.5, f32::INFINITY]);
        assert_eq!(leaves[1].cell.lo, vec![0.5, f32::NEG_INFINITY]);
        assert_eq!(t.depth(), 1);
        let clipped = leaves[1].cell.clip(t.bounds()).unwrap();
        assert_eq!(clipped.min(), &[0.5, 0.0]);
        assert_eq!(clipped.max(), &[1.0, 1.0]);
        assert_eq!(t.map(|p| p * 10).payloads(), &[10, 20]);
    }
}

//! Building a tree from an explicit description of its splits.

use crate::{Aabb, KdTree, KdTreeError, Node};

/// An explicit partition: a leaf, or a split with the parts below and above.
///
/// This is the readable way to state a tree (in tests, or from a build that
/// decides its splits itself); [`KdTree::from_partition`] flattens it.
///
/// ```
/// use rrf_kdtree::{Aabb, KdTree, Partition};
/// let bounds = Aabb::new(vec![0.0, 0.0], vec![1.0, 1.0])?;
/// let tree = KdTree::from_partition(
///     bounds,
///     Partition::split(0, 0.5, Partition::Leaf("left"),
///         Partition::split(1, 0.5, Partition::Leaf("bottom right"), Partition::Leaf("top right"))),
/// )?;
/// assert_eq!(tree.find(&[0.7, 0.9])?, &"top right");
/// # Ok::<(), rrf_kdtree::KdTreeError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub enum Partition<P> {
    /// A leaf with its payload.
    Leaf(P),
    /// A split of dimension `dim` at `value`.
    Split {
        /// The dimension compared.
        dim: usize,
        /// The split coordinate; points with `x[dim] < value` go below.
        value: f32,
        /// The part with `x[dim] < value`.
        below: Box<Partition<P>>,
        /// The part with `x[dim] >= value` (and NaN).
        above: Box<Partition<P>>,
    },
}

impl<P> Partition<P> {
    /// A split, boxing its children.
    #[must_use]
    pub fn split(dim: usize, value: f32, below: Partition<P>, above: Partition<P>) -> Self {
        Partition::Split { dim, value, below: Box::new(below), above: Box::new(above) }
    }
}

impl<P> KdTree<P> {
    /// Flattens an explicit partition into pre-order nodes (each split's
    /// `below` child directly follows it); payloads are numbered in the order
    /// their leaves are met, `below` before `above`.
    ///
    /// Split values need not lie inside the root box or the parent's cell; a
    /// split outside it simply leaves one child with an empty cell.
    ///
    /// # Errors
    /// [`KdTreeError::SplitDimension`] or [`KdTreeError::NonFiniteSplit`]
    /// naming the node in pre-order, [`KdTreeError::TooLarge`] past `u32`
    /// indices.
    pub fn from_partition(bounds: Aabb, partition: Partition<P>) -> Result<Self, KdTreeError> {
        let dims = bounds.dim();
        let mut nodes: Vec<Node> = Vec::new();
        let mut payloads = Vec::new();
        // (part, parent index, whether it is the parent's `above` child);
        // an explicit stack so that deep trees cannot overflow the call stack.
        let mut stack = vec![(partition, None::<(usize, bool)>)];
        while let Some((part, link)) = stack.pop() {
            let index = nodes.len();
            let index32 = u32::try_from(index).map_err(|_| KdTreeError::TooLarge { nodes: index + 1 })?;
            if let Some((parent, is_above)) = link
                && let Node::Split { below, above, .. } = &mut nodes[parent]
            {
                *if is_above { above } else { below } = index32;
            }
            match part {
                Partition::Leaf(payload) => {
                    let payload32 =
                        u32::try_from(payloads.len()).map_err(|_| KdTreeError::TooLarge { nodes: index + 1 })?;
                    nodes.push(Node::Leaf { payload: payload32 });
                    payloads.push(payload);
                }
                Partition::Split { dim, value, below, above } => {
                    if dim >= dims {
                        return Err(KdTreeError::SplitDimension { node: index, dim, dims });
                    }
                    if !value.is_finite() {
                        return Err(KdTreeError::NonFiniteSplit { node: index, value });
                    }
                    nodes.push(Node::Split { dim: dim as u32, value, below: 0, above: 0 });
                    stack.push((*above, Some((index, true))));
                    stack.push((*below, Some((index, false))));
                }
            }
        }
        // The construction above yields a valid tree; validating again costs
        // one pass and keeps a single definition of "valid".
        Self::from_nodes(bounds, nodes, payloads)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flattens_in_pre_order() {
        let b = Aabb::new(vec![0.0; 2], vec![1.0; 2]).unwrap();
        let t = KdTree::from_partition(
            b,
            Partition::split(
                0,
                0.5,
                Partition::split(1, 0.25, Partition::Leaf(0), Partition::Leaf(1)),
                Partition::Leaf(2),
            ),
        )
        .unwrap();
        assert_eq!(t.nodes().len(), 5);
        assert_eq!(t.nodes()[0], Node::Split { dim: 0, value: 0.5, below: 1, above: 4 });
        assert_eq!(t.payloads(), &[0, 1, 2]);
        assert_eq!(t.find(&[0.1, 0.3]).unwrap(), &1);
        assert_eq!(t.find(&[0.1, 0.2]).unwrap(), &0);
        assert_eq!(t.find(&[0.9, 0.2]).unwrap(), &2);
        assert_eq!(t.depth(), 2);
    }

    #[test]
    fn rejects_bad_splits_by_node() {
        let b = Aabb::new(vec![0.0; 2], vec![1.0; 2]).unwrap();
        let bad = Partition::split(
            0,
            0.5,
            Partition::Leaf(()),
            Partition::split(2, 0.5, Partition::Leaf(()), Partition::Leaf(())),
        );
        assert_eq!(
            KdTree::from_partition(b.clone(), bad),
            Err(KdTreeError::SplitDimension { node: 2, dim: 2, dims: 2 })
        );
        let inf = Partition::split(1, f32::INFINITY, Partition::Leaf(()), Partition::Leaf(()));
        assert!(matches!(KdTree::from_partition(b, inf), Err(KdTreeError::NonFiniteSplit { node: 0, .. })));
    }

    #[test]
    fn deep_trees_do_not_overflow_the_stack() {
        let b = Aabb::new(vec![0.0], vec![1.0]).unwrap();
        let mut p = Partition::Leaf(0usize);
        for i in 1..20_000 {
            p = Partition::split(0, 1.0 - 1.0 / i as f32, Partition::Leaf(i), p);
        }
        let t = KdTree::from_partition(b, p).unwrap();
        assert_eq!(t.leaf_count(), 20_000);
        assert_eq!(t.depth(), 19_999);
        assert_eq!(t.leaves().len(), 20_000);
    }
}

//! The error type of `rrf-kdtree`.

use thiserror::Error;

/// Everything that can be wrong with a tree given to, or read by, this crate.
///
/// Lookups never fail once a tree exists; these errors come from constructors
/// and from deserialisation, which validates a tree exactly as the
/// constructors do.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum KdTreeError {
    /// The tree was asked to have zero dimensions.
    #[error("a kd-tree needs at least one dimension")]
    ZeroDimension,

    /// A point or box has the wrong number of coordinates.
    #[error("{what} has {found} coordinates, the tree has {expected} dimensions")]
    DimensionMismatch {
        /// What had the wrong size (`"point"`, `"bounds.min"`, ...).
        what: &'static str,
        /// The tree's dimension.
        expected: usize,
        /// The length that was given.
        found: usize,
    },

    /// A bound of the root box is not finite or `min > max` on an axis.
    #[error("root box axis {axis}: min {min} and max {max} must be finite with min <= max")]
    InvalidBounds {
        /// The offending axis.
        axis: usize,
        /// The box's lower bound on that axis.
        min: f32,
        /// The box's upper bound on that axis.
        max: f32,
    },

    /// A split names a dimension the tree does not have.
    #[error("node {node}: split dimension {dim} is out of range (the tree has {dims} dimensions)")]
    SplitDimension {
        /// Index of the node in pre-order.
        node: usize,
        /// The dimension it names.
        dim: usize,
        /// The tree's dimension.
        dims: usize,
    },

    /// A split value is NaN or infinite.
    #[error("node {node}: split value {value} is not finite")]
    NonFiniteSplit {
        /// Index of the node in pre-order.
        node: usize,
        /// The value.
        value: f32,
    },

    /// The flattened node array does not describe a tree (a child index out
    /// of range or pointing backwards, a node with two parents, an unreachable
    /// node, a payload index out of range or used twice).
    #[error("node {node}: {reason}")]
    Malformed {
        /// Index of the first node found to be wrong.
        node: usize,
        /// What is wrong with it.
        reason: &'static str,
    },

    /// A payload belongs to no leaf.
    #[error("payload {payload} belongs to no leaf")]
    UnusedPayload {
        /// Index of the payload.
        payload: usize,
    },

    /// The tree has more nodes than the `u32` indices of the flattened form
    /// can address.
    #[error("the tree has {nodes} nodes, more than a u32 index can address")]
    TooLarge {
        /// How many nodes were asked for.
        nodes: usize,
    },
}

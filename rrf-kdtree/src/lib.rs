//! A generic kd-tree partition of `R^dim` with one payload per leaf.
//!
//! This is the partition that radiance regression functions use to split a
//! scene's input space into regions with one small network each (Ren et al.,
//! "Global Illumination with Radiance Regression Functions", ACM TOG 32(4),
//! 2013, §5; DESIGN §1). It knows nothing about networks: the payload is any
//! type, and the tree is
//!
//! - **flattened**: [`Node`]s in one array, children after their parent,
//!   leaves indexing a payload array;
//! - **fast to query**: [`KdTree::find`] walks from the root with one
//!   comparison per level and allocates nothing;
//! - **validated**: every constructor and serde deserialisation checks the
//!   structure, so a lookup can neither panic nor loop.
//!
//! Ties and points outside the root box have a fixed meaning, documented on
//! [`KdTree`]: a point on a split goes to the side above it, and a point
//! outside the box goes wherever the same comparisons lead.
//!
//! ```
//! use rrf_kdtree::{Aabb, KdTree, Partition};
//!
//! let bounds = Aabb::new(vec![-1.0, -1.0], vec![1.0, 1.0])?;
//! let tree = KdTree::from_partition(
//!     bounds,
//!     Partition::split(0, 0.0, Partition::Leaf("west"), Partition::Leaf("east")),
//! )?;
//! assert_eq!(tree.find(&[-0.5, 0.3])?, &"west");
//! assert_eq!(tree.find(&[0.0, 0.3])?, &"east"); // on the split: above
//! assert_eq!(tree.find(&[-7.0, 9.0])?, &"west"); // outside the box
//! # Ok::<(), rrf_kdtree::KdTreeError>(())
//! ```
//!
//! [`build`] makes such a tree from data with the RRF method's stop rule:
//! fit every node, keep it when its training and validation errors are both
//! below a threshold (5 %), otherwise split its box at the midpoint of its
//! longest side. The fitter is any [`Fitter`]; the crate knows nothing of
//! networks.
//!
//! # Cargo features
//! - `rayon` (off by default): [`build`] fits sibling subtrees in parallel.
//!   The result does not depend on the number of threads.
//!
//! Without features the crate depends only on `serde` and `thiserror`, so a
//! renderer that only looks trees up links nothing else.

mod bounds;
mod build;
mod error;
mod partition;
mod tree;

pub use bounds::{Aabb, Cell};
pub use build::{
    BuildConfig, BuildError, BuildReport, BuildResult, FitOutcome, Fitter, LeafReport, StopReason, build, signal_error,
};
pub use error::KdTreeError;
pub use partition::Partition;
pub use tree::{KdTree, LeafInfo, Node};

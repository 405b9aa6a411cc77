//! Axis-aligned boxes: the root box of a tree and the cells of its leaves.

use serde::{Deserialize, Serialize};

use crate::KdTreeError;

/// A closed axis-aligned box `[min_d, max_d]` per dimension, with finite bounds.
///
/// It is the root box of a tree: the region its partition was built for.
/// Points outside it are still looked up (see [`crate::KdTree::find`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawAabb")]
pub struct Aabb {
    min: Vec<f32>,
    max: Vec<f32>,
}

#[derive(Deserialize)]
struct RawAabb {
    min: Vec<f32>,
    max: Vec<f32>,
}

impl TryFrom<RawAabb> for Aabb {
    type Error = KdTreeError;
    fn try_from(raw: RawAabb) -> Result<Self, Self::Error> {
        Aabb::new(raw.min, raw.max)
    }
}

impl Aabb {
    /// A box from its corners.
    ///
    /// # Errors
    /// [`KdTreeError::ZeroDimension`] for empty corners,
    /// [`KdTreeError::DimensionMismatch`] when the corners differ in length,
    /// [`KdTreeError::InvalidBounds`] when a bound is not finite or `min > max`.
    pub fn new(min: Vec<f32>, max: Vec<f32>) -> Result<Self, KdTreeError> {
        if min.is_empty() {
            return Err(KdTreeError::ZeroDimension);
        }
        if max.len() != min.len() {
            return Err(KdTreeError::DimensionMismatch { what: "bounds.max", expected: min.len(), found: max.len() });
        }
        for (axis, (&lo, &hi)) in min.iter().zip(&max).enumerate() {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(KdTreeError::InvalidBounds { axis, min: lo, max: hi });
            }
        }
        Ok(Self { min, max })
    }

    /// The smallest box holding every point; `None` for no points, points of
    /// unequal or zero length, or a non-finite coordinate.
    #[must_use]
    pub fn enclosing<'a>(points: impl IntoIterator<Item = &'a [f32]>) -> Option<Self> {
        let mut it = points.into_iter();
        let first = it.next()?;
        let mut min = first.to_vec();
        let mut max = first.to_vec();
        for p in it {
            if p.len() != min.len() {
                return None;
            }
            for (d, &x) in p.iter().enumerate() {
                min[d] = min[d].min(x);
                max[d] = max[d].max(x);
            }
        }
        Self::new(min, max).ok()
    }

    /// The smallest box holding the points `columns[d][i]` (structure of
    /// arrays).
    ///
    /// # Errors
    /// As [`Aabb::new`]; [`KdTreeError::InvalidBounds`] also when a column
    /// is empty or holds a non-finite value.
    pub fn enclosing_columns(columns: &[&[f32]]) -> Result<Self, KdTreeError> {
        let mut min = Vec::with_capacity(columns.len());
        let mut max = Vec::with_capacity(columns.len());
        for c in columns {
            let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
            for &x in c.iter() {
                // NaN must poison the bound rather than be skipped by min/max.
                lo = if x.is_nan() { x } else { lo.min(x) };
                hi = if x.is_nan() { x } else { hi.max(x) };
            }
            min.push(lo);
            max.push(hi);
        }
        Self::new(min, max)
    }

    /// Moves the upper bound of `axis` (used by the build on valid values).
    pub(crate) fn set_max(&mut self, axis: usize, value: f32) {
        self.max[axis] = value;
    }

    /// Moves the lower bound of `axis`.
    pub(crate) fn set_min(&mut self, axis: usize, value: f32) {
        self.min[axis] = value;
    }

    /// Number of dimensions.
    #[inline]
    #[must_use]
    pub fn dim(&self) -> usize {
        self.min.len()
    }

    /// Lower corner.
    #[inline]
    #[must_use]
    pub fn min(&self) -> &[f32] {
        &self.min
    }

    /// Upper corner.
    #[inline]
    #[must_use]
    pub fn max(&self) -> &[f32] {
        &self.max
    }

    /// Whether `point` lies in the closed box (false for a point of the
    /// wrong length or with a NaN coordinate).
    #[must_use]
    pub fn contains(&self, point: &[f32]) -> bool {
        point.len() == self.dim()
            && point.iter().zip(self.min.iter().zip(&self.max)).all(|(&x, (&lo, &hi))| lo <= x && x <= hi)
    }
}

/// The region of space that [`crate::KdTree::find`] sends to one leaf.
///
/// Per dimension it is the half-open interval `lo_d <= x_d < hi_d`, where an
/// infinite `lo_d` or `hi_d` means the side is unbounded (so `x_d = +inf`
/// belongs to a cell with `hi_d = +inf`). Cells of a tree are disjoint and
/// cover all of space; on the outer faces of the root box they extend to
/// infinity, which is how points outside the root box are assigned.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Lower bounds (inclusive), `-inf` when unbounded.
    pub lo: Vec<f32>,
    /// Upper bounds (exclusive), `+inf` when unbounded.
    pub hi: Vec<f32>,
}

impl Cell {
    /// The whole space of `dim` dimensions.
    #[must_use]
    pub fn everything(dim: usize) -> Self {
        Self { lo: vec![f32::NEG_INFINITY; dim], hi: vec![f32::INFINITY; dim] }
    }

    /// Whether the cell contains `point`, by the definition above. A NaN
    /// coordinate belongs to the cells whose `hi` on that axis is `+inf`,
    /// matching the lookup rule (NaN fails every `<` test).
    #[must_use]
    pub fn contains(&self, point: &[f32]) -> bool {
        point.len() == self.lo.len()
            && point.iter().zip(self.lo.iter().zip(&self.hi)).all(|(&x, (&lo, &hi))| {
                let above_lo = lo == f32::NEG_INFINITY || x >= lo || x.is_nan();
                let below_hi = hi == f32::INFINITY || x < hi;
                above_lo && below_hi
            })
    }

    /// The cell clipped to `bounds`: the part of the root box the leaf covers,
    /// as a closed box (`None` when the clipped cell is empty).
    #[must_use]
    pub fn clip(&self, bounds: &Aabb) -> Option<Aabb> {
        let min = self.lo.iter().zip(bounds.min()).map(|(&a, &b)| a.max(b)).collect();
        let max = self.hi.iter().zip(bounds.max()).map(|(&a, &b)| a.min(b)).collect();
        Aabb::new(min, max).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_bad_boxes() {
        assert_eq!(Aabb::new(vec![], vec![]), Err(KdTreeError::ZeroDimension));
        assert!(matches!(Aabb::new(vec![0.0], vec![1.0, 2.0]), Err(KdTreeError::DimensionMismatch { found: 2, .. })));
        assert!(matches!(Aabb::new(vec![0.0, 1.0], vec![1.0, 0.5]), Err(KdTreeError::InvalidBounds { axis: 1, .. })));
        assert!(matches!(Aabb::new(vec![f32::NAN], vec![1.0]), Err(KdTreeError::InvalidBounds { axis: 0, .. })));
    }

    #[test]
    fn enclosing_box() {
        let pts = [[0.0f32, 5.0], [2.0, -1.0], [1.0, 1.0]];
        let b = Aabb::enclosing(pts.iter().map(|p| p.as_slice())).unwrap();
        assert_eq!(b.min(), &[0.0, -1.0]);
        assert_eq!(b.max(), &[2.0, 5.0]);
        assert!(Aabb::enclosing(std::iter::empty()).is_none());
        let ragged: [&[f32]; 2] = [&[0.0, 1.0], &[0.0]];
        assert!(Aabb::enclosing(ragged).is_none());
    }

    #[test]
    fn cell_membership_is_half_open_and_unbounded_outside() {
        let c = Cell { lo: vec![0.0, f32::NEG_INFINITY], hi: vec![1.0, f32::INFINITY] };
        assert!(c.contains(&[0.0, -1e30]));
        assert!(!c.contains(&[1.0, 0.0]));
        assert!(c.contains(&[0.5, f32::INFINITY]));
        assert!(c.contains(&[0.5, f32::NAN]));
        assert!(!c.contains(&[f32::NAN, 0.0]));
    }
}

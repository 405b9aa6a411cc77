//! Per-column min–max normalisation with MATLAB `mapminmax` semantics.

use crate::error::check_finite;
use crate::layout::InputMask;
use crate::{CoreError, Result};

/// Lower end of the normalised range.
pub const YMIN: f32 = -1.0;
/// Upper end of the normalised range.
pub const YMAX: f32 = 1.0;
/// The largest gain `(YMAX − YMIN)/(xmax − xmin)` a column may have; a column
/// whose range is smaller than `2/MAX_GAIN` counts as constant (as in
/// `mapminmax`).
pub const MAX_GAIN: f64 = 1e14;

/// An affine map per column, `y = gain·(x − xoffset) + YMIN`, fitted so that
/// each column's `[xmin, xmax]` maps onto `[−1, 1]` (MATLAB `mapminmax`,
/// `process` direction; `reverse` is its inverse).
///
/// As in `mapminmax`, a column with zero range, or a range so small that the
/// gain would exceed [`MAX_GAIN`] (or, beyond `mapminmax`, below
/// [`MIN_RELATIVE_RANGE`] of its magnitude), is *not scaled*: its map is the identity
/// (`gain = 1`, `xoffset = YMIN`). Network inputs never contain such columns,
/// because [`MinMax::fit_inputs`] drops them through an [`InputMask`];
/// outputs may (a colour channel that is black everywhere).
#[derive(Debug, Clone, PartialEq)]
pub struct MinMax {
    xoffset: Vec<f32>,
    gain: Vec<f32>,
}

/// Smallest and largest value of a column, computed in one pass.
///
/// # Errors
/// [`CoreError::InvalidParameter`] for an empty column,
/// [`CoreError::NonFinite`] naming the first NaN or infinite row.
pub fn column_range(column: &[f32], name: &str) -> Result<(f32, f32)> {
    let Some(&first) = column.first() else {
        return Err(CoreError::InvalidParameter {
            parameter: "columns",
            value: format!("{name} (0 rows)"),
            reason: "a range needs at least one sample",
        });
    };
    let (mut lo, mut hi) = (first, first);
    for (row, &x) in column.iter().enumerate() {
        if !x.is_finite() {
            return Err(CoreError::NonFinite { what: name.to_owned(), index: row, value: f64::from(x) });
        }
        lo = lo.min(x);
        hi = hi.max(x);
    }
    Ok((lo, hi))
}

/// A column whose range is at most this fraction of its magnitude counts
/// as constant too: its values differ only by float rounding (about 80 f32
/// ulps), as the coordinate of a wall hit by rays from many directions does
/// (`py` = −1 ± 1e-7 on a floor). `mapminmax` would scale such noise up by
/// 1e7 and feed it to the network; an RRF drops the column instead.
pub const MIN_RELATIVE_RANGE: f64 = 1e-5;

/// The gain for a range, or `None` when the column counts as constant.
fn gain_for(lo: f32, hi: f32) -> Option<f32> {
    let range = f64::from(hi) - f64::from(lo);
    let gain = f64::from(YMAX - YMIN) / range;
    let magnitude = f64::from(lo.abs().max(hi.abs()));
    (range > 0.0 && gain <= MAX_GAIN && range > MIN_RELATIVE_RANGE * magnitude).then_some(gain as f32)
}

impl MinMax {
    /// A map from its stored settings.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] for slices of unequal length,
    /// [`CoreError::NonFinite`] for a non-finite offset or gain, and
    /// [`CoreError::InvalidModel`] for a gain that is not positive.
    pub fn new(xoffset: Vec<f32>, gain: Vec<f32>) -> Result<Self> {
        if xoffset.len() != gain.len() {
            return Err(CoreError::DimensionMismatch {
                what: "normalisation gains".into(),
                expected: xoffset.len(),
                found: gain.len(),
            });
        }
        check_finite(&xoffset, "normalisation xoffset")?;
        check_finite(&gain, "normalisation gain")?;
        if let Some(i) = gain.iter().position(|&g| g <= 0.0) {
            return Err(CoreError::InvalidModel {
                reason: format!("normalisation gain[{i}] = {} must be positive", gain[i]),
            });
        }
        Ok(Self { xoffset, gain })
    }

    /// Fits the map to columns, `mapminmax` style: constant columns get the
    /// identity.
    ///
    /// # Errors
    /// As [`column_range`], naming the column by its index.
    pub fn fit(columns: &[&[f32]]) -> Result<Self> {
        let mut xoffset = Vec::with_capacity(columns.len());
        let mut gain = Vec::with_capacity(columns.len());
        for (i, c) in columns.iter().enumerate() {
            let (lo, hi) = column_range(c, &format!("column {i}"))?;
            match gain_for(lo, hi) {
                Some(g) => {
                    xoffset.push(lo);
                    gain.push(g);
                }
                None => {
                    xoffset.push(YMIN);
                    gain.push(1.0);
                }
            }
        }
        Ok(Self { xoffset, gain })
    }

    /// Fits the input normalisation of a leaf: drops the columns that count
    /// as constant and fits the rest. `columns` are the raw input columns in
    /// layout order; the mask refers to their indices.
    ///
    /// # Errors
    /// As [`column_range`]; [`CoreError::InvalidModel`] for more than
    /// [`crate::MAX_WIDTH`] columns.
    pub fn fit_inputs(columns: &[&[f32]]) -> Result<(InputMask, Self)> {
        let mut kept = Vec::new();
        let mut xoffset = Vec::new();
        let mut gain = Vec::new();
        for (i, c) in columns.iter().enumerate() {
            let (lo, hi) = column_range(c, &format!("column {i}"))?;
            if let Some(g) = gain_for(lo, hi) {
                kept.push(i);
                xoffset.push(lo);
                gain.push(g);
            }
        }
        Ok((InputMask::new(columns.len(), kept)?, Self { xoffset, gain }))
    }

    /// A map scaling `[min_i, max_i]` onto `[−1, 1]`, refusing constant
    /// columns.
    ///
    /// # Errors
    /// [`CoreError::DegenerateColumn`] for a column that counts as constant,
    /// [`CoreError::NonFinite`] and [`CoreError::DimensionMismatch`] as
    /// their names say.
    pub fn from_ranges(min: &[f32], max: &[f32]) -> Result<Self> {
        if min.len() != max.len() {
            return Err(CoreError::DimensionMismatch {
                what: "range maxima".into(),
                expected: min.len(),
                found: max.len(),
            });
        }
        check_finite(min, "range min")?;
        check_finite(max, "range max")?;
        let mut gain = Vec::with_capacity(min.len());
        for (column, (&lo, &hi)) in min.iter().zip(max).enumerate() {
            gain.push(gain_for(lo, hi).ok_or(CoreError::DegenerateColumn { column, min: lo, max: hi })?);
        }
        Ok(Self { xoffset: min.to_vec(), gain })
    }

    /// Number of columns.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.gain.len()
    }

    /// Whether the map has no columns.
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.gain.is_empty()
    }

    /// The offsets (`xmin` of each scaled column).
    #[must_use]
    pub fn xoffset(&self) -> &[f32] {
        &self.xoffset
    }

    /// The gains.
    #[must_use]
    pub fn gain(&self) -> &[f32] {
        &self.gain
    }

    /// The training range `[xmin, xmax]` of column `i` (recovered from the
    /// settings, so `xmax` is exact only up to rounding).
    #[must_use]
    pub fn range(&self, i: usize) -> Option<(f32, f32)> {
        let (o, g) = (*self.xoffset.get(i)?, *self.gain.get(i)?);
        Some((o, o + (YMAX - YMIN) / g))
    }

    /// `y = gain_i·(x − xoffset_i) + YMIN`; `None` for a column out of range.
    #[inline]
    #[must_use]
    pub fn apply(&self, i: usize, x: f32) -> Option<f32> {
        Some(apply(*self.gain.get(i)?, *self.xoffset.get(i)?, x))
    }

    /// The inverse, `x = (y − YMIN)/gain_i + xoffset_i`.
    #[inline]
    #[must_use]
    pub fn reverse(&self, i: usize, y: f32) -> Option<f32> {
        Some(reverse(*self.gain.get(i)?, *self.xoffset.get(i)?, y))
    }

    #[inline]
    pub(crate) fn columns(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        self.gain.iter().copied().zip(self.xoffset.iter().copied())
    }
}

/// The forward map of one column (kept as one function so that every
/// evaluation path rounds identically).
#[inline(always)]
pub(crate) fn apply(gain: f32, xoffset: f32, x: f32) -> f32 {
    gain * (x - xoffset) + YMIN
}

/// The inverse map of one column.
#[inline(always)]
pub(crate) fn reverse(gain: f32, xoffset: f32, y: f32) -> f32 {
    (y - YMIN) / gain + xoffset
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn matches_mapminmax() {
        // MATLAB: [y, ps] = mapminmax([1 2 4; 10 10 10]) gives
        // y = [-1 -0.3333 1; 10 10 10] (the constant row is passed through).
        let m = MinMax::fit(&[&[1.0, 2.0, 4.0], &[10.0, 10.0, 10.0]]).unwrap();
        assert_eq!(m.apply(0, 1.0), Some(-1.0));
        assert_relative_eq!(m.apply(0, 2.0).unwrap(), -1.0 / 3.0, max_relative = 1e-6);
        assert_eq!(m.apply(0, 4.0), Some(1.0));
        assert_eq!(m.apply(1, 10.0), Some(10.0));
        assert_eq!(m.reverse(1, 10.0), Some(10.0));
        assert_relative_eq!(m.reverse(0, -1.0 / 3.0).unwrap(), 2.0, max_relative = 1e-6);
        assert_eq!(m.apply(2, 0.0), None);
    }

    #[test]
    fn inputs_drop_constant_and_near_constant_columns() {
        let c0 = [0.0f32, 1.0, 2.0];
        let c1 = [5.0f32; 3];
        // Range 1e-15 in magnitude ~1e-15: the gain 2e15 exceeds 1e14.
        let c2 = [1e-15f32, 2e-15, 1.5e-15];
        // A wall coordinate with rounding noise: −1 ± 1 ulp.
        let c4 = [-1.0f32, -0.99999994, -1.0000001];
        let c3 = [-3.0f32, 3.0, 0.0];
        let (mask, m) = MinMax::fit_inputs(&[&c0, &c1, &c2, &c3, &c4]).unwrap();
        assert_eq!(mask.kept().collect::<Vec<_>>(), vec![0, 3]);
        assert_eq!(mask.dim(), 5);
        // Small but real variation is kept.
        let (mask, _) = MinMax::fit_inputs(&[&[1000.0f32, 1000.1, 1000.05]]).unwrap();
        assert_eq!(mask.len(), 1);
        assert_eq!(m.len(), 2);
        assert_eq!(m.apply(1, 3.0), Some(1.0));
        assert_eq!(m.range(1), Some((-3.0, 3.0)));
    }

    #[test]
    fn from_ranges_refuses_constant_columns() {
        assert!(matches!(
            MinMax::from_ranges(&[0.0, 2.0], &[1.0, 2.0]),
            Err(CoreError::DegenerateColumn { column: 1, .. })
        ));
        assert!(MinMax::from_ranges(&[0.0], &[1e-20]).is_err());
        assert!(MinMax::from_ranges(&[0.0], &[1e-12]).is_ok());
    }

    #[test]
    fn bad_input_is_named() {
        let e = MinMax::fit(&[&[1.0], &[0.0, f32::NAN]]).unwrap_err();
        assert!(matches!(e, CoreError::NonFinite { index: 1, .. }), "{e}");
        assert!(e.to_string().contains("column 1"), "{e}");
        assert!(MinMax::fit(&[&[]]).is_err());
        assert!(MinMax::new(vec![0.0], vec![0.0]).is_err());
        assert!(MinMax::new(vec![0.0], vec![f32::INFINITY]).is_err());
        assert!(MinMax::new(vec![0.0, 1.0], vec![1.0]).is_err());
    }
}

//! The attribute layout of an RRF input vector and per-leaf column masks.

use crate::{CoreError, Result};

/// The largest layer width (inputs included) a network may have.
///
/// Evaluation keeps a sample's activations on the stack in arrays of this
/// size, which is what makes single-sample evaluation allocation-free.
pub const MAX_WIDTH: usize = 128;

/// Number of geometric attributes before the material parameters:
/// `x_p`, `v`, `l`, `n`, three coordinates each.
pub const GEOMETRY_ATTRIBUTES: usize = 12;

/// The most material parameters a layout may have.
pub const MAX_PARAMS: usize = MAX_WIDTH - GEOMETRY_ATTRIBUTES;

/// Column names of the geometric attributes, in layout order.
pub(crate) const GEOMETRY_NAMES: [&str; GEOMETRY_ATTRIBUTES] =
    ["px", "py", "pz", "vx", "vy", "vz", "lx", "ly", "lz", "nx", "ny", "nz"];

/// One attribute of the raw input vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Attribute {
    /// Surface position `x_p`, axis 0..3.
    Position(usize),
    /// Direction toward the viewer `v`, axis 0..3.
    View(usize),
    /// Point-light position `l`, axis 0..3.
    Light(usize),
    /// Shading normal `n`, axis 0..3.
    Normal(usize),
    /// Material parameter `a[k]`.
    Param(usize),
}

/// The raw RRF input vector `[x_p(3), v(3), l(3), n(3), a(n_p)]` (DESIGN §1).
///
/// `n_p`, the number of BRDF parameters, is chosen per scene (3 for a
/// Lambertian albedo). The layout is stored in every model and sample file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Layout {
    n_p: u16,
}

impl TryFrom<u32> for Layout {
    type Error = CoreError;
    fn try_from(n_p: u32) -> Result<Self> {
        Layout::new(n_p as usize)
    }
}

impl From<Layout> for u32 {
    fn from(l: Layout) -> u32 {
        u32::from(l.n_p)
    }
}

impl Layout {
    /// Index of `x_p.x`; `x_p` occupies `POSITION..POSITION + 3`.
    pub const POSITION: usize = 0;
    /// Index of `v.x`.
    pub const VIEW: usize = 3;
    /// Index of `l.x`.
    pub const LIGHT: usize = 6;
    /// Index of `n.x`.
    pub const NORMAL: usize = 9;
    /// Index of `a[0]`.
    pub const PARAMS: usize = 12;

    /// A layout with `n_p` material parameters.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] when `n_p > MAX_PARAMS`.
    pub fn new(n_p: usize) -> Result<Self> {
        if n_p > MAX_PARAMS {
            return Err(CoreError::InvalidParameter {
                parameter: "n_p",
                value: n_p.to_string(),
                reason: "at most 116 material parameters (MAX_WIDTH - 12) are supported",
            });
        }
        Ok(Self { n_p: n_p as u16 })
    }

    /// Number of material parameters.
    #[inline]
    #[must_use]
    pub fn n_p(self) -> usize {
        usize::from(self.n_p)
    }

    /// Length of the raw input vector, `12 + n_p`.
    #[inline]
    #[must_use]
    pub fn dim(self) -> usize {
        GEOMETRY_ATTRIBUTES + self.n_p()
    }

    /// The attribute at index `i`, `None` past the end.
    #[must_use]
    pub fn attribute(self, i: usize) -> Option<Attribute> {
        Some(match i {
            0..3 => Attribute::Position(i),
            3..6 => Attribute::View(i - 3),
            6..9 => Attribute::Light(i - 6),
            9..12 => Attribute::Normal(i - 9),
            _ if i < self.dim() => Attribute::Param(i - 12),
            _ => return None,
        })
    }

    /// The sample-file column name of index `i` (`px` .. `nz`, `a0` ..).
    #[must_use]
    pub fn column_name(self, i: usize) -> Option<String> {
        match i {
            0..GEOMETRY_ATTRIBUTES => Some(GEOMETRY_NAMES[i].to_owned()),
            _ if i < self.dim() => Some(format!("a{}", i - GEOMETRY_ATTRIBUTES)),
            _ => None,
        }
    }

    /// The index of a column name of this layout.
    #[must_use]
    pub fn column_index(self, name: &str) -> Option<usize> {
        if let Some(i) = GEOMETRY_NAMES.iter().position(|&g| g == name) {
            return Some(i);
        }
        let k: usize = name.strip_prefix('a')?.parse().ok()?;
        // Reject spellings like "a01" that parse to a valid index.
        (k < self.n_p() && name == format!("a{k}")).then_some(GEOMETRY_ATTRIBUTES + k)
    }

    /// Writes the raw input vector of `(x_p, v, l, n, a)` into
    /// `out[..dim()]` in layout order: `a` shorter than `n_p` is padded with
    /// zeros, extra entries are ignored. The one place that knows the order
    /// of the raw input ([`Layout::POSITION`], [`Layout::VIEW`],
    /// [`Layout::LIGHT`], [`Layout::NORMAL`], [`Layout::PARAMS`]).
    #[inline]
    pub fn assemble(
        self,
        x_p: glam::Vec3,
        v: glam::Vec3,
        l: glam::Vec3,
        n: glam::Vec3,
        a: &[f32],
        out: &mut [f32; MAX_WIDTH],
    ) {
        for (first, u) in [(Self::POSITION, x_p), (Self::VIEW, v), (Self::LIGHT, l), (Self::NORMAL, n)] {
            out[first..first + 3].copy_from_slice(&u.to_array());
        }
        let n_p = self.n_p();
        let given = a.len().min(n_p);
        out[Self::PARAMS..Self::PARAMS + given].copy_from_slice(&a[..given]);
        out[Self::PARAMS + given..Self::PARAMS + n_p].fill(0.0);
    }
}

/// The raw input columns a leaf network actually reads.
///
/// Columns that are constant over a leaf's samples (one material: constant
/// `a`; a fixed light: constant `l`) carry no information and cannot be
/// normalised, so training drops them per leaf (DESIGN §5). The mask lists
/// the kept indices of the raw vector in increasing order.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InputMask {
    dim: u16,
    kept: Vec<u16>,
}

impl InputMask {
    /// A mask keeping the columns `kept` of a raw vector of length `dim`.
    ///
    /// # Errors
    /// [`CoreError::InvalidModel`] unless `kept` is strictly increasing and
    /// below `dim`, and `dim <= MAX_WIDTH`.
    pub fn new(dim: usize, kept: Vec<usize>) -> Result<Self> {
        if dim > MAX_WIDTH {
            return Err(CoreError::InvalidModel {
                reason: format!("input mask of dimension {dim} exceeds MAX_WIDTH = {MAX_WIDTH}"),
            });
        }
        if let Some(w) = kept.windows(2).find(|w| w[0] >= w[1]) {
            return Err(CoreError::InvalidModel {
                reason: format!("input mask indices must be strictly increasing, found {} then {}", w[0], w[1]),
            });
        }
        if let Some(&last) = kept.last()
            && last >= dim
        {
            return Err(CoreError::InvalidModel {
                reason: format!("input mask index {last} is out of range for dimension {dim}"),
            });
        }
        Ok(Self { dim: dim as u16, kept: kept.into_iter().map(|k| k as u16).collect() })
    }

    /// A mask keeping every column of `layout`.
    #[must_use]
    pub fn all(layout: Layout) -> Self {
        Self { dim: layout.dim() as u16, kept: (0..layout.dim() as u16).collect() }
    }

    /// Length of the raw vector the mask applies to.
    #[inline]
    #[must_use]
    pub fn dim(&self) -> usize {
        usize::from(self.dim)
    }

    /// Number of kept columns: the network's input width.
    #[inline]
    #[must_use]
    pub fn len(&self) -> usize {
        self.kept.len()
    }

    /// Whether no column is kept (the network is then a constant).
    #[inline]
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.kept.is_empty()
    }

    /// The kept raw indices, increasing.
    #[inline]
    pub fn kept(&self) -> impl ExactSizeIterator<Item = usize> + '_ {
        self.kept.iter().map(|&k| usize::from(k))
    }

    #[inline]
    pub(crate) fn kept_raw(&self) -> &[u16] {
        &self.kept
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_indices_agree() {
        let l = Layout::new(3).unwrap();
        assert_eq!(l.dim(), 15);
        for i in 0..l.dim() {
            let name = l.column_name(i).unwrap();
            assert_eq!(l.column_index(&name), Some(i), "{name}");
        }
        assert_eq!(l.column_name(15), None);
        assert_eq!(l.column_index("a3"), None);
        assert_eq!(l.column_index("a01"), None);
        assert_eq!(l.column_index("r"), None);
        assert_eq!(l.attribute(7), Some(Attribute::Light(1)));
        assert_eq!(l.attribute(14), Some(Attribute::Param(2)));
        assert_eq!(l.attribute(15), None);
        assert!(Layout::new(MAX_PARAMS).is_ok());
        assert!(matches!(Layout::new(MAX_PARAMS + 1), Err(CoreError::InvalidParameter { parameter: "n_p", .. })));
    }

    #[test]
    fn masks_validate() {
        assert!(InputMask::new(15, vec![0, 3, 14]).is_ok());
        assert!(InputMask::new(15, vec![3, 3]).is_err());
        assert!(InputMask::new(15, vec![4, 2]).is_err());
        assert!(InputMask::new(15, vec![15]).is_err());
        assert!(InputMask::new(MAX_WIDTH + 1, vec![]).is_err());
        let all = InputMask::all(Layout::new(2).unwrap());
        assert_eq!(all.kept().collect::<Vec<_>>(), (0..14).collect::<Vec<_>>());
    }

    #[test]
    fn assemble_pads_and_truncates_params() {
        let l = Layout::new(2).unwrap();
        let mut out = [7.0; MAX_WIDTH];
        let one = glam::Vec3::ONE;
        l.assemble(one, one * 2.0, one * 3.0, one * 4.0, &[5.0], &mut out);
        assert_eq!(&out[9..14], &[4.0, 4.0, 4.0, 5.0, 0.0]);
        l.assemble(one, one, one, one, &[5.0, 6.0, 9.0], &mut out);
        assert_eq!(&out[12..14], &[5.0, 6.0]);
    }
}

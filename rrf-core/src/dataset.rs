//! Training samples: one sample, and datasets stored as structure of arrays.

use std::collections::BTreeMap;

use glam::Vec3;

use crate::error::check_len;
use crate::meta::{self, MaterialParam};
use crate::{CoreError, Layout, Result};

/// One shading sample: the RRF inputs at a visible point and its indirect
/// radiance toward the viewer for a unit-intensity light (DESIGN §1).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// Object id (0 when a dataset has no object column).
    pub object: u32,
    /// Surface position.
    pub x_p: Vec3,
    /// Unit direction from the point toward the viewer.
    pub v: Vec3,
    /// Point-light position.
    pub l: Vec3,
    /// Shading normal, on the viewer's side.
    pub n: Vec3,
    /// Material parameters, `n_p` of them.
    pub a: Vec<f32>,
    /// Indirect radiance (RGB).
    pub rgb: Vec3,
    /// The variance of each channel's estimate of `rgb`, for a dataset that
    /// records it ([`Dataset::variance`]); `None` otherwise.
    pub var: Option<Vec3>,
}

/// Samples as structure of arrays, f32: one column per raw attribute (layout
/// order), three target columns (RGB), optionally an object id per sample,
/// and optionally the variance of each target ([`Dataset::variance`]).
///
/// Every value is finite (and every variance `>= 0`); constructors and
/// readers reject NaN and infinity with an error that says where.
///
/// A dataset also carries the metadata a model records, so that extraction
/// can record it and training copy it into the model: object names
/// ([`Dataset::object_name`]) and the material parameters' names and
/// meanings ([`Dataset::material_params`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Dataset {
    layout: Layout,
    inputs: Vec<Vec<f32>>,
    targets: [Vec<f32>; 3],
    objects: Option<Vec<u32>>,
    variance: Option<[Vec<f32>; 3]>,
    /// Sorted by id, names non-empty.
    object_names: Vec<(u32, String)>,
    material_params: Vec<MaterialParam>,
}

fn check_column(values: &[f32], name: &str) -> Result<()> {
    match values.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => {
            Err(CoreError::NonFinite { what: format!("column {name}"), index, value: f64::from(values[index]) })
        }
    }
}

fn check_variance(values: &[f32], name: &str, first_row: usize) -> Result<()> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(CoreError::NonFinite {
            what: format!("column {name}"),
            index: first_row + i,
            value: f64::from(values[i]),
        }),
        None => match values.iter().position(|&x| x < 0.0) {
            Some(i) => Err(CoreError::InvalidParameter {
                parameter: "variance",
                value: format!("{name}[{}] = {}", first_row + i, values[i]),
                reason: "a variance must not be negative",
            }),
            None => Ok(()),
        },
    }
}

/// Names of the target columns in the sample file.
pub const TARGET_NAMES: [&str; 3] = ["r", "g", "b"];

/// Names of the optional variance columns in the sample file, in target
/// order.
pub const VARIANCE_NAMES: [&str; 3] = ["var_r", "var_g", "var_b"];

impl Dataset {
    /// An empty dataset. `with_objects` says whether samples carry an object
    /// id column (written to and read from files).
    #[must_use]
    pub fn new(layout: Layout, with_objects: bool) -> Self {
        Self {
            layout,
            inputs: vec![Vec::new(); layout.dim()],
            targets: [Vec::new(), Vec::new(), Vec::new()],
            objects: with_objects.then(Vec::new),
            variance: None,
            object_names: Vec::new(),
            material_params: meta::default_params(layout),
        }
    }

    /// A dataset from its columns.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] for a wrong number of input columns
    /// or columns of unequal length, [`CoreError::NonFinite`] naming the
    /// column and row of the first NaN or infinite value.
    pub fn from_columns(
        layout: Layout,
        inputs: Vec<Vec<f32>>,
        targets: [Vec<f32>; 3],
        objects: Option<Vec<u32>>,
    ) -> Result<Self> {
        check_len("input columns", layout.dim(), inputs.len())?;
        let n = targets[0].len();
        for (k, c) in inputs.iter().enumerate() {
            let name = layout.column_name(k).unwrap_or_default();
            check_len(|| format!("length of column {name}"), n, c.len())?;
            check_column(c, &name)?;
        }
        for (c, name) in targets.iter().zip(TARGET_NAMES) {
            check_len(|| format!("length of column {name}"), n, c.len())?;
            check_column(c, name)?;
        }
        if let Some(o) = &objects {
            check_len("length of column object", n, o.len())?;
        }
        Ok(Self {
            layout,
            inputs,
            targets,
            objects,
            variance: None,
            object_names: Vec::new(),
            material_params: meta::default_params(layout),
        })
    }

    /// The same samples with their view columns replaced by
    /// [`crate::anchored_view`]`(anchor, x_p)`: what a model with this view
    /// anchor reads in place of `v` ([`crate::Rrf::with_view_anchor`]).
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] for an anchor that is not finite.
    pub fn with_view_anchor(mut self, anchor: Vec3) -> Result<Self> {
        if let Some(axis) = (0..3).find(|&k| !anchor[k].is_finite()) {
            return Err(CoreError::NonFinite {
                what: "view anchor".into(),
                index: axis,
                value: f64::from(anchor[axis]),
            });
        }
        let p = Layout::POSITION;
        for i in 0..self.len() {
            let x_p = Vec3::new(self.inputs[p][i], self.inputs[p + 1][i], self.inputs[p + 2][i]);
            let v = crate::anchored_view(anchor, x_p);
            for axis in 0..3 {
                self.inputs[Layout::VIEW + axis][i] = v[axis];
            }
        }
        Ok(self)
    }

    /// The same samples with a variance per target (`var_r`, `var_g`,
    /// `var_b`: how uncertain each channel's estimate is), replacing any
    /// they had.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] for a column whose length is not
    /// [`Dataset::len`], [`CoreError::NonFinite`] and
    /// [`CoreError::InvalidParameter`] naming the column and row of the
    /// first value that is not finite or is negative.
    pub fn with_variance(mut self, variance: [Vec<f32>; 3]) -> Result<Self> {
        for (c, name) in variance.iter().zip(VARIANCE_NAMES) {
            check_len(|| format!("length of column {name}"), self.len(), c.len())?;
            check_variance(c, name, 0)?;
        }
        self.variance = Some(variance);
        Ok(self)
    }

    /// The same samples without variance.
    #[must_use]
    pub fn without_variance(mut self) -> Self {
        self.variance = None;
        self
    }

    /// The variance of target `c` (0 = r, 1 = g, 2 = b); `None` past the
    /// end or when the dataset records no variance.
    #[must_use]
    pub fn variance(&self, c: usize) -> Option<&[f32]> {
        self.variance.as_ref()?.get(c).map(Vec::as_slice)
    }

    /// Whether the dataset records a variance per target.
    #[must_use]
    pub fn has_variance(&self) -> bool {
        self.variance.is_some()
    }

    /// The variance of sample `i` as RGB; `None` past the end or without
    /// variance.
    #[must_use]
    pub fn variance_rgb(&self, i: usize) -> Option<Vec3> {
        let v = self.variance.as_ref()?;
        Some(Vec3::new(*v[0].get(i)?, v[1][i], v[2][i]))
    }

    /// The same samples with these object names, replacing any they had (as
    /// [`crate::SceneRrf::with_object_names`]; an id need not occur in the
    /// samples).
    ///
    /// # Errors
    /// As [`crate::SceneRrf::with_object_names`].
    pub fn with_object_names<S: Into<String>>(mut self, names: impl IntoIterator<Item = (u32, S)>) -> Result<Self> {
        self.object_names = meta::object_names(names)?;
        Ok(self)
    }

    /// The name of an object, `None` when it has none.
    #[must_use]
    pub fn object_name(&self, object: u32) -> Option<&str> {
        meta::find_name(&self.object_names, object)
    }

    /// The named objects, in increasing id order.
    pub fn object_names(&self) -> impl ExactSizeIterator<Item = (u32, &str)> {
        self.object_names.iter().map(|(id, n)| (*id, n.as_str()))
    }

    /// The same samples with these descriptions of the material parameters.
    ///
    /// # Errors
    /// As [`crate::SceneRrf::with_material_params`].
    pub fn with_material_params(mut self, params: Vec<MaterialParam>) -> Result<Self> {
        meta::check_params(self.layout, &params)?;
        self.material_params = params;
        Ok(self)
    }

    /// The names and meanings of the material parameters, one per `a_k`
    /// (by default `a0`, `a1`, … with empty meanings).
    #[must_use]
    pub fn material_params(&self) -> &[MaterialParam] {
        &self.material_params
    }

    /// Appends a sample.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when `sample.a.len() != n_p`, or
    /// when the sample has a variance and the dataset does not record one
    /// or the other way round; [`CoreError::NonFinite`] for a NaN or
    /// infinite value and [`CoreError::InvalidParameter`] for a negative
    /// variance (the dataset is then unchanged).
    pub fn push(&mut self, sample: &Sample) -> Result<()> {
        check_len("material parameters of the sample", self.layout.n_p(), sample.a.len())?;
        check_len(
            "variance of the sample (1 = present, 0 = absent, as in the dataset)",
            usize::from(self.variance.is_some()),
            usize::from(sample.var.is_some()),
        )?;
        let row = self.len();
        if let Some(var) = sample.var {
            for (c, name) in VARIANCE_NAMES.iter().enumerate() {
                check_variance(&[var[c]], name, row)?;
            }
        }
        let mut raw = Vec::with_capacity(self.layout.dim());
        for v in [sample.x_p, sample.v, sample.l, sample.n] {
            raw.extend_from_slice(&v.to_array());
        }
        raw.extend_from_slice(&sample.a);
        for (k, &x) in raw
            .iter()
            .enumerate()
            .chain(sample.rgb.to_array().iter().enumerate().map(|(c, x)| (self.layout.dim() + c, x)))
        {
            if !x.is_finite() {
                let name = self.layout.column_name(k).unwrap_or_else(|| TARGET_NAMES[k - self.layout.dim()].to_owned());
                return Err(CoreError::NonFinite { what: format!("column {name}"), index: row, value: f64::from(x) });
            }
        }
        for (c, x) in self.inputs.iter_mut().zip(raw) {
            c.push(x);
        }
        for (c, x) in self.targets.iter_mut().zip(sample.rgb.to_array()) {
            c.push(x);
        }
        if let Some(o) = &mut self.objects {
            o.push(sample.object);
        }
        if let (Some(v), Some(var)) = (&mut self.variance, sample.var) {
            for (c, x) in v.iter_mut().zip(var.to_array()) {
                c.push(x);
            }
        }
        Ok(())
    }

    /// The attribute layout.
    #[must_use]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.targets[0].len()
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Raw input column `k` (layout order), `None` past the end.
    #[must_use]
    pub fn input(&self, k: usize) -> Option<&[f32]> {
        self.inputs.get(k).map(Vec::as_slice)
    }

    /// All input columns, in the form [`crate::Rrf::eval_batch`] takes.
    #[must_use]
    pub fn input_columns(&self) -> Vec<&[f32]> {
        self.inputs.iter().map(Vec::as_slice).collect()
    }

    /// Target column `c` (0 = r, 1 = g, 2 = b), `None` past the end.
    #[must_use]
    pub fn target(&self, c: usize) -> Option<&[f32]> {
        self.targets.get(c).map(Vec::as_slice)
    }

    /// The target of sample `i` as RGB.
    #[must_use]
    pub fn target_rgb(&self, i: usize) -> Option<Vec3> {
        Some(Vec3::new(*self.targets[0].get(i)?, self.targets[1][i], self.targets[2][i]))
    }

    /// The object ids, `None` when the dataset has no object column.
    #[must_use]
    pub fn objects(&self) -> Option<&[u32]> {
        self.objects.as_deref()
    }

    /// Object id of sample `i` (0 without an object column).
    #[must_use]
    pub fn object(&self, i: usize) -> u32 {
        self.objects.as_ref().and_then(|o| o.get(i).copied()).unwrap_or(0)
    }

    /// Sample `i`, `None` past the end.
    #[must_use]
    pub fn sample(&self, i: usize) -> Option<Sample> {
        let rgb = self.target_rgb(i)?;
        let col = |k: usize| self.inputs[k][i];
        let v3 = |k: usize| Vec3::new(col(k), col(k + 1), col(k + 2));
        Some(Sample {
            object: self.object(i),
            x_p: v3(Layout::POSITION),
            v: v3(Layout::VIEW),
            l: v3(Layout::LIGHT),
            n: v3(Layout::NORMAL),
            a: (Layout::PARAMS..self.layout.dim()).map(col).collect(),
            rgb,
            var: self.variance_rgb(i),
        })
    }

    /// Sample indices per object id, ids in increasing order.
    #[must_use]
    pub fn indices_by_object(&self) -> BTreeMap<u32, Vec<usize>> {
        let mut map: BTreeMap<u32, Vec<usize>> = BTreeMap::new();
        for i in 0..self.len() {
            map.entry(self.object(i)).or_default().push(i);
        }
        map
    }

    /// The samples at `indices`, in that order (repeats allowed), with
    /// their variance and the dataset's metadata.
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for an index past the end.
    pub fn subset(&self, indices: &[usize]) -> Result<Dataset> {
        if let Some(&bad) = indices.iter().find(|&&i| i >= self.len()) {
            return Err(CoreError::InvalidParameter {
                parameter: "indices",
                value: bad.to_string(),
                reason: "sample index past the end of the dataset",
            });
        }
        let pick = |c: &Vec<f32>| indices.iter().map(|&i| c[i]).collect::<Vec<f32>>();
        Ok(Self {
            layout: self.layout,
            inputs: self.inputs.iter().map(pick).collect(),
            targets: [pick(&self.targets[0]), pick(&self.targets[1]), pick(&self.targets[2])],
            objects: self.objects.as_ref().map(|o| indices.iter().map(|&i| o[i]).collect()),
            variance: self.variance.as_ref().map(|v| [pick(&v[0]), pick(&v[1]), pick(&v[2])]),
            object_names: self.object_names.clone(),
            material_params: self.material_params.clone(),
        })
    }

    /// Appends all samples of `other` (with their variance). The metadata
    /// of `self` (object names, material parameters) is kept; that of
    /// `other` is not looked at.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when the layouts differ, or one
    /// dataset has an object column or variance and the other does not.
    pub fn append(&mut self, other: &Dataset) -> Result<()> {
        check_len("n_p of the appended dataset", self.layout.n_p(), other.layout.n_p())?;
        check_len(
            "object columns of the appended dataset",
            usize::from(self.objects.is_some()),
            usize::from(other.objects.is_some()),
        )?;
        check_len(
            "variance columns of the appended dataset (1 = present, 0 = absent)",
            usize::from(self.variance.is_some()),
            usize::from(other.variance.is_some()),
        )?;
        for (c, o) in self.inputs.iter_mut().zip(&other.inputs) {
            c.extend_from_slice(o);
        }
        for (c, o) in self.targets.iter_mut().zip(&other.targets) {
            c.extend_from_slice(o);
        }
        if let (Some(c), Some(o)) = (&mut self.objects, &other.objects) {
            c.extend_from_slice(o);
        }
        if let (Some(c), Some(o)) = (&mut self.variance, &other.variance) {
            for (c, o) in c.iter_mut().zip(o) {
                c.extend_from_slice(o);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(i: f32) -> Sample {
        Sample {
            object: i as u32,
            x_p: Vec3::new(i, 1.0, 2.0),
            v: Vec3::Z,
            l: Vec3::new(0.0, 0.5, 0.0),
            n: Vec3::Y,
            a: vec![0.5, 0.25],
            rgb: Vec3::new(0.1 * i, 0.2, 0.3),
            var: None,
        }
    }

    #[test]
    fn push_and_read_back() {
        let mut d = Dataset::new(Layout::new(2).unwrap(), true);
        for i in 0..4 {
            d.push(&sample(i as f32)).unwrap();
        }
        assert_eq!(d.len(), 4);
        assert_eq!(d.sample(2), Some(sample(2.0)));
        assert_eq!(d.sample(4), None);
        assert_eq!(d.input(Layout::PARAMS + 1).unwrap(), &[0.25; 4]);
        assert_eq!(d.indices_by_object().len(), 4);
        let s = d.subset(&[3, 3, 0]).unwrap();
        assert_eq!(s.sample(1), Some(sample(3.0)));
        assert!(d.subset(&[4]).is_err());
        let mut e = d.clone();
        e.append(&s).unwrap();
        assert_eq!(e.len(), 7);
        assert!(e.append(&Dataset::new(Layout::new(2).unwrap(), false)).is_err());
    }

    #[test]
    fn bad_samples_are_rejected_and_leave_the_dataset_unchanged() {
        let mut d = Dataset::new(Layout::new(2).unwrap(), false);
        d.push(&sample(0.0)).unwrap();
        let mut s = sample(1.0);
        s.rgb.y = f32::NAN;
        let e = d.push(&s).unwrap_err();
        assert!(e.to_string().contains("column g[1]"), "{e}");
        s = sample(1.0);
        s.a.pop();
        assert!(matches!(d.push(&s), Err(CoreError::DimensionMismatch { .. })));
        s = sample(1.0);
        s.n.z = f32::INFINITY;
        assert!(d.push(&s).unwrap_err().to_string().contains("column nz"));
        assert_eq!(d.len(), 1);
        assert_eq!(d.object(0), 0);
    }

    #[test]
    fn variance_is_carried_through_push_subset_and_append() {
        let l = Layout::new(2).unwrap();
        let mut d = Dataset::new(l, true).with_variance([vec![], vec![], vec![]]).unwrap();
        assert!(d.push(&sample(0.0)).is_err(), "a sample without variance");
        for i in 0..3 {
            d.push(&Sample { var: Some(Vec3::new(0.0, 0.5, i as f32)), ..sample(i as f32) }).unwrap();
        }
        assert_eq!(d.variance(2).unwrap(), &[0.0, 1.0, 2.0]);
        assert_eq!(d.sample(1).unwrap().var, Some(Vec3::new(0.0, 0.5, 1.0)));
        let bad = Sample { var: Some(Vec3::new(0.0, -1.0, 0.0)), ..sample(9.0) };
        let e = d.push(&bad).unwrap_err();
        assert!(e.to_string().contains("var_g[3]"), "{e}");
        let bad = Sample { var: Some(Vec3::new(f32::NAN, 0.0, 0.0)), ..sample(9.0) };
        assert!(matches!(d.push(&bad), Err(CoreError::NonFinite { index: 3, .. })));
        assert_eq!(d.len(), 3);
        let s = d.subset(&[2, 0]).unwrap();
        assert_eq!(s.variance(2).unwrap(), &[2.0, 0.0]);
        let mut e = d.clone();
        e.append(&s).unwrap();
        assert_eq!(e.variance(2).unwrap(), &[0.0, 1.0, 2.0, 2.0, 0.0]);
        assert!(e.append(&s.clone().without_variance()).is_err());
        let mut plain = Dataset::new(l, false);
        plain.push(&sample(0.0)).unwrap();
        assert!(plain.push(&Sample { var: Some(Vec3::ZERO), ..sample(0.0) }).is_err());
        assert!(plain.variance(0).is_none() && !plain.has_variance());
        assert!(plain.clone().with_variance([vec![0.0], vec![0.0], vec![]]).is_err());
        assert!(plain.clone().with_variance([vec![0.0], vec![-0.5], vec![0.0]]).is_err());
        assert!(plain.with_variance([vec![0.0], vec![0.5], vec![0.0]]).unwrap().has_variance());
    }

    #[test]
    fn metadata_is_validated_and_kept_by_subset() {
        let l = Layout::new(2).unwrap();
        let d = Dataset::new(l, true)
            .with_object_names([(3, "lamp"), (1, "floor")])
            .unwrap()
            .with_material_params(vec![MaterialParam::new("rho", "albedo"), MaterialParam::new("a1", "")])
            .unwrap();
        assert_eq!(d.object_name(1), Some("floor"));
        assert_eq!(d.object_names().collect::<Vec<_>>(), vec![(1, "floor"), (3, "lamp")]);
        assert_eq!(d.material_params()[0].meaning, "albedo");
        let s = d.subset(&[]).unwrap();
        assert_eq!(s.object_name(3), Some("lamp"));
        assert_eq!(s.material_params(), d.material_params());
        assert!(d.clone().with_material_params(vec![]).is_err());
        assert!(d.with_object_names([(1, "a\u{7}")]).is_err());
        assert_eq!(Dataset::new(l, false).material_params()[1], MaterialParam::default_for(1));
    }

    #[test]
    fn from_columns_validates() {
        let l = Layout::new(0).unwrap();
        let good = || vec![vec![0.0f32; 2]; 12];
        let t = || [vec![0.0; 2], vec![0.0; 2], vec![0.0; 2]];
        assert!(Dataset::from_columns(l, good(), t(), None).is_ok());
        assert!(Dataset::from_columns(l, vec![vec![0.0; 2]; 11], t(), None).is_err());
        let mut bad = good();
        bad[4][1] = f32::NAN;
        let e = Dataset::from_columns(l, bad, t(), None).unwrap_err();
        assert!(e.to_string().contains("column vy[1]"), "{e}");
        assert!(Dataset::from_columns(l, good(), t(), Some(vec![0])).is_err());
    }
}

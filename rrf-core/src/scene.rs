//! A scene's model: one RRF per object id.

use glam::Vec3;

use crate::dataset::Dataset;
use crate::error::check_len;
use crate::meta::{self, MaterialParam};
use crate::metric::ErrorReport;
use crate::options::EvalOptions;
use crate::rrf::PointLight;
use crate::stats::LeafStats;
use crate::{CoreError, Layout, Result, Rrf};

/// The trained model of a scene: one [`Rrf`] per object id (objects are
/// topologically disconnected, so each gets its own partition; Ren et al.
/// 2013 §5), all with the same attribute layout. This is what a model file
/// holds, together with metadata that does not change evaluation: the
/// objects' names ([`SceneRrf::object_name`]), the names and meanings of
/// the material parameters ([`SceneRrf::material_params`]) and what training
/// measured at each leaf ([`SceneRrf::leaf_stats`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SceneRrf {
    layout: Layout,
    objects: Vec<(u32, Rrf)>,
    /// Sorted by id, names non-empty.
    object_names: Vec<(u32, String)>,
    /// One per material parameter.
    material_params: Vec<MaterialParam>,
    /// Sorted by id, each id one of `objects`, one entry per leaf.
    leaf_stats: Vec<(u32, Vec<LeafStats>)>,
}

impl SceneRrf {
    /// A scene model from `(object id, rrf)` pairs, in any order.
    ///
    /// # Errors
    /// [`CoreError::InvalidModel`] for a repeated object id,
    /// [`CoreError::DimensionMismatch`] when an RRF's layout differs.
    pub fn new(layout: Layout, objects: impl IntoIterator<Item = (u32, Rrf)>) -> Result<Self> {
        let mut objects: Vec<(u32, Rrf)> = objects.into_iter().collect();
        objects.sort_by_key(|(id, _)| *id);
        if let Some(w) = objects.windows(2).find(|w| w[0].0 == w[1].0) {
            return Err(CoreError::InvalidModel { reason: format!("object id {} appears twice", w[0].0) });
        }
        for (id, rrf) in &objects {
            check_len(|| format!("n_p of object {id}"), layout.n_p(), rrf.layout().n_p())?;
        }
        Ok(Self {
            layout,
            objects,
            object_names: Vec::new(),
            material_params: meta::default_params(layout),
            leaf_stats: Vec::new(),
        })
    }

    /// A scene with a single object, id 0.
    #[must_use]
    pub fn single(rrf: Rrf) -> Self {
        let layout = rrf.layout();
        Self {
            layout,
            objects: vec![(0, rrf)],
            object_names: Vec::new(),
            material_params: meta::default_params(layout),
            leaf_stats: Vec::new(),
        }
    }

    /// The same model with these object names, replacing any it had. An
    /// empty name is the same as no name; a name may be given for an object
    /// without a model (the scene's object list is usually longer than the
    /// list of objects with samples).
    ///
    /// # Errors
    /// [`CoreError::InvalidParameter`] for an id named twice, or a name that
    /// is longer than [`crate::model::MAX_NAME_BYTES`] or has control characters.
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

    /// The same model with these descriptions of its material parameters,
    /// one per `a_k` in order.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] unless there are `n_p` of them,
    /// [`CoreError::InvalidParameter`] for an empty, repeated, too long or
    /// control-character name, or a too long or control-character meaning
    /// (see [`MaterialParam`]).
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

    /// The same model with these training statistics for the leaves of
    /// `object`, replacing any it had: `stats[k]` describes leaf `k` (the
    /// payload index of the object's kd-tree, [`rrf_kdtree::KdTree::payloads`]).
    ///
    /// # Errors
    /// [`CoreError::UnknownObject`] when the model has no such object,
    /// [`CoreError::DimensionMismatch`] (naming the object, its leaf count
    /// and the number of statistics) unless there is one per leaf,
    /// [`CoreError::InvalidLeafStats`] naming the leaf and field of a value
    /// that breaks the rules of [`LeafStats`].
    pub fn with_leaf_stats(mut self, object: u32, stats: Vec<LeafStats>) -> Result<Self> {
        let rrf = self.get(object).ok_or(CoreError::UnknownObject { object })?;
        check_len(
            || format!("leaf statistics of object {object} (one per leaf)"),
            rrf.tree().leaf_count(),
            stats.len(),
        )?;
        for (leaf, s) in stats.iter().enumerate() {
            s.check().map_err(|(field, reason)| CoreError::InvalidLeafStats { object, leaf, field, reason })?;
        }
        match self.leaf_stats.binary_search_by_key(&object, |(id, _)| *id) {
            Ok(i) => self.leaf_stats[i].1 = stats,
            Err(i) => self.leaf_stats.insert(i, (object, stats)),
        }
        Ok(self)
    }

    /// The training statistics of an object's leaves, one per leaf in
    /// payload order; `None` when the object has none (or no model).
    #[must_use]
    pub fn leaf_stats(&self, object: u32) -> Option<&[LeafStats]> {
        self.leaf_stats.binary_search_by_key(&object, |(id, _)| *id).ok().map(|i| self.leaf_stats[i].1.as_slice())
    }

    /// The objects with training statistics, in increasing id order.
    pub(crate) fn all_leaf_stats(&self) -> impl Iterator<Item = (u32, &[LeafStats])> {
        self.leaf_stats.iter().map(|(id, s)| (*id, s.as_slice()))
    }

    /// The same model with `object` reading its view input from `anchor`
    /// ([`Rrf::with_view_anchor`]; `None` removes it).
    ///
    /// # Errors
    /// [`CoreError::UnknownObject`] when the model has no such object,
    /// [`CoreError::NonFinite`] for an anchor that is not finite.
    pub fn with_view_anchor(mut self, object: u32, anchor: Option<Vec3>) -> Result<Self> {
        let i = self
            .objects
            .binary_search_by_key(&object, |(id, _)| *id)
            .map_err(|_| CoreError::UnknownObject { object })?;
        self.objects[i].1.set_view_anchor(anchor)?;
        Ok(self)
    }

    /// The same model with every object evaluating with `options`
    /// ([`Rrf::with_options`]).
    #[must_use]
    pub fn with_options(mut self, options: EvalOptions) -> Self {
        for (_, rrf) in &mut self.objects {
            rrf.set_options(options);
        }
        self
    }

    /// The attribute layout shared by all objects.
    #[must_use]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The RRF of an object.
    #[must_use]
    pub fn get(&self, object: u32) -> Option<&Rrf> {
        self.objects.binary_search_by_key(&object, |(id, _)| *id).ok().map(|i| &self.objects[i].1)
    }

    /// The objects in increasing id order.
    pub fn objects(&self) -> impl ExactSizeIterator<Item = (u32, &Rrf)> {
        self.objects.iter().map(|(id, r)| (*id, r))
    }

    /// Total number of network parameters.
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.objects.iter().map(|(_, r)| r.n_params()).sum()
    }

    /// Total number of leaves.
    #[must_use]
    pub fn leaf_count(&self) -> usize {
        self.objects.iter().map(|(_, r)| r.tree().leaf_count()).sum()
    }

    /// [`Rrf::eval`] for an object; `None` for an object without a model.
    #[inline]
    #[must_use]
    pub fn eval(&self, object: u32, x_p: Vec3, v: Vec3, l: Vec3, n: Vec3, a: &[f32]) -> Option<Vec3> {
        self.get(object).map(|r| r.eval(x_p, v, l, n, a))
    }

    /// [`Rrf::eval_lights`] for an object; `None` for an object without a
    /// model.
    #[must_use]
    pub fn eval_lights(
        &self,
        object: u32,
        x_p: Vec3,
        v: Vec3,
        n: Vec3,
        a: &[f32],
        lights: &[PointLight],
    ) -> Option<Vec3> {
        self.get(object).map(|r| r.eval_lights(x_p, v, n, a, lights))
    }

    /// The model's prediction for every sample of a dataset (samples without
    /// an object column belong to object 0).
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when the dataset's layout differs,
    /// [`CoreError::UnknownObject`] for a sample of an object without a model.
    pub fn predict(&self, data: &Dataset) -> Result<Vec<Vec3>> {
        check_len("n_p of the dataset", self.layout.n_p(), data.layout().n_p())?;
        let mut out = vec![Vec3::ZERO; data.len()];
        for (object, indices) in data.indices_by_object() {
            let rrf = self.get(object).ok_or(CoreError::UnknownObject { object })?;
            if indices.len() == data.len() {
                rrf.eval_batch(&data.input_columns(), &mut out)?;
            } else {
                let part = data.subset(&indices)?;
                let mut values = vec![Vec3::ZERO; indices.len()];
                rrf.eval_batch(&part.input_columns(), &mut values)?;
                for (&i, v) in indices.iter().zip(values) {
                    out[i] = v;
                }
            }
        }
        Ok(out)
    }

    /// Relative L2 errors of the model on a dataset, overall and per object.
    ///
    /// # Errors
    /// As [`SceneRrf::predict`].
    pub fn evaluate(&self, data: &Dataset) -> Result<ErrorReport> {
        let predicted = self.predict(data)?;
        let mut report = ErrorReport::default();
        for (i, &p) in predicted.iter().enumerate() {
            if let Some(r) = data.target_rgb(i) {
                report.add(data.object(i), p, r);
            }
        }
        Ok(report)
    }
}

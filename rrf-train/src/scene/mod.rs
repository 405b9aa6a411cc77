//! Partitioned training of a whole scene: one kd-tree of leaf networks per
//! object, each leaf fitted by Levenberg-Marquardt, split where its errors
//! exceed 5 % (Ren et al. 2013 §5; seed report §4.1; DESIGN §1).

mod config;
mod eye;
mod fitter;
mod report;

use std::borrow::Cow;
use std::time::Instant;

use rrf_core::model::{InputMask, Leaf, MinMax, Mlp, YMIN};
use rrf_core::{Rrf, SceneRrf, data::Dataset};
use rrf_kdtree::{Aabb, BuildConfig, KdTree};

pub use config::{DEFAULT_MAX_ITERATIONS, TrainConfig, ViewInput};
pub use eye::common_eye;
pub use report::{LeafRow, TrainReport};

use crate::TrainError;
use crate::mlp::{TrainWarning, light_ids};
use fitter::LeafFitter;

/// The fallback model of an object with fewer samples than a leaf network
/// has weights: a leaf that predicts the mean of its targets everywhere
/// (a network whose weights are zero and whose output biases give the mean).
fn constant_leaf(data: &Dataset) -> Result<Leaf, TrainError> {
    let targets: Vec<&[f32]> = (0..3).filter_map(|c| data.target(c)).collect();
    let output = MinMax::fit(&targets)?;
    let mut params = vec![0.0f32; Mlp::parameter_count(1, &[1], 3)];
    let n = params.len();
    for (c, t) in targets.iter().enumerate() {
        let mean = t.iter().map(|&x| f64::from(x)).sum::<f64>() / t.len().max(1) as f64;
        // The output layer's bias in normalised units: the mapping the leaf reverses.
        params[n - 3 + c] = output.apply(c, mean as f32).unwrap_or(YMIN);
    }
    let mlp = Mlp::from_parameters(1, &[1], 3, &params)?;
    // One input column, whose weight is zero: the prediction does not depend on it.
    let input = MinMax::new(vec![0.0], vec![1.0])?;
    Ok(Leaf::new(InputMask::new(data.layout().dim(), vec![0])?, input, output, mlp)?)
}

/// Seed of an object's tree, so that objects do not share random streams.
fn object_seed(seed: u64, object: u32) -> u64 {
    seed ^ u64::from(object).wrapping_add(1).wrapping_mul(0xD1B5_4A32_D192_ED03)
}

/// Trains a partitioned RRF for every object of `dataset` (samples without
/// an object column form object 0): per object a kd-tree over its samples'
/// bounding box, each node fitted by [`crate::mlp::MlpTrainer`] and split at
/// the midpoint of its longest side (among `config.build.split_dims`) until
/// its training and validation errors, less the targets' noise where the
/// samples carry variances, are both below `config.build.error_threshold`,
/// it reaches `config.build.max_depth`, or a split would leave fewer than
/// [`TrainConfig::leaf_min_samples`] (or, on a light coordinate, fewer than
/// [`TrainConfig::min_split_lights`] distinct lights). Validation holds out
/// whole light positions ([`crate::mlp::Holdout::Lights`] by default), so
/// every stop decision measures the error on lights a fit has not seen.
///
/// `config.build.time_budget` bounds the wall time: once it is spent, nodes
/// stop splitting and running fits stop with their best weights so far
/// ([`crate::mlp::MlpTrainer::with_deadline`]); [`LeafRow::budget_cut`]
/// says which leaves it cut short.
///
/// `progress` is called (from any thread) with the samples of every leaf as
/// it is finished; they add up to `dataset.len()` by the end, which is what
/// a progress bar with the time left needs.
///
/// The model carries the dataset's material parameter names and meanings,
/// the names of its objects (those that have samples) and each leaf's
/// errors and noise floor ([`LeafRow::stats`]).
///
/// The result depends only on the data, `config` and `config.build.seed`,
/// not on the number of threads (unless the time budget runs out).
///
/// ```
/// use rrf_core::glam::Vec3;
/// use rrf_core::{Layout, data::{Dataset, Sample}};
/// use rrf_train::{TrainConfig, train_scene};
///
/// let mut samples = Dataset::new(Layout::new(3)?, false);
/// for i in 0..400 {
///     let x = i as f32 / 200.0 - 1.0;
///     let rgb = Vec3::splat(0.05 + 0.02 * x * x);
///     let (v, l, n, a) = (Vec3::Y, Vec3::new(0.0, 0.9, 0.0), Vec3::Y, vec![0.7; 3]);
///     samples.push(&Sample { object: 0, x_p: Vec3::new(x, -1.0, 0.5 * x), v, l, n, a, rgb, var: None })?;
/// }
/// let mut config = TrainConfig::default();
/// config.leaf = config.leaf.with_hidden(&[4]);
/// config.build.min_samples = Some(100);
/// let (model, report) = train_scene(&samples, &config, &|_| {})?;
/// assert_eq!(report.converged_leaves(), report.leaf_count());
/// let rgb = model.eval(0, Vec3::new(0.5, -1.0, 0.25), Vec3::Y, Vec3::new(0.0, 0.9, 0.0), Vec3::Y, &[0.7; 3]);
/// assert!((rgb.unwrap().x - 0.055).abs() < 0.005);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
///
/// # Errors
/// [`TrainError::InvalidParameter`] for an empty dataset or invalid
/// settings; [`TrainError::UnencodableTarget`] for a target the leaves'
/// output encoding cannot represent (a negative one under
/// [`rrf_core::model::OutputEncoding::Sqrt`], the default); [`TrainError::TooFewSamples`] and the trainer's other errors
/// when a leaf cannot be trained at all; [`TrainError::Build`] naming the
/// object whose kd-tree build failed.
pub fn train_scene(
    dataset: &Dataset,
    config: &TrainConfig,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(SceneRrf, TrainReport), TrainError> {
    let start = Instant::now();
    if dataset.is_empty() {
        return Err(TrainError::InvalidParameter {
            parameter: "dataset",
            value: "0 samples".into(),
            reason: "there is nothing to train on",
        });
    }
    if config.samples_per_weight == 0 {
        return Err(TrainError::InvalidParameter {
            parameter: "samples_per_weight",
            value: "0".into(),
            reason: "must be at least 1",
        });
    }
    config.leaf.validate()?;
    // Checked once on the whole file, so that the error names the sample's row there, not in a leaf.
    crate::mlp::encoded_targets(dataset, config.leaf.output_encoding())?;
    let layout = dataset.layout();
    if let Some(&k) = config.leaf.ignored_inputs().iter().find(|&&k| k >= layout.dim()) {
        return Err(TrainError::InvalidParameter {
            parameter: "ignored_inputs",
            value: k.to_string(),
            reason: "past the last raw input column",
        });
    }
    let min_samples = config.leaf_min_samples(layout.dim());
    let deadline = config.build.time_budget.and_then(|b| start.checked_add(b));
    let trainer = config.leaf_for(dataset).with_deadline(deadline);
    let anchor = config.view_anchor(dataset);
    // The networks are fitted on the inputs they will be evaluated on: the direction toward the eye.
    let anchored = anchor.map(|c| dataset.clone().with_view_anchor(c)).transpose()?;
    let dataset = anchored.as_ref().unwrap_or(dataset);

    let mut objects = Vec::new();
    let mut leaves = Vec::new();
    let mut stats = Vec::new();
    let mut nodes_fitted = 0;
    let mut constants = Vec::new();
    let subset = |indices: &[usize]| -> Result<Cow<'_, Dataset>, TrainError> {
        Ok(if indices.len() == dataset.len() { Cow::Borrowed(dataset) } else { Cow::Owned(dataset.subset(indices)?) })
    };
    // One subset at a time (a second copy of the data at most); where no object can have a
    // network, the request cannot be met and the trainer's error says why.
    let by_object = dataset.indices_by_object();
    // A network reading every input has the most weights: objects with more samples are never
    // small, and only the others need their subset looked at twice.
    let most = Mlp::parameter_count(layout.dim(), trainer.hidden(), 3);
    let mut small = Vec::with_capacity(by_object.len());
    for indices in by_object.values() {
        small.push(
            indices.len() < most && {
                let data = subset(indices)?;
                data.len() < trainer.weights_for(&data)
            },
        );
    }
    let fallback = small.iter().any(|s| !s);
    for ((object, indices), small) in by_object.into_iter().zip(small) {
        let data = subset(&indices)?;
        drop(indices);
        let columns = data.input_columns();
        if small && fallback {
            // Too few samples for a network in a scene whose other objects have them: the mean.
            let bounds = Aabb::enclosing_columns(&columns)
                .map_err(|source| TrainError::Build { object, source: Box::new(source.into()) })?;
            let tree = KdTree::single(bounds, constant_leaf(&data)?);
            constants.push((object, data.len()));
            objects.push((object, Rrf::new(layout, tree)?.with_view_anchor(anchor)?));
            continue;
        }
        let (lights, _) = light_ids(&data);
        let fitter = LeafFitter {
            data: &data,
            trainer: &trainer,
            min_samples,
            lights: &lights,
            min_split_lights: config.min_split_lights,
            progress,
        };
        let build = BuildConfig {
            min_samples: Some(min_samples),
            max_leaf_samples: config.max_leaf_samples(layout.dim()),
            time_budget: config.build.time_budget.map(|b| b.saturating_sub(start.elapsed())),
            seed: object_seed(config.build.seed, object),
            ..config.build.clone()
        };
        let (tree, report) = rrf_kdtree::build(&columns, &fitter, &build)
            .map_err(|source| TrainError::Build { object, source: Box::new(source) })?;
        nodes_fitted += report.nodes_fitted;
        for (rep, fit) in report.leaves.iter().zip(tree.payloads()) {
            leaves.push(LeafRow {
                object,
                leaf: rep.payload,
                depth: rep.depth,
                bounds: rep.bounds.clone(),
                samples: rep.samples,
                train_error: rep.train_error,
                validation_error: rep.validation_error,
                iterations: fit.iterations,
                termination: fit.termination,
                stop: rep.stop,
                seconds: rep.seconds,
                warnings: fit.warnings.clone(),
                trace: fit.trace.clone(),
                validation_samples: fit.validation_samples,
                validation_lights: fit.validation_lights,
                train_noise: fit.train_noise,
                validation_noise: fit.validation_noise,
                budget_cut: fit.termination == crate::Termination::TimeBudget
                    || fit.warnings.contains(&TrainWarning::DeadlineReached),
                refit_iterations: fit.refit_iterations,
            });
        }
        let first = leaves.len() - report.leaves.len();
        stats.push((object, leaves[first..].iter().map(LeafRow::stats).collect::<Vec<_>>()));
        objects.push((object, Rrf::new(layout, tree.map(|f| f.leaf))?.with_view_anchor(anchor)?));
    }
    let trained: Vec<u32> = objects.iter().map(|(id, _)| *id).collect();
    let names = dataset.object_names().filter(|(id, _)| trained.binary_search(id).is_ok());
    let mut scene = SceneRrf::new(layout, objects)?
        .with_object_names(names)?
        .with_material_params(dataset.material_params().to_vec())?;
    for (object, s) in stats {
        scene = scene.with_leaf_stats(object, s)?;
    }
    let report = TrainReport {
        leaves,
        samples: dataset.len(),
        objects: scene.objects().len(),
        weights: scene.n_params(),
        model_bytes: scene.to_bytes()?.len(),
        nodes_fitted,
        wall_seconds: start.elapsed().as_secs_f64(),
        error_threshold: config.build.error_threshold,
        ignored_view: trainer.ignored_inputs().contains(&rrf_core::Layout::VIEW),
        view_anchor: anchor,
        constant_objects: constants,
    };
    Ok((scene, report))
}

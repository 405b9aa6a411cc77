//! Samples where the error is: after a first model, a second extraction
//! pass spends its samples on the leaves whose fits are worst, chosen by
//! their validation errors only (never by the held-out configurations).

use rand::distr::Distribution;
use rrf::rrf_scene::{ExtractSettings, SceneFile, TargetedReport, extract_where};
use rrf::{Dataset, SceneRrf, TrainConfig};

use crate::LabError;

/// A cheap model whose leaves' errors say where a second pass should
/// sample: `train` with one network per leaf and at most `iterations`
/// Levenberg-Marquardt iterations per fit. Its tree is the same as the
/// full training's (nodes above the leaf size split unfitted), so its
/// leaves are the regions the final model will refine.
#[must_use]
pub fn pilot_config(train: &TrainConfig, iterations: usize) -> TrainConfig {
    let mut pilot = train.clone();
    let solver = pilot.leaf.solver().clone().with_max_iterations(iterations);
    pilot.leaf = pilot.leaf.with_ensemble(1).with_solver(solver);
    pilot
}

/// A leaf of a first model and the samples a second pass adds to it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineTarget {
    /// The object.
    pub object: u32,
    /// The leaf's payload index in the object's kd-tree.
    pub leaf: usize,
    /// Its validation error less its targets' noise floor (in quadrature),
    /// from the model's leaf statistics.
    pub error: f64,
    /// Its samples in the first pass.
    pub samples: usize,
    /// Samples the second pass adds.
    pub quota: usize,
}

/// Shares `budget` new samples among the leaves of `model` in proportion to
/// each leaf's sample count times its model error to the power `power`
/// (2: the leaf's part of the squared training-set error; 0: evenly by
/// samples, as a first pass spends them), taking the error from the leaf statistics
/// the model file carries: the validation error (the training error where
/// there is none) with the noise floor taken out in quadrature. Leaves
/// without statistics get nothing; the result is in object, then leaf,
/// order, and its quotas add up to `budget` (less rounding) when any leaf
/// has a non-zero error.
#[must_use]
pub fn refine_targets(model: &SceneRrf, budget: usize, power: f64) -> Vec<RefineTarget> {
    let mut targets: Vec<RefineTarget> = Vec::new();
    for (object, _) in model.objects() {
        for (leaf, s) in model.leaf_stats(object).into_iter().flatten().enumerate() {
            let e = s.validation_error.unwrap_or(s.train_error);
            let noise = s.noise_floor.unwrap_or(0.0);
            let error = (e * e - noise * noise).max(0.0).sqrt();
            targets.push(RefineTarget { object, leaf, error, samples: s.samples as usize, quota: 0 });
        }
    }
    let weight = |t: &RefineTarget| t.error.powf(power) * t.samples as f64;
    let total: f64 = targets.iter().map(weight).sum();
    if total > 0.0 {
        for t in &mut targets {
            t.quota = (budget as f64 * weight(t) / total).round() as usize;
        }
    }
    targets
}

/// The second pass: extracts the quotas of `targets` ([`refine_targets`])
/// with [`extract_where`], a candidate counting for the target whose leaf
/// `model` routes it to. Draws at most `max_configurations` configurations.
///
/// # Errors
/// As [`extract_where`].
pub fn refine_samples<D: Distribution<glam::Vec3> + Sync + ?Sized>(
    file: &SceneFile,
    model: &SceneRrf,
    targets: &[RefineTarget],
    directions: &D,
    settings: &ExtractSettings,
    max_configurations: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Dataset, TargetedReport), LabError> {
    let quotas: Vec<usize> = targets.iter().map(|t| t.quota).collect();
    let layout = model.layout();
    let accept = |s: &rrf::rrf_core::data::Sample| {
        let rrf = model.get(s.object)?;
        let mut raw = [0.0f32; rrf::rrf_core::MAX_WIDTH];
        layout.assemble(s.x_p, s.v, s.l, s.n, &s.a, &mut raw);
        let leaf = rrf.tree().find_index(&raw[..layout.dim()]).ok()?;
        targets.iter().position(|t| t.object == s.object && t.leaf == leaf)
    };
    Ok(extract_where(file, &quotas, &accept, directions, settings, max_configurations, progress)?)
}

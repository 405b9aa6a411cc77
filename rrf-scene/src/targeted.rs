//! A second extraction pass that puts samples where a caller wants them
//! (for the RRF: in the kd-tree leaves whose fits are worst), instead of
//! spreading them evenly over the configurations as [`crate::extract`] does.

use glam::Vec3;
use rand::RngExt;
use rand::distr::Distribution;
use rayon::prelude::*;
use rrf_core::data::{Dataset, Sample};

use crate::camera::SphericalCamera;
use crate::error::{Result, invalid};
use crate::extract::{ExtractSettings, empty_samples, indirect_estimate, is_inside};
use crate::mesh::SurfacePoint;
use crate::rng::stream;
use crate::scene_file::SceneFile;

/// Configurations drawn per round of [`extract_where`]: enough to keep both
/// cores busy tracing candidate rays, few enough that a round past the last
/// quota wastes little.
const ROUND: usize = 2048;

/// What [`extract_where`] did.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct TargetedReport {
    /// Samples written, per quota (in the order of the quotas).
    pub filled: Vec<usize>,
    /// Configurations drawn (camera and light positions).
    pub configurations: usize,
    /// Of those, the ones left out because the camera or the light lay
    /// inside closed geometry.
    pub inside: usize,
    /// Visible points found by the candidate rays.
    pub candidates: usize,
}

impl TargetedReport {
    /// Samples written in all.
    #[must_use]
    pub fn samples(&self) -> usize {
        self.filled.iter().sum()
    }
}

/// A visible point kept for a quota, before its target is estimated.
struct Candidate {
    sp: SurfacePoint,
    v: Vec3,
    light: Vec3,
}

/// Extracts samples at the visible points that `accept` assigns to one of
/// `quotas`, until every quota is filled or `max_configurations` camera and
/// light positions have been drawn.
///
/// Configurations are drawn uniformly from the file's camera and light
/// regions (a position inside closed geometry, by [`is_inside`] with
/// `settings.inside`, discards its configuration); each casts
/// `settings.dirs` rays from the camera in directions from `directions`.
/// Every hit becomes a candidate [`Sample`] (target and variance zero) that
/// `accept` maps to a quota index, or to `None`; candidates fill their quota
/// in drawing order, and only the kept ones get the `settings.spp`-path
/// estimate of their indirect radiance, exactly as [`crate::extract`]
/// computes it. Rays are cheap beside paths, so a quota that few rays reach
/// costs rays, not estimates.
///
/// The result depends on `settings.seed` only, not on the number of
/// threads. The report says how far each quota was filled; `progress(n)`
/// reports `n` more samples estimated.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] for `dirs == 0` or `spp == 0`.
pub fn extract_where<D: Distribution<Vec3> + Sync + ?Sized>(
    file: &SceneFile,
    quotas: &[usize],
    accept: &(dyn Fn(&Sample) -> Option<usize> + Sync),
    directions: &D,
    settings: &ExtractSettings,
    max_configurations: usize,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Dataset, TargetedReport)> {
    if settings.dirs == 0 {
        return Err(invalid("dirs", 0, "must be at least 1"));
    }
    if settings.spp == 0 {
        return Err(invalid("spp", 0, "must be at least 1"));
    }
    let scene = &file.scene;
    // Streams of their own, apart from the first pass's `(seed, index)`.
    let (draw_seed, path_seed) = (settings.seed ^ 0x7A4E_7ED0_0000_0001, settings.seed ^ 0x7A4E_7ED0_0000_0002);
    let mut remaining = quotas.to_vec();
    let mut kept: Vec<(usize, Candidate)> = Vec::new();
    let mut report = TargetedReport { filled: vec![0; quotas.len()], ..TargetedReport::default() };
    while remaining.iter().any(|&r| r > 0) && report.configurations < max_configurations {
        let first = report.configurations;
        let count = ROUND.min(max_configurations - first);
        let rounds: Vec<Option<Vec<(usize, Candidate)>>> = (first..first + count)
            .into_par_iter()
            .map(|c| {
                let mut rng = stream(draw_seed, c as u64);
                let u = |rng: &mut rand::rngs::SmallRng| Vec3::new(rng.random(), rng.random(), rng.random());
                let camera = file.camera_region.lerp(u(&mut rng));
                let light = file.light_region.lerp(u(&mut rng));
                if is_inside(scene, camera, &settings.inside, directions, &mut rng)
                    || is_inside(scene, light, &settings.inside, directions, &mut rng)
                {
                    return None;
                }
                let mut found = Vec::new();
                for _ in 0..settings.dirs {
                    let ray = SphericalCamera { position: camera }.ray(directions, &mut rng);
                    let Some(sp) = scene.intersect(&ray) else { continue };
                    let v = -ray.dir.normalize();
                    let candidate = Sample {
                        object: sp.object,
                        x_p: sp.p,
                        v,
                        l: light,
                        n: sp.ns,
                        a: scene.params_at(&sp).unwrap_or_default(),
                        rgb: Vec3::ZERO,
                        var: None,
                    };
                    found.push((accept(&candidate), Candidate { sp, v, light }));
                }
                Some(found.into_iter().filter_map(|(q, c)| q.map(|q| (q, c))).collect())
            })
            .collect();
        report.configurations += count;
        for found in rounds {
            let Some(found) = found else {
                report.inside += 1;
                continue;
            };
            for (q, c) in found {
                report.candidates += 1;
                if let Some(r) = remaining.get_mut(q).filter(|r| **r > 0) {
                    *r -= 1;
                    report.filled[q] += 1;
                    kept.push((q, c));
                }
            }
        }
    }
    let samples: Vec<Sample> = kept
        .par_iter()
        .enumerate()
        .map(|(k, (_, c))| {
            let mut rng = stream(path_seed, k as u64);
            let estimate = indirect_estimate(scene, &settings.tracer, settings.spp, (&c.sp, c.v, c.light), &mut rng);
            progress(1);
            Sample {
                object: c.sp.object,
                x_p: c.sp.p,
                v: c.v,
                l: c.light,
                n: c.sp.ns,
                a: scene.params_at(&c.sp).unwrap_or_default(),
                rgb: estimate.mean().as_vec3(),
                var: estimate.variance_of_mean().map(|v| v.as_vec3()),
            }
        })
        .collect();
    let mut data = empty_samples(scene, settings.spp)?;
    for s in &samples {
        data.push(s)?;
    }
    Ok((data, report))
}

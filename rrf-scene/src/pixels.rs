//! Per-pixel extraction: the data a renderer of its own produces for
//! training, one fixed pinhole camera and a few dozen light positions, one
//! sample per covered pixel and light, with the variance of each target.

use glam::Vec3;
use rayon::prelude::*;
use rrf_core::data::{Dataset, Sample};
use rrf_sampling::LatinHypercube;

use crate::camera::PinholeCamera;
use crate::error::{Result, invalid};
use crate::extract::{InsideTest, SphereMethod, empty_samples, indirect_estimate, replace_inside};
use crate::gbuffer::GBuffer;
use crate::integrator::PathTracer;
use crate::rng::{splitmix64, stream};
use crate::scene::Scene;
use crate::scene_file::Region;

/// How to extract per-pixel samples ([`extract_pixels`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelSettings {
    /// Paths per sample, `K` (at least 1; with 2 or more each sample
    /// records the variance of its target).
    pub spp: u32,
    /// The seed; the result does not depend on the number of threads.
    pub seed: u64,
    /// The path tracer (its indirect mode gives the targets); by default
    /// with light connections, as [`crate::ExtractSettings`].
    pub tracer: PathTracer,
}

impl Default for PixelSettings {
    /// 64 paths per sample, seed 0, the path tracer with light connections.
    fn default() -> Self {
        Self { spp: 64, seed: 0, tracer: PathTracer::default().with_light_connections(true) }
    }
}

/// What per-pixel extraction did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PixelReport {
    /// Samples written: `covered × lights`.
    pub samples: usize,
    /// Pixels of the camera, `width × height`.
    pub pixels: usize,
    /// Pixels whose centre ray hits geometry (one sample per light each).
    pub covered: usize,
    /// Light positions.
    pub lights: usize,
}

/// Extracts one sample per light and covered pixel, the data shape of a
/// renderer that renders a few light positions through one fixed camera
/// (the seed's §2.1 with the spherical cameras replaced by the pinhole
/// camera of DESIGN §3).
///
/// For light `k` (a unit-intensity point light at `lights[k]`) and pixel
/// `p` (row-major) whose centre ray hits geometry ([`GBuffer::trace`]), the
/// sample has the visible point's inputs ([`GBuffer::inputs`]: `x_p`, `v`
/// toward the camera, `n` the shading normal, `a` the material's
/// parameters, the object id), `l = lights[k]`, and as target the mean of
/// `settings.spp` estimates of the indirect radiance leaving `x_p` toward
/// the camera ([`PathTracer::radiance_at`] in [`Mode::Indirect`](crate::Mode::Indirect), as
/// [`crate::extract()`] computes it). With `spp >= 2` each sample records the
/// variance of that mean (the unbiased sample variance of the estimates
/// over `spp`, per channel); with `spp == 1` the dataset has no variance.
///
/// Samples are in light-major order (light 0's covered pixels row by row,
/// then light 1's, …). Pair `(k, p)` draws from the random stream
/// `(seed, k · width · height + p)`, so the result does not depend on the
/// number of threads. `progress(n)` reports `n` more (light, pixel) pairs
/// done, `lights.len() × width × height` in all (covered or not). The
/// dataset records the scene's object names and what its material
/// parameters mean, as [`crate::extract()`]'s does.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] for `settings.spp == 0`
/// (`spp`), no light (`lights`), a light position that is not finite
/// (`lights[k]`), or more pairs than a `u64` index holds.
pub fn extract_pixels(
    scene: &Scene,
    camera: &PinholeCamera,
    lights: &[Vec3],
    settings: &PixelSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Dataset, PixelReport)> {
    if settings.spp == 0 {
        return Err(invalid("spp", 0, "must be at least 1"));
    }
    if lights.is_empty() {
        return Err(invalid("lights", "[]", "must hold at least one light position"));
    }
    if let Some((k, l)) = lights.iter().enumerate().find(|(_, l)| !l.is_finite()) {
        return Err(invalid(format!("lights[{k}]"), format!("{:?}", l.to_array()), "must be finite"));
    }
    let pixels = camera.width() as usize * camera.height() as usize;
    let total = lights
        .len()
        .checked_mul(pixels)
        .filter(|&t| u64::try_from(t).is_ok())
        .ok_or_else(|| invalid("lights", lights.len(), "lights × pixels overflows the sample index"))?;
    let g = GBuffer::trace(scene, camera);
    let samples: Vec<Option<Sample>> = (0..total)
        .into_par_iter()
        .map(|index| {
            let (k, p) = (index / pixels, index % pixels);
            let sample = g.points()[p].as_ref().zip(g.inputs(scene, p)).map(|(sp, inputs)| {
                let mut rng = stream(settings.seed, index as u64);
                let estimate =
                    indirect_estimate(scene, &settings.tracer, settings.spp, (sp, inputs.v, lights[k]), &mut rng);
                Sample {
                    object: inputs.object,
                    x_p: inputs.x_p,
                    v: inputs.v,
                    l: lights[k],
                    n: inputs.n,
                    a: inputs.a.to_vec(),
                    rgb: estimate.mean().as_vec3(),
                    var: estimate.variance_of_mean().map(|v| v.as_vec3()),
                }
            });
            progress(1);
            sample
        })
        .collect();
    let mut data = empty_samples(scene, settings.spp)?;
    for s in samples.iter().flatten() {
        data.push(s)?;
    }
    let covered = g.points().iter().filter(|sp| sp.is_some()).count();
    Ok((data, PixelReport { samples: covered * lights.len(), pixels, covered, lights: lights.len() }))
}

/// `n` light positions from a Latin hypercube over `region` (McKay, Beckman
/// and Conover, Technometrics 21(2), 1979: every coordinate falls once in
/// each of `n` strata), those inside closed geometry replaced by
/// [`replace_inside`] (directions from [`SphereMethod::Marsaglia`]); returns
/// the positions, in the design's order, and how many were replaced. The
/// design draws from the random stream `(seed, u64::MAX)`, the replacements
/// from streams of `splitmix64(seed) ^ 1`, as [`crate::extract_scene`]
/// draws its light positions; the same seed gives the same positions on
/// any number of threads.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] for `n == 0` (`n`) or when no
/// position outside closed geometry is found for a replacement
/// (`light_region`); [`crate::SceneError::Sampling`] for a region of zero
/// extent on an axis.
pub fn lhs_light_positions(
    scene: &Scene,
    region: &Region,
    n: usize,
    inside: &InsideTest,
    seed: u64,
) -> Result<(Vec<Vec3>, usize)> {
    if n == 0 {
        return Err(invalid("n", 0, "must be at least 1"));
    }
    let lo: Vec<f64> = region.min.to_array().into_iter().map(f64::from).collect();
    let hi: Vec<f64> = region.max.to_array().into_iter().map(f64::from).collect();
    let design = LatinHypercube::new(n, &lo, &hi)?.sample(&mut stream(seed, u64::MAX));
    let mut positions: Vec<Vec3> = design.rows().map(|r| Vec3::new(r[0] as f32, r[1] as f32, r[2] as f32)).collect();
    let replaced = replace_inside(
        scene,
        "light_region",
        region,
        &mut positions,
        inside,
        &SphereMethod::Marsaglia,
        splitmix64(seed) ^ 1,
    )?;
    Ok((positions, replaced))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SceneFile;

    fn cornell() -> SceneFile {
        SceneFile::load(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json")).unwrap()
    }

    #[test]
    fn bad_settings_name_the_parameter() {
        let f = cornell();
        let camera = f.camera.with_size(4, 4).unwrap();
        let light = [Vec3::new(0.0, 0.5, 0.0)];
        let zero = PixelSettings { spp: 0, ..Default::default() };
        let e = extract_pixels(&f.scene, &camera, &light, &zero, &|_| {}).unwrap_err();
        assert!(e.to_string().starts_with("spp = 0"), "{e}");
        let e = extract_pixels(&f.scene, &camera, &[], &PixelSettings::default(), &|_| {}).unwrap_err();
        assert!(e.to_string().starts_with("lights = []"), "{e}");
        let bad = [light[0], Vec3::new(f32::NAN, 0.0, 0.0)];
        let e = extract_pixels(&f.scene, &camera, &bad, &PixelSettings::default(), &|_| {}).unwrap_err();
        assert!(e.to_string().starts_with("lights[1] = "), "{e}");
        let e = lhs_light_positions(&f.scene, &f.light_region, 0, &InsideTest::default(), 1).unwrap_err();
        assert!(e.to_string().starts_with("n = 0"), "{e}");
    }

    #[test]
    fn one_path_per_sample_records_no_variance() {
        let f = cornell();
        let camera = f.camera.with_size(3, 3).unwrap();
        let settings = PixelSettings { spp: 1, ..Default::default() };
        let (data, report) = extract_pixels(&f.scene, &camera, &[Vec3::Y * 0.5], &settings, &|_| {}).unwrap();
        assert_eq!((data.len(), report.samples), (report.covered, report.covered));
        assert!(!data.has_variance());
    }
}

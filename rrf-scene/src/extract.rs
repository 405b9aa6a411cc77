//! Extraction of training samples (the seed's §2.1): spherical cameras and
//! point lights at given positions, directions around each camera, and the
//! indirect radiance at each visible point.

use glam::Vec3;
use rand::distr::Distribution;
use rand::{Rng, RngExt};
use rayon::prelude::*;
use rrf_core::{
    PointLight,
    data::{Dataset, Sample},
};
use rrf_sampling::LatinHypercube;
use rrf_sampling::optimize::CdOptimizer;
use rrf_sampling::sphere::{Cook, Marsaglia, Muller};

use crate::camera::SphericalCamera;
use crate::error::{Result, invalid};
use crate::estimate::MeanVar;
use crate::integrator::{Mode, PathTracer};
use crate::rng::stream;
use crate::scene::Scene;
use crate::scene_file::{Region, SceneFile};

/// The uniform sphere sampler of the directions around each camera (from
/// `rrf-sampling`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SphereMethod {
    /// Marsaglia, "Choosing a Point from the Surface of a Sphere", Ann.
    /// Math. Statist. 43(2), 1972.
    #[default]
    Marsaglia,
    /// Cook, "Rational formulae for the production of a spherically
    /// symmetric probability distribution", Math. Comp. 11, 1957.
    Cook,
    /// Muller, "A note on a method for generating points uniformly on
    /// n-dimensional spheres", Comm. ACM 2(4), 1959.
    Muller,
}

impl Distribution<Vec3> for SphereMethod {
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        match self {
            Self::Marsaglia => Marsaglia.sample(rng),
            Self::Cook => Cook.sample(rng),
            Self::Muller => Muller.sample(rng),
        }
    }
}

/// `n` camera/light configurations from a Latin hypercube over the product
/// of the two regions (McKay, Beckman and Conover, "A Comparison of Three
/// Methods for Selecting Values of Input Variables in the Analysis of
/// Output from a Computer Code", Technometrics 21(2), 1979): every camera
/// and light coordinate falls once in each of `n` strata.
///
/// # Errors
/// [`crate::SceneError::Sampling`] for `n == 0` or a region of zero extent
/// on an axis.
pub fn lhs_configurations<R: Rng + ?Sized>(
    n: usize,
    camera_region: &Region,
    light_region: &Region,
    rng: &mut R,
) -> Result<Vec<Configuration>> {
    designed_configurations(n, camera_region, light_region, ConfigDesign::Plain, rng)
}

/// How [`extract_scene`] places its configurations in the product of the
/// camera and light regions: a Latin hypercube, optimised or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum ConfigDesign {
    /// A random Latin hypercube ([`lhs_configurations`]).
    #[default]
    Plain,
    /// A Latin hypercube whose centred L2 discrepancy is lowered by random
    /// column exchanges (`rrf_sampling::optimize::CdOptimizer` with its
    /// default budget; 8·N² bytes while it runs).
    CenteredDiscrepancy,
}

/// `n` configurations from a Latin hypercube over the two regions, placed
/// as `design` says ([`lhs_configurations`] is the plain one).
///
/// # Errors
/// As [`lhs_configurations`].
pub fn designed_configurations<R: Rng + ?Sized>(
    n: usize,
    camera_region: &Region,
    light_region: &Region,
    design: ConfigDesign,
    rng: &mut R,
) -> Result<Vec<Configuration>> {
    let lo: Vec<f64> =
        camera_region.min.to_array().into_iter().chain(light_region.min.to_array()).map(f64::from).collect();
    let hi: Vec<f64> =
        camera_region.max.to_array().into_iter().chain(light_region.max.to_array()).map(f64::from).collect();
    let mut points = LatinHypercube::new(n, &lo, &hi)?.sample(rng);
    if design == ConfigDesign::CenteredDiscrepancy {
        CdOptimizer::new().optimize(&mut points, rng);
    }
    Ok(points
        .rows()
        .map(|r| {
            let v = |k: usize| Vec3::new(r[k] as f32, r[k + 1] as f32, r[k + 2] as f32);
            Configuration { camera: v(0), light: v(3) }
        })
        .collect())
}

/// The whole extraction of a scene file (the seed's §2.1): `n_configs`
/// configurations from [`lhs_configurations`] over the file's camera and
/// light regions, positions inside closed geometry replaced
/// ([`replace_inside`]), then [`extract`] with `settings.dirs` directions
/// from `sphere` per configuration.
///
/// # Errors
/// As [`lhs_configurations`], [`replace_inside`] and [`extract`].
pub fn extract_scene(
    file: &SceneFile,
    n_configs: usize,
    sphere: SphereMethod,
    settings: &ExtractSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Dataset, ExtractReport)> {
    let mut rng = stream(settings.seed, u64::MAX);
    let mut configs =
        designed_configurations(n_configs, &file.camera_region, &file.light_region, settings.design, &mut rng)?;
    let mut cameras: Vec<Vec3> = configs.iter().map(|c| c.camera).collect();
    let mut lights: Vec<Vec3> = configs.iter().map(|c| c.light).collect();
    let scene = &file.scene;
    let seed = crate::rng::splitmix64(settings.seed);
    let replaced_cameras =
        replace_inside(scene, "camera_region", &file.camera_region, &mut cameras, &settings.inside, &sphere, seed)?;
    let replaced_lights =
        replace_inside(scene, "light_region", &file.light_region, &mut lights, &settings.inside, &sphere, seed ^ 1)?;
    for ((c, camera), light) in configs.iter_mut().zip(cameras).zip(lights) {
        *c = Configuration { camera, light };
    }
    let (data, mut report) = extract(scene, &configs, &sphere, settings, progress)?;
    report.replaced_cameras = replaced_cameras;
    report.replaced_lights = replaced_lights;
    Ok((data, report))
}

/// One camera/light configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Configuration {
    /// The spherical camera's position.
    pub camera: Vec3,
    /// The point light's position (unit intensity).
    pub light: Vec3,
}

/// How to tell a position inside closed geometry: from inside a closed
/// object (the Cornell box's blocks) rays hit back faces. A position is
/// inside when more than `max_back_fraction` of `rays` rays that hit
/// something hit a back face, or when none hits anything from the front.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InsideTest {
    /// Rays cast from a position.
    pub rays: usize,
    /// The largest fraction of back-face hits of a valid position.
    pub max_back_fraction: f32,
    /// Replacement positions tried before giving up.
    pub max_tries: usize,
}

impl Default for InsideTest {
    /// 64 rays, at most half of the hits on back faces, 1000 tries.
    fn default() -> Self {
        Self { rays: 64, max_back_fraction: 0.5, max_tries: 1000 }
    }
}

/// How to extract samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExtractSettings {
    /// Directions (samples) per configuration, `M`.
    pub dirs: usize,
    /// Paths per sample, `K`.
    pub spp: u32,
    /// The seed; the result does not depend on the number of threads.
    pub seed: u64,
    /// The path tracer (its indirect mode gives the targets); by default
    /// with light connections ([`PathTracer::with_light_connections`]),
    /// whose targets are more efficient where lights are close to surfaces
    /// (`docs/experiments.md`, "Light connections").
    pub tracer: PathTracer,
    /// The test for positions inside closed geometry.
    pub inside: InsideTest,
    /// How [`extract_scene`] places its configurations (plain Latin
    /// hypercube by default).
    pub design: ConfigDesign,
}

impl Default for ExtractSettings {
    fn default() -> Self {
        Self {
            dirs: 256,
            spp: 64,
            seed: 0,
            tracer: PathTracer::default().with_light_connections(true),
            inside: InsideTest::default(),
            design: ConfigDesign::Plain,
        }
    }
}

/// What extraction did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ExtractReport {
    /// Samples written.
    pub samples: usize,
    /// Directions that hit no geometry (no sample).
    pub misses: usize,
    /// Camera positions found inside closed geometry and replaced.
    pub replaced_cameras: usize,
    /// Light positions found inside closed geometry and replaced.
    pub replaced_lights: usize,
}

/// Whether `p` lies inside closed geometry by [`InsideTest`], casting rays in
/// directions drawn from `directions`.
pub fn is_inside<D, R>(scene: &Scene, p: Vec3, test: &InsideTest, directions: &D, rng: &mut R) -> bool
where
    D: Distribution<Vec3> + ?Sized,
    R: Rng + ?Sized,
{
    let camera = SphericalCamera { position: p };
    let (mut front, mut back) = (0usize, 0usize);
    for _ in 0..test.rays {
        if let Some(sp) = scene.intersect(&camera.ray(directions, rng)) {
            if sp.front_face {
                front += 1;
            } else {
                back += 1;
            }
        }
    }
    front == 0 || back as f32 > test.max_back_fraction * (front + back) as f32
}

/// Replaces the positions that lie inside closed geometry by uniform random
/// positions of `region` that do not; returns how many were replaced.
/// Position `k` uses the random stream `(seed, k)`.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] (naming `what`) when no valid
/// position is found in `test.max_tries` tries.
pub fn replace_inside<D: Distribution<Vec3> + Sync + ?Sized>(
    scene: &Scene,
    what: &str,
    region: &Region,
    positions: &mut [Vec3],
    test: &InsideTest,
    directions: &D,
    seed: u64,
) -> Result<usize> {
    let results: Vec<Option<bool>> = positions
        .par_iter_mut()
        .enumerate()
        .map(|(k, p)| {
            let mut rng = stream(seed, k as u64);
            if !is_inside(scene, *p, test, directions, &mut rng) {
                return Some(false);
            }
            for _ in 0..test.max_tries {
                let candidate = region.lerp(Vec3::new(rng.random(), rng.random(), rng.random()));
                if !is_inside(scene, candidate, test, directions, &mut rng) {
                    *p = candidate;
                    return Some(true);
                }
            }
            None
        })
        .collect();
    if results.iter().any(Option::is_none) {
        return Err(invalid(
            what.to_owned(),
            format!("min {:?}, max {:?}", region.min.to_array(), region.max.to_array()),
            "no position outside closed geometry found in the region",
        ));
    }
    Ok(results.iter().filter(|r| **r == Some(true)).count())
}

/// Extracts samples: for configuration `c` and direction `m`, a ray from
/// `c.camera` in a direction drawn from `directions` finds the visible point
/// `x_p` (shading normal `n`, material parameters `a`, object id), and the
/// sample's target is the mean of `spp` estimates of the indirect radiance
/// leaving `x_p` toward the camera (`v`) under a unit-intensity point light at
/// `c.light` (`l`), with the variance of that mean (`var`, from the
/// estimates' spread; none for `spp == 1`). Directions that hit nothing give
/// no sample.
///
/// Sample `c · dirs + m` draws from the random stream `(seed, c · dirs + m)`,
/// so the result does not depend on the number of threads; samples are in
/// that order. `progress(n)` reports `n` more directions done. The dataset
/// records the scene's object names and what its material parameters mean
/// ([`Scene::material_params`]), which training copies into the model.
///
/// # Errors
/// [`crate::SceneError::InvalidParameter`] for `dirs == 0` or `spp == 0`.
pub fn extract<D: Distribution<Vec3> + Sync + ?Sized>(
    scene: &Scene,
    configurations: &[Configuration],
    directions: &D,
    settings: &ExtractSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(Dataset, ExtractReport)> {
    if settings.dirs == 0 {
        return Err(invalid("dirs", 0, "must be at least 1"));
    }
    if settings.spp == 0 {
        return Err(invalid("spp", 0, "must be at least 1"));
    }
    let total = configurations.len() * settings.dirs;
    let samples: Vec<Option<Sample>> = (0..total)
        .into_par_iter()
        .map(|index| {
            let c = configurations[index / settings.dirs];
            let mut rng = stream(settings.seed, index as u64);
            let ray = SphericalCamera { position: c.camera }.ray(directions, &mut rng);
            let sample = scene.intersect(&ray).map(|sp| {
                let v = -ray.dir.normalize();
                let estimate = indirect_estimate(scene, &settings.tracer, settings.spp, (&sp, v, c.light), &mut rng);
                Sample {
                    object: sp.object,
                    x_p: sp.p,
                    v,
                    l: c.light,
                    n: sp.ns,
                    a: scene.params_at(&sp).unwrap_or_default(),
                    rgb: estimate.mean().as_vec3(),
                    var: estimate.variance_of_mean().map(|v| v.as_vec3()),
                }
            });
            progress(1);
            sample
        })
        .collect();
    let mut data = empty_samples(scene, settings.spp)?;
    let mut report = ExtractReport::default();
    for s in samples {
        match s {
            Some(s) => data.push(&s)?,
            None => report.misses += 1,
        }
    }
    report.samples = data.len();
    Ok((data, report))
}

/// The mean of `spp` estimates of the indirect radiance leaving `sp` toward
/// `v` under a unit-intensity point light at `light`, and its variance.
pub(crate) fn indirect_estimate<R: Rng + ?Sized>(
    scene: &Scene,
    tracer: &PathTracer,
    spp: u32,
    (sp, v, light): (&crate::SurfacePoint, Vec3, Vec3),
    rng: &mut R,
) -> MeanVar {
    let light = [PointLight { position: light, intensity: Vec3::ONE }];
    let mut estimate = MeanVar::new();
    for _ in 0..spp {
        estimate.push(tracer.radiance_at(scene, sp, v, &light, Mode::Indirect, rng).as_dvec3());
    }
    estimate
}

/// An empty sample set of `scene`'s layout, object names and material
/// parameters, with variance columns when targets are means of `spp ≥ 2`
/// estimates.
pub(crate) fn empty_samples(scene: &Scene, spp: u32) -> Result<Dataset> {
    let names = scene.objects().iter().enumerate().map(|(id, name)| (id as u32, name.as_str()));
    let data =
        Dataset::new(scene.layout(), true).with_object_names(names)?.with_material_params(scene.material_params())?;
    Ok(if spp >= 2 { data.with_variance([Vec::new(), Vec::new(), Vec::new()])? } else { data })
}

//! The path tracer with light connections against the plain one on the
//! Cornell box: the same expected values, less variance, and the same
//! decomposition into direct and indirect light.
//!
//! The statistical check compares two Monte Carlo means within 4.5 standard
//! errors of their difference at 8 points in 2 modes: for normally
//! distributed means the false-failure rate is below 1.1e-4. Seeds are
//! fixed, so the tests are deterministic.

mod common;

use common::{Uniform, cornell_path, mean_and_error};
use glam::Vec3;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use rrf_core::PointLight;
use rrf_scene::rng::stream;
use rrf_scene::{Mode, PathTracer, SceneFile, SphericalCamera, SurfacePoint};

/// Visible points seen from a point of the box outside the blocks, each
/// with a light: two close to walls (where connections matter), two in the
/// open.
fn points(file: &SceneFile, n: usize) -> Vec<(SurfacePoint, Vec3, PointLight)> {
    let lights =
        [Vec3::new(-0.9, 0.2, 0.0), Vec3::new(0.1, 0.93, -0.3), Vec3::new(0.3, 0.5, 0.2), Vec3::new(0.0, 0.0, 0.6)];
    let camera = SphericalCamera { position: Vec3::new(0.2, 0.3, 0.5) };
    let mut dirs = SmallRng::seed_from_u64(3);
    let mut points = Vec::new();
    while points.len() < n {
        // Rays through the open front of the box hit nothing.
        let ray = camera.ray(&Uniform, &mut dirs);
        if let Some(sp) = file.scene.intersect(&ray) {
            let light = PointLight { position: lights[points.len() % lights.len()], intensity: Vec3::ONE };
            points.push((sp, -ray.dir.normalize(), light));
        }
    }
    points
}

/// `n` estimates (sum of the three channels) at one point, stream `(seed, k)`.
fn estimates(
    file: &SceneFile,
    tracer: &PathTracer,
    p: &(SurfacePoint, Vec3, PointLight),
    mode: Mode,
    seed: u64,
    n: u64,
) -> Vec<f64> {
    let (sp, wo, light) = p;
    (0..n)
        .map(|k| {
            let l = tracer.radiance_at(&file.scene, sp, *wo, std::slice::from_ref(light), mode, &mut stream(seed, k));
            f64::from(l.element_sum())
        })
        .collect()
}

fn scene() -> SceneFile {
    SceneFile::load(cornell_path()).unwrap()
}

#[test]
fn connections_keep_the_expected_value() {
    let file = scene();
    let plain = PathTracer::default();
    let connected = plain.with_light_connections(true);
    for (k, p) in points(&file, 8).iter().enumerate() {
        for mode in [Mode::Indirect, Mode::Full] {
            let (a, ea) = mean_and_error(&estimates(&file, &plain, p, mode, 10 + k as u64, 20_000));
            let (b, eb) = mean_and_error(&estimates(&file, &connected, p, mode, 100 + k as u64, 20_000));
            let se = (ea * ea + eb * eb).sqrt();
            assert!((a - b).abs() < 4.5 * se, "point {k} {mode:?}: plain {a} ± {ea}, connected {b} ± {eb}");
            assert!(se < 0.05 * a, "the check must be sharp: point {k} {mode:?}: {a} ± {se}");
        }
    }
}

/// Pooled over the points, the connections cut the variance of one
/// indirect estimate (the extraction's targets) more than 4×; the example
/// `light_connections` measures 4–20× over the whole training design.
#[test]
fn connections_cut_the_variance_of_indirect_estimates() {
    let file = scene();
    let plain = PathTracer::default();
    let connected = plain.with_light_connections(true);
    let (mut va, mut vb) = (0.0, 0.0);
    for (k, p) in points(&file, 8).iter().enumerate() {
        let var = |xs: &[f64]| {
            let (_, e) = mean_and_error(xs);
            e * e * xs.len() as f64
        };
        va += var(&estimates(&file, &plain, p, Mode::Indirect, 1 + k as u64, 4000));
        vb += var(&estimates(&file, &connected, p, Mode::Indirect, 1 + k as u64, 4000));
    }
    // Measured: 24× at these points, whose lights are mostly near walls.
    assert!(va > 4.0 * vb, "variance plain {va}, with connections {vb}");
}

/// With the same random numbers, full = direct + indirect path by path.
#[test]
fn full_is_direct_plus_indirect_for_the_same_paths() {
    let file = scene();
    let tracer = PathTracer::default().with_light_connections(true);
    for p in points(&file, 8) {
        let (sp, wo, light) = &p;
        for k in 0..200 {
            let run =
                |mode| tracer.radiance_at(&file.scene, sp, *wo, std::slice::from_ref(light), mode, &mut stream(7, k));
            let (full, direct, indirect) = (run(Mode::Full), run(Mode::Direct), run(Mode::Indirect));
            assert!(full.is_finite() && indirect.min_element() >= 0.0);
            assert!(
                (full - direct - indirect).abs().max_element() <= 1e-5 * full.max_element().max(1e-6),
                "{full} vs {direct} + {indirect}"
            );
        }
    }
}

//! The path tracer with light connections against the plain one on the
//! Cornell box and in a closed glossy cube: the same expected values, less
//! variance, and the same decomposition into direct and indirect light.
//!
//! The statistical checks compare two Monte Carlo means within 4.5 standard
//! errors of their difference at 8 Cornell points in 2 modes and 6 glossy
//! points: for normally distributed means the false-failure rate is below
//! 1.6e-4. Seeds are fixed, so the tests are deterministic.

mod common;

use common::{Uniform, closed_cube_of, cornell_path, mean_and_error};
use glam::Vec3;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use rrf_core::PointLight;
use rrf_scene::rng::stream;
use rrf_scene::{Bsdf, BurleyGgx, Material, Mode, PathTracer, SceneFile, SphericalCamera, SurfacePoint};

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

/// The multiple importance sampling weights use the BRDF's own sampling
/// density, so a glossy material (the Burley + GGX mixture, whose density
/// is far from the cosine) must give the same means as well.
#[test]
fn connections_keep_the_expected_value_on_glossy_surfaces() {
    let glossy = BurleyGgx::new("glossy", Vec3::splat(0.5), Vec3::splat(0.3), 0.35).unwrap();
    let light = PointLight { position: Vec3::new(0.4, 0.1, -0.2), intensity: Vec3::ONE };
    let scene = closed_cube_of(vec![Material::new("glossy", Bsdf::BurleyGgx(glossy))], light);
    let estimate = |sp: &SurfacePoint, wo: Vec3, tracer: &PathTracer, seed: u64| -> Vec<f64> {
        (0..40_000u64)
            .map(|k| {
                let l = tracer.radiance_at(&scene, sp, wo, scene.lights(), Mode::Indirect, &mut stream(seed, k));
                f64::from(l.element_sum())
            })
            .collect()
    };
    let plain = PathTracer::default();
    let connected = plain.with_light_connections(true);
    let camera = SphericalCamera { position: Vec3::new(0.1, -0.2, 0.3) };
    let mut dirs = SmallRng::seed_from_u64(5);
    for k in 0..6u64 {
        let ray = camera.ray(&Uniform, &mut dirs);
        let sp = scene.intersect(&ray).expect("closed");
        let wo = -ray.dir.normalize();
        let (a, ea) = mean_and_error(&estimate(&sp, wo, &plain, 30 + k));
        let (b, eb) = mean_and_error(&estimate(&sp, wo, &connected, 60 + k));
        let se = (ea * ea + eb * eb).sqrt();
        assert!((a - b).abs() < 4.5 * se, "point {k}: plain {a} ± {ea}, connected {b} ± {eb}");
        assert!(se < 0.05 * a, "the check must be sharp: point {k}: {a} ± {se}");
    }
}

//! Light transport against closed forms.
//!
//! Statistical checks compare a Monte Carlo mean with its expected value
//! within 4.5 standard errors: for a normally distributed mean the
//! false-failure rate is 7e-6 per check. Seeds are fixed, so the tests are
//! deterministic.

mod common;

use std::f64::consts::PI;

use common::{Uniform, closed_cube, closed_sphere, mean_and_error};
use glam::Vec3;
use rand::SeedableRng;
use rand::rngs::SmallRng;
use rrf_core::PointLight;
use rrf_scene::rng::stream;
use rrf_scene::{Mode, PathTracer, Scene, SphericalCamera};

const Z: f64 = 4.5;

/// Per-direction estimates of `L(x) · 4π r² / cos θ` from a spherical camera
/// at `centre`: their mean is `∫ L dA` over the surface seen from there.
fn area_integral(scene: &Scene, tracer: &PathTracer, centre: Vec3, n: usize, seed: u64) -> Vec<f64> {
    let camera = SphericalCamera { position: centre };
    let mut dirs = SmallRng::seed_from_u64(seed);
    (0..n)
        .map(|k| {
            let ray = camera.ray(&Uniform, &mut dirs);
            let sp = scene.intersect(&ray).expect("a closed scene");
            let mut rng = stream(seed, k as u64);
            let l = tracer.radiance_at(scene, &sp, -ray.dir, scene.lights(), Mode::Indirect, &mut rng);
            let r2 = f64::from((sp.p - centre).length_squared());
            let cos = f64::from(sp.ng.dot(-ray.dir.normalize()));
            f64::from(l.x) * 4.0 * PI * r2 / cos
        })
        .collect()
}

/// White furnace for point lights: in a closed box of albedo 1 nothing is
/// absorbed, so every bounce carries the light's whole power `Φ = 4π I`
/// over the walls: `∫ L_k dA = Φ / π` for each order `k`. Indirect light
/// with `max_depth = D` holds orders 2 ..= D − 1, so `∫ L_ind dA = (D − 2) 4 I`.
#[test]
fn white_furnace_conserves_energy_at_every_bounce() {
    let light = PointLight { position: Vec3::new(0.3, 0.2, -0.1), intensity: Vec3::ONE };
    let scene = closed_cube(1.0, light);
    for connections in [false, true] {
        for depth in [3u32, 6] {
            let tracer = PathTracer::new(depth, 2).unwrap().with_light_connections(connections);
            let xs = area_integral(&scene, &tracer, Vec3::ZERO, 20_000, u64::from(depth));
            let (mean, err) = mean_and_error(&xs);
            let expected = f64::from(depth - 2) * 4.0;
            assert!(
                (mean - expected).abs() < Z * err,
                "max_depth {depth}, connections {connections}: {mean} ± {err}, expected {expected}"
            );
            assert!(err < 0.01 * expected, "the check must be sharp: error {err}");
        }
    }
}

/// Inside a closed Lambertian sphere of radius R and albedo ρ, the form
/// factor between any two surface elements is `dA / (4π R²)`, so after one
/// bounce irradiance is uniform whatever the light's position: `E_j = ρ^j I / R²`
/// and the radiance of order k ≥ 2 is `ρ^k I / (π R²)`. Indirect radiance:
/// `Σ_{k=2}^{D−1} ρ^k I / (π R²)`, `ρ² I / (π R² (1 − ρ))` for infinite depth.
#[test]
fn closed_sphere_matches_the_interreflection_series() {
    let (r, rho) = (1.0f32, 0.6f32);
    let light = PointLight { position: Vec3::new(0.25, -0.1, 0.3), intensity: Vec3::ONE };
    let scene = closed_sphere(r, 48, rho, light);
    let camera = SphericalCamera { position: Vec3::new(-0.2, 0.3, 0.1) };
    let unit = f64::from(light.intensity.x) / (PI * f64::from(r * r));
    let rho = f64::from(rho);
    // max_depth 4 (orders 2 and 3, no roulette) and 200 (with roulette from depth 2).
    for (depth, rr, expected, connections) in [
        (4u32, 4u32, unit * (rho.powi(2) + rho.powi(3)), false),
        (200, 2, unit * rho * rho / (1.0 - rho), false),
        (4, 4, unit * (rho.powi(2) + rho.powi(3)), true),
        (200, 2, unit * rho * rho / (1.0 - rho), true),
    ] {
        let tracer = PathTracer::new(depth, rr).unwrap().with_light_connections(connections);
        let mut dirs = SmallRng::seed_from_u64(11);
        let xs: Vec<f64> = (0..20_000u64)
            .map(|k| {
                let ray = camera.ray(&Uniform, &mut dirs);
                let sp = scene.intersect(&ray).expect("closed");
                let l = tracer.radiance_at(&scene, &sp, -ray.dir, scene.lights(), Mode::Indirect, &mut stream(5, k));
                f64::from(l.x)
            })
            .collect();
        let (mean, err) = mean_and_error(&xs);
        // The tessellated sphere is not exactly a sphere: allow 0.5 % besides the noise.
        let tolerance = Z * err + 0.005 * expected;
        assert!(
            (mean - expected).abs() < tolerance,
            "depth {depth}, connections {connections}: {mean} ± {err}, expected {expected}"
        );
        assert!(err < 0.01 * expected, "the check must be sharp: error {err}");
    }
    assert!(scene.degenerate_triangles() > 0, "the poles' collapsed triangles are skipped");
}

/// Direct light of a point light on the floor of the sphere: `ρ/π · I cos θ / d²`.
#[test]
fn direct_light_is_exact() {
    let light = PointLight { position: Vec3::new(0.0, 0.5, 0.0), intensity: Vec3::new(2.0, 1.0, 0.5) };
    let scene = closed_cube(0.5, light);
    let tracer = PathTracer::default();
    let ray = rrf_scene::Ray::new(Vec3::new(0.4, 0.0, 0.0), Vec3::new(0.0, -1.0, 0.0));
    let l = tracer.radiance(&scene, &ray, Mode::Direct, &mut stream(0, 0));
    let d2 = 0.4f32 * 0.4 + 1.5 * 1.5;
    let cos = 1.5 / d2.sqrt();
    let expected = light.intensity * (0.5 / std::f32::consts::PI) * cos / d2;
    assert!((l - expected).abs().max_element() < 1e-6 * expected.max_element(), "{l} vs {expected}");
}

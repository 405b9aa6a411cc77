//! Scenes and helpers shared by the integration tests.
#![allow(dead_code)]

use std::f32::consts::PI;
use std::path::PathBuf;

use glam::Vec3;
use rand::Rng;
use rand::distr::Distribution;
use rrf_core::PointLight;
use rrf_scene::{Bsdf, Material, Scene, Triangle};

/// Uniform directions on the unit sphere (rand_distr's `UnitSphere`, as a
/// `Distribution<Vec3>`), standing in for rrf-sampling's samplers.
pub struct Uniform;

impl Distribution<Vec3> for Uniform {
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        let [x, y, z]: [f32; 3] = rand_distr::UnitSphere.sample(rng);
        Vec3::new(x, y, z)
    }
}

fn material(albedo: f32) -> Vec<Material> {
    vec![Material::new("grey", Bsdf::lambert("grey", Vec3::splat(albedo)).unwrap())]
}

/// The closed cube `[-1, 1]³` with faces toward the inside, one Lambertian
/// material.
pub fn closed_cube(albedo: f32, light: PointLight) -> Scene {
    closed_cube_of(material(albedo), light)
}

/// The closed cube `[-1, 1]³` with faces toward the inside, made of
/// `materials[0]`.
pub fn closed_cube_of(materials: Vec<Material>, light: PointLight) -> Scene {
    let mut tris = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            // Corners of the face at coordinate `sign` on `axis`.
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |a: f32, b: f32| {
                let mut p = [0.0f32; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b;
                Vec3::from_array(p)
            };
            let q = [corner(-1.0, -1.0), corner(1.0, -1.0), corner(1.0, 1.0), corner(-1.0, 1.0)];
            for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
                // Wind so that the front face looks inward.
                let inward = Vec3::from_array({
                    let mut n = [0.0f32; 3];
                    n[axis] = -sign;
                    n
                });
                let tri = Triangle { positions: t, normals: None, uvs: None, material: 0, object: 0 };
                let t = if tri.cross().dot(inward) > 0.0 { t } else { [t[0], t[2], t[1]] };
                tris.push(Triangle { positions: t, normals: None, uvs: None, material: 0, object: 0 });
            }
        }
    }
    Scene::new(tris, materials, vec!["cube".into()], vec![light]).unwrap()
}

/// A UV sphere of radius `r` around the origin, `n` stacks by `2n` slices,
/// with smooth shading normals pointing inward.
pub fn closed_sphere(r: f32, n: usize, albedo: f32, light: PointLight) -> Scene {
    let point = |i: usize, j: usize| {
        let theta = PI * i as f32 / n as f32;
        let phi = PI * j as f32 / n as f32;
        r * Vec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin())
    };
    let mut tris = Vec::new();
    for i in 0..n {
        for j in 0..2 * n {
            let (a, b, c, d) = (point(i, j), point(i + 1, j), point(i + 1, j + 1), point(i, j + 1));
            for t in [[a, b, c], [a, c, d]] {
                let normals = Some(t.map(|p| -p.normalize()));
                tris.push(Triangle { positions: t, normals, uvs: None, material: 0, object: 0 });
            }
        }
    }
    Scene::new(tris, material(albedo), vec!["sphere".into()], vec![light]).unwrap()
}

/// Mean and standard error of the mean.
pub fn mean_and_error(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The Cornell box scene file of the repository (`scenes/cornell/`).
pub fn cornell_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

/// A fresh directory for one test's files (`tag` names the test file, `name` the test).
pub fn temp_dir(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rrf-{tag}-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The sidecar `NAME.rrf.json` of the small Mitsuba scenes of the tests.
pub const SIDECAR: &str = r#"{ "light_region": { "min": [0, 0, 0], "max": [1, 1, 1] },
  "camera_region": { "min": [0, 0, 1], "max": [1, 1, 2] } }"#;

/// The camera of the small Mitsuba scenes of the tests: 8×6, looking down −z from z = 5.
pub const SENSOR: &str = r#"<sensor type="perspective">
    <float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film>
  </sensor>"#;

//! Meshes that are not manifold load, cast rays and render: an edge shared
//! by three triangles, a T-junction, degenerate triangles (dropped and
//! counted), and the BVH's closest hits against a loop over all triangles
//! on such a mesh and on many random triangles.

mod common;

use std::fs;

use glam::Vec3;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rrf_core::PointLight;
use rrf_scene::{Bvh, Mode, PathTracer, PixelFilter, Ray, RenderSettings, SceneFile, ShearedRay, render};

use common::{SENSOR, SIDECAR, temp_dir};

/// A floor at z = 0 with a T-junction (the vertex (0, 0, 0) of two
/// triangles lies on the long edge of a third, which does not use it),
/// three fins sharing the edge from (−1, −1, 0.2) to (−1, −1, 1.2), a
/// triangle with collinear vertices and one with a repeated vertex.
const OBJ: &str = "\
v -2 -2 0
v 2 -2 0
v -2 2 0
v 2 2 0
v 0 0 0
v -1 -1 0.2
v -1 -1 1.2
v -0.5 -1 0.7
v -1.25 -0.567 0.7
v -1.25 -1.433 0.7
v 0 0 0.1
v 1 0 0.1
v 2 0 0.1
f 1 2 3
f 2 4 5
f 4 3 5
f 6 7 8
f 6 7 9
f 6 7 10
f 11 12 13
f 11 11 12
";

fn load() -> SceneFile {
    let dir = temp_dir("bvh", "non_manifold");
    fs::write(dir.join("m.obj"), OBJ).unwrap();
    let xml = format!(
        r#"<scene version="3.0.0">{SENSOR}
      <bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.8 0.7 0.6"/></bsdf></bsdf>
      <shape type="obj"><string name="filename" value="m.obj"/><boolean name="face_normals" value="true"/><ref id="white"/></shape>
    </scene>"#
    );
    fs::write(dir.join("s.xml"), xml).unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    SceneFile::load(dir.join("s.xml")).unwrap()
}

/// The closest hit's `t` by a loop over `triangles`.
fn brute(triangles: &[[Vec3; 3]], ray: &Ray, t_max: f32) -> Option<f32> {
    let sheared = ShearedRay::new(ray);
    let mut best: Option<f32> = None;
    for t in triangles {
        if let Some(h) = sheared.intersect(t, best.unwrap_or(t_max)) {
            best = Some(best.map_or(h.t, |b| b.min(h.t)));
        }
    }
    best
}

#[test]
fn non_manifold_mesh_loads_and_renders() {
    let mut file = load();
    assert_eq!(file.scene.triangles().len(), 6, "three floor triangles and three fins");
    assert_eq!(file.scene.degenerate_triangles(), 2, "the collinear and the repeated-vertex triangle");

    // Straight down through points of the T-junction's long edge (the
    // floor's diagonal x + y = 0, exactly representable here), the
    // junction itself among them: the floor is hit at t = 5 everywhere.
    for k in -8..=8 {
        let x = k as f32 / 8.0;
        let ray = Ray::new(Vec3::new(x, -x, 5.0), -Vec3::Z);
        let sp = file.scene.intersect(&ray).unwrap_or_else(|| panic!("leak at ({x}, {})", -x));
        assert!((sp.p.z).abs() < 1e-6 && (sp.p.x - x).abs() < 1e-6, "{sp:?}");
    }

    // Each fin is hit where it stands out from the shared edge.
    for r in [Vec3::new(-0.5, -1.0, 0.7), Vec3::new(-1.25, -0.567, 0.7), Vec3::new(-1.25, -1.433, 0.7)] {
        let target = Vec3::new(-1.0, -1.0, 0.7).lerp(r, 0.5);
        let origin = target + Vec3::new(0.0, 0.0, 3.0);
        let sp = file.scene.intersect(&Ray::new(origin, target - origin));
        assert!(sp.is_some(), "fin toward {r}");
    }

    // The BVH agrees with a loop over the triangles.
    let positions: Vec<[Vec3; 3]> = file.scene.triangles().iter().map(|t| t.positions).collect();
    let mut rng = SmallRng::seed_from_u64(5);
    for _ in 0..2000 {
        let o = Vec3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-1.0..3.0));
        let d = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let ray = Ray::new(o, d);
        let got = file.scene.intersect(&ray).map(|sp| (sp.p - o).length() / d.length());
        match (got, brute(&positions, &ray, f32::INFINITY)) {
            (None, None) => {}
            (Some(a), Some(b)) => assert!((a - b).abs() <= 1e-4 * b.max(1.0), "ray {ray:?}: {a} vs {b}"),
            (a, b) => panic!("ray {ray:?}: {a:?} vs {b:?}"),
        }
    }

    // And it renders: finite, non-negative, lit.
    file.scene
        .set_lights(vec![PointLight { position: Vec3::new(0.5, 0.5, 3.0), intensity: Vec3::splat(10.0) }])
        .unwrap();
    let settings =
        RenderSettings { spp: 16, mode: Mode::Full, seed: 3, tracer: PathTracer::default(), filter: PixelFilter::Box };
    let image = render(&file.scene, &file.camera, &settings, &|_| {}).unwrap();
    assert!(image.pixels().iter().all(|p| p.is_finite() && p.min_element() >= 0.0));
    assert!(image.pixels().iter().map(|p| p.element_sum()).sum::<f32>() > 0.0);
    // The camera looks down at the floor: the centre pixel sees it lit.
    let centre = image.get(4, 3).unwrap();
    assert!(centre.min_element() > 0.0, "{centre}");
}

/// Many random triangles, some sharing edges three and four times and some
/// coinciding: the 4-wide BVH's closest hit and any-hit against the loop.
#[test]
fn bvh_agrees_with_brute_force_on_a_messy_soup() {
    let mut rng = SmallRng::seed_from_u64(11);
    let mut v = || Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
    let mut tris: Vec<[Vec3; 3]> = Vec::new();
    for _ in 0..3000 {
        let c = v() * 3.0;
        tris.push([c + v() * 0.3, c + v() * 0.3, c + v() * 0.3]);
    }
    // Fans of 3 and 4 triangles around shared edges, and duplicates.
    for k in 0..200 {
        let (a, b) = (tris[k][0], tris[k][1]);
        for _ in 0..(3 + k % 2) {
            let w = v();
            tris.push([a, b, a.lerp(b, 0.5) + w * 0.3]);
        }
        tris.push(tris[k + 500]);
    }
    let bvh = Bvh::build(&tris);
    assert_eq!(bvh.len(), tris.len());
    let mut rng = SmallRng::seed_from_u64(12);
    for _ in 0..3000 {
        let o = Vec3::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0));
        let d = Vec3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        let ray = Ray::new(o, d);
        let t_max = if rng.random::<bool>() { f32::INFINITY } else { rng.random_range(0.1..6.0) };
        let want = brute(&tris, &ray, t_max);
        let got = bvh.intersect(&ray, t_max).map(|h| h.at.t);
        assert_eq!(got, want, "ray {ray:?}, t_max {t_max}");
        assert_eq!(bvh.occluded(&ray, t_max), want.is_some(), "ray {ray:?}, t_max {t_max}");
    }
}

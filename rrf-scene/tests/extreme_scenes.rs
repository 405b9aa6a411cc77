//! Extreme scenes: the Cornell box at 1e-4 and 1e6 times its size, a scene
//! of one triangle, degenerate and zero-area triangles, a light on a
//! surface and inside an object, a camera inside an object. Each renders a
//! finite image that means what it should, or is refused with an error.

mod common;

use common::cornell_path;
use glam::Vec3;
use rrf_core::PointLight;
use rrf_scene::{Bsdf, Image, Material, Mode, PinholeCamera, RenderSettings, Scene, SceneFile, Triangle, render};

const EYE: Vec3 = Vec3::new(0.0, 0.0, 3.9);
const FOV: f32 = 39.3077;

fn camera(scale: f32) -> PinholeCamera {
    PinholeCamera::new(EYE * scale, Vec3::ZERO, Vec3::Y, FOV, 16, 16).unwrap()
}

fn image(scene: &Scene, camera: &PinholeCamera, mode: Mode) -> Image {
    let settings = RenderSettings { spp: 4, mode, seed: 7, ..Default::default() };
    let img = render(scene, camera, &settings, &|_| {}).unwrap();
    assert!(img.pixels().iter().all(|p| p.is_finite() && p.min_element() >= 0.0), "a pixel is not finite");
    img
}

fn sum(img: &Image) -> f32 {
    img.pixels().iter().map(|p| p.element_sum()).sum()
}

/// The Cornell box with its geometry and light positions scaled by `s` and
/// its light intensities by `s²`: the same radiance everywhere.
fn scaled(file: &SceneFile, s: f32) -> Scene {
    let triangles =
        file.scene.triangles().iter().map(|t| Triangle { positions: t.positions.map(|p| p * s), ..*t }).collect();
    let lights = file
        .scene
        .lights()
        .iter()
        .map(|l| PointLight { position: l.position * s, intensity: l.intensity * (s * s) })
        .collect();
    Scene::new(triangles, file.scene.materials().to_vec(), file.scene.objects().to_vec(), lights).unwrap()
}

/// Ray offsets follow the scene's unit (a power of two), so scaling a scene
/// by a power of two scales every floating-point step exactly: at 2⁻¹³
/// (about 1.2e-4) and 2²⁰ (about 1e6) times its size the box renders the
/// same image, bit for bit, in every mode. With the offset of before (1e-4
/// plus 1e-4 of the coordinates), the small box's rays left from 1e-4 off
/// every surface, the size of the box itself.
#[test]
fn the_cornell_box_at_1e_minus_4_and_1e6_times_its_size() {
    let file = SceneFile::load(cornell_path()).unwrap();
    assert_eq!(file.scene.unit(), 1.0);
    for mode in [Mode::Full, Mode::Direct, Mode::Indirect] {
        let reference = image(&file.scene, &camera(1.0), mode);
        assert!(sum(&reference) > 0.0);
        for s in [2f32.powi(-13), 2f32.powi(20)] {
            let scene = scaled(&file, s);
            assert_eq!(scene.unit(), s);
            let img = image(&scene, &camera(s), mode);
            assert_eq!(img.pixels(), reference.pixels(), "{mode:?} at scale {s:e}");
        }
    }
}

fn grey() -> Vec<Material> {
    vec![Material::new("grey", Bsdf::lambert("grey", Vec3::splat(0.5)).unwrap())]
}

fn light(position: Vec3) -> PointLight {
    PointLight { position, intensity: Vec3::splat(4.0) }
}

/// One triangle facing the camera, lit from the front: direct light where
/// it is, no indirect light at all (nothing else to reflect from).
#[test]
fn a_scene_of_one_triangle() {
    let t = Triangle {
        positions: [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
        normals: None,
        uvs: None,
        material: 0,
        object: 0,
    };
    let scene = Scene::new(vec![t], grey(), vec!["one".into()], vec![light(Vec3::new(0.0, 0.0, 1.0))]).unwrap();
    assert!(sum(&image(&scene, &camera(1.0), Mode::Direct)) > 0.0);
    assert_eq!(sum(&image(&scene, &camera(1.0), Mode::Indirect)), 0.0);
}

/// Zero-area triangles (a repeated vertex, three collinear points, a
/// vertex at infinity or NaN) are dropped and counted; the image is the one
/// without them, bit for bit.
#[test]
fn degenerate_and_zero_area_triangles_are_dropped_and_counted() {
    let file = SceneFile::load(cornell_path()).unwrap();
    let mut triangles = file.scene.triangles().to_vec();
    let first = triangles[0];
    let bad = [
        [Vec3::ZERO, Vec3::ZERO, Vec3::X],
        [Vec3::ZERO, Vec3::X, Vec3::X * 2.0],
        [Vec3::ZERO, Vec3::X, Vec3::splat(f32::INFINITY)],
        [Vec3::ZERO, Vec3::X, Vec3::splat(f32::NAN)],
        [Vec3::splat(0.3); 3],
    ];
    for (k, positions) in bad.into_iter().enumerate() {
        triangles.insert(3 * k + 1, Triangle { positions, ..first });
    }
    let scene = Scene::new(
        triangles,
        file.scene.materials().to_vec(),
        file.scene.objects().to_vec(),
        file.scene.lights().to_vec(),
    )
    .unwrap();
    assert_eq!(scene.degenerate_triangles(), file.scene.degenerate_triangles() + 5);
    let (a, b) = (image(&scene, &camera(1.0), Mode::Full), image(&file.scene, &camera(1.0), Mode::Full));
    assert_eq!(a.pixels(), b.pixels());
}

fn cornell_with_light(position: Vec3) -> Scene {
    let mut scene = SceneFile::load(cornell_path()).unwrap().scene;
    scene.set_lights(vec![light(position)]).unwrap();
    scene
}

/// A light on the floor (at the floor's height, y = −1, in the box's front
/// left): the walls are lit, the image finite. Shadow rays stop 1e-4 of
/// their length short of the light, so a light within that distance of a
/// surface, on either side, lights what it faces. A light inside the tall
/// block: its closed faces keep the light in, so the visible scene gets
/// almost none.
#[test]
fn a_light_on_a_surface_or_inside_an_object() {
    let on_floor = image(&cornell_with_light(Vec3::new(-0.6, -1.0, 0.7)), &camera(1.0), Mode::Full);
    let centre = image(&cornell_with_light(Vec3::new(0.0, 0.0, 0.5)), &camera(1.0), Mode::Full);
    assert!(sum(&on_floor) > 0.1 * sum(&centre), "{} against {}", sum(&on_floor), sum(&centre));
    // The tall block stands at about (−0.33, −0.4, −0.29), 1.2 high.
    let inside = image(&cornell_with_light(Vec3::new(-0.33, -0.4, -0.29)), &camera(1.0), Mode::Full);
    assert!(sum(&inside) < 1e-3 * sum(&centre), "{} against {}", sum(&inside), sum(&centre));
}

/// A camera inside the tall block sees its inner faces, lit by nothing:
/// black, and finite.
#[test]
fn a_camera_inside_an_object() {
    let scene = cornell_with_light(Vec3::new(0.0, 0.5, 0.5));
    let inside =
        PinholeCamera::new(Vec3::new(-0.33, -0.4, -0.29), Vec3::new(0.5, -0.4, 0.5), Vec3::Y, FOV, 16, 16).unwrap();
    assert_eq!(sum(&image(&scene, &inside, Mode::Full)), 0.0);
}

/// What cannot be rendered is refused: a non-finite light, a camera whose
/// target is its eye.
#[test]
fn impossible_lights_and_cameras_are_errors() {
    let mut scene = cornell_with_light(Vec3::ZERO);
    assert!(scene.set_lights(vec![light(Vec3::splat(f32::NAN))]).is_err());
    assert!(scene.set_lights(vec![PointLight { position: Vec3::ZERO, intensity: Vec3::splat(-1.0) }]).is_err());
    assert!(PinholeCamera::new(Vec3::ONE, Vec3::ONE, Vec3::Y, FOV, 4, 4).is_err());
    assert!(PinholeCamera::new(Vec3::ZERO, Vec3::Z, Vec3::Z, FOV, 4, 4).is_err());
}

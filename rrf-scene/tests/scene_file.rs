//! Loading scene files, and the errors bad files give.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::cornell_path;
use glam::Vec3;
use rrf_scene::{Bsdf, Ray, SceneError, SceneFile};

/// A fresh directory for one test's files.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rrf-scene-test-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

const MTL: &str = "newmtl white\nKd 0.8 0.8 0.8\nnewmtl red\nKd 0.6 0.1 0.1\n";
const OBJ: &str = "mtllib m.mtl\no quad\nusemtl white\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3\nf 1 3 4\n";

fn scene_json(extra: &str) -> String {
    format!(
        r#"{{ "obj": "m.obj",
  "lights": [ {{ "position": [0.5, 0.5, 1.0], "intensity": [1, 1, 1] }} ],
  "camera": {{ "eye": [0.5, 0.5, 3], "target": [0.5, 0.5, 0], "up": [0, 1, 0], "fov_y_deg": 40, "width": 8, "height": 8 }},
  "light_region": {{ "min": [0, 0, 0.5], "max": [1, 1, 1] }},
  "camera_region": {{ "min": [0, 0, 1], "max": [1, 1, 2] }}{extra} }}"#
    )
}

fn write_scene(name: &str, obj: &str, mtl: &str, json: &str) -> PathBuf {
    let dir = temp_dir(name);
    fs::write(dir.join("m.obj"), obj).unwrap();
    fs::write(dir.join("m.mtl"), mtl).unwrap();
    fs::write(dir.join("s.json"), json).unwrap();
    dir.join("s.json")
}

fn load_err(name: &str, obj: &str, mtl: &str, json: &str) -> SceneError {
    SceneFile::load(write_scene(name, obj, mtl, json)).unwrap_err()
}

#[test]
fn cornell_box_loads() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let s = &f.scene;
    assert_eq!(
        s.objects(),
        ["floor", "ceiling", "back", "red-wall", "green-wall", "large-box", "small-box"].map(String::from)
    );
    assert_eq!(s.triangles().len(), 34);
    assert_eq!(s.degenerate_triangles(), 0);
    assert_eq!(s.materials().len(), 3);
    assert_eq!(s.layout().n_p(), 3);
    assert_eq!(s.lights().len(), 1);
    assert_eq!(s.lights()[0].intensity, Vec3::splat(10.0));
    assert_eq!((f.camera.width(), f.camera.height()), (96, 96));
    assert_eq!(f.camera_region.max, Vec3::new(0.8, 0.8, 0.95));
    let Bsdf::Lambert(red) = s.materials()[1].bsdf else { panic!("lambert") };
    assert_eq!(red.albedo, Vec3::new(0.570068, 0.0430135, 0.0443706));
    // Object ids and shading normals facing the viewer.
    let floor = s.intersect(&Ray::new(Vec3::new(0.0, 0.0, 0.9), Vec3::new(0.0, -1.0, 0.0))).unwrap();
    assert_eq!(s.objects()[floor.object as usize], "floor");
    assert!((floor.ns - Vec3::Y).length() < 1e-5 && floor.front_face);
    assert_eq!(s.params(floor.material), &[0.885809, 0.698859, 0.666422]);
}

#[test]
fn scene_file_materials_override_the_mtl() {
    let json = scene_json(
        r#", "materials": { "white": { "type": "burley_ggx", "specular": [0.04, 0.04, 0.04], "roughness": 0.3 } }"#,
    );
    let f = SceneFile::load(write_scene("burley", OBJ, MTL, &json)).unwrap();
    assert_eq!(f.scene.layout().n_p(), 7);
    assert_eq!(f.scene.params(0), &[0.8, 0.8, 0.8, 0.04, 0.04, 0.04, 0.3]);
    assert_eq!(f.scene.params(1), &[0.6, 0.1, 0.1, 0.0, 0.0, 0.0, 0.0], "lambert padded");
    let e = load_err("bad-type", OBJ, MTL, &scene_json(r#", "materials": { "white": { "type": "phong" } }"#));
    assert!(matches!(e, SceneError::Json { line: 5, .. }) && e.to_string().contains("phong"), "{e}");
    let e = load_err("unknown-mat", OBJ, MTL, &scene_json(r#", "materials": { "blue": { "type": "lambert" } }"#));
    assert!(matches!(&e, SceneError::UnknownMaterial { name, .. } if name == "blue"), "{e}");
    let e = load_err(
        "rough",
        OBJ,
        MTL,
        &scene_json(r#", "materials": { "white": { "type": "burley_ggx", "specular": [0, 0, 0], "roughness": 2 } }"#),
    );
    assert!(e.to_string().contains("materials.white.roughness"), "{e}");
}

#[test]
fn json_errors_name_the_line() {
    let e = load_err("unknown-key", OBJ, MTL, &scene_json(r#", "colour": 3"#));
    assert!(matches!(e, SceneError::Json { line: 5, .. }), "{e}");
    assert!(e.to_string().contains("colour") && e.to_string().contains("s.json"), "{e}");
    let e = load_err("syntax", OBJ, MTL, "{ \"obj\": \"m.obj\",\n  \"lights\": [ }");
    assert!(matches!(e, SceneError::Json { line: 2, .. }), "{e}");
    let e = load_err("camera", OBJ, MTL, &scene_json("").replace("\"width\": 8", "\"width\": 0"));
    assert!(e.to_string().contains("camera.width"), "{e}");
    let e = load_err("region", OBJ, MTL, &scene_json("").replace("\"max\": [1, 1, 2]", "\"max\": [1, 1, 0]"));
    assert!(e.to_string().contains("camera_region"), "{e}");
}

fn mesh_line(e: &SceneError) -> (PathBuf, usize) {
    match e {
        SceneError::Mesh { path, line, .. } | SceneError::UnknownMaterial { path, line, .. } => (path.clone(), *line),
        other => panic!("not a mesh error: {other}"),
    }
}

#[test]
fn obj_errors_name_the_file_and_line() {
    let json = scene_json("");
    let cases: [(&str, String, usize); 7] = [
        ("bad-face", OBJ.replace("f 1 3 4", "f 1 x 4"), 9),
        ("short-face", OBJ.replace("f 1 3 4", "f 1 3"), 9),
        ("index-range", OBJ.replace("f 1 3 4", "f 1 3 9"), 9),
        ("zero-index", OBJ.replace("f 1 2 3", "f 0 2 3"), 8),
        ("nan", OBJ.replace("v 1 1 0", "v 1 nan 0"), 6),
        ("bad-number", OBJ.replace("v 1 0 0", "v 1 zero 0"), 5),
        ("unknown-usemtl", OBJ.replace("usemtl white", "usemtl gold"), 3),
    ];
    for (name, obj, line) in cases {
        let e = load_err(name, &obj, MTL, &json);
        let (path, got) = mesh_line(&e);
        assert_eq!(got, line, "{name}: {e}");
        assert!(path.ends_with("m.obj"), "{name}: {e}");
        assert!(e.to_string().contains(&format!("line {line}")), "{name}: {e}");
    }
    let e = load_err("bad-mtl", OBJ, "newmtl white\nKd 0.8 x 0.8\n", &json);
    let (path, line) = mesh_line(&e);
    assert!(path.ends_with("m.mtl") && line == 2, "{e}");
    // Two numbers where three are needed (tobj 4.0.5 panicked on it: found by fuzzing).
    let e = load_err("short-colour", OBJ, "newmtl white\nKs 0.1 0.1\nKd 0.8 0.8 0.8\n", &json);
    let (path, line) = mesh_line(&e);
    assert!(path.ends_with("m.mtl") && line == 2 && e.to_string().contains("Ks"), "{e}");
    let e = load_err("no-material", &OBJ.replace("usemtl white\n", ""), MTL, &json);
    assert!(matches!(e, SceneError::MissingMaterial { .. }), "{e}");
}

#[test]
fn missing_files_are_named() {
    let e = SceneFile::load(Path::new("/nonexistent/s.json")).unwrap_err();
    assert!(matches!(e, SceneError::Io { .. }) && e.to_string().contains("/nonexistent/s.json"), "{e}");
    let path = write_scene("no-obj", OBJ, MTL, &scene_json(""));
    fs::remove_file(path.with_file_name("m.obj")).unwrap();
    let e = SceneFile::load(&path).unwrap_err();
    assert!(e.to_string().contains("m.obj"), "{e}");
    let path = write_scene("no-mtl", OBJ, MTL, &scene_json(""));
    fs::remove_file(path.with_file_name("m.mtl")).unwrap();
    let e = SceneFile::load(&path).unwrap_err();
    assert!(matches!(e, SceneError::Io { .. }) && e.to_string().contains("m.mtl"), "{e}");
}

#[test]
fn degenerate_triangles_are_skipped_and_counted() {
    let obj = format!("{OBJ}v 2 2 2\nf 1 2 2\nf 1 3 5\nf 5 5 5\n");
    let f = SceneFile::load(write_scene("degenerate", &obj, MTL, &scene_json(""))).unwrap();
    assert_eq!(f.scene.triangles().len(), 3);
    assert_eq!(f.scene.degenerate_triangles(), 2);
    let e = load_err("empty", "mtllib m.mtl\nusemtl white\nv 0 0 0\nv 1 1 1\nf 1 1 2\n", MTL, &scene_json(""));
    assert!(matches!(e, SceneError::EmptyMesh { .. }), "{e}");
}

#[test]
fn groups_and_objects_become_object_ids() {
    let obj = format!(
        "{OBJ}g second\nusemtl red\nv 0 0 1\nv 1 0 1\nv 1 1 1\nf 5 6 7\nusemtl white\nf 7 6 1\no quad\nf 1 2 6\n"
    );
    let f = SceneFile::load(write_scene("groups", &obj, MTL, &scene_json(""))).unwrap();
    assert_eq!(f.scene.objects(), ["quad", "second"].map(String::from));
    let ids: Vec<u32> = f.scene.triangles().iter().map(|t| t.object).collect();
    assert_eq!(ids, [0, 0, 1, 1, 0]);
    let mats: Vec<u32> = f.scene.triangles().iter().map(|t| t.material).collect();
    assert_eq!(mats, [0, 0, 1, 0, 0]);
}

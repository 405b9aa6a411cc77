//! Mitsuba 3 scene files: the Cornell box against its JSON twin, the
//! breakfast room, transforms, parameters, includes, and the errors of
//! what is not supported.

mod common;

use std::fs;
use std::path::{Path, PathBuf};

use common::{SENSOR, SIDECAR, temp_dir};
use glam::{Vec2, Vec3};
use rrf_scene::{Bsdf, ReconstructionFilter, SceneError, SceneFile, Triangle};

fn scenes() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes")
}

const WHITE: &str = r#"<bsdf type="twosided" id="white"><bsdf type="diffuse"><rgb name="reflectance" value="0.8 0.7 0.6"/></bsdf></bsdf>"#;

/// `body` inside `<scene version="3.0.0">` after a sensor and a white bsdf,
/// written as `s.xml` with its sidecar.
fn write(name: &str, body: &str) -> PathBuf {
    write_raw(name, &format!("<scene version=\"3.0.0\">\n  {SENSOR}\n  {WHITE}\n{body}\n</scene>\n"))
}

fn write_raw(name: &str, xml: &str) -> PathBuf {
    let dir = temp_dir("mitsuba", name);
    fs::write(dir.join("s.xml"), xml).unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    dir.join("s.xml")
}

fn load(name: &str, body: &str) -> SceneFile {
    SceneFile::load(write(name, body)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// The error of a scene, checked to be an XML error at `line` whose
/// message contains every one of `words`.
fn xml_err(path: &Path, line: usize, words: &[&str]) -> String {
    let e = SceneFile::load(path).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SceneError::Xml { line: l, .. } if l == line), "line {line} expected: {msg}");
    assert!(msg.contains(&format!("line {line}")), "{msg}");
    for w in words {
        assert!(msg.contains(w), "{w:?} not in {msg}");
    }
    msg
}

fn vertices(t: &[Triangle]) -> Vec<Vec3> {
    t.iter().flat_map(|t| t.positions).collect()
}

fn has_point(t: &[Triangle], p: Vec3) -> bool {
    vertices(t).iter().any(|v| (*v - p).length() < 1e-5)
}

fn area(t: &[Triangle], object: u32) -> f64 {
    t.iter().filter(|t| t.object == object).map(|t| f64::from(t.area())).sum()
}

#[test]
fn cornell_xml_and_json_are_the_same_scene() {
    let json = SceneFile::load(scenes().join("cornell/scene.json")).unwrap();
    let xml = SceneFile::load(scenes().join("cornell/scene.xml")).unwrap();
    let (a, b) = (&json.scene, &xml.scene);
    assert_eq!(a.objects(), b.objects());
    assert_eq!(a.triangles().len(), b.triangles().len());
    for k in 0..a.objects().len() as u32 {
        let count = |s: &rrf_scene::Scene| s.triangles().iter().filter(|t| t.object == k).count();
        assert_eq!(count(a), count(b), "object {k}");
        let (x, y) = (area(a.triangles(), k), area(b.triangles(), k));
        assert!((x - y).abs() <= 1e-5 * x, "object {k}: area {x} vs {y}");
        let albedo = |s: &rrf_scene::Scene| {
            let t = s.triangles().iter().find(|t| t.object == k).unwrap();
            s.params(t.material).to_vec()
        };
        assert_eq!(albedo(a), albedo(b), "object {k}");
    }
    assert_eq!(a.materials().len(), b.materials().len());
    assert_eq!(a.lights(), b.lights());
    assert_eq!((xml.camera.width(), xml.camera.height()), (96, 96));
    for (x, y) in [(0.5, 0.5), (48.0, 48.0), (95.5, 0.5), (10.25, 80.75), (96.0, 96.0)] {
        let (r, s) = (json.camera.ray(Vec2::new(x, y)), xml.camera.ray(Vec2::new(x, y)));
        assert!((r.origin - s.origin).length() < 1e-5, "({x}, {y})");
        assert!((r.dir - s.dir).length() < 1e-5, "({x}, {y}): {} vs {}", r.dir, s.dir);
    }
    assert_eq!(xml.light_region, json.light_region);
    assert_eq!(xml.camera_region, json.camera_region);
    assert_eq!(xml.rfilter, Some(ReconstructionFilter::Box));
    assert_eq!(json.rfilter, None);
}

#[test]
fn the_image_is_not_mirrored() {
    // Mitsuba's perspective camera puts +x of its local frame on the LEFT
    // of the image (look_at: left = cross(up, dir)). With the Cornell
    // camera (origin (0, 0, 3.9) looking at -z, up +y) that local +x is
    // world -x, so world +x is on the right, where the red wall (x = -1)
    // is on the left: the column of a point at world x = +0.5 is > W/2.
    let xml = SceneFile::load(scenes().join("cornell/scene.xml")).unwrap();
    let c = &xml.camera;
    let right = c.project(Vec3::new(0.5, 0.0, 0.0) - c.eye()).unwrap();
    assert!(right.x > 48.0 + 1.0, "{right}");
    let red = c.project(Vec3::new(-1.0, 0.0, 0.0) - c.eye()).unwrap();
    assert!(red.x < 48.0 - 1.0, "{red}");
    // A camera turned by 90° about y: it looks along world +x, and its
    // local +x (the image's left, for Mitsuba) is R_y(90°)·x = world -z.
    let body = r#"<sensor type="perspective"><float name="fov" value="60"/>
      <transform name="to_world"><rotate y="1" angle="90"/><translate x="1" y="2" z="3"/></transform>
      <film type="hdrfilm"><integer name="width" value="100"/><integer name="height" value="50"/></film></sensor>
      <shape type="rectangle"><ref id="white"/></shape>"#;
    let xml = format!("<scene version=\"3.0.0\">{WHITE}{body}</scene>");
    let f = SceneFile::load(write_raw("turned", &xml)).unwrap();
    let c = &f.camera;
    assert!((c.eye() - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-6);
    let centre = c.project(Vec3::X).unwrap();
    assert!((centre - Vec2::new(50.0, 25.0)).length() < 1e-3, "{centre}");
    let left = c.project(Vec3::new(1.0, 0.0, -0.3)).unwrap();
    assert!(left.x < 50.0 - 1.0, "world -z must be on the left: {left}");
    let up = c.project(Vec3::new(1.0, 0.3, 0.0)).unwrap();
    assert!(up.y < 25.0 - 1.0, "world +y must be at the top: {up}");
    // The default fov axis is x: a point at the horizontal half-angle
    // (30°) lies on the image's edge.
    let edge = c.project(Vec3::new(1.0, 0.0, 30f32.to_radians().tan())).unwrap();
    assert!((edge.x - 100.0).abs() < 1e-3, "{edge}");
    // A mirroring camera is an error, not a silent flip.
    let body = r#"<sensor type="perspective"><float name="fov" value="60"/>
      <transform name="to_world"><scale x="-1"/></transform></sensor>"#;
    let p = write_raw("mirror", &format!("<scene version=\"3.0.0\">\n{body}</scene>"));
    xml_err(&p, 2, &["<sensor type=\"perspective\">", "mirrors"]);
}

#[test]
fn breakfast_room_loads() {
    let f = SceneFile::load(scenes().join("breakfast-room/scene.xml")).unwrap();
    let s = &f.scene;
    assert_eq!(s.objects().len(), 53);
    assert_eq!(s.objects()[0], "Mesh013");
    assert_eq!(s.objects()[52], "rectangle#52");
    assert!(s.objects().iter().take(52).all(|n| n.starts_with("Mesh")));
    // 269 536 triangles of the 52 OBJ files and the rectangle's 2; none degenerate.
    assert_eq!(s.triangles().len(), 269_536 + 2);
    assert_eq!(s.degenerate_triangles(), 0, "degenerate triangles");
    assert_eq!(s.materials().len(), 15);
    assert_eq!(s.lights().len(), 0);
    assert_eq!((f.camera.width(), f.camera.height()), (640, 480));
    // fov 60 along x, 640x480: fov_y = 2 atan(tan 30° · 480/640).
    let fov_y = 2.0 * (30f64.to_radians().tan() * 480.0 / 640.0).atan();
    let expected = rrf_scene::mitsuba::fov_y_deg(60.0, "x", 640, 480).unwrap();
    assert!((expected - fov_y.to_degrees()).abs() < 1e-12);
    let top = f.camera.ray(Vec2::new(320.0, 0.0)).dir;
    let centre = f.camera.ray(Vec2::new(320.0, 240.0)).dir;
    assert!((f64::from(top.angle_between(centre)) - fov_y / 2.0).abs() < 1e-5);
    assert!((f.camera.eye() - Vec3::new(-0.587317, 2.7623, 9.71429)).length() < 1e-5);
    assert_eq!(f.rfilter, Some(ReconstructionFilter::Box));
    // The regions lie inside the room.
    let b = s.bounds();
    for r in [f.light_region, f.camera_region] {
        assert!(r.min.cmpgt(b.min).all() && r.max.cmplt(b.max).all(), "{r:?} in {b:?}");
    }
    let Bsdf::Lambert(l) = s.materials().iter().find(|m| m.name == "FloorTiles").unwrap().bsdf else { panic!() };
    assert_eq!(l.albedo, Vec3::new(0.45, 0.42, 0.38));
}

#[test]
fn transforms_compose_as_mitsuba() {
    // Children apply in order: translate, then rotate, then scale.
    let f = load(
        "compose",
        r#"<shape type="rectangle"><transform name="to_world">
             <translate x="1"/><rotate z="1" angle="90"/><scale value="2"/>
           </transform><ref id="white"/></shape>"#,
    );
    let t = f.scene.triangles();
    // (-1,-1) → T (0,-1) → R (1,0) → S (2,0); likewise the other corners.
    for p in [Vec3::new(2.0, 0.0, 0.0), Vec3::new(2.0, 4.0, 0.0), Vec3::new(-2.0, 4.0, 0.0), Vec3::new(-2.0, 0.0, 0.0)]
    {
        assert!(has_point(t, p), "{p} not in {:?}", vertices(t));
    }
    // Matrices are row-major: the last column is the translation.
    let f = load(
        "matrix",
        r#"<shape type="rectangle"><transform name="to_world">
             <matrix value="1 0 0 5  0 1 0 6  0 0 1 7  0 0 0 1"/><scale x="3" y="1" z="1"/>
           </transform><ref id="white"/></shape>"#,
    );
    assert!(has_point(f.scene.triangles(), Vec3::new(18.0, 7.0, 7.0)), "{:?}", vertices(f.scene.triangles()));
    // lookat: local x → left = up × dir, y → up, z → dir, origin → origin.
    let f = load(
        "lookat",
        r#"<shape type="rectangle"><transform name="to_world">
             <lookat origin="1, 2, 3" target="1, 2, 2" up="0, 1, 0"/>
           </transform><ref id="white"/></shape>"#,
    );
    let t = f.scene.triangles();
    assert!(has_point(t, Vec3::new(0.0, 3.0, 3.0)) && has_point(t, Vec3::new(2.0, 1.0, 3.0)), "{:?}", vertices(t));
    assert!((t[0].cross().normalize() - Vec3::NEG_Z).length() < 1e-6, "the normal +z goes to dir");
    // Normals transform by the inverse transpose.
    let f = load(
        "normals",
        r#"<shape type="sphere"><transform name="to_world"><scale x="1" y="1" z="4"/><rotate x="1" angle="45"/></transform>
           <ref id="white"/></shape>"#,
    );
    for tri in f.scene.triangles() {
        let n = tri.normals.unwrap();
        assert!(n.iter().all(|n| n.dot(tri.cross()) > 0.0), "outward shading normals");
        // The vertex normals of a fine tessellation agree with its faces
        // (they would not if the normals were transformed by the matrix).
        let mean = (n[0] + n[1] + n[2]).normalize();
        assert!(mean.angle_between(tri.cross()) < 5f32.to_radians(), "{mean} vs {}", tri.cross().normalize());
    }
}

#[test]
fn built_in_shapes() {
    let f = load(
        "shapes",
        r#"<shape type="cube"><ref id="white"/></shape>
           <shape type="sphere"><point name="center" value="10, 0, 0"/><float name="radius" value="2"/><ref id="white"/></shape>
           <shape type="disk"><transform name="to_world"><translate z="-5"/></transform><ref id="white"/></shape>
           <shape type="rectangle" id="quad"><ref id="white"/></shape>
           <shape type="rectangle" id="quad"><boolean name="flip_normals" value="true"/><ref id="white"/></shape>"#,
    );
    let s = &f.scene;
    assert_eq!(s.objects(), ["cube#0", "sphere#1", "disk#2", "quad", "quad#1"].map(String::from));
    let t = s.triangles();
    assert_eq!(t.iter().filter(|t| t.object == 0).count(), 12);
    assert!((area(t, 0) - 24.0).abs() < 1e-5);
    for tri in t.iter().filter(|t| t.object == 0) {
        let c = (tri.positions[0] + tri.positions[1] + tri.positions[2]) / 3.0;
        assert!(tri.cross().dot(c) > 0.0, "outward cube faces");
    }
    let sphere = area(t, 1);
    let exact = 4.0 * std::f64::consts::PI * 4.0;
    assert!((sphere - exact).abs() < 0.01 * exact, "{sphere} vs {exact}");
    for tri in t.iter().filter(|t| t.object == 1) {
        let c = (tri.positions[0] + tri.positions[1] + tri.positions[2]) / 3.0;
        assert!(tri.cross().dot(c - Vec3::new(10.0, 0.0, 0.0)) > 0.0, "outward sphere faces");
        assert!(tri.positions.iter().all(|p| ((*p - Vec3::new(10.0, 0.0, 0.0)).length() - 2.0).abs() < 1e-5));
    }
    assert!((area(t, 2) - std::f64::consts::PI).abs() < 0.001 * std::f64::consts::PI);
    assert!(t.iter().filter(|t| t.object == 2).all(|t| t.cross().z > 0.0 && t.positions[0].z == -5.0));
    assert!(t.iter().filter(|t| t.object == 3).all(|t| t.cross().z > 0.0));
    assert!(t.iter().filter(|t| t.object == 4).all(|t| t.cross().z < 0.0), "flip_normals");
    assert_eq!(s.materials().len(), 1);
    assert_eq!(f.rfilter, Some(ReconstructionFilter::Gaussian), "Mitsuba's default");
}

#[test]
fn obj_shapes_face_normals_and_lights() {
    let dir = temp_dir("mitsuba", "obj");
    fs::write(dir.join("m.obj"), "mtllib none.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvn 1 0 1\nusemtl x\nf 1//1 2//1 3//1\n")
        .unwrap();
    let xml = format!(
        r#"<scene version="3.0.0">{SENSOR}{WHITE}
      <shape type="obj"><string name="filename" value="m.obj"/><ref id="white"/></shape>
      <shape type="obj"><string name="filename" value="m.obj"/><boolean name="face_normals" value="true"/>
        <bsdf type="twosided"><bsdf type="diffuse"><spectrum name="reflectance" value="0.25"/></bsdf></bsdf></shape>
      <emitter type="point"><transform name="to_world"><translate x="1" y="2" z="3"/></transform><rgb name="intensity" value="4, 5, 6"/></emitter>
      <emitter type="point"><point name="position" x="0" y="1" z="0"/></emitter>
    </scene>"#
    );
    fs::write(dir.join("s.xml"), xml).unwrap();
    fs::write(
        dir.join("s.rrf.json"),
        r#"{ "light_region": { "min": [0, 0, 0], "max": [1, 1, 1] }, "camera_region": { "min": [0, 0, 1], "max": [1, 1, 2] },
             "lights": [ { "position": [0, 0, 9], "intensity": [1, 2, 3] } ] }"#,
    )
    .unwrap();
    let f = SceneFile::load(dir.join("s.xml")).unwrap();
    let s = &f.scene;
    assert_eq!(s.objects(), ["m", "m#1"].map(String::from));
    let n = s.triangles()[0].normals.unwrap()[0];
    assert!((n - Vec3::new(1.0, 0.0, 1.0).normalize()).length() < 1e-6, "vertex normals kept");
    assert_eq!(s.triangles()[1].normals, None, "face_normals");
    assert_eq!(s.params(s.triangles()[1].material), &[0.25, 0.25, 0.25]);
    assert_eq!(s.materials()[1].name, "m#1");
    let lights = s.lights();
    assert_eq!(lights.len(), 3);
    assert_eq!((lights[0].position, lights[0].intensity), (Vec3::new(1.0, 2.0, 3.0), Vec3::new(4.0, 5.0, 6.0)));
    assert_eq!((lights[1].position, lights[1].intensity), (Vec3::Y, Vec3::ONE));
    assert_eq!(lights[2].position, Vec3::new(0.0, 0.0, 9.0));
}

#[test]
fn defaults_includes_and_old_versions() {
    let dir = temp_dir("mitsuba", "include");
    fs::write(
        dir.join("s.xml"),
        format!(
            r#"<scene version="3.0.0">
  <default name="w" value="0.3"/>
  <default name="res" value="20"/>
  {SENSOR}
  <include filename="sub/parts.xml"/>
  <shape type="rectangle"><bsdf type="twosided"><bsdf type="diffuse"><float name="reflectance" value="$w"/></bsdf></bsdf></shape>
</scene>"#
        ),
    )
    .unwrap();
    fs::create_dir_all(dir.join("sub")).unwrap();
    fs::write(
        dir.join("sub/parts.xml"),
        format!(
            r#"<scene version="3.0.0">
  <default name="res" value="99"/>
  {WHITE}
  <shape type="cube" id="c$res"><ref id="white"/></shape>
</scene>"#
        ),
    )
    .unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    let f = SceneFile::load(dir.join("s.xml")).unwrap();
    assert_eq!(f.scene.objects(), ["c20", "rectangle#1"].map(String::from), "the includer's default wins");
    assert_eq!(f.scene.params(1), &[0.3, 0.3, 0.3]);
    // An error in the included file names that file and its line.
    fs::write(dir.join("sub/parts.xml"), "<scene version=\"3.0.0\">\n\n  <shape type=\"serialized\"/>\n</scene>")
        .unwrap();
    let e = SceneFile::load(dir.join("s.xml")).unwrap_err().to_string();
    assert!(e.contains("parts.xml: line 3") && e.contains("serialized"), "{e}");

    // Version 0.5: camelCase parameter names.
    let old = r#"<scene version="0.5.0">
  <sensor type="perspective"><float name="fov" value="40"/><string name="fovAxis" value="y"/>
    <transform name="toWorld"><lookat origin="0, 0, 5" target="0, 0, 0" up="0, 1, 0"/></transform>
    <sampler type="independent"><integer name="sampleCount" value="4"/></sampler>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>
  <bsdf type="twosided" id="w"><bsdf type="diffuse"/></bsdf>
  <shape type="rectangle"><transform name="toWorld"><translate z="1"/></transform><ref id="w"/></shape>
</scene>"#;
    let f = SceneFile::load(write_raw("old", old)).unwrap();
    assert!(f.scene.triangles().iter().all(|t| t.positions.iter().all(|p| p.z == 1.0)));
    assert_eq!(f.scene.params(0), &[0.5, 0.5, 0.5], "Mitsuba's default reflectance");
    let top = f.camera.ray(Vec2::new(4.0, 0.0)).dir;
    assert!((top.angle_between(Vec3::NEG_Z) - 20f32.to_radians()).abs() < 1e-5, "fov_axis y read");
}

#[test]
fn errors_name_the_line_and_the_element() {
    let p = write_raw("malformed", "<scene version=\"3.0.0\">\n  <shape type=\"cube\">\n</scene>\n");
    xml_err(&p, 3, &["malformed XML"]);
    let p = write_raw("version", "<scene>\n</scene>");
    xml_err(&p, 1, &["<scene>", "version"]);
    // Lines: 1 scene, 2-6 sensor, 7 white, 8 the body.
    let p = write(
        "serialized",
        r#"<shape type="serialized" id="p"><string name="filename" value="x.serialized"/></shape>"#,
    );
    xml_err(&p, 8, &["<shape type=\"serialized\" id=\"p\">", "unsupported shape type", "ply"]);
    let p = write("rough", r#"<bsdf type="roughplastic" id="rp"/>"#);
    xml_err(&p, 8, &["<bsdf type=\"roughplastic\" id=\"rp\">", "unsupported bsdf type"]);
    let p = write("ref", "<shape type=\"cube\">\n  <ref id=\"nope\"/></shape>");
    xml_err(&p, 9, &["<ref id=\"nope\">", "no bsdf with id \"nope\""]);
    let p = write(
        "objmissing",
        r#"<shape type="obj" id="o"><string name="filename" value="gone.obj"/><ref id="white"/></shape>"#,
    );
    xml_err(&p, 8, &["<shape type=\"obj\" id=\"o\">", "gone.obj"]);
    let p = write(
        "nan",
        r#"<shape type="cube"><transform name="to_world"><matrix value="1 0 0 0 0 NaN 0 0 0 0 1 0 0 0 0 1"/></transform></shape>"#,
    );
    xml_err(&p, 8, &["<matrix>", "not a finite number"]);
    let p = write("undefined", r#"<shape type="cube" id="$nothing"><ref id="white"/></shape>"#);
    xml_err(&p, 8, &["<shape>", "$nothing"]);
    let p = write("texture", r#"<texture type="bitmap" id="t"/>"#);
    xml_err(&p, 8, &["<texture type=\"bitmap\" id=\"t\">", "missing <string name=\"filename\">"]);
    let p = write("checker", r#"<texture type="checkerboard" id="t"/>"#);
    xml_err(&p, 8, &["<texture type=\"checkerboard\" id=\"t\">", "unsupported texture type", "bitmap"]);
    let p = write("area", r#"<emitter type="area" id="sun"/>"#);
    xml_err(&p, 8, &["<emitter type=\"area\" id=\"sun\">", "point"]);
    let p = write("param", r#"<shape type="cube"><float name="radius" value="2"/><ref id="white"/></shape>"#);
    xml_err(&p, 8, &["<float name=\"radius\">", "unsupported in <shape type=\"cube\">"]);
    let p = write(
        "texref",
        r#"<bsdf type="twosided" id="tx"><bsdf type="diffuse"><texture name="reflectance" type="bitmap"><string name="filename" value="gone.png"/></texture></bsdf></bsdf>"#,
    );
    xml_err(&p, 8, &["<texture type=\"bitmap\" name=\"reflectance\">", "gone.png"]);

    // The sidecar: missing, or with an unknown key.
    let p = write("sidecar", r#"<shape type="cube"><ref id="white"/></shape>"#);
    let side = p.with_extension("rrf.json");
    fs::remove_file(&side).unwrap();
    let e = SceneFile::load(&p).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SceneError::MissingSidecar { .. }), "{msg}");
    assert!(msg.contains("s.rrf.json") && msg.contains("light_region") && msg.contains("camera_region"), "{msg}");
    fs::write(&side, r#"{ "light_region": { "min": [0, 0, 0], "max": [1, 1, 1] }, "camera_region": { "min": [0, 0, 0], "max": [1, 1, 1] }, "fov": 3 }"#).unwrap();
    let e = SceneFile::load(&p).unwrap_err();
    assert!(matches!(e, SceneError::Json { .. }) && e.to_string().contains("fov"), "{e}");
}

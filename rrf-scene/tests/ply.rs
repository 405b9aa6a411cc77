//! Mitsuba `ply` shapes: small PLY files written here (ASCII, binary little
//! and big endian) against the built-in `rectangle` and `cube` under the
//! same `to_world`, normals, and the errors of bad files.

mod common;

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use common::{SENSOR, SIDECAR, temp_dir};
use glam::Vec3;
use rrf_scene::{SceneError, SceneFile, Triangle};

const WHITE: &str = r#"<bsdf type="twosided" id="white"><bsdf type="diffuse"/></bsdf>"#;

/// Writes `s.xml` (sensor, white bsdf, then `body` from line 8) and its
/// sidecar into `dir`.
fn write_scene(dir: &Path, body: &str) -> PathBuf {
    let xml = format!("<scene version=\"3.0.0\">\n  {SENSOR}\n  {WHITE}\n{body}\n</scene>\n");
    fs::write(dir.join("s.xml"), xml).unwrap();
    fs::write(dir.join("s.rrf.json"), SIDECAR).unwrap();
    dir.join("s.xml")
}

fn load(path: &Path) -> SceneFile {
    SceneFile::load(path).unwrap_or_else(|e| panic!("{e}"))
}

fn of(t: &[Triangle], object: u32) -> Vec<Triangle> {
    t.iter().filter(|t| t.object == object).copied().collect()
}

fn area(t: &[Triangle]) -> f64 {
    t.iter().map(|t| f64::from(t.area())).sum()
}

fn close(a: Vec3, b: Vec3) -> bool {
    (a - b).length() < 1e-5
}

/// The square `[-1, 1]²` of `z = 0` as one quad, counter-clockwise about +z.
const QUAD: [[f32; 3]; 4] = [[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]];

/// The cube `[-1, 1]³`: corner `k` has x, y, z = ±1 from bits 0, 1, 2.
fn cube_vertices() -> Vec<[f64; 3]> {
    (0..8).map(|k| [0, 1, 2].map(|b| if k >> b & 1 == 1 { 1.0 } else { -1.0 })).collect()
}

/// The cube's faces as quads wound counter-clockwise seen from outside.
const CUBE_FACES: [[u32; 4]; 6] = [[1, 3, 7, 5], [0, 4, 6, 2], [2, 6, 7, 3], [0, 1, 5, 4], [4, 5, 7, 6], [0, 2, 3, 1]];

/// The cube as binary PLY: `double` positions, `float` normals (the unit
/// corner directions), faces as `vertex_index` lists of `int` count and
/// `uint` indices.
fn binary_cube(big_endian: bool) -> Vec<u8> {
    let format = if big_endian { "binary_big_endian" } else { "binary_little_endian" };
    let mut out = Vec::new();
    write!(
        out,
        "ply\nformat {format} 1.0\ncomment a cube\nelement vertex 8\nproperty double x\nproperty double y\nproperty double z\n\
         property float nx\nproperty float ny\nproperty float nz\nelement face 6\nproperty list int uint vertex_index\nend_header\n"
    )
    .unwrap();
    let f64b = |x: f64| if big_endian { x.to_be_bytes() } else { x.to_le_bytes() };
    let f32b = |x: f32| if big_endian { x.to_be_bytes() } else { x.to_le_bytes() };
    let u32b = |x: u32| if big_endian { x.to_be_bytes() } else { x.to_le_bytes() };
    for v in cube_vertices() {
        for c in v {
            out.write_all(&f64b(c)).unwrap();
        }
        for c in v {
            out.write_all(&f32b(c as f32 / 3f32.sqrt())).unwrap();
        }
    }
    for f in CUBE_FACES {
        out.write_all(&u32b(4)).unwrap();
        for i in f {
            out.write_all(&u32b(i)).unwrap();
        }
    }
    out
}

/// The cube as ASCII PLY without normals.
fn ascii_cube() -> String {
    let mut s = String::from(
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n\
         element face 6\nproperty list uchar int vertex_indices\nend_header\n",
    );
    for v in cube_vertices() {
        s.push_str(&format!("{} {} {}\n", v[0], v[1], v[2]));
    }
    for f in CUBE_FACES {
        s.push_str(&format!("4 {} {} {} {}\n", f[0], f[1], f[2], f[3]));
    }
    s
}

/// The quad as binary little-endian PLY, `float` positions, with the given
/// vertex count in the header and the given vertex-index list.
fn binary_quad(declared_vertices: usize, face: &[i32], positions: &[[f32; 3]]) -> Vec<u8> {
    let mut out = Vec::new();
    write!(
        out,
        "ply\nformat binary_little_endian 1.0\nelement vertex {declared_vertices}\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
    .unwrap();
    for p in positions {
        for c in p {
            out.write_all(&c.to_le_bytes()).unwrap();
        }
    }
    out.push(face.len() as u8);
    for i in face {
        out.write_all(&i.to_le_bytes()).unwrap();
    }
    out
}

const TO_WORLD: &str =
    r#"<transform name="to_world"><rotate x="1" angle="90"/><scale x="2" y="1" z="3"/><translate y="4"/></transform>"#;

#[test]
fn an_ascii_quad_is_the_rectangle() {
    let dir = temp_dir("ply", "quad");
    let ascii = "ply\nformat ascii 1.0\ncomment the square [-1, 1]^2 of z = 0\nelement vertex 4\nproperty float x\n\
                 property float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\
                 -1 -1 0\n1 -1 0\n1 1 0\n-1 1 0\n4 0 1 2 3\n";
    fs::write(dir.join("quad.ply"), ascii).unwrap();
    let p = write_scene(
        &dir,
        &format!(
            r#"<shape type="ply"><string name="filename" value="quad.ply"/>{TO_WORLD}<ref id="white"/></shape>
<shape type="rectangle">{TO_WORLD}<ref id="white"/></shape>
<shape type="ply"><string name="filename" value="quad.ply"/>{TO_WORLD}<boolean name="face_normals" value="true"/><boolean name="flip_normals" value="true"/><ref id="white"/></shape>"#
        ),
    );
    let f = load(&p);
    let s = &f.scene;
    assert_eq!(s.objects(), ["quad", "rectangle#1", "quad#1"].map(String::from), "named by the file stem");
    let t = s.triangles();
    let (ply, rect, flipped) = (of(t, 0), of(t, 1), of(t, 2));
    assert_eq!((ply.len(), rect.len(), flipped.len()), (2, 2, 2), "the quad is fanned into 2 triangles");
    // rotate x 90 then scale (2, 1, 3): the square lies in y = 4 with area 4 · 2 · 3.
    assert!((area(&ply) - 24.0).abs() < 1e-4 && (area(&rect) - 24.0).abs() < 1e-4, "{} {}", area(&ply), area(&rect));
    let n = rect[0].cross().normalize();
    assert!(close(n, Vec3::NEG_Y), "{n}");
    for tri in &ply {
        assert!(close(tri.cross().normalize(), n), "the same orientation as the rectangle");
        assert!(tri.positions.iter().all(|p| (p.y - 4.0).abs() < 1e-5));
        // No normals in the file: smooth normals, which on a plane are its normal.
        let ns = tri.normals.expect("computed vertex normals");
        assert!(ns.iter().all(|v| close(*v, n)), "{ns:?}");
    }
    for c in rect.iter().flat_map(|t| t.positions) {
        assert!(ply.iter().flat_map(|t| t.positions).any(|p| close(p, c)), "corner {c}");
    }
    for tri in &flipped {
        assert_eq!(tri.normals, None, "face_normals");
        assert!(close(tri.cross().normalize(), -n), "flip_normals");
    }
}

#[test]
fn binary_cubes_are_the_cube() {
    let dir = temp_dir("ply", "cube");
    fs::write(dir.join("le.ply"), binary_cube(false)).unwrap();
    fs::write(dir.join("be.ply"), binary_cube(true)).unwrap();
    fs::write(dir.join("smooth.ply"), ascii_cube()).unwrap();
    let p = write_scene(
        &dir,
        &format!(
            r#"<shape type="ply" id="a"><string name="filename" value="le.ply"/>{TO_WORLD}<ref id="white"/></shape>
<shape type="ply" id="b"><string name="filename" value="be.ply"/>{TO_WORLD}<ref id="white"/></shape>
<shape type="cube">{TO_WORLD}<ref id="white"/></shape>
<shape type="ply"><string name="filename" value="smooth.ply"/><ref id="white"/></shape>"#
        ),
    );
    let f = load(&p);
    let s = &f.scene;
    assert_eq!(s.objects(), ["a", "b", "cube#2", "smooth"].map(String::from));
    let t = s.triangles();
    let (le, be, cube, smooth) = (of(t, 0), of(t, 1), of(t, 2), of(t, 3));
    assert_eq!((le.len(), cube.len(), smooth.len()), (12, 12, 12));
    let strip = |v: &[Triangle]| v.iter().map(|t| (t.positions, t.normals)).collect::<Vec<_>>();
    assert_eq!(strip(&le), strip(&be), "both endiannesses read the same");
    // Faces of 4 · (3, 2, 6) for the local x, y, z faces: 88 in all.
    assert!((area(&le) - area(&cube)).abs() < 1e-4 && (area(&cube) - 88.0).abs() < 1e-4, "{}", area(&le));
    let centre = Vec3::new(0.0, 4.0, 0.0);
    for tri in &le {
        let c = (tri.positions[0] + tri.positions[1] + tri.positions[2]) / 3.0;
        assert!(tri.cross().dot(c - centre) > 0.0, "outward faces");
        // The file's normals, transformed by the inverse transpose: still
        // along the corner's direction in the cube's frame.
        let ns = tri.normals.expect("the file's normals");
        for (p, n) in tri.positions.iter().zip(ns) {
            let local = *p - centre;
            // rotate x 90°: (x, y, z) → (x, -z, y); scale (2, 1, 3).
            let corner = Vec3::new(local.x / 2.0, local.z / 3.0, -local.y).signum();
            let expected = Vec3::new(corner.x / 2.0, -corner.z, corner.y / 3.0).normalize();
            assert!(close(n, expected), "{n} vs {expected} at {p}");
        }
    }
    // Without normals: angle-weighted smooth normals, at a cube's corner
    // the diagonal (each face meets it at 90°, in one or two triangles).
    for tri in &smooth {
        for (p, n) in tri.positions.iter().zip(tri.normals.expect("smooth normals")) {
            assert!(close(n, p.normalize()), "{n} at {p}");
        }
    }
}

/// The error of loading `s.xml` in `dir`: an XML error at line 8 whose
/// message contains each of `words`.
fn ply_err(dir: &Path, file: &str, words: &[&str]) {
    let p = write_scene(
        dir,
        &format!(r#"<shape type="ply" id="m"><string name="filename" value="{file}"/><ref id="white"/></shape>"#),
    );
    let e = SceneFile::load(&p).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, SceneError::Xml { line: 8, .. }), "{msg}");
    assert!(msg.contains("<shape type=\"ply\" id=\"m\">") && msg.contains(file), "{msg}");
    for w in words {
        assert!(msg.contains(w), "{w:?} not in {msg}");
    }
}

#[test]
fn bad_ply_files_are_errors_that_name_the_file_and_the_place() {
    let dir = temp_dir("ply", "errors");
    ply_err(&dir, "gone.ply", &["gone.ply"]);

    // The header declares 1200 vertices: the 4 real ones, one read from the
    // face's 17 bytes, then the file ends.
    fs::write(dir.join("short.ply"), binary_quad(1200, &[0, 1, 2, 3], &QUAD)).unwrap();
    ply_err(&dir, "short.ply", &["element vertex: 1200 declared, file ends after 5"]);
    let ascii = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
                 element face 3\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
    fs::write(dir.join("faces.ply"), ascii).unwrap();
    ply_err(&dir, "faces.ply", &["element face: 3 declared, file ends after 1"]);
    // Fewer declared than the file holds.
    fs::write(dir.join("long.ply"), ascii.replace("element face 3", "element face 1") + "3 0 2 1\n").unwrap();
    ply_err(&dir, "long.ply", &["8 bytes after the last element"]);

    fs::write(dir.join("range.ply"), binary_quad(4, &[0, 1, 2, 7], &QUAD)).unwrap();
    ply_err(&dir, "range.ply", &["face 0: vertex index 7 out of range (4 vertices)"]);
    fs::write(dir.join("negative.ply"), binary_quad(4, &[0, 1, -2], &QUAD)).unwrap();
    ply_err(&dir, "negative.ply", &["face 0", "non-negative"]);
    fs::write(dir.join("two.ply"), binary_quad(4, &[0, 1], &QUAD)).unwrap();
    ply_err(&dir, "two.ply", &["face 0: 2 vertices, a face needs at least 3"]);

    let mut nan = QUAD;
    nan[2][1] = f32::NAN;
    fs::write(dir.join("nan.ply"), binary_quad(4, &[0, 1, 2, 3], &nan)).unwrap();
    ply_err(&dir, "nan.ply", &["vertex 2: y = NaN is not finite"]);

    fs::write(dir.join("obj.ply"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    ply_err(&dir, "obj.ply", &["not a PLY file"]);

    let edges = ascii
        .replace("element face 3", "element face 1")
        .replace("end_header", "element edge 0\nproperty int vertex1\nend_header");
    fs::write(dir.join("edge.ply"), edges).unwrap();
    ply_err(&dir, "edge.ply", &["element edge: unsupported"]);
    let no_z = ascii
        .replace("element face 3", "element face 1")
        .replace("property float z\n", "")
        .replace("0 0 0\n1 0 0\n0 1 0\n", "0 0\n1 0\n0 1\n");
    fs::write(dir.join("noz.ply"), no_z).unwrap();
    ply_err(&dir, "noz.ply", &["element vertex: no property z"]);
    // A trillion vertices of no properties take no bytes: refused, not read
    // for ever (found by the ply fuzz target, which timed out on it).
    let empty = "ply\nformat binary_big_endian 1.0\nelement vertex 2444444444422\nelement face 0\n\
                 property list uchar int vertex_indices\nend_header\n";
    fs::write(dir.join("empty.ply"), empty).unwrap();
    ply_err(&dir, "empty.ply", &["element vertex: 2444444444422 entries of no properties"]);
}

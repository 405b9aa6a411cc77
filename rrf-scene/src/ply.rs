//! Loading PLY meshes (Mitsuba's `ply` shape) with `ply-rs-bw`, with errors
//! that name the file, the element and the place in it.
//!
//! What is read: ASCII and binary (little and big endian) files with an
//! `element vertex` of `x y z` (float or double) and optionally
//! `nx ny nz` and texture coordinates (`u v`, `s t`, `texture_u
//! texture_v` or `texture_s texture_t`, as Mitsuba 3 reads them, not
//! flipped), and an `element face` with a `vertex_indices` (or
//! `vertex_index`) list of integer indices: triangles as they are,
//! polygons of more vertices as fans around their first vertex. Other
//! properties (colours) are not used. Any other element, a face of fewer
//! than 3 vertices, an index out of range, a NaN or infinite coordinate, a
//! header that declares more elements than the file holds (or fewer: data
//! after the last element) are errors ([`SceneError::Ply`]).
//!
//! Without `nx ny nz` the vertex normals are computed as Mitsuba 3 does for
//! a PLY file without normals: each vertex's normal is the mean of the unit
//! normals of the triangles around it, weighted by the triangle's angle at
//! the vertex.

use std::fs;
use std::io::{BufRead, Cursor, ErrorKind};
use std::path::Path;

use glam::{DVec3, Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{DefaultElement, ElementDef, Encoding, Header, Property};

use crate::error::{Result, SceneError};
use crate::mesh::{Triangle, smooth_normals};
use crate::obj::ObjMesh;

fn ply_error(path: &Path, reason: impl Into<String>) -> SceneError {
    SceneError::Ply { path: path.to_owned(), reason: reason.into() }
}

/// Loads a PLY mesh (what Mitsuba's `ply` shape reads) as one object named
/// by its file stem, every triangle of material 0.
///
/// # Errors
/// As listed in the module docs: [`SceneError::Io`], [`SceneError::Ply`]
/// naming the file, element and place, [`SceneError::EmptyMesh`].
pub fn load_ply(path: &Path) -> Result<ObjMesh> {
    let bytes = fs::read(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })?;
    let parser = Parser::<DefaultElement>::new();
    let mut reader = Reader::new(Cursor::new(bytes.as_slice()));
    let header = parser.read_header(&mut reader).map_err(|e| {
        let what = if bytes.starts_with(b"ply") { "malformed PLY header" } else { "not a PLY file" };
        ply_error(path, format!("{what}: {e}"))
    })?;
    let mut cursor = reader.into_inner();
    let mut vertices = None;
    let mut faces = None;
    for (name, def) in &header.elements {
        let slot = match name.as_str() {
            "vertex" => &mut vertices,
            "face" => &mut faces,
            _ => {
                return Err(ply_error(
                    path,
                    format!("element {name}: unsupported (rrf-scene reads the elements vertex and face)"),
                ));
            }
        };
        *slot = Some((def, read_element(path, &parser, &header, &mut cursor, def)?));
    }
    let rest = &bytes[(cursor.position() as usize).min(bytes.len())..];
    let trailing = match header.encoding {
        Encoding::Ascii => rest.iter().any(|b| !b.is_ascii_whitespace()),
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => !rest.is_empty(),
    };
    if trailing {
        return Err(ply_error(
            path,
            format!(
                "{} bytes after the last element: the header declares fewer elements than the file holds",
                rest.len()
            ),
        ));
    }
    let (vdef, vertices) = vertices.ok_or_else(|| ply_error(path, "no element vertex"))?;
    let (fdef, faces) = faces.ok_or_else(|| ply_error(path, "no element face (a point cloud is not a surface)"))?;
    let Vertices { positions, normals, uvs } = read_vertices(path, vdef, &vertices)?;
    let indices = read_faces(path, fdef, &faces, positions.len())?;
    let normals = match normals {
        Some(n) => n,
        None => smooth_normals(&positions, &indices),
    };
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut triangles = Vec::with_capacity(indices.len());
    let mut degenerate = 0;
    for f in &indices {
        let n = f.map(|i| normals[i as usize].normalize_or_zero().as_vec3());
        let tri = Triangle {
            positions: f.map(|i| positions[i as usize].as_vec3()),
            normals: n.iter().all(|v| *v != Vec3::ZERO).then_some(n),
            uvs: uvs.as_ref().map(|uv| f.map(|i| uv[i as usize])),
            material: 0,
            object: 0,
        };
        if tri.is_degenerate() {
            degenerate += 1;
        } else {
            triangles.push(tri);
        }
    }
    if triangles.is_empty() {
        return Err(SceneError::EmptyMesh { path: path.to_owned() });
    }
    Ok(ObjMesh { triangles, objects: vec![stem], materials: Vec::new(), degenerate })
}

/// Reads the `def.count` entries of one element, so that a file that ends
/// early names the element and how many it holds.
fn read_element(
    path: &Path,
    parser: &Parser<DefaultElement>,
    header: &Header,
    cursor: &mut Cursor<&[u8]>,
    def: &ElementDef,
) -> Result<Vec<DefaultElement>> {
    // Entries of no properties take no bytes: a count of 10^12 of them would
    // be read for ever (found by the ply fuzz target).
    if def.properties.is_empty() && def.count > 0 {
        return Err(ply_error(path, format!("element {}: {} entries of no properties", def.name, def.count)));
    }
    let short =
        |read: usize| ply_error(path, format!("element {}: {} declared, file ends after {read}", def.name, def.count));
    // At most what the file could hold (one byte per entry), so that a
    // lying count does not reserve memory.
    let mut out = Vec::with_capacity(def.count.min(cursor.get_ref().len()));
    let mut line = String::new();
    for i in 0..def.count {
        let entry = match header.encoding {
            Encoding::Ascii => {
                let start = cursor.position() as usize;
                line.clear();
                match cursor.read_line(&mut line) {
                    Ok(0) => return Err(short(i)),
                    Ok(_) => {}
                    Err(e) => return Err(ply_error(path, format!("element {} {i}: {e}", def.name))),
                }
                parser.read_ascii_element(&line, def).map_err(|e| {
                    let line_no = 1 + cursor.get_ref()[..start].iter().filter(|&&b| b == b'\n').count();
                    ply_error(path, format!("line {line_no}: element {} {i}: {e}", def.name))
                })?
            }
            Encoding::BinaryLittleEndian => parser.read_little_endian_element(cursor, def).map_err(|e| {
                if e.kind() == ErrorKind::UnexpectedEof {
                    short(i)
                } else {
                    ply_error(path, format!("element {} {i}: {e}", def.name))
                }
            })?,
            Encoding::BinaryBigEndian => parser.read_big_endian_element(cursor, def).map_err(|e| {
                if e.kind() == ErrorKind::UnexpectedEof {
                    short(i)
                } else {
                    ply_error(path, format!("element {} {i}: {e}", def.name))
                }
            })?,
        };
        out.push(entry);
    }
    Ok(out)
}

/// Positions, normals (when the element has `nx ny nz`) and texture
/// coordinates (when it has them).
struct Vertices {
    positions: Vec<DVec3>,
    normals: Option<Vec<DVec3>>,
    uvs: Option<Vec<Vec2>>,
}

/// The property pairs Mitsuba 3 reads as texture coordinates.
const UV_NAMES: [[&str; 2]; 4] = [["u", "v"], ["s", "t"], ["texture_u", "texture_v"], ["texture_s", "texture_t"]];

fn read_vertices(path: &Path, def: &ElementDef, vertices: &[DefaultElement]) -> Result<Vertices> {
    let has = |k: &str| def.properties.contains_key(k);
    for k in ["x", "y", "z"] {
        if !has(k) {
            return Err(ply_error(path, format!("element vertex: no property {k}")));
        }
    }
    let with_normals = match ["nx", "ny", "nz"].map(has) {
        [true, true, true] => true,
        [false, false, false] => false,
        _ => return Err(ply_error(path, "element vertex: nx, ny, nz must be given all three or none")),
    };
    let get = |i: usize, v: &DefaultElement, k: &str| -> Result<f64> {
        let x = match v.get(k) {
            Some(Property::Float(x)) => f64::from(*x),
            Some(Property::Double(x)) => *x,
            Some(p) => {
                return Err(ply_error(
                    path,
                    format!("element vertex: property {k} is {p:?}-typed; it must be float or double"),
                ));
            }
            None => return Err(ply_error(path, format!("vertex {i}: no value for {k}"))),
        };
        if x.is_finite() { Ok(x) } else { Err(ply_error(path, format!("vertex {i}: {k} = {x} is not finite"))) }
    };
    let uv_names = UV_NAMES.into_iter().find(|[a, b]| has(a) && has(b));
    let mut positions = Vec::with_capacity(vertices.len());
    let mut normals = Vec::with_capacity(if with_normals { vertices.len() } else { 0 });
    let mut uvs = Vec::with_capacity(if uv_names.is_some() { vertices.len() } else { 0 });
    for (i, v) in vertices.iter().enumerate() {
        positions.push(DVec3::new(get(i, v, "x")?, get(i, v, "y")?, get(i, v, "z")?));
        if with_normals {
            normals.push(DVec3::new(get(i, v, "nx")?, get(i, v, "ny")?, get(i, v, "nz")?));
        }
        if let Some([a, b]) = uv_names {
            uvs.push(Vec2::new(get(i, v, a)? as f32, get(i, v, b)? as f32));
        }
    }
    Ok(Vertices { positions, normals: with_normals.then_some(normals), uvs: uv_names.map(|_| uvs) })
}

/// The faces as triangles of vertex indices (fans for polygons).
fn read_faces(path: &Path, def: &ElementDef, faces: &[DefaultElement], vertex_count: usize) -> Result<Vec<[u32; 3]>> {
    let key = ["vertex_indices", "vertex_index"]
        .into_iter()
        .find(|k| def.properties.contains_key(*k))
        .ok_or_else(|| ply_error(path, "element face: no property vertex_indices (or vertex_index)"))?;
    let mut out = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let list = match f.get(key) {
            Some(p @ (Property::ListFloat(_) | Property::ListDouble(_))) => {
                return Err(ply_error(path, format!("element face: {key} is {p:?}: indices must be integers")));
            }
            Some(p) => p.to_u32_list().ok_or_else(|| {
                ply_error(path, format!("face {i}: {key} must be a list of non-negative integers, found {p:?}"))
            })?,
            None => return Err(ply_error(path, format!("face {i}: no {key}"))),
        };
        if list.len() < 3 {
            return Err(ply_error(path, format!("face {i}: {} vertices, a face needs at least 3", list.len())));
        }
        if let Some(bad) = list.iter().find(|&&k| k as usize >= vertex_count) {
            return Err(ply_error(
                path,
                format!("face {i}: vertex index {bad} out of range ({vertex_count} vertices)"),
            ));
        }
        out.extend((1..list.len() - 1).map(|k| [list[0], list[k], list[k + 1]]));
    }
    Ok(out)
}

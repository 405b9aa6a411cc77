//! Loading OBJ meshes and their MTL materials with `tobj`, with errors that
//! name the file and line.

use std::cell::RefCell;
use std::collections::{BTreeMap, HashMap};
use std::fs;
use std::io::{self, BufRead};
use std::path::{Path, PathBuf};

use glam::{DVec3, Vec2, Vec3};

use crate::error::{Result, SceneError};
use crate::mesh::{Triangle, smooth_normals};

/// A material as the MTL file defines it.
#[derive(Debug, Clone, PartialEq)]
pub struct MtlMaterial {
    /// `newmtl` name.
    pub name: String,
    /// `Kd`, the diffuse albedo (linear RGB), if given.
    pub kd: Option<Vec3>,
}

/// An OBJ file as triangles: objects (OBJ `o`/`g` names) become RRF object
/// ids in order of first appearance; materials are indices into
/// [`ObjMesh::materials`].
#[derive(Debug, Clone, PartialEq)]
pub struct ObjMesh {
    /// The non-degenerate triangles.
    pub triangles: Vec<Triangle>,
    /// Object names; object id `k` is `objects[k]`.
    pub objects: Vec<String>,
    /// Materials of the MTL libraries, in file order.
    pub materials: Vec<MtlMaterial>,
    /// Degenerate triangles (no area, or collinear vertices) that were
    /// skipped.
    pub degenerate: usize,
}

/// A `BufRead` that counts the lines consumed, so that the line on which
/// `tobj` stopped with an error is known (it reads line by line and stops at
/// the first bad one).
struct LineCounter<R> {
    inner: R,
    newlines: usize,
    bytes: usize,
}

impl<'a> LineCounter<&'a [u8]> {
    fn new(text: &'a str) -> Self {
        Self { inner: text.as_bytes(), newlines: 0, bytes: 0 }
    }

    /// The 1-based line the reader stopped on.
    fn line(&self, text: &str) -> usize {
        let unterminated_last = self.bytes >= text.len() && !text.ends_with('\n');
        (self.newlines + usize::from(unterminated_last)).max(1)
    }
}

impl<R: BufRead> io::Read for LineCounter<R> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.bytes += n;
        self.newlines += buf[..n].iter().filter(|&&b| b == b'\n').count();
        Ok(n)
    }
}

impl<R: BufRead> BufRead for LineCounter<R> {
    fn fill_buf(&mut self) -> io::Result<&[u8]> {
        self.inner.fill_buf()
    }
    fn consume(&mut self, amt: usize) {
        self.bytes += amt;
        if let Ok(buf) = self.inner.fill_buf() {
            self.newlines += buf[..amt.min(buf.len())].iter().filter(|&&b| b == b'\n').count();
        }
        self.inner.consume(amt);
    }
}

fn read_text(path: &Path) -> Result<String> {
    fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })
}

fn mesh_error(path: &Path, line: usize, reason: impl Into<String>) -> SceneError {
    SceneError::Mesh { path: path.to_owned(), line, reason: reason.into() }
}

/// The colour lines of an MTL file (`Ka`, `Kd`, `Ks`, `Ke`) have three
/// values: tobj 4.0.5 panics on fewer (an `unwrap` in its `parse_float3`,
/// found by the `obj` fuzz target), so they are checked before it reads the
/// file.
fn check_mtl_colours(path: &Path, text: &str) -> Result<()> {
    for (k, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next()
            && words.count() < 3
        {
            return Err(mesh_error(path, k + 1, format!("`{key}` needs three numbers (r g b)")));
        }
    }
    Ok(())
}

/// Loads an OBJ file and the MTL libraries it names (paths relative to the
/// OBJ file). Polygons are triangulated; per-vertex normals are kept as
/// shading normals when every vertex of a triangle has one.
///
/// # Errors
/// [`SceneError::Io`] for a missing OBJ or MTL file; [`SceneError::Mesh`]
/// with the line for a malformed line, a face with fewer than three vertices
/// or an index out of range, a NaN or infinite coordinate;
/// [`SceneError::UnknownMaterial`] for a `usemtl` the MTL files do not
/// define; [`SceneError::MissingMaterial`] for faces without `usemtl`;
/// [`SceneError::EmptyMesh`] when no triangle is left.
pub fn load_obj(path: &Path) -> Result<ObjMesh> {
    load(path, true)
}

/// [`load_obj`] without materials, as Mitsuba 3's `obj` shape reads a file:
/// `mtllib` and `usemtl` are ignored (no MTL file is opened) and every
/// triangle gets material 0; `o`/`g` groups still become
/// [`ObjMesh::objects`], which the caller may merge.
pub(crate) fn load_obj_geometry(path: &Path) -> Result<ObjMesh> {
    load(path, false)
}

fn load(path: &Path, with_materials: bool) -> Result<ObjMesh> {
    let text = read_text(path)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mtl_error: RefCell<Option<SceneError>> = RefCell::new(None);
    let loader = |name: &Path| -> tobj::MTLLoadResult {
        if !with_materials {
            return Ok((Vec::new(), Default::default()));
        }
        let mtl_path = dir.join(name);
        let fail = |e: SceneError| {
            mtl_error.borrow_mut().get_or_insert(e);
            Err(tobj::LoadError::GenericFailure)
        };
        let mtl_text = match read_text(&mtl_path).and_then(|t| check_mtl_colours(&mtl_path, &t).map(|()| t)) {
            Ok(t) => t,
            Err(e) => return fail(e),
        };
        let mut reader = LineCounter::new(&mtl_text);
        tobj::load_mtl_buf(&mut reader).or_else(|e| fail(mesh_error(&mtl_path, reader.line(&mtl_text), e.to_string())))
    };
    let options = tobj::LoadOptions { triangulate: true, single_index: true, ..Default::default() };
    let mut reader = LineCounter::new(&text);
    let loaded = tobj::load_obj_buf(&mut reader, &options, loader);
    if let Some(e) = mtl_error.into_inner() {
        return Err(e);
    }
    // The checks tobj does not make, or makes only after the faces are read
    // (index bounds), located by line.
    let materials_defined = match &loaded {
        Ok((_, Ok(m))) => m.iter().map(|m| m.name.clone()).collect(),
        _ => Vec::new(),
    };
    validate_lines(path, &text, (with_materials && loaded.is_ok()).then_some(&materials_defined))?;
    let (models, materials) = loaded.map_err(|e| mesh_error(path, reader.line(&text), e.to_string()))?;
    let materials = materials.map_err(|e| mesh_error(path, 0, format!("material library: {e}")))?;
    build(path, &models, &materials, with_materials)
}

fn build(path: &Path, models: &[tobj::Model], materials: &[tobj::Material], with_materials: bool) -> Result<ObjMesh> {
    let mut object_ids: BTreeMap<&str, u32> = BTreeMap::new();
    let mut objects = Vec::new();
    let mut triangles = Vec::new();
    let mut degenerate = 0;
    for model in models {
        let m = &model.mesh;
        if m.indices.is_empty() {
            continue;
        }
        let material = match m.material_id {
            _ if !with_materials => 0,
            Some(id) => id,
            None => return Err(SceneError::MissingMaterial { path: path.to_owned(), object: model.name.clone() }),
        };
        let object = *object_ids.entry(model.name.as_str()).or_insert_with(|| {
            objects.push(model.name.clone());
            (objects.len() - 1) as u32
        });
        let pos = |i: u32| {
            Vec3::new(m.positions[3 * i as usize], m.positions[3 * i as usize + 1], m.positions[3 * i as usize + 2])
        };
        let has_normals = m.normals.len() == m.positions.len() && !m.normals.is_empty();
        // Mitsuba 3 gives a mesh without normals smooth vertex normals (as
        // for PLY files); the project's JSON scenes keep face normals.
        let smooth = (!has_normals && !with_materials).then(|| {
            let p: Vec<DVec3> = m.positions.chunks_exact(3).map(|c| Vec3::from_slice(c).as_dvec3()).collect();
            let t: Vec<[u32; 3]> = m.indices.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect();
            smooth_normals(&p, &t)
        });
        let nor = |i: u32| match &smooth {
            Some(n) => n[i as usize].normalize_or_zero().as_vec3(),
            None => Vec3::new(m.normals[3 * i as usize], m.normals[3 * i as usize + 1], m.normals[3 * i as usize + 2])
                .normalize_or_zero(),
        };
        let has_uvs = m.texcoords.len() / 2 == m.positions.len() / 3 && !m.texcoords.is_empty();
        // OBJ's `vt` puts v = 0 at the bottom of an image; Mitsuba 3 (whose
        // `flip_tex_coords` is true by default) and these coordinates at the top.
        let uv = |i: u32| Vec2::new(m.texcoords[2 * i as usize], 1.0 - m.texcoords[2 * i as usize + 1]);
        for f in m.indices.chunks_exact(3) {
            let uvs = has_uvs.then(|| [uv(f[0]), uv(f[1]), uv(f[2])]);
            let normals = (has_normals || smooth.is_some())
                .then(|| [nor(f[0]), nor(f[1]), nor(f[2])])
                .filter(|n| n.iter().all(|v| *v != Vec3::ZERO));
            let tri = Triangle {
                positions: [pos(f[0]), pos(f[1]), pos(f[2])],
                normals,
                uvs,
                material: material as u32,
                object,
            };
            if tri.is_degenerate() {
                degenerate += 1;
            } else {
                triangles.push(tri);
            }
        }
    }
    if triangles.is_empty() {
        return Err(SceneError::EmptyMesh { path: path.to_owned() });
    }
    let materials =
        materials.iter().map(|m| MtlMaterial { name: m.name.clone(), kd: m.diffuse.map(Vec3::from_array) }).collect();
    Ok(ObjMesh { triangles, objects, materials, degenerate })
}

/// Checks every line of an OBJ file for what `tobj` accepts silently or
/// reports without a position: faces with fewer than three vertices or an
/// index out of range, non-finite coordinates, and (when `materials` is
/// given) `usemtl` names that no MTL file defines.
fn validate_lines(path: &Path, text: &str, materials: Option<&Vec<String>>) -> Result<()> {
    let mut counts: HashMap<&str, isize> = HashMap::new();
    for (k, line) in text.lines().enumerate() {
        let line_no = k + 1;
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        match key {
            "v" | "vn" | "vt" => {
                *counts.entry(key).or_default() += 1;
                if let Some(bad) = words.find(|w| w.parse::<f32>().is_ok_and(|x| !x.is_finite())) {
                    return Err(mesh_error(path, line_no, format!("`{key}` has the non-finite value {bad}")));
                }
            }
            "f" => {
                let corners: Vec<&str> = words.collect();
                if corners.len() < 3 {
                    return Err(mesh_error(
                        path,
                        line_no,
                        format!("a face needs at least 3 vertices, found {}", corners.len()),
                    ));
                }
                for c in corners {
                    for (slot, idx) in c.split('/').enumerate() {
                        let kind = ["v", "vt", "vn"].get(slot).copied().unwrap_or("v");
                        let Ok(i) = idx.parse::<isize>() else { continue };
                        let n = counts.get(kind).copied().unwrap_or(0);
                        let resolved = if i < 0 { n + i } else { i - 1 };
                        if i == 0 || resolved < 0 || resolved >= n {
                            return Err(mesh_error(
                                path,
                                line_no,
                                format!("face index {i} refers to no `{kind}` (there are {n} so far)"),
                            ));
                        }
                    }
                }
            }
            "usemtl" => {
                let name = line.trim_start()[6..].trim();
                if let Some(defined) = materials
                    && !defined.iter().any(|d| d == name)
                {
                    return Err(SceneError::UnknownMaterial {
                        path: path.to_owned(),
                        line: line_no,
                        name: name.to_owned(),
                    });
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Resolves `name` relative to the directory of `base`.
#[must_use]
pub fn relative_to(base: &Path, name: &Path) -> PathBuf {
    match base.parent() {
        Some(dir) if name.is_relative() => dir.join(name),
        _ => name.to_owned(),
    }
}

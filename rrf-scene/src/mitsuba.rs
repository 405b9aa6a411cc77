//! Mitsuba 3 scene files (XML): the subset that real scenes of diffuse
//! interiors use, read into a [`SceneFile`].
//!
//! The format is Mitsuba 3's ("Mitsuba 3 scene format",
//! <https://mitsuba.readthedocs.io/en/stable/src/key_topics/scene_format.html>;
//! the plugins are those of its "Plugin reference"). What is read:
//! - `<scene version="3.x">` (also `2.x`; `0.5`/`0.6` files are accepted
//!   with Mitsuba 3's upgrade of parameter names from camelCase to
//!   snake_case, `toWorld` → `to_world`: an `_` before each uppercase
//!   letter, which is lowercased);
//! - `<default name value>` and `$name` in attribute values, `<include
//!   filename>` (relative to the including file; its children join the
//!   scene), `id` on top-level `bsdf`s and `<ref id>` in shapes;
//! - `sensor type="perspective"` with `fov`, `fov_axis` (x, y, smaller,
//!   larger, diagonal; default x), `to_world`, a `film` of any type
//!   (`width`, `height`, default 768 × 576; `rfilter` box or gaussian,
//!   recorded in [`SceneFile::rfilter`]; the output-format strings
//!   `pixel_format`, `component_format`, `file_format` are ignored) and a
//!   `sampler` (ignored: a renderer setting);
//! - `transform` with `lookat`, `matrix` (16 numbers, row-major),
//!   `translate`, `rotate`, `scale`, each child applied after the earlier
//!   ones;
//! - shapes `obj`, `ply`, `rectangle`, `cube`, `sphere`, `disk` (the last
//!   two tessellated, see [`SPHERE_SEGMENTS`], [`DISK_SEGMENTS`]), with
//!   `to_world`, `flip_normals`, and for `obj` and `ply` `filename` and
//!   `face_normals` (for `obj` also `flip_tex_coords`, default true as in
//!   Mitsuba). A `ply` file is ASCII or binary (either endianness)
//!   with `element vertex` (`x y z`, optional `nx ny nz` and `u v`) and
//!   `element face` (`vertex_indices`, polygons fan-triangulated); a mesh
//!   without normals (and `face_normals` false) gets smooth vertex normals,
//!   the angle-weighted mean of the normals of the faces around each
//!   vertex, as Mitsuba computes them. `rectangle` has Mitsuba's texture
//!   coordinates; `cube`, `sphere` and `disk` have none (a texture on them
//!   is an error);
//! - `bsdf type="diffuse"` (`reflectance` as `rgb`, constant `spectrum`,
//!   `float`, a `texture type="bitmap"` or a `ref` to a top-level one;
//!   default 0.5), one-sided as in Mitsuba (black seen from behind its
//!   shading normal), and `twosided` around it; a shape without a bsdf gets
//!   Mitsuba's default, a one-sided diffuse of 0.5;
//! - `texture type="bitmap"` (top level with an `id`, or inline):
//!   `filename` (PNG, JPEG or OpenEXR), `filter_type` (bilinear, nearest),
//!   `wrap_mode` (repeat, mirror, clamp), `raw`, `to_uv`; see
//!   [`crate::Texture`] for the lookup. Every texel must lie in `[0, 1]`;
//! - `emitter type="point"` (`position` or `to_world`, `intensity`);
//! - `integrator` elements are ignored (a renderer setting: `rrf-scene`
//!   has its own path tracer).
//!
//! Everything else is an error ([`SceneError::Xml`]) that names the file,
//! the element, its `id` if any and its line; nothing is dropped silently.
//! With [`load_with`]`(path, true)` (the CLI's `--approximate`) a BSDF
//! outside the subset becomes a two-sided diffuse of its nearest colour
//! instead, each replacement listed in [`SceneFile::substitutions`].
//!
//! # Shading normals
//! As in Mitsuba 3, the side of a surface a ray sees is decided by the
//! shading normal ([`crate::SurfacePoint`]): `twosided` flips the shading
//! frame toward the viewer, BRDFs are evaluated in it, and no test
//! against the geometric normal is made, for light or for sampled
//! directions.
//!
//! The settings an RRF needs that Mitsuba files do not carry come from a
//! sidecar file beside the scene, `NAME.rrf.json` for `NAME.xml`:
//! ```json
//! { "light_region":  { "min": [-4, 1, -3], "max": [3.5, 6.5, 6] },
//!   "camera_region": { "min": [-2, 2, 7], "max": [1, 3.5, 9.7] },
//!   "lights": [ { "position": [0, 4, 0], "intensity": [10, 10, 10] } ] }
//! ```
//! `lights` is optional and adds to the file's point emitters.
//!
//! # Camera convention
//! Mitsuba's perspective camera looks along `+z` of its local frame with
//! `+y` up and `+x` toward the *left* of the image (its `look_at` builds
//! `left = up × dir`). [`PinholeCamera`] takes world vectors and puts
//! `forward × up` on the right, which is `−x` of that frame for a
//! rotation: the two agree. A `to_world` with a negative determinant
//! (a mirrored image) or with shear or non-uniform scale is an error.
//!
//! # Objects and materials
//! Each shape is one RRF object, named by its `id`, else (for `obj` and
//! `ply`) its
//! file's stem, else `TYPE#INDEX` with `INDEX` the shape's position
//! among all the scene's shapes, 0-based (`rectangle#52`); a name already
//! taken gets `#1`, `#2`, … appended. Materials are the bsdfs that shapes
//! use, in the order of first use, named by their `id` (an inline bsdf by
//! its shape's object name).

use std::collections::HashMap;
use std::fmt::Display;
use std::fs;
use std::io;
use std::path::Path;
use std::rc::Rc;
use std::sync::Arc;

use glam::{DMat3, DMat4, DVec3, Vec2, Vec3};
use rrf_core::PointLight;
use serde::Deserialize;

use crate::bsdf::Bsdf;
use crate::camera::PinholeCamera;
use crate::error::{Result, SceneError};
use crate::mesh::Triangle;
use crate::obj::{load_obj_geometry, relative_to};
use crate::ply::load_ply;
use crate::scene::{Material, Scene};
use crate::scene_file::{RawLight, RawRegion, Region, SceneFile};
pub use crate::scene_file::{ReconstructionFilter, Substitution};
use crate::texture::{Texture, TextureFilter, WrapMode};

/// Rings (from pole to pole) and segments (around the axis) of the UV
/// sphere a `sphere` shape is tessellated into: its area is within 0.3 % of
/// `4πr²` (Mitsuba's sphere is analytic; the shading normals here are the
/// exact sphere normals at the vertices).
pub const SPHERE_SEGMENTS: (usize, usize) = (32, 64);

/// Triangles of the fan a `disk` shape is tessellated into (area within
/// 0.05 % of the unit disk's π).
pub const DISK_SEGMENTS: usize = 128;

/// The shape types read.
const SHAPES: [&str; 6] = ["obj", "ply", "rectangle", "cube", "sphere", "disk"];

/// How deep `include`s may nest (a cycle stops here with an error).
const MAX_INCLUDE_DEPTH: usize = 16;

/// Mitsuba's default film size.
const DEFAULT_FILM: (u32, u32) = (768, 576);

/// An element of a scene file, with `$name` substituted and (for old
/// versions) parameter names upgraded.
#[derive(Debug)]
struct Elem {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<Elem>,
    line: usize,
    file: Rc<Path>,
}

impl Elem {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    /// `<tag type=".." name=".." id="..">`, for messages.
    fn describe(&self) -> String {
        let mut s = format!("<{}", self.tag);
        for key in ["type", "name", "id"] {
            if let Some(v) = self.attr(key) {
                s.push_str(&format!(" {key}=\"{v}\""));
            }
        }
        s.push('>');
        s
    }

    fn err(&self, message: impl Display) -> SceneError {
        SceneError::Xml {
            path: self.file.to_path_buf(),
            line: self.line,
            message: format!("{}: {message}", self.describe()),
        }
    }

    fn required(&self, name: &str) -> Result<&str> {
        self.attr(name).ok_or_else(|| self.err(format!("missing attribute \"{name}\"")))
    }

    fn plugin_type(&self) -> Result<&str> {
        self.required("type")
    }

    /// The plugin type, which must be `supported` (an error naming the
    /// element and the supported type otherwise).
    fn expect_type(&self, kind: &str, supported: &str) -> Result<()> {
        match self.plugin_type()? {
            t if t == supported => Ok(()),
            t => Err(self.err(format!("unsupported {kind} type \"{t}\" (supported: {supported})"))),
        }
    }

    fn param_name(&self) -> &str {
        self.attr("name").unwrap_or("")
    }

    fn unsupported(&self, within: &Elem) -> SceneError {
        self.err(format!("unsupported in {} (rrf-scene reads a subset of Mitsuba 3's format)", within.describe()))
    }
}

fn xml_error(path: &Path, line: usize, message: impl Into<String>) -> SceneError {
    SceneError::Xml { path: path.to_owned(), line, message: message.into() }
}

/// Mitsuba 3's upgrade of a 0.x parameter name: `toWorld` → `to_world`.
fn camel_to_snake(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    for c in name.chars() {
        if c.is_ascii_uppercase() {
            out.push('_');
            out.push(c.to_ascii_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}

/// Replaces each `$name` (`name` of letters, digits and `_`) by its value.
fn substitute(value: &str, params: &HashMap<String, String>) -> std::result::Result<String, String> {
    let mut out = String::with_capacity(value.len());
    let mut rest = value;
    while let Some(k) = rest.find('$') {
        out.push_str(&rest[..k]);
        let after = &rest[k + 1..];
        let len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        if len == 0 {
            out.push('$');
        } else {
            let name = &after[..len];
            let v = params
                .get(name)
                .ok_or_else(|| format!("undefined parameter ${name} (no <default name=\"{name}\">)"))?;
            out.push_str(v);
        }
        rest = &after[len..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Reads a scene file's `<scene>` and returns its children, `default`s
/// consumed into `params` (earlier definitions win) and `include`s
/// expanded.
fn read_file(path: &Path, params: &mut HashMap<String, String>, depth: usize) -> Result<Vec<Elem>> {
    let text = fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })?;
    let doc = roxmltree::Document::parse(&text)
        .map_err(|e| xml_error(path, e.pos().row as usize, format!("malformed XML: {e}")))?;
    let line = |n: roxmltree::Node<'_, '_>| doc.text_pos_at(n.range().start).row as usize;
    let root = doc.root_element();
    if root.tag_name().name() != "scene" {
        return Err(xml_error(
            path,
            line(root),
            format!("<{}>: the root element must be <scene>", root.tag_name().name()),
        ));
    }
    let version = root.attribute("version").ok_or_else(|| {
        xml_error(
            path,
            line(root),
            "<scene>: missing attribute \"version\" (Mitsuba 3 requires it, e.g. version=\"3.0.0\")",
        )
    })?;
    let major = version.split('.').next().and_then(|m| m.trim().parse::<u32>().ok());
    let upgrade = match major {
        Some(0) => true,
        Some(2 | 3) => false,
        _ => {
            return Err(xml_error(
                path,
                line(root),
                format!("<scene version=\"{version}\">: unsupported version (3.x, 2.x, 0.5 and 0.6 are read)"),
            ));
        }
    };
    let file: Rc<Path> = Rc::from(path);
    for d in root.children().filter(|n| n.is_element() && n.tag_name().name() == "default") {
        let get = |key: &str| {
            d.attribute(key).ok_or_else(|| xml_error(path, line(d), format!("<default>: missing attribute \"{key}\"")))
        };
        let (name, value) = (get("name")?, get("value")?);
        params.entry(name.to_owned()).or_insert_with(|| value.to_owned());
    }
    let mut out = Vec::new();
    for n in root.children().filter(roxmltree::Node::is_element) {
        match n.tag_name().name() {
            "default" => {}
            "include" => {
                let filename = n
                    .attribute("filename")
                    .ok_or_else(|| xml_error(path, line(n), "<include>: missing attribute \"filename\""))?;
                let filename =
                    substitute(filename, params).map_err(|m| xml_error(path, line(n), format!("<include>: {m}")))?;
                if depth >= MAX_INCLUDE_DEPTH {
                    return Err(xml_error(
                        path,
                        line(n),
                        format!(
                            "<include filename=\"{filename}\">: includes nest deeper than {MAX_INCLUDE_DEPTH} (a cycle?)"
                        ),
                    ));
                }
                let inner = relative_to(path, Path::new(&filename));
                let children = read_file(&inner, params, depth + 1).map_err(|e| match e {
                    SceneError::Io { .. } => {
                        xml_error(path, line(n), format!("<include filename=\"{filename}\">: {e}"))
                    }
                    e => e,
                })?;
                out.extend(children);
            }
            _ => out.push(convert(n, &doc, &file, upgrade, params)?),
        }
    }
    Ok(out)
}

fn convert(
    n: roxmltree::Node<'_, '_>,
    doc: &roxmltree::Document<'_>,
    file: &Rc<Path>,
    upgrade: bool,
    params: &HashMap<String, String>,
) -> Result<Elem> {
    let line = doc.text_pos_at(n.range().start).row as usize;
    let tag = n.tag_name().name().to_owned();
    let mut attrs = Vec::new();
    for a in n.attributes() {
        let mut v = substitute(a.value(), params).map_err(|m| xml_error(file, line, format!("<{tag}>: {m}")))?;
        if upgrade && a.name() == "name" {
            v = camel_to_snake(&v);
        }
        attrs.push((a.name().to_owned(), v));
    }
    let mut children = Vec::new();
    for c in n.children().filter(roxmltree::Node::is_element) {
        if matches!(c.tag_name().name(), "include" | "default") {
            let l = doc.text_pos_at(c.range().start).row as usize;
            return Err(xml_error(file, l, format!("<{}>: allowed only as a child of <scene>", c.tag_name().name())));
        }
        children.push(convert(c, doc, file, upgrade, params)?);
    }
    Ok(Elem { tag, attrs, children, line, file: Rc::clone(file) })
}

// ---------------------------------------------------------------- values

fn numbers(e: &Elem, text: &str) -> Result<Vec<f64>> {
    text.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|w| !w.is_empty())
        .map(|w| match w.parse::<f64>() {
            Ok(x) if x.is_finite() => Ok(x),
            _ => Err(e.err(format!("{w:?} is not a finite number"))),
        })
        .collect()
}

fn float_value(e: &Elem) -> Result<f64> {
    match numbers(e, e.required("value")?)?.as_slice() {
        [x] => Ok(*x),
        v => Err(e.err(format!("expected one number, found {}", v.len()))),
    }
}

/// `x`, `y`, `z` attributes (each defaulting to `default`) or
/// `value="x, y, z"` (or one number for all three when `splat`).
fn vector(e: &Elem, default: f64, splat: bool) -> Result<DVec3> {
    if let Some(v) = e.attr("value") {
        if ["x", "y", "z"].iter().any(|k| e.attr(k).is_some()) {
            return Err(e.err("give either value or x/y/z, not both"));
        }
        return match numbers(e, v)?.as_slice() {
            [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
            [s] if splat => Ok(DVec3::splat(*s)),
            v => Err(e.err(format!("expected 3 numbers, found {}", v.len()))),
        };
    }
    let get = |k: &str| -> Result<f64> {
        match e.attr(k) {
            None => Ok(default),
            Some(t) => match numbers(e, t)?.as_slice() {
                [x] => Ok(*x),
                _ => Err(e.err(format!("attribute {k} must be one number"))),
            },
        }
    };
    Ok(DVec3::new(get("x")?, get("y")?, get("z")?))
}

fn integer(e: &Elem) -> Result<u32> {
    let v = e.required("value")?;
    v.trim().parse::<u32>().map_err(|_| e.err(format!("{v:?} is not a non-negative integer")))
}

fn boolean(e: &Elem) -> Result<bool> {
    match e.required("value")?.trim() {
        "true" => Ok(true),
        "false" => Ok(false),
        v => Err(e.err(format!("{v:?} is not a boolean (true or false)"))),
    }
}

fn string_value(e: &Elem) -> Result<&str> {
    e.required("value")
}

/// A colour: `rgb` (3 numbers, or 1 for grey), a constant `spectrum`, or a
/// `float`.
fn color(e: &Elem) -> Result<DVec3> {
    match e.tag.as_str() {
        "rgb" => vector(e, 0.0, true),
        "float" => Ok(DVec3::splat(float_value(e)?)),
        "spectrum" => {
            let v = e.required("value")?;
            if v.contains(':') || e.attr("filename").is_some() {
                return Err(e.err("only a constant spectrum (one number) is supported"));
            }
            Ok(DVec3::splat(float_value(e)?))
        }
        _ => Err(e.err("expected an <rgb>, a constant <spectrum> or a <float> (textures are not supported)")),
    }
}

// ------------------------------------------------------------- transforms

/// A `<transform>`: its children composed as Mitsuba 3 does, each later
/// one applied after (multiplied onto the left of) the earlier ones.
fn transform(e: &Elem) -> Result<DMat4> {
    if e.tag != "transform" {
        return Err(e.err("expected a <transform>"));
    }
    let mut m = DMat4::IDENTITY;
    for c in &e.children {
        let step = match c.tag.as_str() {
            "translate" => DMat4::from_translation(vector(c, 0.0, false)?),
            "scale" => {
                let s = vector(c, 1.0, true)?;
                DMat4::from_scale(s)
            }
            "rotate" => {
                let axis = vector(c, 0.0, false)?;
                let angle = numbers(c, c.required("angle")?)?;
                let [angle] = angle.as_slice() else { return Err(c.err("angle must be one number")) };
                let axis = axis.try_normalize().ok_or_else(|| c.err("the rotation axis must not be zero"))?;
                DMat4::from_axis_angle(axis, angle.to_radians())
            }
            "matrix" => {
                let v = numbers(c, c.required("value")?)?;
                match v.len() {
                    16 => DMat4::from_cols_array(&v.try_into().unwrap_or([0.0; 16])).transpose(),
                    9 => DMat4::from_mat3(DMat3::from_cols_array(&v.try_into().unwrap_or([0.0; 9])).transpose()),
                    n => return Err(c.err(format!("expected 16 (or 9) numbers, found {n}"))),
                }
            }
            "lookat" => {
                let point = |k: &str| -> Result<DVec3> {
                    let v = numbers(c, c.required(k)?)?;
                    match v.as_slice() {
                        [x, y, z] => Ok(DVec3::new(*x, *y, *z)),
                        _ => Err(c.err(format!("{k} needs 3 numbers"))),
                    }
                };
                let (origin, target, up) = (point("origin")?, point("target")?, point("up")?);
                let dir = (target - origin).try_normalize().ok_or_else(|| c.err("target must differ from origin"))?;
                let left =
                    up.cross(dir).try_normalize().ok_or_else(|| c.err("up must not be parallel to target - origin"))?;
                let new_up = dir.cross(left);
                DMat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0))
            }
            _ => return Err(c.unsupported(e)),
        };
        m = step * m;
    }
    if !m.is_finite() {
        return Err(e.err("the transform is not finite"));
    }
    Ok(m)
}

// ------------------------------------------------------------------ build

/// A bsdf: what it is, its name, and its material index once a shape uses
/// it.
struct BsdfDef {
    name: String,
    spec: BsdfSpec,
    used: Option<u32>,
}

#[derive(Default)]
struct Builder {
    defs: Vec<BsdfDef>,
    by_id: HashMap<String, usize>,
    textures: HashMap<String, Arc<Texture>>,
    approximate: bool,
    substitutions: Vec<Substitution>,
    materials: Vec<Material>,
    triangles: Vec<Triangle>,
    objects: Vec<String>,
    degenerate: usize,
    lights: Vec<PointLight>,
    camera: Option<(PinholeCamera, ReconstructionFilter)>,
    shapes: usize,
}

impl Builder {
    fn bsdf(&mut self, e: &Elem) -> Result<BsdfSpec> {
        let mut cx = BsdfContext {
            textures: &self.textures,
            approximate: self.approximate,
            substitutions: &mut self.substitutions,
        };
        bsdf(e, &mut cx)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Sidecar {
    light_region: RawRegion,
    camera_region: RawRegion,
    #[serde(default)]
    lights: Vec<RawLight>,
}

/// Reads a Mitsuba 3 scene file (see the [module documentation](self))
/// and its sidecar `NAME.rrf.json`. [`SceneFile::load`] calls it for
/// paths ending in `.xml`.
///
/// # Errors
/// [`SceneError::Xml`] naming the file, line and element for malformed XML
/// or anything outside the supported subset; [`SceneError::Io`] for a
/// missing scene file; [`SceneError::MissingSidecar`] when the sidecar does
/// not exist, [`SceneError::Json`] when it is malformed;
/// [`SceneError::InvalidParameter`] for an invalid region.
pub fn load(path: &Path) -> Result<SceneFile> {
    load_with(path, false)
}

/// [`load`], with `approximate` true replacing each BSDF outside the
/// subset by a two-sided `diffuse` of its nearest colour (the first of
/// its `reflectance`, `diffuse_reflectance`, `base_color`,
/// `specular_reflectance`, `color` parameters, or of its nested BSDFs',
/// else 0.5) instead of failing; [`SceneFile::substitutions`] lists every
/// replacement.
///
/// # Errors
/// As [`load`], but for the BSDFs replaced.
pub fn load_with(path: &Path, approximate: bool) -> Result<SceneFile> {
    let mut params = HashMap::new();
    let elems = read_file(path, &mut params, 0)?;
    let mut b = Builder { approximate, ..Builder::default() };
    for e in &elems {
        match e.tag.as_str() {
            "sensor" => {
                if b.camera.is_some() {
                    return Err(e.err("a second sensor (rrf-scene reads one camera)"));
                }
                b.camera = Some(sensor(e)?);
            }
            "texture" => {
                let id = e.required("id")?;
                let t = Arc::new(bitmap(e)?);
                if b.textures.insert(id.to_owned(), t).is_some() {
                    return Err(e.err(format!("id \"{id}\" is defined twice")));
                }
            }
            "bsdf" => {
                let spec = b.bsdf(e)?;
                let name = e.attr("id").map_or_else(|| format!("bsdf#{}", b.defs.len()), str::to_owned);
                if let Some(id) = e.attr("id")
                    && b.by_id.insert(id.to_owned(), b.defs.len()).is_some()
                {
                    return Err(e.err(format!("id \"{id}\" is defined twice")));
                }
                b.defs.push(BsdfDef { name, spec, used: None });
            }
            "shape" => b.shape(e)?,
            "emitter" => b.lights.push(emitter(e)?),
            "integrator" => {}
            _ => return Err(e.err("unsupported element in <scene> (rrf-scene reads a subset of Mitsuba 3's format)")),
        }
    }
    let Some((camera, rfilter)) = b.camera else {
        return Err(xml_error(path, 1, "<scene>: no <sensor type=\"perspective\">; rrf-scene needs a camera"));
    };
    let sidecar_path = path.with_extension("rrf.json");
    let text = fs::read_to_string(&sidecar_path).map_err(|source| match source.kind() {
        io::ErrorKind::NotFound => SceneError::MissingSidecar { path: sidecar_path.clone(), scene: path.to_owned() },
        _ => SceneError::Io { path: sidecar_path.clone(), source },
    })?;
    let side: Sidecar = serde_json::from_str(&text).map_err(|e| SceneError::Json {
        path: sidecar_path.clone(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })?;
    b.lights.extend(
        side.lights
            .iter()
            .map(|l| PointLight { position: Vec3::from_array(l.position), intensity: Vec3::from_array(l.intensity) }),
    );
    let region = |name: &str, r: &RawRegion| Region::new(name, Vec3::from_array(r.min), Vec3::from_array(r.max));
    let light_region = region("light_region", &side.light_region)?;
    let camera_region = region("camera_region", &side.camera_region)?;
    if b.triangles.is_empty() {
        return Err(xml_error(path, 1, "<scene>: no shape with a non-degenerate triangle"));
    }
    let mut scene = Scene::new(b.triangles, b.materials, b.objects, b.lights)?;
    scene.add_degenerate(b.degenerate);
    Ok(SceneFile {
        scene,
        camera,
        light_region,
        camera_region,
        path: path.to_owned(),
        rfilter: Some(rfilter),
        substitutions: b.substitutions,
    })
}

/// A diffuse reflectance: constant, or a `bitmap` texture.
#[derive(Clone)]
enum Reflectance {
    Constant(Vec3),
    Bitmap(Arc<Texture>),
}

/// What a `bsdf` element becomes: a Lambertian reflectance, one- or
/// two-sided.
#[derive(Clone)]
struct BsdfSpec {
    reflectance: Reflectance,
    two_sided: bool,
}

/// The BSDF plugins read exactly (the rest are errors, or with
/// `approximate` diffuse substitutes).
const BSDFS: &str = "diffuse, twosided around diffuse";

/// The parameters whose colour `approximate` takes for a BSDF it replaces,
/// in order of preference.
const COLOUR_PARAMS: [&str; 5] = ["reflectance", "diffuse_reflectance", "base_color", "specular_reflectance", "color"];

/// What reading the BSDFs needs besides the element: the textures declared
/// at the top level (by id), and whether to substitute unsupported BSDFs.
struct BsdfContext<'a> {
    textures: &'a HashMap<String, Arc<Texture>>,
    approximate: bool,
    substitutions: &'a mut Vec<Substitution>,
}

/// A top-level or inline `bsdf`: `diffuse` (one-sided, as in Mitsuba) or a
/// `twosided` around a `diffuse`.
fn bsdf(e: &Elem, cx: &mut BsdfContext<'_>) -> Result<BsdfSpec> {
    if e.tag != "bsdf" {
        return Err(e.err("expected a <bsdf>"));
    }
    match e.plugin_type()? {
        "twosided" => {
            let inner: Vec<&Elem> = e.children.iter().collect();
            let [inner] = inner.as_slice() else {
                return Err(e.err(format!(
                    "expected one nested <bsdf>, found {} elements (different front and back bsdfs are not supported)",
                    inner.len()
                )));
            };
            if inner.tag != "bsdf" {
                return Err(inner.unsupported(e));
            }
            if inner.plugin_type()? == "twosided" {
                return Err(inner.err("a twosided inside a twosided"));
            }
            Ok(BsdfSpec { two_sided: true, ..bsdf(inner, cx)? })
        }
        "diffuse" => Ok(BsdfSpec { reflectance: diffuse(e, cx)?, two_sided: false }),
        t if cx.approximate => {
            let albedo = nearest_colour(e).clamp(DVec3::ZERO, DVec3::ONE).as_vec3();
            cx.substitutions.push(Substitution {
                file: e.file.to_path_buf(),
                line: e.line,
                element: e.describe(),
                plugin: t.to_owned(),
                albedo,
            });
            Ok(BsdfSpec { reflectance: Reflectance::Constant(albedo), two_sided: true })
        }
        t => Err(e.err(format!(
            "unsupported bsdf type \"{t}\" (supported: {BSDFS}; --approximate replaces it by a diffuse one)"
        ))),
    }
}

/// The colour of an unsupported BSDF for its diffuse substitute: the first
/// of [`COLOUR_PARAMS`] it has (a texture's mean for a `bitmap` that can be
/// read), else that of its first nested BSDF that has one, else Mitsuba's
/// default diffuse reflectance 0.5.
fn nearest_colour(e: &Elem) -> DVec3 {
    fn find(e: &Elem) -> Option<DVec3> {
        for name in COLOUR_PARAMS {
            for c in e.children.iter().filter(|c| c.param_name() == name) {
                if let Ok(v) = color(c) {
                    return Some(v);
                }
                if c.tag == "texture"
                    && let Ok(t) = bitmap(c)
                {
                    return Some(t.mean().as_dvec3());
                }
            }
        }
        e.children.iter().filter(|c| c.tag == "bsdf").find_map(find)
    }
    find(e).unwrap_or(DVec3::splat(0.5))
}

fn diffuse(e: &Elem, cx: &BsdfContext<'_>) -> Result<Reflectance> {
    let mut reflectance = Reflectance::Constant(Vec3::splat(0.5));
    for c in &e.children {
        match (c.tag.as_str(), c.param_name()) {
            ("texture", "reflectance") => reflectance = Reflectance::Bitmap(Arc::new(bitmap(c)?)),
            ("ref", "reflectance") => {
                let id = c.required("id")?;
                let t = cx.textures.get(id).ok_or_else(|| {
                    c.err(format!("no texture with id \"{id}\" (a <texture id=\"{id}\"> must come before it)"))
                })?;
                reflectance = Reflectance::Bitmap(Arc::clone(t));
            }
            (_, "reflectance") => {
                let albedo = color(c)?.as_vec3();
                Bsdf::lambert("reflectance", albedo).map_err(|err| c.err(err))?;
                reflectance = Reflectance::Constant(albedo);
            }
            _ => return Err(c.unsupported(e)),
        }
    }
    Ok(reflectance)
}

/// A `texture type="bitmap"` (`filename`, `filter_type`, `wrap_mode`,
/// `raw`, `to_uv`), read as a reflectance: every texel in `[0, 1]`.
fn bitmap(e: &Elem) -> Result<Texture> {
    e.expect_type("texture", "bitmap")?;
    let mut filename = None;
    let mut filter = TextureFilter::Bilinear;
    let mut wrap = WrapMode::Repeat;
    let mut raw = false;
    let mut to_uv = None;
    for c in &e.children {
        match (c.tag.as_str(), c.param_name()) {
            ("string", "filename") => filename = Some(string_value(c)?.to_owned()),
            ("string", "filter_type") => {
                filter = match string_value(c)? {
                    "bilinear" => TextureFilter::Bilinear,
                    "nearest" => TextureFilter::Nearest,
                    f => return Err(c.err(format!("filter_type \"{f}\" must be bilinear or nearest"))),
                };
            }
            ("string", "wrap_mode") => {
                let w = string_value(c)?;
                wrap = WrapMode::from_name(w)
                    .ok_or_else(|| c.err(format!("wrap_mode \"{w}\" must be repeat, mirror or clamp")))?;
            }
            ("boolean", "raw") => raw = boolean(c)?,
            ("transform", "to_uv") => {
                let m = transform(c)?;
                let (x, y, w) = (m.x_axis, m.y_axis, m.w_axis);
                to_uv = Some([[x.x, y.x, w.x].map(|v| v as f32), [x.y, y.y, w.y].map(|v| v as f32)]);
            }
            _ => return Err(c.unsupported(e)),
        }
    }
    let name = filename.ok_or_else(|| e.err("missing <string name=\"filename\">"))?;
    let path = relative_to(&e.file, Path::new(&name));
    let mut texture = Texture::load(&path, raw, wrap, filter).map_err(|err| e.err(err))?;
    if let Some(k) = texture.texels().iter().position(|t| t.min_element() < 0.0 || t.max_element() > 1.0) {
        let w = texture.width() as usize;
        return Err(e.err(format!(
            "{}: texel ({}, {}) = {:?} is not a reflectance (each channel must lie in [0, 1])",
            path.display(),
            k % w,
            k / w,
            texture.texels()[k].to_array()
        )));
    }
    if let Some(m) = to_uv {
        texture = texture.with_to_uv(m);
    }
    Ok(texture)
}

fn sensor(e: &Elem) -> Result<(PinholeCamera, ReconstructionFilter)> {
    e.expect_type("sensor", "perspective")?;
    let mut fov = None;
    let mut axis = "x".to_owned();
    let mut to_world = DMat4::IDENTITY;
    let (mut width, mut height) = DEFAULT_FILM;
    let mut rfilter = ReconstructionFilter::Gaussian;
    for c in &e.children {
        match (c.tag.as_str(), c.param_name()) {
            ("float", "fov") => fov = Some(float_value(c)?),
            ("string", "fov_axis") => axis = string_value(c)?.to_owned(),
            ("transform", "to_world") => to_world = transform(c)?,
            ("sampler", _) => {}
            ("film", _) => {
                for f in &c.children {
                    match (f.tag.as_str(), f.param_name()) {
                        ("integer", "width") => width = integer(f)?,
                        ("integer", "height") => height = integer(f)?,
                        ("string", "pixel_format" | "component_format" | "file_format") => {}
                        ("rfilter", _) => {
                            rfilter = match f.plugin_type()? {
                                "box" => ReconstructionFilter::Box,
                                "gaussian" => ReconstructionFilter::Gaussian,
                                t => return Err(f.err(format!("unsupported rfilter type \"{t}\" (box, gaussian)"))),
                            };
                            if let Some(p) =
                                f.children.iter().find(|p| !(p.tag == "float" && p.param_name() == "stddev"))
                            {
                                return Err(p.unsupported(f));
                            }
                        }
                        _ => return Err(f.unsupported(c)),
                    }
                }
            }
            _ => return Err(c.unsupported(e)),
        }
    }
    let fov = fov.ok_or_else(|| e.err("missing <float name=\"fov\"> (focal_length is not supported)"))?;
    if !(fov > 0.0 && fov < 180.0) {
        return Err(e.err(format!("fov = {fov} must lie in (0, 180) degrees")));
    }
    if width == 0 || height == 0 {
        return Err(e.err(format!("film size {width}x{height} must be at least 1x1")));
    }
    let fov_y = fov_y_deg(fov, &axis, width, height)
        .ok_or_else(|| e.err(format!("fov_axis \"{axis}\" must be one of x, y, smaller, larger, diagonal")))?;
    let l = DMat3::from_mat4(to_world);
    let (c0, c1, c2) = (l.x_axis, l.y_axis, l.z_axis);
    let s = c0.length();
    let similar = [c1.length(), c2.length()].iter().all(|n| (n - s).abs() <= 1e-4 * s)
        && [c0.dot(c1), c1.dot(c2), c2.dot(c0)].iter().all(|d| d.abs() <= 1e-4 * s * s)
        && s > 0.0;
    if !similar {
        return Err(e.err(
            "the sensor's to_world must be a rotation, translation and uniform scale (no shear or non-uniform scale)",
        ));
    }
    if l.determinant() < 0.0 {
        return Err(e.err(
            "the sensor's to_world mirrors the image (negative determinant), which PinholeCamera cannot express",
        ));
    }
    let eye = to_world.transform_point3(DVec3::ZERO);
    let target = to_world.transform_point3(DVec3::Z);
    let up = to_world.transform_vector3(DVec3::Y);
    let camera = PinholeCamera::new(eye.as_vec3(), target.as_vec3(), up.as_vec3(), fov_y as f32, width, height)
        .map_err(|err| e.err(err))?;
    Ok((camera, rfilter))
}

/// Mitsuba's `fov` along `axis` as the vertical field of view in degrees
/// (Mitsuba 3's `parse_fov`); `None` for an unknown axis.
#[must_use]
pub fn fov_y_deg(fov_deg: f64, axis: &str, width: u32, height: u32) -> Option<f64> {
    let (w, h) = (f64::from(width), f64::from(height));
    let t = (fov_deg.to_radians() * 0.5).tan();
    let aspect = w / h;
    let tan_y = match axis {
        "x" => t / aspect,
        "y" => t,
        // Mitsuba: `smaller` is y when the image is wider than high.
        "smaller" => {
            if aspect > 1.0 {
                t
            } else {
                t / aspect
            }
        }
        "larger" => {
            if aspect > 1.0 {
                t / aspect
            } else {
                t
            }
        }
        "diagonal" => t * h / w.hypot(h),
        _ => return None,
    };
    Some(2.0 * tan_y.atan().to_degrees())
}

fn emitter(e: &Elem) -> Result<PointLight> {
    e.expect_type("emitter", "point")?;
    let mut position = None;
    let mut intensity = DVec3::ONE;
    for c in &e.children {
        match (c.tag.as_str(), c.param_name()) {
            ("point", "position") | ("vector", "position") => {
                if position.replace(vector(c, 0.0, false)?).is_some() {
                    return Err(c.err("the position is given twice"));
                }
            }
            ("transform", "to_world") => {
                if position.replace(transform(c)?.transform_point3(DVec3::ZERO)).is_some() {
                    return Err(c.err("the position is given twice (position and to_world)"));
                }
            }
            (_, "intensity") => intensity = color(c)?,
            _ => return Err(c.unsupported(e)),
        }
    }
    if intensity.min_element() < 0.0 {
        return Err(e.err("the intensity must not be negative"));
    }
    Ok(PointLight { position: position.unwrap_or(DVec3::ZERO).as_vec3(), intensity: intensity.as_vec3() })
}

/// Local geometry: positions, optional vertex normals and optional texture
/// coordinates per triangle.
type LocalTriangle = ([DVec3; 3], Option<[DVec3; 3]>, Option<[Vec2; 3]>);

impl Builder {
    fn shape(&mut self, e: &Elem) -> Result<()> {
        let index = self.shapes;
        self.shapes += 1;
        let t = e.plugin_type()?.to_owned();
        if !SHAPES.contains(&t.as_str()) {
            return Err(e.err(format!("unsupported shape type \"{t}\" (supported: {})", SHAPES.join(", "))));
        }
        let mut to_world = DMat4::IDENTITY;
        let mut filename = None;
        let mut face_normals = false;
        let mut flip = false;
        let mut flip_tex_coords = true;
        let mut center = None;
        let mut radius = None;
        let mut material: Option<(usize, bool)> = None;
        for c in &e.children {
            let set_material = |m: &mut Option<(usize, bool)>, k: usize, inline: bool| {
                if m.replace((k, inline)).is_some() {
                    return Err(c.err("a second bsdf for this shape"));
                }
                Ok(())
            };
            match (c.tag.as_str(), c.param_name(), t.as_str()) {
                ("transform", "to_world", _) => to_world = transform(c)?,
                ("boolean", "flip_normals", _) => flip = boolean(c)?,
                ("string", "filename", "obj" | "ply") => filename = Some(string_value(c)?.to_owned()),
                ("boolean", "face_normals", "obj" | "ply") => face_normals = boolean(c)?,
                ("boolean", "flip_tex_coords", "obj") => flip_tex_coords = boolean(c)?,
                ("point", "center", "sphere") => center = Some(vector(c, 0.0, false)?),
                ("float", "radius", "sphere") => radius = Some(float_value(c)?),
                ("ref", _, _) => {
                    let id = c.required("id")?;
                    let k = *self.by_id.get(id).ok_or_else(|| {
                        c.err(format!("no bsdf with id \"{id}\" (a <bsdf id=\"{id}\"> must come before the shape)"))
                    })?;
                    set_material(&mut material, k, false)?;
                }
                ("bsdf", _, _) => {
                    let spec = self.bsdf(c)?;
                    self.defs.push(BsdfDef { name: String::new(), spec, used: None });
                    set_material(&mut material, self.defs.len() - 1, true)?;
                }
                ("emitter", _, _) => {
                    return Err(
                        c.err("area emitters (an emitter inside a shape) are not supported; use point emitters")
                    );
                }
                _ => return Err(c.unsupported(e)),
            }
        }
        let local: Vec<LocalTriangle>;
        let mut stem = None;
        match t.as_str() {
            "obj" | "ply" => {
                let name = filename.ok_or_else(|| e.err("missing <string name=\"filename\">"))?;
                let obj_path = relative_to(&e.file, Path::new(&name));
                let mesh = if t == "obj" { load_obj_geometry(&obj_path) } else { load_ply(&obj_path) }
                    .map_err(|err| e.err(err))?;
                self.degenerate += mesh.degenerate;
                stem = Path::new(&name).file_stem().map(|s| s.to_string_lossy().into_owned());
                local = mesh
                    .triangles
                    .iter()
                    .map(|t| {
                        let n = if face_normals { None } else { t.normals.map(|n| n.map(|v| v.as_dvec3())) };
                        // The OBJ reader flips v as Mitsuba does by default.
                        let uv =
                            t.uvs.map(|uv| if flip_tex_coords { uv } else { uv.map(|c| Vec2::new(c.x, 1.0 - c.y)) });
                        (t.positions.map(|p| p.as_dvec3()), n, uv)
                    })
                    .collect();
            }
            "rectangle" => local = rectangle(),
            "cube" => {
                local = [DVec3::X, DVec3::Y, DVec3::Z, -DVec3::X, -DVec3::Y, -DVec3::Z]
                    .into_iter()
                    .flat_map(quad)
                    .collect();
            }
            "sphere" => {
                let r = radius.unwrap_or(1.0);
                if r <= 0.0 {
                    return Err(e.err(format!("radius = {r} must be positive")));
                }
                to_world = to_world
                    * DMat4::from_translation(center.unwrap_or(DVec3::ZERO))
                    * DMat4::from_scale(DVec3::splat(r));
                local = sphere();
            }
            "disk" => local = disk(),
            _ => {
                return Err(e.err(format!("unsupported shape type \"{t}\" (supported: {})", SHAPES.join(", "))));
            }
        }
        let base = e.attr("id").map(str::to_owned).or(stem).unwrap_or_else(|| format!("{t}#{index}"));
        let mut name = base.clone();
        let mut k = 1;
        while self.objects.contains(&name) {
            name = format!("{base}#{k}");
            k += 1;
        }
        // Mitsuba's default: a one-sided diffuse of reflectance 0.5.
        let (def, inline) = match material {
            Some(m) => m,
            None => {
                let spec = BsdfSpec { reflectance: Reflectance::Constant(Vec3::splat(0.5)), two_sided: false };
                self.defs.push(BsdfDef { name: String::new(), spec, used: None });
                (self.defs.len() - 1, true)
            }
        };
        if matches!(self.defs[def].spec.reflectance, Reflectance::Bitmap(_))
            && local.iter().any(|(_, _, uv)| uv.is_none())
        {
            return Err(e.err(match t.as_str() {
                "obj" | "ply" => "a textured bsdf on a mesh without texture coordinates".to_owned(),
                _ => format!("textures on a {t} are not supported (rrf-scene gives texture coordinates to obj, ply and rectangle shapes)"),
            }));
        }
        if inline {
            self.defs[def].name.clone_from(&name);
        }
        let material = match self.defs[def].used {
            Some(m) => m,
            None => {
                let d = &self.defs[def];
                let (albedo, texture) = match &d.spec.reflectance {
                    Reflectance::Constant(a) => (*a, None),
                    Reflectance::Bitmap(t) => (t.mean(), Some(Arc::clone(t))),
                };
                let bsdf = Bsdf::lambert(&d.name, albedo).map_err(|err| e.err(err))?;
                let mut m = Material::new(d.name.clone(), bsdf).with_two_sided(d.spec.two_sided);
                if let Some(t) = texture {
                    m = m.with_albedo_texture(t);
                }
                self.materials.push(m);
                let m = (self.materials.len() - 1) as u32;
                self.defs[def].used = Some(m);
                m
            }
        };
        let linear = DMat3::from_mat4(to_world);
        let det = linear.determinant();
        if det == 0.0 || !det.is_finite() {
            return Err(e.err("to_world is singular"));
        }
        let normal_matrix = linear.inverse().transpose();
        let object = self.objects.len() as u32;
        self.objects.push(name);
        for (mut p, mut n, mut uvs) in local {
            if flip {
                p.swap(1, 2);
                n = n.map(|[a, b, c]| [-a, -c, -b]);
                uvs = uvs.map(|[a, b, c]| [a, c, b]);
            }
            let positions = p.map(|v| to_world.transform_point3(v).as_vec3());
            let normals = n.map(|n| n.map(|v| (normal_matrix * v).normalize_or_zero().as_vec3()));
            self.triangles.push(Triangle { positions, normals, uvs, material, object });
        }
        Ok(())
    }
}

/// The `rectangle` shape: the square `[-1, 1]²` of the plane `z = 0`
/// facing `+z`, with Mitsuba's texture coordinates `((x + 1)/2, (y + 1)/2)`.
fn rectangle() -> Vec<LocalTriangle> {
    let uv = |v: DVec3| Vec2::new(((v.x + 1.0) * 0.5) as f32, ((v.y + 1.0) * 0.5) as f32);
    quad(DVec3::Z).into_iter().map(|(p, n, _)| (p.map(|v| v - DVec3::Z), n, Some(p.map(uv)))).collect()
}

/// The face of the cube `[-1, 1]³` whose outward normal is `n` (a unit
/// axis): two triangles wound counter-clockwise about `n`.
fn quad(n: DVec3) -> Vec<LocalTriangle> {
    let a = n.abs().max_position();
    let (mut u, mut v) = (DVec3::ZERO, DVec3::ZERO);
    u[(a + 1) % 3] = 1.0;
    v[(a + 2) % 3] = 1.0;
    if n[a] < 0.0 {
        std::mem::swap(&mut u, &mut v);
    }
    let c = [n - u - v, n + u - v, n + u + v, n - u + v];
    vec![([c[0], c[1], c[2]], None, None), ([c[0], c[2], c[3]], None, None)]
}

/// The unit sphere as a UV sphere ([`SPHERE_SEGMENTS`]), wound outward,
/// with the exact normals at the vertices.
fn sphere() -> Vec<LocalTriangle> {
    let (rings, segments) = SPHERE_SEGMENTS;
    let v = |i: usize, j: usize| {
        let theta = std::f64::consts::PI * i as f64 / rings as f64;
        let phi = std::f64::consts::TAU * (j % segments) as f64 / segments as f64;
        DVec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
    };
    let mut out = Vec::new();
    for i in 0..rings {
        for j in 0..segments {
            let (a, b, c, d) = (v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1));
            if i + 1 < rings {
                out.push(([a, b, c], Some([a, b, c]), None));
            }
            if i > 0 {
                out.push(([a, c, d], Some([a, c, d]), None));
            }
        }
    }
    out
}

/// The unit disk of the plane `z = 0` facing `+z` as a fan of
/// [`DISK_SEGMENTS`] triangles.
fn disk() -> Vec<LocalTriangle> {
    let p = |k: usize| {
        let phi = std::f64::consts::TAU * k as f64 / DISK_SEGMENTS as f64;
        DVec3::new(phi.cos(), phi.sin(), 0.0)
    };
    (0..DISK_SEGMENTS).map(|k| ([DVec3::ZERO, p(k), p(k + 1)], None, None)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camel_case_names_are_upgraded() {
        assert_eq!(camel_to_snake("toWorld"), "to_world");
        assert_eq!(camel_to_snake("fovAxis"), "fov_axis");
        assert_eq!(camel_to_snake("faceNormals"), "face_normals");
        assert_eq!(camel_to_snake("sampleCount"), "sample_count");
        assert_eq!(camel_to_snake("radius"), "radius");
    }

    #[test]
    fn parameters_are_substituted() {
        let params: HashMap<String, String> = [("a".into(), "1".into()), ("ab".into(), "2".into())].into();
        assert_eq!(
            substitute("$a, $ab;$a_", &params),
            Err("undefined parameter $a_ (no <default name=\"a_\">)".into())
        );
        assert_eq!(substitute("$a, $ab, $", &params).unwrap(), "1, 2, $");
        assert!(substitute("x$b", &params).unwrap_err().contains("$b"));
    }

    #[test]
    fn fov_axes_follow_mitsuba() {
        let t = |deg: f64| (deg.to_radians() / 2.0).tan();
        let fy = |fov, axis, w, h| t(fov_y_deg(fov, axis, w, h).unwrap());
        // x: tan(fy/2) = tan(fx/2) · h/w; y as is.
        assert!((fy(60.0, "x", 640, 480) - t(60.0) * 0.75).abs() < 1e-12);
        assert!((fy(60.0, "y", 640, 480) - t(60.0)).abs() < 1e-12);
        // smaller/larger: the smaller side is y for a wide image, x for a tall one.
        assert!((fy(60.0, "smaller", 640, 480) - t(60.0)).abs() < 1e-12);
        assert!((fy(60.0, "larger", 640, 480) - t(60.0) * 0.75).abs() < 1e-12);
        assert!((fy(60.0, "smaller", 480, 640) - t(60.0) * 640.0 / 480.0).abs() < 1e-12);
        assert!((fy(60.0, "larger", 480, 640) - t(60.0)).abs() < 1e-12);
        // diagonal: 3-4-5 image, the half-diagonal's tangent scaled by 3/5.
        assert!((fy(60.0, "diagonal", 400, 300) - t(60.0) * 0.6).abs() < 1e-12);
        assert_eq!(fov_y_deg(60.0, "z", 4, 3), None);
    }

    #[test]
    fn tessellations_are_close_to_the_exact_areas() {
        let area = |t: &[LocalTriangle]| {
            t.iter().map(|(p, _, _)| 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).length()).sum::<f64>()
        };
        let s = area(&sphere());
        assert!((s / (4.0 * std::f64::consts::PI) - 1.0).abs() < 0.003, "{s}");
        let d = area(&disk());
        assert!((d / std::f64::consts::PI - 1.0).abs() < 0.0005, "{d}");
        assert!((area(&rectangle()) - 4.0).abs() < 1e-12);
        assert!(rectangle().iter().all(|(p, _, _)| p.iter().all(|v| v.z == 0.0)));
    }
}

//! The JSON scene file of DESIGN §4.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use glam::Vec3;
use rrf_core::PointLight;
use serde::Deserialize;

use crate::bsdf::{Bsdf, BurleyGgx};
use crate::camera::PinholeCamera;
use crate::error::{Result, SceneError, invalid};
use crate::obj::{load_obj, relative_to};
use crate::scene::{Material, Scene};

/// An axis-aligned box from which training camera or light positions are
/// drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// Lower corner.
    pub min: Vec3,
    /// Upper corner (`>= min` on every axis).
    pub max: Vec3,
}

impl Region {
    /// A region; `name` is used in error messages.
    ///
    /// # Errors
    /// [`SceneError::InvalidParameter`] for non-finite corners or
    /// `min > max` on an axis.
    pub fn new(name: &str, min: Vec3, max: Vec3) -> Result<Self> {
        if !min.is_finite() || !max.is_finite() || min.cmpgt(max).any() {
            return Err(invalid(
                name,
                format!("min {:?}, max {:?}", min.to_array(), max.to_array()),
                "corners must be finite with min <= max on every axis",
            ));
        }
        Ok(Self { min, max })
    }

    /// The point at relative coordinates `u ∈ [0, 1]³`.
    #[inline]
    #[must_use]
    pub fn lerp(&self, u: Vec3) -> Vec3 {
        self.min + (self.max - self.min) * u
    }
}

/// The reconstruction filter (`rfilter`) of a Mitsuba film.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReconstructionFilter {
    /// `box`: each sample counts in its own pixel only.
    Box,
    /// `gaussian`: Mitsuba 3's default when the film names none.
    Gaussian,
}

/// A loaded scene file: the scene, its camera and its training regions.
#[derive(Debug, Clone)]
pub struct SceneFile {
    /// Geometry, materials and lights.
    pub scene: Scene,
    /// The pinhole camera.
    pub camera: PinholeCamera,
    /// Where training light positions are drawn.
    pub light_region: Region,
    /// Where training camera positions are drawn.
    pub camera_region: Region,
    /// The scene file's path.
    pub path: PathBuf,
    /// The film's reconstruction filter of a Mitsuba scene file (`None`
    /// for a JSON scene file). Renders here choose their own
    /// [`crate::PixelFilter`]; this records what the Mitsuba file asked for.
    pub rfilter: Option<ReconstructionFilter>,
    /// The BSDFs of a Mitsuba scene file read with `approximate`
    /// ([`crate::mitsuba::load_with`]) that were replaced by a diffuse one;
    /// empty otherwise.
    pub substitutions: Vec<Substitution>,
}

/// A BSDF outside the supported subset replaced by a two-sided diffuse one
/// (`--approximate`).
#[derive(Debug, Clone, PartialEq)]
pub struct Substitution {
    /// The scene file (or included file) of the element.
    pub file: PathBuf,
    /// Its line.
    pub line: usize,
    /// The element, as `<bsdf type=".." id="..">`.
    pub element: String,
    /// The plugin replaced (`roughplastic`, …).
    pub plugin: String,
    /// The diffuse albedo it was given.
    pub albedo: Vec3,
}

impl std::fmt::Display for Substitution {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let [r, g, b] = self.albedo.to_array();
        write!(
            f,
            "{}:{}: {} replaced by a two-sided diffuse of reflectance ({r:.4}, {g:.4}, {b:.4})",
            self.file.display(),
            self.line,
            self.element
        )
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    obj: PathBuf,
    #[serde(default)]
    lights: Vec<RawLight>,
    camera: RawCamera,
    light_region: RawRegion,
    camera_region: RawRegion,
    #[serde(default)]
    materials: BTreeMap<String, RawMaterial>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawLight {
    pub(crate) position: [f32; 3],
    pub(crate) intensity: [f32; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: [f32; 3],
    target: [f32; 3],
    up: [f32; 3],
    fov_y_deg: f32,
    width: u32,
    height: u32,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRegion {
    pub(crate) min: [f32; 3],
    pub(crate) max: [f32; 3],
}

/// Scene-file material entries override the MTL material of the same name.
#[derive(Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
enum RawMaterial {
    Lambert {
        #[serde(default)]
        albedo: Option<[f32; 3]>,
    },
    BurleyGgx {
        #[serde(default)]
        albedo: Option<[f32; 3]>,
        specular: [f32; 3],
        roughness: f32,
    },
}

impl SceneFile {
    /// The JSON scene file of [`SceneFile::load`].
    pub(crate) fn load_json(path: &Path) -> Result<Self> {
        let text = fs::read_to_string(path).map_err(|source| SceneError::Io { path: path.to_owned(), source })?;
        let raw: RawFile = serde_json::from_str(&text).map_err(|e| SceneError::Json {
            path: path.to_owned(),
            line: e.line(),
            column: e.column(),
            message: e.to_string(),
        })?;
        let obj_path = relative_to(path, &raw.obj);
        let mesh = load_obj(&obj_path)?;
        if let Some(name) = raw.materials.keys().find(|k| !mesh.materials.iter().any(|m| &m.name == *k)) {
            return Err(SceneError::UnknownMaterial { path: path.to_owned(), line: 0, name: name.clone() });
        }
        let mut materials = Vec::with_capacity(mesh.materials.len());
        for m in &mesh.materials {
            let kd = m.kd;
            let albedo = |given: Option<[f32; 3]>| -> Result<Vec3> {
                given.map(Vec3::from_array).or(kd).ok_or_else(|| {
                    invalid(
                        format!("materials.{}.albedo", m.name),
                        "missing",
                        "give Kd in the MTL file or albedo in the scene file",
                    )
                })
            };
            let bsdf = match raw.materials.get(&m.name) {
                None => Bsdf::lambert(&m.name, albedo(None)?)?,
                Some(RawMaterial::Lambert { albedo: a }) => Bsdf::lambert(&m.name, albedo(*a)?)?,
                Some(RawMaterial::BurleyGgx { albedo: a, specular, roughness }) => {
                    Bsdf::BurleyGgx(BurleyGgx::new(&m.name, albedo(*a)?, Vec3::from_array(*specular), *roughness)?)
                }
            };
            materials.push(Material::new(m.name.clone(), bsdf));
        }
        let lights = raw
            .lights
            .iter()
            .map(|l| PointLight { position: Vec3::from_array(l.position), intensity: Vec3::from_array(l.intensity) })
            .collect();
        let c = &raw.camera;
        let camera = PinholeCamera::new(
            Vec3::from_array(c.eye),
            Vec3::from_array(c.target),
            Vec3::from_array(c.up),
            c.fov_y_deg,
            c.width,
            c.height,
        )?;
        let region = |name: &str, r: &RawRegion| Region::new(name, Vec3::from_array(r.min), Vec3::from_array(r.max));
        let light_region = region("light_region", &raw.light_region)?;
        let camera_region = region("camera_region", &raw.camera_region)?;
        let mut scene = Scene::new(mesh.triangles, materials, mesh.objects, lights)?;
        scene.add_degenerate(mesh.degenerate);
        Ok(Self {
            scene,
            camera,
            light_region,
            camera_region,
            path: path.to_owned(),
            rfilter: None,
            substitutions: Vec::new(),
        })
    }
}

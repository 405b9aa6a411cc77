//! Scenes: triangles, materials, point lights and ray queries.

use std::sync::Arc;

use glam::Vec3;
use rrf_core::{Layout, PointLight, model::MaterialParam};

use crate::bsdf::Bsdf;
use crate::bvh::{Bounds, Bvh};
use crate::error::{Result, invalid};
use crate::mesh::{SurfacePoint, Triangle};
use crate::ray::Ray;
use crate::texture::Texture;

/// A named material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Its name (the MTL `newmtl` name for loaded scenes).
    pub name: String,
    /// Its BRDF.
    pub bsdf: Bsdf,
    /// A texture that gives the diffuse albedo at each point (the BRDF's own
    /// albedo is then not used): Mitsuba's `bitmap` reflectance.
    pub albedo_texture: Option<Arc<Texture>>,
    /// Whether both sides reflect. A one-sided material (Mitsuba's BSDFs
    /// unless wrapped in `twosided`) is black seen from behind its shading
    /// normal ([`SurfacePoint::shading_front`]).
    pub two_sided: bool,
}

impl Material {
    /// A two-sided material without texture.
    #[must_use]
    pub fn new(name: impl Into<String>, bsdf: Bsdf) -> Self {
        Self { name: name.into(), bsdf, albedo_texture: None, two_sided: true }
    }

    /// The material with its diffuse albedo taken from `texture`.
    #[must_use]
    pub fn with_albedo_texture(self, texture: Arc<Texture>) -> Self {
        Self { albedo_texture: Some(texture), ..self }
    }

    /// The material, one-sided (`two_sided = false`) or two-sided.
    #[must_use]
    pub fn with_two_sided(self, two_sided: bool) -> Self {
        Self { two_sided, ..self }
    }
}

/// Geometry, materials and point lights, ready for ray queries.
///
/// The RRF layout of a scene has `n_p = 3` (the albedo) when every material
/// is Lambertian, and `n_p = 7` when any material is
/// [`crate::BurleyGgx`]; then Lambertian materials' parameters are
/// their albedo padded with zeros.
#[derive(Debug, Clone)]
pub struct Scene {
    triangles: Vec<Triangle>,
    bvh: Bvh,
    materials: Vec<Material>,
    params: Vec<Vec<f32>>,
    objects: Vec<String>,
    lights: Vec<PointLight>,
    layout: Layout,
    degenerate: usize,
    unit: f32,
}

impl Scene {
    /// A scene. Degenerate triangles are skipped and counted
    /// ([`Scene::degenerate_triangles`]); `objects` names the object ids the
    /// triangles use.
    ///
    /// # Errors
    /// [`crate::SceneError::InvalidParameter`] for a triangle whose material
    /// or object index is out of range, a non-finite or negative light.
    pub fn new(
        triangles: Vec<Triangle>,
        materials: Vec<Material>,
        objects: Vec<String>,
        lights: Vec<PointLight>,
    ) -> Result<Self> {
        check_lights(&lights)?;
        let mut degenerate = 0;
        let mut kept = Vec::with_capacity(triangles.len());
        for (k, t) in triangles.into_iter().enumerate() {
            if t.material as usize >= materials.len() {
                return Err(invalid(format!("triangles[{k}].material"), t.material, "no such material"));
            }
            if t.object as usize >= objects.len() {
                return Err(invalid(format!("triangles[{k}].object"), t.object, "no such object"));
            }
            if t.is_degenerate() {
                degenerate += 1;
            } else {
                kept.push(t);
            }
        }
        let n_p = materials.iter().map(|m| m.bsdf.n_params()).max().unwrap_or(3);
        let layout = Layout::new(n_p)?;
        let params = materials
            .iter()
            .map(|m| {
                let mut a = m.bsdf.params();
                a.resize(n_p, 0.0);
                a
            })
            .collect();
        let positions: Vec<[Vec3; 3]> = kept.iter().map(|t| t.positions).collect();
        let bvh = Bvh::build(&positions);
        let unit = unit_of(&positions);
        Ok(Self { triangles: kept, bvh, materials, params, objects, lights, layout, degenerate, unit })
    }

    /// The scene's unit of length: the power of two nearest its largest
    /// coordinate (1 for the Cornell box, whose coordinates reach 1.01; 1
    /// for a scene without triangles). Ray offsets scale with it, so a scene
    /// scaled by a power of two renders the same image with its lights'
    /// intensities scaled by the square.
    #[must_use]
    pub fn unit(&self) -> f32 {
        self.unit
    }

    /// The closest surface point along `ray` (any direction length).
    #[inline]
    #[must_use]
    pub fn intersect(&self, ray: &Ray) -> Option<SurfacePoint> {
        let hit = self.bvh.intersect(ray, f32::INFINITY)?;
        let sp = SurfacePoint::new(&self.triangles[hit.triangle as usize], &hit, ray.dir);
        Some(SurfacePoint { unit: self.unit, ..sp })
    }

    /// Whether the segment from just off `from` to `to` is free of geometry
    /// (a shadow ray).
    #[inline]
    #[must_use]
    pub fn unoccluded(&self, from: &SurfacePoint, to: Vec3) -> bool {
        let origin = from.spawn_origin(to - from.p);
        // The ray runs from the offset origin to 1 − 1e-4 of the way to `to`
        // so that a surface through `to` itself does not count.
        !self.bvh.occluded(&Ray::new(origin, to - origin), 1.0 - 1e-4)
    }

    /// The triangles (degenerate ones removed).
    #[must_use]
    pub fn triangles(&self) -> &[Triangle] {
        &self.triangles
    }

    /// The materials.
    #[must_use]
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }

    /// The BRDF of material `id`.
    #[inline]
    #[must_use]
    pub fn bsdf(&self, id: u32) -> &Bsdf {
        &self.materials[id as usize].bsdf
    }

    /// The BRDF at surface point `sp`: its material's, with the albedo from
    /// the material's texture at `sp.uv` if it has one; `None` where the
    /// point reflects nothing (the back of a one-sided material).
    #[inline]
    #[must_use]
    pub fn bsdf_at(&self, sp: &SurfacePoint) -> Option<Bsdf> {
        let m = &self.materials[sp.material as usize];
        if !m.two_sided && !sp.shading_front {
            return None;
        }
        Some(match &m.albedo_texture {
            Some(t) => m.bsdf.with_albedo(t.eval(sp.uv)),
            None => m.bsdf,
        })
    }

    /// The RRF parameter vector `a` at surface point `sp`,
    /// `layout().n_p()` long: [`Scene::params`] of its material, with the
    /// albedo from the material's texture at `sp.uv` if it has one (the
    /// value [`Scene::bsdf_at`] reflects with). `None` for a material id
    /// this scene does not have.
    #[must_use]
    pub fn params_at(&self, sp: &SurfacePoint) -> Option<Vec<f32>> {
        let mut a = vec![0.0; self.layout.n_p()];
        self.write_params_at(sp, &mut a).then_some(a)
    }

    /// [`Scene::params_at`] written into `out` (`layout().n_p()` long)
    /// without allocating; `false`, `out` untouched, for a material id this
    /// scene does not have or an `out` of another length.
    #[inline]
    pub fn write_params_at(&self, sp: &SurfacePoint, out: &mut [f32]) -> bool {
        let Some(a) = self.try_params(sp.material) else { return false };
        if a.len() != out.len() {
            return false;
        }
        out.copy_from_slice(a);
        if let Some(t) = &self.materials[sp.material as usize].albedo_texture {
            out[..3].copy_from_slice(&t.eval(sp.uv).to_array());
        }
        true
    }

    /// The RRF parameter vector `a` of material `id`, `layout().n_p()` long
    /// (for a textured material, with the BRDF's own albedo; see
    /// [`Scene::params_at`]).
    #[inline]
    #[must_use]
    pub fn params(&self, id: u32) -> &[f32] {
        &self.params[id as usize]
    }

    /// The names and meanings of the RRF material parameters `a` of this
    /// scene's layout (the sample file's columns `a0…`): the diffuse albedo,
    /// then for a scene with [`crate::BurleyGgx`] materials the specular
    /// reflectance at normal incidence and the roughness (Lambertian
    /// materials read 0 there).
    #[must_use]
    pub fn material_params(&self) -> Vec<MaterialParam> {
        const MEANINGS: [&str; 7] = [
            "diffuse albedo, red",
            "diffuse albedo, green",
            "diffuse albedo, blue",
            "specular reflectance at normal incidence (F0), red",
            "specular reflectance at normal incidence (F0), green",
            "specular reflectance at normal incidence (F0), blue",
            "GGX roughness (alpha = roughness^2)",
        ];
        (0..self.layout.n_p())
            .map(|k| MaterialParam::new(format!("a{k}"), MEANINGS.get(k).copied().unwrap_or_default()))
            .collect()
    }

    /// [`Scene::params`], `None` for a material id this scene does not have.
    #[must_use]
    pub fn try_params(&self, id: u32) -> Option<&[f32]> {
        self.params.get(id as usize).map(Vec::as_slice)
    }

    /// Object names; object id `k` is `objects()[k]`.
    #[must_use]
    pub fn objects(&self) -> &[String] {
        &self.objects
    }

    /// The point lights.
    #[must_use]
    pub fn lights(&self) -> &[PointLight] {
        &self.lights
    }

    /// Replaces the point lights.
    ///
    /// # Errors
    /// As [`Scene::new`] for the lights.
    pub fn set_lights(&mut self, lights: Vec<PointLight>) -> Result<()> {
        check_lights(&lights)?;
        self.lights = lights;
        Ok(())
    }

    /// The RRF attribute layout of the scene's samples.
    #[must_use]
    pub fn layout(&self) -> Layout {
        self.layout
    }

    /// The bounding box of the geometry.
    #[must_use]
    pub fn bounds(&self) -> Bounds {
        self.bvh.bounds()
    }

    /// How many degenerate triangles were skipped.
    #[must_use]
    pub fn degenerate_triangles(&self) -> usize {
        self.degenerate
    }

    pub(crate) fn add_degenerate(&mut self, n: usize) {
        self.degenerate += n;
    }
}

fn check_lights(lights: &[PointLight]) -> Result<()> {
    for (k, l) in lights.iter().enumerate() {
        if !l.position.is_finite() {
            return Err(invalid(
                format!("lights[{k}].position"),
                format!("{:?}", l.position.to_array()),
                "must be finite",
            ));
        }
        if !l.intensity.is_finite() || l.intensity.min_element() < 0.0 {
            return Err(invalid(
                format!("lights[{k}].intensity"),
                format!("{:?}", l.intensity.to_array()),
                "must be finite and non-negative",
            ));
        }
    }
    Ok(())
}

/// The power of two nearest (in the logarithm) the largest absolute
/// coordinate of `positions`; 1 when there is none or it is 0.
fn unit_of(positions: &[[Vec3; 3]]) -> f32 {
    let max = positions.iter().flatten().fold(0.0f32, |m, p| m.max(p.abs().max_element()));
    if max > 0.0 && max.is_finite() { 2f32.powi(max.log2().round() as i32) } else { 1.0 }
}

//! The G-buffer: the surface point seen through every pixel centre, what a
//! rasteriser hands a deferred shader, and the two things an RRF renderer
//! computes from it: the direct term and the inputs of the RRF.

use glam::{Vec2, Vec3};
use rayon::prelude::*;
use rrf_core::PointLight;

use crate::camera::PinholeCamera;
use crate::direct::direct_light;
use crate::mesh::SurfacePoint;
use crate::scene::Scene;

/// The visible point of every pixel through its centre, `None` where the
/// ray leaves the scene, and the direction from each toward the camera
/// (made by [`GBuffer::trace`], so its parts always agree).
#[derive(Debug, Clone)]
pub struct GBuffer {
    width: u32,
    height: u32,
    points: Vec<Option<SurfacePoint>>,
    view: Vec<Vec3>,
    /// The material parameters `a` of every pixel (`n_p` each, zeros where
    /// it sees nothing), taken at the point (textures) when traced.
    params: Vec<f32>,
    n_p: usize,
}

/// What the RRF reads at a pixel that sees geometry (DESIGN §1:
/// `Φ(x_p, v, l, n, a)`, the light supplied by the renderer).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelInputs<'a> {
    /// The object seen (whose RRF applies).
    pub object: u32,
    /// Surface position.
    pub x_p: Vec3,
    /// Unit direction toward the viewer.
    pub v: Vec3,
    /// Shading normal, on the viewer's side.
    pub n: Vec3,
    /// The material's parameters at the point ([`Scene::params_at`]).
    pub a: &'a [f32],
}

impl GBuffer {
    /// Traces one primary ray per pixel centre, in parallel.
    #[must_use]
    pub fn trace(scene: &Scene, camera: &PinholeCamera) -> Self {
        let (w, h) = (camera.width(), camera.height());
        let (points, view): (Vec<_>, Vec<_>) = (0..w as usize * h as usize)
            .into_par_iter()
            .map(|p| {
                let (i, j) = ((p % w as usize) as f32, (p / w as usize) as f32);
                let ray = camera.ray(Vec2::new(i + 0.5, j + 0.5));
                (scene.intersect(&ray), -ray.dir.normalize())
            })
            .unzip();
        let n_p = scene.layout().n_p();
        // Filled in place: a frame's G-buffer allocates nothing per pixel.
        let mut params = vec![0.0; points.len() * n_p];
        params.par_chunks_mut(n_p.max(1)).zip(&points).for_each(|(out, sp)| {
            if let Some(sp) = sp {
                scene.write_params_at(sp, out);
            }
        });
        Self { width: w, height: h, points, view, params, n_p }
    }

    /// Width in pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The visible point of every pixel, row-major.
    #[must_use]
    pub fn points(&self) -> &[Option<SurfacePoint>] {
        &self.points
    }

    /// The unit direction from every pixel's point toward the camera,
    /// row-major.
    #[must_use]
    pub fn view(&self) -> &[Vec3] {
        &self.view
    }

    /// Number of pixels.
    #[must_use]
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the buffer has no pixels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Which pixels see geometry: the mask for [`crate::relative_l2`] that
    /// leaves out the background.
    #[must_use]
    pub fn coverage(&self) -> Vec<bool> {
        self.points.iter().map(Option::is_some).collect()
    }

    /// The RRF's inputs at pixel `p` of the scene this buffer was traced
    /// in: `x_p` the visible point, `v` the view direction, `n` the shading
    /// normal, `a` the material's parameters; `None` where the pixel sees
    /// no geometry, `p` is out of range, or the point's material is not
    /// one of `scene`'s (a G-buffer traced in another scene). The one place
    /// where a G-buffer becomes RRF inputs, for the CPU and the GPU renders
    /// alike.
    #[must_use]
    pub fn inputs(&self, scene: &Scene, p: usize) -> Option<PixelInputs<'_>> {
        let sp = self.points.get(p)?.as_ref()?;
        if scene.try_params(sp.material)?.len() != self.n_p {
            return None;
        }
        let a = self.params.get(p * self.n_p..(p + 1) * self.n_p)?;
        Some(PixelInputs { object: sp.object, x_p: sp.p, v: *self.view.get(p)?, n: sp.ns, a })
    }

    /// The direct term of every pixel under `lights`: the scene's BRDFs and
    /// one shadow ray per light ([`direct_light`]), 0 where the pixel sees
    /// no geometry. In parallel.
    #[must_use]
    pub fn direct(&self, scene: &Scene, lights: &[PointLight]) -> Vec<Vec3> {
        self.points
            .par_iter()
            .zip(&self.view)
            .map(|(sp, &v)| sp.as_ref().map_or(Vec3::ZERO, |sp| direct_light(scene, sp, v, lights)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SceneFile;

    #[test]
    fn inputs_are_the_visible_points_attributes() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
        let file = SceneFile::load(path).unwrap();
        let camera = file.camera.with_size(12, 10).unwrap();
        let g = GBuffer::trace(&file.scene, &camera);
        assert_eq!((g.len(), g.width, g.height), (120, 12, 10));
        let covered = g.coverage();
        assert!(covered.iter().filter(|&&c| c).count() > 60, "most of the view sees the box");
        let direct = g.direct(&file.scene, file.scene.lights());
        for (p, &d) in direct.iter().enumerate() {
            let Some(sp) = g.points[p] else {
                assert!(!covered[p] && g.inputs(&file.scene, p).is_none() && d == Vec3::ZERO);
                continue;
            };
            assert!(covered[p]);
            let inputs = g.inputs(&file.scene, p).unwrap();
            assert_eq!(inputs.object, sp.object);
            assert_eq!((inputs.x_p, inputs.v, inputs.n), (sp.p, g.view[p], sp.ns));
            assert_eq!(inputs.a, file.scene.params(sp.material));
            assert!((inputs.v.length() - 1.0).abs() < 1e-5 && inputs.v.dot(inputs.n) > 0.0);
            assert_eq!(d, direct_light(&file.scene, &sp, g.view[p], file.scene.lights()));
        }
        assert!(g.inputs(&file.scene, g.len()).is_none());
    }
}

//! Triangle meshes and the surface points rays find on them.

use glam::{DVec3, Vec2, Vec3};

use crate::bvh::Hit;

/// One triangle of a scene: positions, optional per-vertex shading normals,
/// its material and object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Triangle {
    /// Vertex positions; the front face is the side toward which
    /// `(p1 − p0) × (p2 − p0)` points (counter-clockwise winding).
    pub positions: [Vec3; 3],
    /// Unit shading normals at the vertices, if the mesh has them.
    pub normals: Option<[Vec3; 3]>,
    /// Texture coordinates at the vertices, if the mesh has them, in
    /// Mitsuba 3's convention: `(0, 0)` is the top left of an image (an OBJ
    /// file's `vt` has its `v` flipped on loading).
    pub uvs: Option<[Vec2; 3]>,
    /// Material index into the scene's materials.
    pub material: u32,
    /// RRF object id.
    pub object: u32,
}

impl Triangle {
    /// The unnormalised geometric normal `(p1 − p0) × (p2 − p0)`.
    #[inline]
    #[must_use]
    pub fn cross(&self) -> Vec3 {
        let [p0, p1, p2] = self.positions;
        (p1 - p0).cross(p2 - p0)
    }

    /// Area.
    #[inline]
    #[must_use]
    pub fn area(&self) -> f32 {
        0.5 * self.cross().length()
    }

    /// Whether the triangle has no usable area or normal (collinear or
    /// coincident vertices, or non-finite coordinates).
    #[must_use]
    pub fn is_degenerate(&self) -> bool {
        let c = self.cross();
        let scale = self.positions.iter().map(|p| p.abs().max_element()).fold(0.0f32, f32::max);
        !c.is_finite() || c.length() <= 1e-10 * scale * scale || self.area() <= 0.0
    }
}

/// A point where a ray meets a surface, oriented toward the ray's origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// Position.
    pub p: Vec3,
    /// Unit geometric normal, on the side the ray came from.
    pub ng: Vec3,
    /// Unit shading normal, on the side the ray came from (DESIGN §3: the
    /// normal facing the viewer). As in Mitsuba 3, the side is decided by
    /// the shading normal itself, not by `ng`: at grazing views of a
    /// smooth mesh the two can face opposite sides.
    pub ns: Vec3,
    /// Whether the ray hit the triangle's front face (see [`Triangle`]).
    pub front_face: bool,
    /// Whether the ray came from the side the interpolated shading normal
    /// points to (the side a one-sided material reflects on; Mitsuba 3's
    /// `cos_theta(si.wi) > 0`). The same as `front_face` for a triangle
    /// without vertex normals.
    pub shading_front: bool,
    /// Texture coordinates ([`Triangle::uvs`] interpolated; the
    /// barycentric `(b1, b2)` for a triangle without them, as Mitsuba's
    /// meshes give).
    pub uv: Vec2,
    /// Material index.
    pub material: u32,
    /// RRF object id.
    pub object: u32,
    /// The triangle's index in the scene.
    pub triangle: u32,
    /// The scene's unit of length ([`crate::Scene::unit`]), which the
    /// offset of rays leaving the point scales with; 1 for a point made
    /// outside a scene.
    pub unit: f32,
}

impl SurfacePoint {
    /// The surface point of `hit` on `tri`, for a ray of direction `dir`.
    #[must_use]
    pub fn new(tri: &Triangle, hit: &Hit, dir: Vec3) -> Self {
        let [p0, p1, p2] = tri.positions;
        let (b0, b1, b2) = (hit.at.b0, hit.at.b1, hit.at.b2);
        // Barycentric interpolation is more accurate than origin + t·dir.
        let p = b0 * p0 + b1 * p1 + b2 * p2;
        let raw_ng = tri.cross().normalize();
        let front_face = raw_ng.dot(dir) < 0.0;
        let ng = if front_face { raw_ng } else { -raw_ng };
        let raw_ns = match tri.normals {
            Some([n0, n1, n2]) => match (b0 * n0 + b1 * n1 + b2 * n2).normalize_or_zero() {
                Vec3::ZERO => raw_ng,
                n => n,
            },
            None => raw_ng,
        };
        // Mitsuba 3's `twosided` flips the shading frame by the viewer's side
        // of the shading normal; so does this, for every material.
        let shading_front = raw_ns.dot(dir) < 0.0;
        let ns = if shading_front { raw_ns } else { -raw_ns };
        let uv = match tri.uvs {
            Some([t0, t1, t2]) => b0 * t0 + b1 * t1 + b2 * t2,
            None => Vec2::new(b1, b2),
        };
        Self {
            p,
            ng,
            ns,
            front_face,
            shading_front,
            uv,
            material: tri.material,
            object: tri.object,
            triangle: hit.triangle,
            unit: 1.0,
        }
    }

    /// The origin for a ray leaving the surface toward `dir`: the point moved
    /// off the surface along the geometric normal on `dir`'s side, by a
    /// distance relative to the scene's unit and the coordinates' magnitude
    /// so that the new ray does not hit the surface it leaves, at any scale
    /// of the scene.
    #[inline]
    #[must_use]
    pub fn spawn_origin(&self, dir: Vec3) -> Vec3 {
        let eps = RAY_EPSILON * (self.unit + self.p.abs().max_element());
        let side = if dir.dot(self.ng) >= 0.0 { eps } else { -eps };
        self.p + self.ng * side
    }
}

/// Relative offset of spawned rays (the order of Mitsuba 3's
/// `RayEpsilon`, about 1e-4 relative to the coordinates).
pub const RAY_EPSILON: f32 = 1e-4;

/// Smooth vertex normals: at each vertex the sum of the unit normals of the
/// triangles around it, each weighted by the triangle's angle at the vertex
/// (not normalised; a vertex of no triangle, or of degenerate ones only,
/// gets zero).
pub(crate) fn smooth_normals(positions: &[DVec3], triangles: &[[u32; 3]]) -> Vec<DVec3> {
    let mut normals = vec![DVec3::ZERO; positions.len()];
    for t in triangles {
        let p = t.map(|i| positions[i as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize_or_zero();
        if n == DVec3::ZERO {
            continue;
        }
        for j in 0..3 {
            let (a, b) = (p[(j + 1) % 3] - p[j], p[(j + 2) % 3] - p[j]);
            normals[t[j] as usize] += n * a.angle_between(b);
        }
    }
    normals
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_normals_weight_by_angle() {
        // A vertex shared by a right-angled triangle in z = 0 (angle 90° at
        // the vertex, normal +z) and a 45° one in x = 0 (normal +x).
        let p = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::new(0.0, 1.0, 1.0)];
        let n = smooth_normals(&p, &[[0, 1, 2], [0, 2, 3]]);
        let expected = DVec3::Z * std::f64::consts::FRAC_PI_2 + DVec3::X * std::f64::consts::FRAC_PI_4;
        assert!((n[0] - expected).length() < 1e-12, "{}", n[0]);
        // Vertex 1 lies on the first triangle only.
        assert!((n[1].normalize() - DVec3::Z).length() < 1e-12);
    }

    use crate::ray::TriangleHit;

    fn at_centre(tri: &Triangle, dir: Vec3) -> SurfacePoint {
        let at = TriangleHit { t: 1.0, b0: 1.0 / 3.0, b1: 1.0 / 3.0, b2: 1.0 / 3.0 };
        SurfacePoint::new(tri, &Hit { triangle: 0, at }, dir)
    }

    #[test]
    fn the_shading_normal_faces_the_viewer_by_its_own_side_as_in_mitsuba() {
        // A triangle in z = 0 facing +z whose vertex normals lean 60° toward
        // +x: a ray of direction (1, 0, −0.2) sees the front face but the
        // back of the shading normal.
        let n = Vec3::new(3.0f32.sqrt() / 2.0, 0.0, 0.5);
        let tri = Triangle {
            positions: [Vec3::ZERO, Vec3::X, Vec3::Y],
            normals: Some([n; 3]),
            uvs: Some([Vec2::ZERO, Vec2::X, Vec2::Y]),
            material: 0,
            object: 0,
        };
        let dir = Vec3::new(1.0, 0.0, -0.2).normalize();
        let sp = at_centre(&tri, dir);
        assert!(sp.front_face && !sp.shading_front);
        assert_eq!(sp.ng, Vec3::Z);
        assert!((sp.ns + n).length() < 1e-6, "flipped toward the viewer: {}", sp.ns);
        assert!(sp.ns.dot(-dir) > 0.0);
        assert!((sp.uv - Vec2::splat(1.0 / 3.0)).length() < 1e-6);
        // Head-on, both agree.
        let sp = at_centre(&tri, -Vec3::Z);
        assert!(sp.front_face && sp.shading_front && (sp.ns - n).length() < 1e-6);
        // Without vertex normals the two sides are the geometric one.
        let flat = Triangle { normals: None, uvs: None, ..tri };
        let sp = at_centre(&flat, Vec3::Z);
        assert!(!sp.front_face && !sp.shading_front && sp.ns == -Vec3::Z && sp.ng == -Vec3::Z);
        assert_eq!(sp.uv, Vec2::splat(1.0 / 3.0), "the barycentric (b1, b2)");
    }
}

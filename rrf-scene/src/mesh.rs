//! Triangle meshes and the surface points rays find on them.

use glam::Vec3;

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
    /// Unit shading normal, on the same side as `ng` (DESIGN §3: the normal
    /// facing the viewer).
    pub ns: Vec3,
    /// Whether the ray hit the triangle's front face (see [`Triangle`]).
    pub front_face: bool,
    /// Material index.
    pub material: u32,
    /// RRF object id.
    pub object: u32,
    /// The triangle's index in the scene.
    pub triangle: u32,
}

impl SurfacePoint {
    /// The surface point of `hit` on `tri`, for a ray of direction `dir`.
    #[must_use]
    pub fn new(tri: &Triangle, hit: &Hit, dir: Vec3) -> Self {
        let [p0, p1, p2] = tri.positions;
        let (b0, b1, b2) = (hit.at.b0, hit.at.b1, hit.at.b2);
        // Barycentric interpolation is more accurate than origin + t·dir.
        let p = b0 * p0 + b1 * p1 + b2 * p2;
        let mut ng = tri.cross().normalize();
        let front_face = ng.dot(dir) < 0.0;
        if !front_face {
            ng = -ng;
        }
        let ns = match tri.normals {
            Some([n0, n1, n2]) => {
                let n = (b0 * n0 + b1 * n1 + b2 * n2).normalize_or_zero();
                if n == Vec3::ZERO {
                    ng
                } else if n.dot(ng) < 0.0 {
                    -n
                } else {
                    n
                }
            }
            None => ng,
        };
        Self { p, ng, ns, front_face, material: tri.material, object: tri.object, triangle: hit.triangle }
    }

    /// The origin for a ray leaving the surface toward `dir`: the point moved
    /// off the surface along the geometric normal on `dir`'s side, by a
    /// distance relative to the coordinates' magnitude so that the new ray
    /// does not hit the surface it leaves.
    #[inline]
    #[must_use]
    pub fn spawn_origin(&self, dir: Vec3) -> Vec3 {
        let eps = RAY_EPSILON * (1.0 + self.p.abs().max_element());
        let side = if dir.dot(self.ng) >= 0.0 { eps } else { -eps };
        self.p + self.ng * side
    }
}

/// Relative offset of spawned rays (the order of Mitsuba 3's
/// `RayEpsilon`, about 1e-4 relative to the coordinates).
pub const RAY_EPSILON: f32 = 1e-4;

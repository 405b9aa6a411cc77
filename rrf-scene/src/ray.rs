//! Rays and ray–triangle intersection.

use glam::Vec3;

/// A ray `origin + t · dir`, `t > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction (not necessarily unit length; `t` is in units of it).
    pub dir: Vec3,
}

impl Ray {
    /// A ray.
    #[inline]
    #[must_use]
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self { origin, dir }
    }

    /// The point at parameter `t`.
    #[inline]
    #[must_use]
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// Where a ray meets a triangle: its parameter and barycentric coordinates
/// (`p = b0 p0 + b1 p1 + b2 p2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangleHit {
    /// Ray parameter.
    pub t: f32,
    /// Barycentric weight of vertex 0.
    pub b0: f32,
    /// Barycentric weight of vertex 1.
    pub b1: f32,
    /// Barycentric weight of vertex 2.
    pub b2: f32,
}

/// A ray prepared for the watertight test: the axis permutation and shear
/// that map its direction onto `+z` (Woop, Benthin and Wald, "Watertight
/// Ray/Triangle Intersection", JCGT 2(1), 2013).
#[derive(Debug, Clone, Copy)]
pub struct ShearedRay {
    origin: Vec3,
    /// The permutation: `z'` is axis `kz` (the direction's largest
    /// component), `x'` and `y'` the next two in cyclic order.
    kx: usize,
    ky: usize,
    kz: usize,
    /// The shear: `x' = q[kx] + sx·q[kz]`, `y' = q[ky] + sy·q[kz]`,
    /// `z' = q[kz]` for `q = p − origin`.
    sx: f32,
    sy: f32,
    sz: f32,
}

impl ShearedRay {
    /// Prepares `ray` (its direction must be non-zero and finite).
    #[inline]
    #[must_use]
    pub fn new(ray: &Ray) -> Self {
        let a = ray.dir.abs();
        let kz = if a.x > a.y {
            if a.x > a.z { 0 } else { 2 }
        } else if a.y > a.z {
            1
        } else {
            2
        };
        let kx = (kz + 1) % 3;
        let ky = (kx + 1) % 3;
        let d = ray.dir;
        Self { origin: ray.origin, kx, ky, kz, sx: -d[kx] / d[kz], sy: -d[ky] / d[kz], sz: 1.0 / d[kz] }
    }

    /// The watertight ray–triangle test: a hit with `0 < t < t_max`, never
    /// missing a ray through a shared edge or vertex. Triangles are
    /// two-sided. The conservative `t > 0` bound follows pbrt-v4
    /// (Pharr, Jakob, Humphreys, *Physically Based Rendering*, 4th ed., §6.5.3).
    #[inline]
    #[must_use]
    pub fn intersect(&self, p: &[Vec3; 3], t_max: f32) -> Option<TriangleHit> {
        let tr = |p: Vec3| {
            let q = (p - self.origin).to_array();
            let z = q[self.kz];
            Vec3::new(q[self.kx] + self.sx * z, q[self.ky] + self.sy * z, z)
        };
        let (p0, p1, p2) = (tr(p[0]), tr(p[1]), tr(p[2]));
        let mut e0 = p1.x * p2.y - p1.y * p2.x;
        let mut e1 = p2.x * p0.y - p2.y * p0.x;
        let mut e2 = p0.x * p1.y - p0.y * p1.x;
        if e0 == 0.0 || e1 == 0.0 || e2 == 0.0 {
            // Exactly on an edge in f32: decide in f64 as Woop et al. do.
            let w = |a: f32, b: f32, c: f32, d: f32| (f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d)) as f32;
            e0 = w(p1.x, p2.y, p1.y, p2.x);
            e1 = w(p2.x, p0.y, p2.y, p0.x);
            e2 = w(p0.x, p1.y, p0.y, p1.x);
        }
        if (e0 < 0.0 || e1 < 0.0 || e2 < 0.0) && (e0 > 0.0 || e1 > 0.0 || e2 > 0.0) {
            return None;
        }
        let det = e0 + e1 + e2;
        if det == 0.0 {
            return None;
        }
        let (z0, z1, z2) = (p0.z * self.sz, p1.z * self.sz, p2.z * self.sz);
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        if (det < 0.0 && (t_scaled >= 0.0 || t_scaled < t_max * det))
            || (det > 0.0 && (t_scaled <= 0.0 || t_scaled > t_max * det))
        {
            return None;
        }
        let inv_det = 1.0 / det;
        let t = t_scaled * inv_det;
        // Conservative bound on the error of t (pbrt-v4 §6.5.3).
        let max_z = z0.abs().max(z1.abs()).max(z2.abs());
        let max_x = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_y = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        let delta_z = gamma(3) * max_z;
        let delta_x = gamma(5) * (max_x + max_z);
        let delta_y = gamma(5) * (max_y + max_z);
        let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
        let max_e = e0.abs().max(e1.abs()).max(e2.abs());
        let delta_t = 3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs();
        if t <= delta_t {
            return None;
        }
        Some(TriangleHit { t, b0: e0 * inv_det, b1: e1 * inv_det, b2: e2 * inv_det })
    }
}

/// pbrt's `γ(n) = nε / (1 − nε)` with `ε` half the f32 machine epsilon.
#[inline]
fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const TRI: [Vec3; 3] = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)];

    #[test]
    fn hits_and_misses() {
        let r = Ray::new(Vec3::new(0.25, 0.25, 1.0), Vec3::new(0.0, 0.0, -1.0));
        let h = ShearedRay::new(&r).intersect(&TRI, f32::INFINITY).unwrap();
        assert!((h.t - 1.0).abs() < 1e-6);
        assert!((h.b0 - 0.5).abs() < 1e-6 && (h.b1 - 0.25).abs() < 1e-6 && (h.b2 - 0.25).abs() < 1e-6);
        // Back side, beyond t_max, behind the origin, outside.
        let back = Ray::new(Vec3::new(0.25, 0.25, -1.0), Vec3::Z);
        assert!(ShearedRay::new(&back).intersect(&TRI, 2.0).is_some());
        assert!(ShearedRay::new(&r).intersect(&TRI, 0.5).is_none());
        assert!(ShearedRay::new(&Ray::new(r.origin, Vec3::Z)).intersect(&TRI, 10.0).is_none());
        let out = Ray::new(Vec3::new(0.75, 0.75, 1.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(ShearedRay::new(&out).intersect(&TRI, 10.0).is_none());
    }

    /// Two triangles folded along the edge from the origin to `+x`, wound
    /// consistently (the shared edge runs in opposite directions).
    const FOLD: ([Vec3; 3], [Vec3; 3]) = (
        [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.3, 1.0, 0.1)],
        [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.6, -1.0, -0.2)],
    );

    /// Whether `origin` sees one of two consistently wound triangles from
    /// the front and the other from the back.
    fn is_silhouette(a: &[Vec3; 3], b: &[Vec3; 3], origin: Vec3) -> bool {
        let side = |t: &[Vec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).dot(origin - t[0]);
        (side(a) > 0.0) != (side(b) > 0.0)
    }

    /// The case proptest once found: from this origin the fold's edge is a
    /// silhouette, the rounded direction passes just outside it, and both
    /// triangles are missed, which is correct, not a leak.
    #[test]
    fn silhouette_edges_may_be_missed() {
        let (a, b) = FOLD;
        let origin = Vec3::new(-2.773_509_5, 2.685_008_5, 0.5);
        assert!(is_silhouette(&a, &b, origin));
        let target = a[0].lerp(a[1], 0.935_620_2);
        let sr = ShearedRay::new(&Ray::new(origin, target - origin));
        assert!(sr.intersect(&a, 2.0).is_none() && sr.intersect(&b, 2.0).is_none());
        // Seen from the other side of `b`'s plane the edge is interior and
        // the same kind of ray is caught.
        let inside = Vec3::new(-2.773_509_5, 2.685_008_5, 1.5);
        assert!(!is_silhouette(&a, &b, inside));
        let sr = ShearedRay::new(&Ray::new(inside, target - inside));
        assert!(sr.intersect(&a, 2.0).is_some() || sr.intersect(&b, 2.0).is_some());
    }

    proptest! {
        /// A ray through the shared edge of two triangles hits one of them:
        /// the test is watertight. The edge must not be a silhouette seen
        /// from the origin (one triangle facing the ray, the other facing
        /// away): there the two triangles project onto the same side of the
        /// edge, and a ray that rounding puts a hair beyond it rightly
        /// misses both (see `silhouette_edges_may_be_missed`).
        #[test]
        fn shared_edges_leak_no_rays(s in 0.0f32..1.0, ox in -3.0f32..3.0, oy in -3.0f32..3.0, oz in 0.5f32..3.0) {
            let (a, b) = FOLD;
            let origin = Vec3::new(ox, oy, oz);
            prop_assume!(!is_silhouette(&a, &b, origin));
            let target = a[0].lerp(a[1], s);
            let sr = ShearedRay::new(&Ray::new(origin, target - origin));
            prop_assert!(sr.intersect(&a, 2.0).is_some() || sr.intersect(&b, 2.0).is_some());
        }

        /// The same for coplanar triangles, where no edge is a silhouette.
        #[test]
        fn coplanar_shared_edges_leak_no_rays(s in 0.0f32..1.0, ox in -3.0f32..3.0, oy in -3.0f32..3.0, oz in 0.01f32..3.0) {
            let a = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.3, 1.0, 0.0)];
            let b = [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 0.0, 0.0), Vec3::new(0.6, -1.0, 0.0)];
            let target = a[0].lerp(a[1], s);
            let origin = Vec3::new(ox, oy, oz);
            let sr = ShearedRay::new(&Ray::new(origin, target - origin));
            prop_assert!(sr.intersect(&a, 2.0).is_some() || sr.intersect(&b, 2.0).is_some());
        }

        #[test]
        fn hit_point_lies_on_the_triangle(b1 in 0.01f32..0.98, f in 0.01f32..0.99, dx in -1.0f32..1.0, dy in -1.0f32..1.0) {
            let b2 = (1.0 - b1) * f;
            let p = TRI[0] * (1.0 - b1 - b2) + TRI[1] * b1 + TRI[2] * b2;
            let origin = p + Vec3::new(dx, dy, 1.5);
            let h = ShearedRay::new(&Ray::new(origin, p - origin)).intersect(&TRI, 2.0).unwrap();
            prop_assert!((h.t - 1.0).abs() < 1e-4);
            prop_assert!((h.b1 - b1).abs() < 1e-4 && (h.b2 - b2).abs() < 1e-4);
        }
    }
}

//! Rays and ray–triangle intersection.

use glam::{BVec4A, Vec3, Vec4};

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
        let max_z = z0.abs().max(z1.abs()).max(z2.abs());
        let max_x = p0.x.abs().max(p1.x.abs()).max(p2.x.abs());
        let max_y = p0.y.abs().max(p1.y.abs()).max(p2.y.abs());
        if t <= t_error_bound([max_x, max_y, max_z], [e0, e1, e2], inv_det) {
            return None;
        }
        Some(TriangleHit { t, b0: e0 * inv_det, b1: e1 * inv_det, b2: e2 * inv_det })
    }
}

/// Four triangles, one coordinate per vector (`v[vertex][axis]`, lane `k`
/// is triangle `k`), for [`ShearedRay::intersect4`]: a BVH leaf tests its
/// triangles four at a time, as Embree's `Triangle4` leaves do (Wald et al.,
/// "Embree: A Kernel Framework for Efficient CPU Ray Tracing", ACM TOG 33(4),
/// 2014).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(16))]
pub(crate) struct Tri4 {
    pub(crate) v: [[Vec4; 3]; 3],
}

impl Tri4 {
    /// Four triangles in lanes 0 to 3.
    pub(crate) fn new(triangles: &[[Vec3; 3]; 4]) -> Self {
        let mut v = [[[0.0f32; 4]; 3]; 3];
        for (k, t) in triangles.iter().enumerate() {
            for (j, p) in t.iter().enumerate() {
                for a in 0..3 {
                    v[j][a][k] = p[a];
                }
            }
        }
        Self { v: v.map(|vertex| vertex.map(Vec4::from_array)) }
    }
}

impl ShearedRay {
    /// [`ShearedRay::intersect`] on four triangles at once, lane by lane
    /// the same arithmetic in the same order (so the same bits): the
    /// nearest of their hits with `0 < t < t_max`, as the lane and the hit.
    /// A tie goes to the lowest lane.
    #[inline(always)]
    #[must_use]
    pub(crate) fn intersect4(&self, tri: &Tri4, t_max: f32) -> Option<(usize, TriangleHit)> {
        let lanes = self.test4(tri, t_max)?;
        let ts = lanes.t.to_array();
        let mut mask = lanes.ok.bitmask();
        let mut lane = mask.trailing_zeros() as usize;
        mask &= mask - 1;
        while mask != 0 {
            let k = mask.trailing_zeros() as usize;
            if ts[k] < ts[lane] {
                lane = k;
            }
            mask &= mask - 1;
        }
        let inv = lanes.inv_det.to_array()[lane];
        let at = |v: Vec4| v.to_array()[lane] * inv;
        let e = &lanes.e;
        Some((lane, TriangleHit { t: ts[lane], b0: at(e[0]), b1: at(e[1]), b2: at(e[2]) }))
    }

    /// Whether any of the four triangles is hit with `0 < t < t_max`.
    #[inline(always)]
    #[must_use]
    pub(crate) fn hits4(&self, tri: &Tri4, t_max: f32) -> bool {
        self.test4(tri, t_max).is_some()
    }

    /// The four lanes' test; `None` when no lane is hit.
    #[inline(always)]
    fn test4(&self, tri: &Tri4, t_max: f32) -> Option<Lanes> {
        let o = self.origin;
        let (ox, oy, oz) = (Vec4::splat(o[self.kx]), Vec4::splat(o[self.ky]), Vec4::splat(o[self.kz]));
        let (sx, sy) = (Vec4::splat(self.sx), Vec4::splat(self.sy));
        let tr = |v: &[Vec4; 3]| {
            let z = v[self.kz] - oz;
            (v[self.kx] - ox + sx * z, v[self.ky] - oy + sy * z, z)
        };
        let (p0, p1, p2) = (tr(&tri.v[0]), tr(&tri.v[1]), tr(&tri.v[2]));
        let mut e0 = p1.0 * p2.1 - p1.1 * p2.0;
        let mut e1 = p2.0 * p0.1 - p2.1 * p0.0;
        let mut e2 = p0.0 * p1.1 - p0.1 * p1.0;
        let zero = Vec4::ZERO;
        let on_edge = (e0.cmpeq(zero) | e1.cmpeq(zero) | e2.cmpeq(zero)).bitmask();
        if on_edge != 0 {
            // Exactly on an edge in f32: decide in f64 as Woop et al. do.
            let w = |a: f32, b: f32, c: f32, d: f32| (f64::from(a) * f64::from(b) - f64::from(c) * f64::from(d)) as f32;
            let [a0, a1, a2] = [p0.0, p1.0, p2.0].map(|v| v.to_array());
            let [b0, b1, b2] = [p0.1, p1.1, p2.1].map(|v| v.to_array());
            let (mut f0, mut f1, mut f2) = (e0.to_array(), e1.to_array(), e2.to_array());
            for k in (0..4).filter(|k| on_edge & (1 << k) != 0) {
                f0[k] = w(a1[k], b2[k], b1[k], a2[k]);
                f1[k] = w(a2[k], b0[k], b2[k], a0[k]);
                f2[k] = w(a0[k], b1[k], b0[k], a1[k]);
            }
            (e0, e1, e2) = (Vec4::from_array(f0), Vec4::from_array(f1), Vec4::from_array(f2));
        }
        let neg = e0.cmplt(zero) | e1.cmplt(zero) | e2.cmplt(zero);
        let pos = e0.cmpgt(zero) | e1.cmpgt(zero) | e2.cmpgt(zero);
        let det = e0 + e1 + e2;
        let sz = Vec4::splat(self.sz);
        let (z0, z1, z2) = (p0.2 * sz, p1.2 * sz, p2.2 * sz);
        let t_scaled = e0 * z0 + e1 * z1 + e2 * z2;
        let bound = Vec4::splat(t_max) * det;
        let behind_neg = det.cmplt(zero) & (t_scaled.cmpge(zero) | t_scaled.cmplt(bound));
        let behind_pos = det.cmpgt(zero) & (t_scaled.cmple(zero) | t_scaled.cmpgt(bound));
        let ok = !((neg & pos) | det.cmpeq(zero) | behind_neg | behind_pos);
        if !ok.any() {
            return None;
        }
        let inv_det = Vec4::ONE / det;
        let t = t_scaled * inv_det;
        let max_x = p0.0.abs().max(p1.0.abs()).max(p2.0.abs());
        let max_y = p0.1.abs().max(p1.1.abs()).max(p2.1.abs());
        let max_z = z0.abs().max(z1.abs()).max(z2.abs());
        let ok = ok & t.cmpgt(t_error_bound([max_x, max_y, max_z], [e0, e1, e2], inv_det));
        ok.any().then_some(Lanes { t, ok, e: [e0, e1, e2], inv_det })
    }
}

/// The lanes of [`ShearedRay::test4`].
struct Lanes {
    t: Vec4,
    /// Lanes hit.
    ok: BVec4A,
    /// Edge functions.
    e: [Vec4; 3],
    inv_det: Vec4,
}

/// What [`t_error_bound`] needs of an f32 or of four.
trait Real: Copy + std::ops::Add<Output = Self> + std::ops::Mul<Output = Self> {
    fn abs(self) -> Self;
    fn max(self, other: Self) -> Self;
}

impl Real for f32 {
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f32::max(self, other)
    }
}

impl Real for Vec4 {
    #[inline(always)]
    fn abs(self) -> Self {
        Vec4::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        Vec4::max(self, other)
    }
}

/// The conservative bound on the error of the watertight test's `t`
/// (pbrt-v4 §6.5.3), from the largest magnitudes of the sheared vertices'
/// coordinates, the edge functions and `1 / det`; the same operations in
/// the same order for one lane and for four, so the same bits.
#[inline(always)]
fn t_error_bound<T: Real>(max: [T; 3], e: [T; 3], inv_det: T) -> T
where
    f32: std::ops::Mul<T, Output = T>,
{
    let [max_x, max_y, max_z] = max;
    let delta_z = gamma(3) * max_z;
    let delta_x = gamma(5) * (max_x + max_z);
    let delta_y = gamma(5) * (max_y + max_z);
    let delta_e = 2.0 * (gamma(2) * max_x * max_y + delta_y * max_x + delta_x * max_y);
    let max_e = e[0].abs().max(e[1].abs()).max(e[2].abs());
    3.0 * (gamma(3) * max_e * max_z + delta_e * max_z + delta_z * max_e) * inv_det.abs()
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

    /// Each lane's scalar test, and the nearest of them (the lowest lane of
    /// a tie), as [`ShearedRay::intersect4`] should find.
    fn scalar4(sr: &ShearedRay, tris: &[[Vec3; 3]; 4], t_max: f32) -> Option<(usize, TriangleHit)> {
        let mut best: Option<(usize, TriangleHit)> = None;
        for (k, t) in tris.iter().enumerate() {
            if let Some(h) = sr.intersect(t, t_max)
                && best.is_none_or(|(_, b)| h.t < b.t)
            {
                best = Some((k, h));
            }
        }
        best
    }

    fn bits(h: Option<(usize, TriangleHit)>) -> Option<(usize, [u32; 4])> {
        h.map(|(k, h)| (k, [h.t, h.b0, h.b1, h.b2].map(f32::to_bits)))
    }

    /// Rays along the grid lines of triangles with integer vertices meet
    /// edges and vertices exactly, where the test decides in f64.
    #[test]
    fn four_at_once_on_edges_and_vertices() {
        let tris = [
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
            [Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(0.0, 1.0, 0.0)],
            [Vec3::new(0.0, 0.0, 1.0), Vec3::new(2.0, 0.0, 1.0), Vec3::new(0.0, 2.0, 1.0)],
            [Vec3::new(-1.0, -1.0, 0.5), Vec3::new(1.0, -1.0, 0.5), Vec3::new(0.0, 1.0, 0.5)],
        ];
        let block = Tri4::new(&tris);
        let mut edge_cases = 0;
        for x in -4..=8 {
            for y in -4..=8 {
                let (x, y) = (x as f32 * 0.25, y as f32 * 0.25);
                for dir in [-Vec3::Z, Vec3::Z] {
                    let origin = Vec3::new(x, y, if dir.z < 0.0 { 3.0 } else { -3.0 });
                    let sr = ShearedRay::new(&Ray::new(origin, dir));
                    let want = scalar4(&sr, &tris, 10.0);
                    assert_eq!(bits(sr.intersect4(&block, 10.0)), bits(want), "ray from {origin}");
                    assert_eq!(sr.hits4(&block, 10.0), want.is_some());
                    edge_cases += usize::from(x.fract() == 0.0 || y.fract() == 0.0);
                }
            }
        }
        assert!(edge_cases > 50);
    }

    proptest! {
        /// Four triangles at once give each lane's scalar result, bit for
        /// bit, whether one lane or several are hit.
        #[test]
        fn four_at_once_as_one_by_one(
            v in proptest::collection::vec(-2.0f32..2.0, 36),
            o in proptest::array::uniform3(-3.0f32..3.0),
            d in proptest::array::uniform3(-1.0f32..1.0),
            t_max in 0.1f32..10.0,
        ) {
            prop_assume!(d.iter().any(|c| c.abs() > 1e-3));
            let tris: [[Vec3; 3]; 4] =
                std::array::from_fn(|k| std::array::from_fn(|j| Vec3::from_slice(&v[9 * k + 3 * j..])));
            let sr = ShearedRay::new(&Ray::new(Vec3::from(o), Vec3::from(d)));
            let want = scalar4(&sr, &tris, t_max);
            prop_assert_eq!(bits(sr.intersect4(&Tri4::new(&tris), t_max)), bits(want));
            prop_assert_eq!(sr.hits4(&Tri4::new(&tris), t_max), want.is_some());
        }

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

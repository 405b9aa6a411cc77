//! Orthonormal shading frames.

use glam::Vec3;

/// An orthonormal basis `(s, t, n)`; local coordinates have `z` along `n`.
///
/// Built with the branchless construction of Duff, Burgess, Christensen,
/// Hery, Kensler, Liani and Villemin, "Building an Orthonormal Basis,
/// Revisited", JCGT 6(1), 2017.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// The normal (local `z`).
    pub n: Vec3,
}

impl Frame {
    /// A frame around the unit vector `n`.
    #[inline]
    #[must_use]
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        let s = Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
        let t = Vec3::new(b, sign + n.y * n.y * a, -n.y);
        Self { s, t, n }
    }

    /// World direction → local coordinates.
    #[inline]
    #[must_use]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Local coordinates → world direction.
    #[inline]
    #[must_use]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn frames_are_orthonormal_and_round_trip(x in -1.0f32..1.0, y in -1.0f32..1.0, z in -1.0f32..1.0,
                                                 a in -1.0f32..1.0, b in -1.0f32..1.0, c in -1.0f32..1.0) {
            let n = Vec3::new(x, y, z);
            prop_assume!(n.length() > 1e-3);
            let f = Frame::from_normal(n.normalize());
            for (u, v) in [(f.s, f.t), (f.s, f.n), (f.t, f.n)] {
                prop_assert!(u.dot(v).abs() < 1e-5);
            }
            for u in [f.s, f.t, f.n] {
                prop_assert!((u.length() - 1.0).abs() < 1e-5);
            }
            prop_assert!((f.s.cross(f.t) - f.n).length() < 1e-5, "right-handed");
            let w = Vec3::new(a, b, c);
            prop_assert!((f.to_world(f.to_local(w)) - w).length() < 1e-5);
        }
    }
}

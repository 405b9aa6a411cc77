//! G. Marsaglia, "Choosing a point from the surface of a sphere", Ann. Math.
//! Statist. 43(2), 1972, doi:10.1214/aoms/1177692644.

use glam::{DVec3, Vec3};
use rand::Rng;
use rand::distr::Distribution;

use super::{MAX_TRIES, SignedUnit, SphereMap};

/// Marsaglia's method: draw `(x₁, x₂)` uniformly in the unit disc by
/// rejection from the square (`s = x₁² + x₂² < 1`), then return
/// `(2x₁√(1−s), 2x₂√(1−s), 1 − 2s)`.
///
/// Two uniforms per try, acceptance π/4. After [`MAX_TRIES`] rejected tries
/// (a degenerate generator) it returns [`SphereMap`] of two fresh uniforms,
/// see the [module documentation](super).
///
/// ```
/// use rand::{SeedableRng, distr::Distribution};
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
/// let d: glam::Vec3 = rrf_sampling::sphere::Marsaglia.sample(&mut rng);
/// assert!((d.length() - 1.0).abs() < 1e-6);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Marsaglia;

macro_rules! marsaglia {
    ($float:ty, $vec:ty) => {
        impl Distribution<$vec> for Marsaglia {
            #[inline]
            fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> $vec {
                for _ in 0..MAX_TRIES {
                    let x1 = <$float as SignedUnit>::draw(rng);
                    let x2 = <$float as SignedUnit>::draw(rng);
                    let s = x1 * x1 + x2 * x2;
                    if s < 1.0 {
                        let f = 2.0 * (1.0 - s).sqrt();
                        return <$vec>::new(x1 * f, x2 * f, 1.0 - 2.0 * s);
                    }
                }
                SphereMap.sample(rng)
            }
        }
    };
}

marsaglia!(f32, Vec3);
marsaglia!(f64, DVec3);

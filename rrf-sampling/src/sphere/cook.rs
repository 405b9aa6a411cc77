//! J. M. Cook, "Rational formulae for the production of a spherically
//! symmetric probability distribution", Math. Tables Aids Comput. 11(58),
//! 1957, doi:10.2307/2002015 (after J. von Neumann's method for the circle).

use glam::{DVec3, Vec3};
use rand::Rng;
use rand::distr::Distribution;

use super::{MAX_TRIES, SignedUnit, SphereMap};

/// Cook's method: draw `(x₀, x₁, x₂, x₃)` uniformly in the unit 4-ball by
/// rejection from `[−1, 1]⁴` (`s = Σ xᵢ² < 1`); the unit quaternion
/// `x/√s` rotates +z to
///
/// ```text
/// (2(x₁x₃ + x₀x₂), 2(x₂x₃ − x₀x₁), x₀² + x₃² − x₁² − x₂²) / s.
/// ```
///
/// Four uniforms per try, acceptance π²/32 ≈ 0.31. A try with `s` below the
/// smallest normal float is rejected too (the direction of a uniform point
/// of the ball does not depend on its radius, so this biases nothing and
/// avoids dividing by zero). After [`MAX_TRIES`] rejected tries it returns
/// [`SphereMap`] of two fresh uniforms, see the [module documentation](super).
///
/// ```
/// use rand::{SeedableRng, distr::Distribution};
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
/// let d: glam::DVec3 = rrf_sampling::sphere::Cook.sample(&mut rng);
/// assert!((d.length() - 1.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Cook;

macro_rules! cook {
    ($float:ty, $vec:ty) => {
        impl Distribution<$vec> for Cook {
            #[inline]
            fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> $vec {
                for _ in 0..MAX_TRIES {
                    let x0 = <$float as SignedUnit>::draw(rng);
                    let x1 = <$float as SignedUnit>::draw(rng);
                    let x2 = <$float as SignedUnit>::draw(rng);
                    let x3 = <$float as SignedUnit>::draw(rng);
                    let s = x0 * x0 + x1 * x1 + x2 * x2 + x3 * x3;
                    if (<$float>::MIN_POSITIVE..1.0).contains(&s) {
                        let inv = 1.0 / s;
                        return <$vec>::new(
                            2.0 * (x1 * x3 + x0 * x2) * inv,
                            2.0 * (x2 * x3 - x0 * x1) * inv,
                            (x0 * x0 + x3 * x3 - x1 * x1 - x2 * x2) * inv,
                        );
                    }
                }
                SphereMap.sample(rng)
            }
        }
    };
}

cook!(f32, Vec3);
cook!(f64, DVec3);

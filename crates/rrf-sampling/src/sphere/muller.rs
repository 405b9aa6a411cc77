//! M. E. Muller, "A note on a method for generating points uniformly on
//! n-dimensional spheres", Commun. ACM 2(4), 1959, doi:10.1145/377939.377946.

use glam::{DVec3, Vec3};
use rand::Rng;
use rand::distr::Distribution;
use rand_distr::StandardNormal;

use super::guard::Guard;
use super::{MAX_TRIES, MAX_WORDS, SphereMap};

/// Muller's method: three independent standard Gaussians (ziggurat,
/// `rand_distr::StandardNormal`) normalised to unit length. The Gaussian
/// vector is isotropic, so its direction is uniform.
///
/// A vector of squared length below the smallest normal float is drawn
/// again (its direction is independent of its length, so this biases
/// nothing); after [`MAX_TRIES`] such vectors it returns [`SphereMap`] of two
/// fresh uniforms. The Gaussians are drawn through a guard that bounds the
/// words taken from the caller's generator to [`MAX_WORDS`] per sample, see
/// the [module documentation](super). The f32 path draws the same f64
/// Gaussians (`StandardNormal` has no native f32 form) and normalises in f32.
///
/// ```
/// use rand::{SeedableRng, distr::Distribution};
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
/// let d: glam::DVec3 = rrf_sampling::sphere::Muller.sample(&mut rng);
/// assert!((d.length() - 1.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Muller;

macro_rules! muller {
    ($float:ty, $vec:ty) => {
        impl Distribution<$vec> for Muller {
            #[inline]
            fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> $vec {
                let mut guard = Guard::new(rng, MAX_WORDS);
                for _ in 0..MAX_TRIES {
                    let g = |rng: &mut Guard<'_, R>| {
                        <StandardNormal as Distribution<f64>>::sample(&StandardNormal, rng) as $float
                    };
                    let v = <$vec>::new(g(&mut guard), g(&mut guard), g(&mut guard));
                    let r2 = v.length_squared();
                    if r2 >= <$float>::MIN_POSITIVE {
                        return v * (1.0 / r2.sqrt());
                    }
                }
                SphereMap.sample(&mut guard)
            }
        }
    };
}

muller!(f32, Vec3);
muller!(f64, DVec3);

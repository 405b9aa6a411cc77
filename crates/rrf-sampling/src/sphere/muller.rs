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
/// the [module documentation](super). The f32 path is the f64 direction
/// rounded to f32 (the same stream of Gaussians).
///
/// ```
/// use rand::{SeedableRng, distr::Distribution};
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(1);
/// let d: glam::DVec3 = rrf_sampling::sphere::Muller.sample(&mut rng);
/// assert!((d.length() - 1.0).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Muller;

impl Distribution<DVec3> for Muller {
    #[inline(always)]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> DVec3 {
        let mut guard = Guard::new(rng, MAX_WORDS);
        for _ in 0..MAX_TRIES {
            let g = |rng: &mut Guard<'_, R>| -> f64 { StandardNormal.sample(rng) };
            let v = DVec3::new(g(&mut guard), g(&mut guard), g(&mut guard));
            let r2 = v.length_squared();
            if r2 >= f64::MIN_POSITIVE {
                return v * (1.0 / r2.sqrt());
            }
        }
        SphereMap.sample(&mut guard)
    }
}

impl Distribution<Vec3> for Muller {
    /// The f64 direction rounded to f32: `StandardNormal` has no native f32
    /// form, and normalising in f64 costs no more than in f32 here.
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        Distribution::<DVec3>::sample(self, rng).as_vec3()
    }
}

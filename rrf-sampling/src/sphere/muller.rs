//! M. E. Muller, "A note on a method for generating points uniformly on
//! n-dimensional spheres", Commun. ACM 2(4), 1959, doi:10.1145/377939.377946.

use glam::{DVec3, Vec3};
use rand::Rng;
use rand::distr::Distribution;
use rand_distr::StandardNormal;

use super::guard::Guard;
use super::{MAX_TRIES, MAX_WORDS, SphereMap, ziggurat};

/// Muller's method: three independent standard Gaussians normalised to unit
/// length. The Gaussian vector is isotropic, so its direction is uniform.
/// The f64 path draws its Gaussians with `rand_distr::StandardNormal` (a
/// 256-layer ziggurat, one 64-bit word each); the f32 path with the crate's
/// 128-layer 32-bit ziggurat (Marsaglia & Tsang 2000), half a word each.
///
/// A vector of squared length below the smallest normal float is drawn
/// again (its direction is independent of its length, so this biases
/// nothing); after [`MAX_TRIES`] such vectors it returns [`SphereMap`] of two
/// fresh uniforms. The f64 Gaussians are drawn through a guard that bounds
/// the words taken from the caller's generator to [`MAX_WORDS`] per sample;
/// the f32 ziggurat bounds its own slow path (64 words per Gaussian) and
/// falls back to [`SphereMap`] when a generator exhausts it; see the
/// [module documentation](super).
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
    #[inline]
    fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec3 {
        let t = ziggurat::tables();
        for _ in 0..MAX_TRIES {
            // Two Gaussians from the halves of one word, one from a third
            // half-word.
            let w = rng.next_u64();
            let a = ziggurat::normal(t, w as u32, rng);
            let b = ziggurat::normal(t, (w >> 32) as u32, rng);
            let w = rng.next_u32();
            let c = ziggurat::normal(t, w, rng);
            let (Some(a), Some(b), Some(c)) = (a, b, c) else {
                // Only a degenerate generator exhausts the ziggurat.
                break;
            };
            let v = Vec3::new(a, b, c);
            let r2 = v.length_squared();
            if r2 >= f32::MIN_POSITIVE {
                return v * (1.0 / r2.sqrt());
            }
        }
        SphereMap.sample(rng)
    }
}

//! Random number streams keyed by a seed and an index, so that results do
//! not depend on how work is spread over threads.

use rand::SeedableRng;
use rand::rngs::SmallRng;

/// SplitMix64's output function (Steele, Lea and Flood, "Fast Splittable
/// Pseudorandom Number Generators", OOPSLA 2014).
#[inline]
#[must_use]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of work item `index` (a pixel, a sample) for `seed`.
#[inline]
#[must_use]
pub fn stream(seed: u64, index: u64) -> SmallRng {
    SmallRng::seed_from_u64(splitmix64(splitmix64(seed) ^ index))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_differ_by_seed_and_index_and_repeat() {
        let first = |s, i| stream(s, i).random::<u64>();
        assert_eq!(first(1, 2), first(1, 2));
        assert_ne!(first(1, 2), first(1, 3));
        assert_ne!(first(1, 2), first(2, 2));
        assert_ne!(first(0, 1), first(1, 0));
    }
}

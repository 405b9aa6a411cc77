//! A generator wrapper that bounds how many words a sampler takes from the
//! caller's generator, so that a degenerate generator cannot make a
//! rejection loop inside another crate spin forever.

use std::convert::Infallible;

use rand::{Rng, TryRng};

/// Passes through up to `left` words of `inner`, then continues with a
/// SplitMix64 stream (Steele, Lea, Flood, "Fast splittable pseudorandom
/// number generators", OOPSLA 2014, doi:10.1145/2660193.2660195) from a fixed
/// seed. Only a counter is kept on the normal path: mixing the words seen
/// into the seed cost Muller a third of its speed, and the stream only has
/// to be varied, not unpredictable.
pub(crate) struct Guard<'a, R: ?Sized> {
    inner: &'a mut R,
    left: u32,
    state: u64,
}

impl<'a, R: Rng + ?Sized> Guard<'a, R> {
    pub(crate) fn new(inner: &'a mut R, words: u32) -> Self {
        Self { inner, left: words, state: 0x853c_49e6_748f_ea9b }
    }
}

impl<R: Rng + ?Sized> TryRng for Guard<'_, R> {
    type Error = Infallible;

    #[inline(always)]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        if self.left > 0 {
            self.left -= 1;
            return Ok(self.inner.next_u64());
        }
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        Ok(z ^ (z >> 31))
    }

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.try_next_u64().map(|w| (w >> 32) as u32)
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let w = self.try_next_u64()?.to_le_bytes();
            chunk.copy_from_slice(&w[..chunk.len()]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Constant(u64);
    impl TryRng for Constant {
        type Error = Infallible;
        fn try_next_u32(&mut self) -> Result<u32, Infallible> {
            Ok(self.0 as u32)
        }
        fn try_next_u64(&mut self) -> Result<u64, Infallible> {
            Ok(self.0)
        }
        fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
            dst.fill(self.0 as u8);
            Ok(())
        }
    }

    #[test]
    fn passes_words_then_varies() {
        let mut c = Constant(7);
        let mut g = Guard::new(&mut c, 3);
        assert_eq!([g.next_u64(), g.next_u64(), g.next_u64()], [7, 7, 7]);
        let (a, b) = (g.next_u64(), g.next_u64());
        assert!(a != 7 && b != 7 && a != b);
        let mut bytes = [0u8; 11];
        g.fill_bytes(&mut bytes);
        assert!(bytes.iter().any(|&x| x != 0));
    }
}

//! What a degenerate generator does: one that returns the same word forever
//! (all zeros, all ones, the middle value, any constant). Every sampler and
//! optimiser must return promptly with valid output — no infinite loop, no
//! NaN — as documented in `rrf_sampling::sphere`.

use std::convert::Infallible;

use glam::{DVec3, Vec3};
use rand::TryRng;
use rand::distr::Distribution;
use rrf_sampling::LatinHypercube;
use rrf_sampling::optimize::{CdOptimizer, MaximinOptimizer};
use rrf_sampling::sphere::{Cook, MAX_TRIES, MAX_WORDS, Marsaglia, Muller, SphereMap};

/// Returns `word` forever and counts the words taken.
struct Constant {
    word: u64,
    taken: u64,
}

impl Constant {
    fn new(word: u64) -> Self {
        Self { word, taken: 0 }
    }
}

impl TryRng for Constant {
    type Error = Infallible;
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.taken += 1;
        Ok((self.word >> 32) as u32)
    }
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.taken += 1;
        Ok(self.word)
    }
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        self.taken += 1;
        dst.fill(self.word as u8);
        Ok(())
    }
}

const WORDS: [u64; 5] = [0, u64::MAX, 1 << 63, 0x5555_5555_5555_5555, 0x0123_4567_89ab_cdef];

fn check<D: Distribution<DVec3> + Distribution<Vec3> + Copy>(name: &str, dist: D, max_words: u64) {
    for word in WORDS {
        let mut rng = Constant::new(word);
        let a: DVec3 = dist.sample(&mut rng);
        assert!((a.length() - 1.0).abs() < 1e-12, "{name} f64, word {word:#x}: {a}");
        assert!(rng.taken <= max_words, "{name} f64 took {} words", rng.taken);
        // The same word gives the same direction every time.
        let b: DVec3 = dist.sample(&mut Constant::new(word));
        assert_eq!(a, b);
        let mut rng = Constant::new(word);
        let c: Vec3 = dist.sample(&mut rng);
        assert!((c.length() - 1.0).abs() < 1e-5, "{name} f32, word {word:#x}: {c}");
        assert!(rng.taken <= max_words, "{name} f32 took {} words", rng.taken);
    }
}

#[test]
fn rejection_samplers_fall_back_after_bounded_tries() {
    let tries = u64::from(MAX_TRIES);
    check("Marsaglia", Marsaglia, 2 * tries + 2);
    check("Cook", Cook, 4 * tries + 2);
    check("SphereMap", SphereMap, 2);
    // All-zero words: every try is rejected (s = 2 or s = 4), and the
    // fallback map of two zero uniforms is +z.
    let z: DVec3 = Marsaglia.sample(&mut Constant::new(0));
    assert_eq!(z, DVec3::Z);
    let z: DVec3 = Cook.sample(&mut Constant::new(0));
    assert_eq!(z, DVec3::Z);
    // The middle word makes Cook's 4-vector zero: rejected as degenerate,
    // not divided by zero.
    let v: DVec3 = Cook.sample(&mut Constant::new(1 << 63));
    assert!(v.is_finite() && (v.length() - 1.0).abs() < 1e-12);
}

#[test]
fn muller_bounds_the_words_it_takes() {
    // The ziggurat of rand_distr loops forever on an all-zero generator; the
    // guard hands it at most MAX_WORDS words of ours.
    check("Muller", Muller, u64::from(MAX_WORDS));
}

#[test]
fn designs_and_optimisers_terminate() {
    for word in WORDS {
        let mut rng = Constant::new(word);
        let mut d = LatinHypercube::unit(12, 3).unwrap().sample(&mut rng);
        assert!(d.is_latin_hypercube());
        let r = CdOptimizer::new().optimize(&mut d, &mut rng);
        assert!(r.best.is_finite() && d.is_latin_hypercube());
        let r = MaximinOptimizer::new().optimize(&mut d, &mut rng);
        assert!(r.best.is_finite() && d.is_latin_hypercube());
    }
}

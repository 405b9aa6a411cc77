//! A 32-bit ziggurat for standard Gaussians in f32 (G. Marsaglia, W. W.
//! Tsang, "The ziggurat method for generating random variables", J. Stat.
//! Softw. 5(8), 2000, doi:10.18637/jss.v005.i08), with the layer index and
//! the value taken from disjoint bits of the word as J. A. Doornik, "An
//! improved ziggurat method to generate normal random samples", 2005,
//! recommends.
//!
//! Hand-written because `rand_distr::StandardNormal` has no f32 form (its
//! f32 samples are f64 samples rounded, one 64-bit word each) and cannot be
//! bounded: [`Muller`](super::Muller)'s f32 path takes 32 bits per Gaussian
//! and gives up, rather than loop, on a degenerate generator.

use std::sync::OnceLock;

use rand::Rng;

/// Number of layers.
const LAYERS: usize = 128;
/// Start of the tail, `r`, for 128 layers (Marsaglia & Tsang 2000).
const R: f64 = 3.442_619_855_899;
/// Area of each layer, `v`, for 128 layers.
const V: f64 = 9.912_563_035_262_17e-3;
/// Scale of the 25-bit signed value part of a word.
const M: f64 = (1u32 << 24) as f64;
/// Most words one Gaussian may take from the slow path before giving up.
pub(crate) const MAX_SLOW_WORDS: u32 = 64;

pub(crate) struct Tables {
    /// `|value| < k[i]` accepts at once.
    k: [u32; LAYERS],
    /// value → x scale of layer `i`.
    w: [f32; LAYERS],
    /// `exp(−x_i²/2)` at the layer edges.
    f: [f32; LAYERS],
}

/// The tables, computed on first use.
pub(crate) fn tables() -> &'static Tables {
    static TABLES: OnceLock<Tables> = OnceLock::new();
    TABLES.get_or_init(|| {
        let mut t = Tables { k: [0; LAYERS], w: [0.0; LAYERS], f: [0.0; LAYERS] };
        let pdf = |x: f64| (-0.5 * x * x).exp();
        let q = V / pdf(R);
        let (mut dn, mut tn) = (R, R);
        t.k[0] = ((R / q) * M) as u32;
        t.k[1] = 0;
        t.w[0] = (q / M) as f32;
        t.w[LAYERS - 1] = (R / M) as f32;
        t.f[0] = 1.0;
        t.f[LAYERS - 1] = pdf(R) as f32;
        for i in (1..LAYERS - 1).rev() {
            dn = (-2.0 * (V / dn + pdf(dn)).ln()).sqrt();
            t.k[i + 1] = ((dn / tn) * M) as u32;
            tn = dn;
            t.f[i] = pdf(dn) as f32;
            t.w[i] = (dn / M) as f32;
        }
        t
    })
}

/// A uniform in `(0, 1)` from 24 bits of a word.
#[inline]
fn open01(w: u32) -> f32 {
    ((w >> 8) as f32 + 0.5) * (1.0 / (1u32 << 24) as f32)
}

/// The Gaussian of one 32-bit word: bits 0–6 pick the layer, bits 7–31 are
/// a signed 25-bit value. Most words are accepted at once (98.8 %); the
/// others continue from `rng`, and after [`MAX_SLOW_WORDS`] words `None`
/// reports a generator that keeps being rejected.
#[inline]
pub(crate) fn normal<R: Rng + ?Sized>(t: &Tables, word: u32, rng: &mut R) -> Option<f32> {
    let i = (word & 127) as usize;
    let s = (word >> 7) as i32 - (1 << 24);
    if s.unsigned_abs() < t.k[i] {
        return Some(s as f32 * t.w[i]);
    }
    slow(t, word, rng)
}

#[cold]
fn slow<R: Rng + ?Sized>(t: &Tables, mut word: u32, rng: &mut R) -> Option<f32> {
    let mut budget = MAX_SLOW_WORDS;
    loop {
        let i = (word & 127) as usize;
        let s = (word >> 7) as i32 - (1 << 24);
        let x = s as f32 * t.w[i];
        if s.unsigned_abs() < t.k[i] {
            return Some(x);
        }
        if i == 0 {
            // The tail beyond r (Marsaglia 1964): x = −ln(U₁)/r, accepted
            // when −2 ln(U₂) ≥ x². It must loop here: restarting from a new
            // layer after a rejection would under-weight the tail.
            while budget >= 2 {
                budget -= 2;
                let x = -open01(rng.next_u32()).ln() / R as f32;
                let y = -open01(rng.next_u32()).ln();
                if y + y >= x * x {
                    let r = R as f32 + x;
                    return Some(if s > 0 { r } else { -r });
                }
            }
            return None;
        }
        // A point of the wedge of layer i, accepted under the curve.
        let f = t.f[i] + open01(rng.next_u32()) * (t.f[i - 1] - t.f[i]);
        if f < (-0.5 * x * x).exp() {
            return Some(x);
        }
        if budget < 2 {
            return None;
        }
        budget -= 2;
        word = rng.next_u32();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn layers_have_equal_area() {
        // Layer i ≥ 1 is the box of width x_i = w_i · M between heights f_i
        // and f_{i−1}; each has area v (the top one only up to the rounding
        // of r and v to 13 digits).
        let t = tables();
        for i in 1..LAYERS {
            let x = f64::from(t.w[i]) * M;
            let area = x * (f64::from(t.f[i - 1]) - f64::from(t.f[i]));
            assert!((area - V).abs() < 1e-4 * V, "layer {i}: area {area}, v {V}");
        }
        // The base strip: the rectangle r · f(r) plus the tail make v.
        let tail = 0.5 * libm_erfc(R / 2f64.sqrt()) * (2.0 * std::f64::consts::PI).sqrt();
        let base = R * f64::from(t.f[LAYERS - 1]) + tail;
        assert!((base - V).abs() < 1e-6, "base {base}");
        assert!(t.k[2..].iter().all(|&k| k > 0 && f64::from(k) < M));
    }

    /// erfc by its continued fraction, enough for x ≈ 2.4 to 1e-12.
    fn libm_erfc(x: f64) -> f64 {
        let mut f = 0.0;
        for k in (1..200).rev() {
            f = f64::from(k) * 0.5 / (x + f);
        }
        (-x * x).exp() / std::f64::consts::PI.sqrt() / (x + f)
    }

    #[test]
    fn matches_the_normal_cdf_and_its_tail() {
        use statrs::distribution::Normal;
        use statrs::stats_tests::NaNPolicy;
        use statrs::stats_tests::ks_test::{KSOneSampleAlternativeMethod, ks_onesample};
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(10);
        let t = tables();
        let xs: Vec<f64> = (0..200_000)
            .map(|_| {
                let w = rng.next_u32();
                f64::from(normal(t, w, &mut rng).unwrap())
            })
            .collect();
        // Beyond r the tail sampler runs: P(|x| > r) = 2 Φ(−r) = 5.7634e-4.
        let tail = xs.iter().filter(|x| x.abs() > R).count() as f64;
        let expected = 5.7634e-4 * xs.len() as f64;
        assert!((tail - expected).abs() < 5.0 * expected.sqrt(), "{tail} vs {expected}");
        let normal01 = Normal::new(0.0, 1.0).unwrap();
        let (_, p) =
            ks_onesample(xs, &normal01, KSOneSampleAlternativeMethod::TwoSidedAsymptotic, NaNPolicy::Error).unwrap();
        // One test at a fixed seed; a correct sampler fails it with
        // probability 1e-3 over seeds.
        assert!(p > 1e-3, "KS p = {p}");
    }

    #[test]
    fn moments_are_standard() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
        let t = tables();
        let n = 400_000;
        let (mut s1, mut s2, mut s4) = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..n {
            let w = rng.next_u32();
            let x = f64::from(normal(t, w, &mut rng).unwrap());
            s1 += x;
            s2 += x * x;
            s4 += x * x * x * x;
        }
        let nf = n as f64;
        // Standard errors: 1/√n, √2/√n, √96/√n; 5 sigma.
        assert!((s1 / nf).abs() < 5.0 / nf.sqrt());
        assert!((s2 / nf - 1.0).abs() < 5.0 * 2f64.sqrt() / nf.sqrt());
        assert!((s4 / nf - 3.0).abs() < 5.0 * 96f64.sqrt() / nf.sqrt());
    }
}

//! The hidden layers' activation: exact `tanh`, or a fast rational
//! approximation that vectorises.

use serde::{Deserialize, Serialize};

/// Which `tanh` the hidden layers use at evaluation.
///
/// Both are evaluated identically by [`crate::Rrf::eval`] and
/// [`crate::Rrf::eval_batch`] (bit for bit); only the function differs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Tanh {
    /// The platform's `tanhf` (correctly rounded or within 1 ulp on glibc):
    /// the reference, and what training uses. Scalar even in the batch
    /// kernel, so several times slower.
    Exact,
    /// [`fast_tanh`]: at most [`FAST_TANH_MAX_ABS_ERROR`] from `tanh` over all
    /// f32 inputs, and vectorised in the batch kernel.
    #[default]
    Fast,
}

/// Largest `|fast_tanh(x) − tanh(x)|` over every f32 `x`, measured against
/// f64 `tanh` by the exhaustive test `tests/tanh_exhaustive.rs` (attained
/// near `x = 5.83`, where the measured error is 4.102e-7). It is also the largest relative error, since it occurs
/// where `|tanh(x)|` is close to 1; near zero the relative error is below
/// 2e-7.
pub const FAST_TANH_MAX_ABS_ERROR: f64 = 4.11e-7;

/// Largest error of [`fast_tanh`] in units in the last place of the
/// correctly rounded result, over every f32 input.
pub const FAST_TANH_MAX_ULPS: u32 = 7;

/// Inputs are clamped to `±CLAMP`, where the rational below reaches 1 to f32
/// precision.
#[allow(clippy::excessive_precision)]
pub(crate) const CLAMP: f32 = 7.90531110763549805;
/// Below this magnitude `tanh(x)` rounds to `x` and the rational is skipped
/// (it would lose relative precision on subnormals).
pub(crate) const TINY: f32 = 4e-4;
/// Odd numerator coefficients, highest first (α13 … α1), as published in
/// Eigen (`generic_fast_tanh_float`); each rounds to the nearest f32.
#[allow(clippy::excessive_precision)]
pub(crate) const ALPHA: [f32; 7] = [
    -2.76076847742355e-16,
    2.00018790482477e-13,
    -8.60467152213735e-11,
    5.12229709037114e-08,
    1.48572235717979e-05,
    6.37261928875436e-04,
    4.89352455891786e-03,
];
/// Even denominator coefficients, highest first (β6 … β0).
#[allow(clippy::excessive_precision)]
pub(crate) const BETA: [f32; 4] =
    [1.19825839466702e-06, 1.18534705686654e-04, 2.26843463243900e-03, 4.89352518554385e-03];

/// A fast `tanh`: the [13/6] rational minimax approximation used by Eigen
/// and TensorFlow (`generic_fast_tanh_float`), evaluated by Horner's rule
/// with separate multiplies and adds.
///
/// Errors over all f32 inputs: see [`FAST_TANH_MAX_ABS_ERROR`] and
/// [`FAST_TANH_MAX_ULPS`]. It is odd (`fast_tanh(−x) == −fast_tanh(x)`
/// exactly), maps `±inf` to `±1`, and NaN to `−1` (the clamp sends NaN to the
/// lower bound), so it never returns NaN.
#[inline(always)]
#[must_use]
pub fn fast_tanh(x: f32) -> f32 {
    #[allow(clippy::manual_clamp)] // `clamp` passes NaN through; see above
    let c = x.max(-CLAMP).min(CLAMP);
    let x2 = c * c;
    let mut p = ALPHA[0];
    for &a in &ALPHA[1..] {
        p = p * x2 + a;
    }
    p *= c;
    let mut q = BETA[0];
    for &b in &BETA[1..] {
        q = q * x2 + b;
    }
    let r = p / q;
    if x.abs() < TINY { x } else { r }
}

impl Tanh {
    /// The activation of one value.
    #[inline(always)]
    #[must_use]
    pub fn apply(self, x: f32) -> f32 {
        match self {
            Tanh::Exact => x.tanh(),
            Tanh::Fast => fast_tanh(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_to_tanh_and_odd() {
        for i in -2000..=2000 {
            let x = i as f32 * 0.005;
            let err = (f64::from(fast_tanh(x)) - f64::from(x).tanh()).abs();
            assert!(err <= FAST_TANH_MAX_ABS_ERROR, "x = {x}: error {err:e}");
            assert_eq!(fast_tanh(-x), -fast_tanh(x));
        }
        assert_eq!(fast_tanh(f32::INFINITY), 1.0);
        assert_eq!(fast_tanh(f32::NEG_INFINITY), -1.0);
        assert_eq!(fast_tanh(f32::NAN), -1.0);
        assert_eq!(fast_tanh(1e-30), 1e-30);
        assert_eq!(fast_tanh(0.0).to_bits(), 0);
        assert_eq!(fast_tanh(-0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(Tanh::default(), Tanh::Fast);
        assert_eq!(Tanh::Exact.apply(0.5), 0.5f32.tanh());
    }
}

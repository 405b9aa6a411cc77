//! The hidden layers' activation: exact `tanh`, or a fast rational
//! approximation that vectorises.

use crate::arith::{self, Arithmetic, Madd, MaddFn};

/// Which `tanh` the hidden layers use at evaluation.
///
/// Both are evaluated identically by [`crate::Rrf::eval`] and
/// [`crate::Rrf::eval_batch`] (bit for bit); only the function differs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum Tanh {
    /// The platform's `tanhf` (`f32::tanh`; glibc's is within 2 ulp, so its bits depend on the C library):
    /// the reference, and what training uses. Scalar even in the batch
    /// kernel, so several times slower.
    Exact,
    /// [`fast_tanh`]: at most [`FAST_TANH_MAX_ABS_ERROR`] from `tanh` over all
    /// f32 inputs, and vectorised in the batch kernel.
    #[default]
    Fast,
}

/// Largest `|fast_tanh(x) − tanh(x)|` over every f32 `x` and both
/// [`Arithmetic`]s, measured against f64 `tanh` by the exhaustive test
/// `tests/tanh_exhaustive.rs`: 5.643e-7 near `x = 4.20` with separate
/// multiplies and adds, 5.170e-7 near `x = 7.72` fused. Where `|tanh(x)|`
/// is close to 1 it is also the relative error; for small `x` see
/// [`FAST_TANH_MAX_ULPS`].
pub const FAST_TANH_MAX_ABS_ERROR: f64 = 5.65e-7;

/// Largest error of [`fast_tanh`] in units in the last place of the
/// correctly rounded result, over every f32 input and both
/// [`Arithmetic`]s (9 separate, 8 fused), so a relative error of at most
/// `9 · 2⁻²³ ≈ 1.1e-6` wherever the result is a normal number.
pub const FAST_TANH_MAX_ULPS: u32 = 9;

/// Inputs are clamped to `±CLAMP`, the end of the interval the rational was
/// fitted on; there it is within the error bound of 1.
pub(crate) const CLAMP: f32 = 8.0;
/// Numerator coefficients in `t = x²`, highest first (p₄ … p₁, then
/// p₀ = 1): `tanh(x) ≈ x·P(t)/Q(t)`.
#[allow(clippy::excessive_precision)]
pub(crate) const ALPHA: [f32; 5] =
    [-6.029100273517736e-09, 7.098877729148523e-06, 2.6878954133505726e-03, 1.2703956500468425e-01, 1.0];
/// Denominator coefficients in `t`, highest first (q₃ … q₁, then q₀ = 1).
#[allow(clippy::excessive_precision)]
pub(crate) const BETA: [f32; 4] = [1.9565332841668787e-04, 2.281405335494627e-02, 4.603712476041981e-01, 1.0];

/// A fast `tanh`: `x·P(x²)/Q(x²)` with `P` of degree 4 and `Q` of degree 3
/// (a [9/6] rational), the minimax approximation of `tanh` on `[−8, 8]`
/// in absolute error with `P(0) = Q(0) = 1` and the value at ±8 held
/// within the bound of ±1, fitted by differential-correction linear
/// programming (Cheney and Loeb, 1961; `tools/tanh/fit.py`), evaluated by
/// Horner's rule in `arithmetic` (the model's: [`crate::EvalOptions`]).
///
/// Errors over all f32 inputs: see [`FAST_TANH_MAX_ABS_ERROR`] and
/// [`FAST_TANH_MAX_ULPS`]. It is odd (`fast_tanh(−x) == −fast_tanh(x)`
/// exactly), maps `±inf` to `±tanh(8)` rounded (within the bound of ±1),
/// NaN to the value at −8 (the clamp sends NaN to the lower bound), so it
/// never returns NaN; tiny and subnormal `x` give `x` exactly (`x²`
/// vanishes against the constant terms 1).
///
/// Fewer terms than Eigen's [13/6] rational (`generic_fast_tanh_float`):
/// the batch kernel is bound by its multiply-add pipes, of which the
/// activation takes a third (`docs/experiments.md`).
#[must_use]
pub fn fast_tanh(x: f32, arithmetic: Arithmetic) -> f32 {
    struct F(f32);
    impl MaddFn<f32> for F {
        #[inline(always)]
        fn call<M: Madd>(self) -> f32 {
            fast_tanh_in::<M>(self.0)
        }
    }
    arith::with(arithmetic, F(x))
}

/// [`fast_tanh`] with the arithmetic as a type.
#[inline(always)]
pub(crate) fn fast_tanh_in<M: Madd>(x: f32) -> f32 {
    #[allow(clippy::manual_clamp)] // `clamp` passes NaN through; see above
    let c = x.max(-CLAMP).min(CLAMP);
    let t = c * c;
    let mut p = ALPHA[0];
    for &a in &ALPHA[1..] {
        p = M::s(p, t, a);
    }
    let mut q = BETA[0];
    for &b in &BETA[1..] {
        q = M::s(q, t, b);
    }
    (c * p) / q
}

impl Tanh {
    /// The activation of one value, in `arithmetic`.
    #[inline]
    #[must_use]
    pub fn apply(self, x: f32, arithmetic: Arithmetic) -> f32 {
        match self {
            Tanh::Exact => x.tanh(),
            Tanh::Fast => fast_tanh(x, arithmetic),
        }
    }

    /// [`Tanh::apply`] with the arithmetic as a type.
    #[inline(always)]
    pub(crate) fn apply_in<M: Madd>(self, x: f32) -> f32 {
        match self {
            Tanh::Exact => x.tanh(),
            Tanh::Fast => fast_tanh_in::<M>(x),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_to_tanh_and_odd() {
        for a in [Arithmetic::Fused, Arithmetic::Separate] {
            for i in -2000..=2000 {
                let x = i as f32 * 0.005;
                let err = (f64::from(fast_tanh(x, a)) - f64::from(x).tanh()).abs();
                assert!(err <= FAST_TANH_MAX_ABS_ERROR, "x = {x}: error {err:e}");
                assert_eq!(fast_tanh(-x, a), -fast_tanh(x, a));
            }
            let top = fast_tanh(f32::INFINITY, a);
            assert!((1.0 - f64::from(top)) <= FAST_TANH_MAX_ABS_ERROR, "{a:?}: {top}");
            assert_eq!(top, fast_tanh(CLAMP, a));
            assert_eq!(fast_tanh(f32::NEG_INFINITY, a), -top);
            assert_eq!(fast_tanh(f32::NAN, a), -top);
            for x in [1e-30f32, 1e-40, 3e-4, -2e-38] {
                assert_eq!(fast_tanh(x, a), x, "{a:?}");
            }
            assert_eq!(fast_tanh(0.0, a).to_bits(), 0);
            assert_eq!(fast_tanh(-0.0, a).to_bits(), (-0.0f32).to_bits());
            assert_eq!(Tanh::Exact.apply(0.5, a), 0.5f32.tanh());
            assert_eq!(Tanh::Fast.apply(0.5, a), fast_tanh(0.5, a));
        }
        assert_eq!(Tanh::default(), Tanh::Fast);
    }
}

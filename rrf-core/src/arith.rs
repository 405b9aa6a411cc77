//! How the evaluators round a multiply-add: fused (one rounding, IEEE 754
//! `fusedMultiplyAdd`) or as a separate multiply and add (two roundings).
//!
//! Both are exactly specified by IEEE 754, so a given choice gives the same
//! bits on every instruction set and every CPU; [`crate::Rrf::eval`] and
//! [`crate::Rrf::eval_batch`] always make the same choice, which is what
//! their bit-for-bit agreement rests on. Fused is the default where the CPU
//! does it in hardware (x86-64 with FMA3, AArch64): it is faster (one
//! instruction instead of two, see [`Arithmetic`]) and slightly more
//! accurate. Elsewhere `f32::mul_add` would be a software routine, so
//! the default there is separate.

#![allow(unsafe_code)]

use crate::simd::F32x16;

/// How multiply-adds are rounded by every evaluator of a model (a setting
/// of [`crate::Rrf`], like [`crate::Tanh`]). Fused is the faster where the
/// CPU has FMA (`docs/experiments.md` has the measurement).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Arithmetic {
    /// `a·b + c` rounded once (`f32::mul_add`). Identical bits on every CPU;
    /// fast where the CPU has fused multiply-add ([`Arithmetic::native`]),
    /// a software routine (correct, several times slower) elsewhere.
    Fused,
    /// `a·b` rounded, then `+ c` rounded. Identical bits on every CPU and
    /// fast everywhere, but slower than `Fused` where FMA exists.
    Separate,
}

impl Arithmetic {
    /// `Fused` where the CPU has hardware fused multiply-add (x86-64 with
    /// FMA3, detected at run time; every AArch64), `Separate` elsewhere. The
    /// default of every model.
    #[must_use]
    pub fn native() -> Arithmetic {
        if hardware_fma() { Arithmetic::Fused } else { Arithmetic::Separate }
    }

    /// `a·b + c` in this arithmetic: the scalar operation every evaluator
    /// uses, for code that transcribes the evaluation (tests, other
    /// back ends).
    #[inline]
    #[must_use]
    pub fn mul_add(self, a: f32, b: f32, c: f32) -> f32 {
        match self {
            Arithmetic::Fused => a.mul_add(b, c),
            Arithmetic::Separate => a * b + c,
        }
    }
}

impl Default for Arithmetic {
    fn default() -> Self {
        Arithmetic::native()
    }
}

/// Whether this CPU fuses multiply-adds in hardware.
#[must_use]
pub(crate) fn hardware_fma() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(target_arch = "aarch64")]
    {
        true
    }
    #[cfg(not(any(target_arch = "x86_64", target_arch = "aarch64")))]
    {
        cfg!(target_feature = "fma")
    }
}

/// The rounding of a multiply-add as a type, so that the scalar and SIMD
/// evaluators are compiled once per arithmetic with no branch inside.
pub(crate) trait Madd {
    /// Whether this is [`Arithmetic::Fused`].
    const FUSED: bool;
    /// `a·b + c`, scalar.
    fn s(a: f32, b: f32, c: f32) -> f32;
    /// `a·b + c`, lane by lane.
    fn v<V: F32x16>(a: V, b: V, c: V) -> V;
}

/// [`Arithmetic::Fused`].
pub(crate) struct Fused;
/// [`Arithmetic::Separate`].
pub(crate) struct Separate;

impl Madd for Fused {
    const FUSED: bool = true;
    #[inline(always)]
    fn s(a: f32, b: f32, c: f32) -> f32 {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn v<V: F32x16>(a: V, b: V, c: V) -> V {
        a.fma(b, c)
    }
}

impl Madd for Separate {
    const FUSED: bool = false;
    #[inline(always)]
    fn s(a: f32, b: f32, c: f32) -> f32 {
        a * b + c
    }
    #[inline(always)]
    fn v<V: F32x16>(a: V, b: V, c: V) -> V {
        a.mul(b).add(c)
    }
}

/// Runs `f` with the arithmetic `a` as a type: for `Fused` on an x86-64 CPU
/// with FMA3 inside a function compiled with it, so that `f32::mul_add`
/// becomes one instruction instead of a call to the C library's `fmaf`.
#[inline(always)]
pub(crate) fn with<R>(a: Arithmetic, f: impl MaddFn<R>) -> R {
    match a {
        Arithmetic::Separate => f.call::<Separate>(),
        Arithmetic::Fused => {
            #[cfg(target_arch = "x86_64")]
            if hardware_fma() {
                // SAFETY: FMA3 was detected at run time.
                return unsafe { fused_with_fma3(f) };
            }
            f.call::<Fused>()
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn fused_with_fma3<R>(f: impl MaddFn<R>) -> R {
    f.call::<Fused>()
}

/// A computation generic over the arithmetic, for [`with`].
pub(crate) trait MaddFn<R> {
    /// Runs with arithmetic `M`; implementations are `#[inline(always)]`.
    fn call<M: Madd>(self) -> R;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fused_rounds_once_and_separate_twice() {
        // (1 + 2⁻²³)·(1 − 2⁻²³) − 1 = −2⁻⁴⁶ exactly; the product alone rounds to 1.
        let (a, b) = (1.0 + f32::EPSILON, 1.0 - f32::EPSILON);
        assert_eq!(Arithmetic::Fused.mul_add(a, b, -1.0), -(2.0f32.powi(-46)));
        assert_eq!(Arithmetic::Separate.mul_add(a, b, -1.0), 0.0);
        assert_eq!(Fused::s(a, b, -1.0), Arithmetic::Fused.mul_add(a, b, -1.0));
        assert_eq!(Separate::s(a, b, -1.0), 0.0);
        assert_eq!(Arithmetic::default(), Arithmetic::native());
    }
}

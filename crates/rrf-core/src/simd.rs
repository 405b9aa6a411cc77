//! Sixteen f32 lanes as one value, for the batch kernel, with an
//! implementation per instruction set: AVX-512 (one `__m512`), AVX2 (two
//! `__m256`), SSE2 (four `__m128`, the x86-64 baseline) and portable arrays.
//!
//! Every operation is the IEEE operation of the scalar code, lane by lane,
//! so a kernel written once over [`F32x16`] gives the same bits on every
//! instruction set and the same bits as the scalar path. In particular no
//! fused multiply-add is used (it rounds once instead of twice), and `max`
//! / `min` follow the scalar `f32::max(x, c)` / `f32::min(x, c)` for a NaN
//! `x` and a constant `c`: they return `c`.
//!
//! Hand-written rather than through a SIMD crate (`pulp`, `wide`) because
//! those choices, exact operation order and the NaN behaviour of `max`/`min`,
//! are what the bit-for-bit guarantee rests on; the whole layer is small.

#![allow(unsafe_code)]

/// Number of lanes.
pub(crate) const W: usize = 16;

/// Sixteen f32 lanes.
///
/// # Safety
/// Implementations for an instruction set may only be used inside
/// functions compiled with that instruction set enabled, on a CPU that has
/// it; [`crate::kernel`] guarantees this by runtime detection.
pub(crate) trait F32x16: Copy {
    fn splat(x: f32) -> Self;
    fn load(x: &[f32; W]) -> Self;
    fn store(self, out: &mut [f32; W]);
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
    /// `f32::max(self, c)` per lane: `c` where `self` is NaN.
    fn max_c(self, c: Self) -> Self;
    /// `f32::min(self, c)` per lane: `c` where `self` is NaN.
    fn min_c(self, c: Self) -> Self;
    /// `self` where `|self| < t`, otherwise `other`.
    fn select_tiny(self, t: Self, other: Self) -> Self;
}

/// Portable lanes: plain arrays, what the compiler makes of them.
#[derive(Clone, Copy)]
pub(crate) struct Portable([f32; W]);

impl Portable {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(f32, f32) -> f32) -> Self {
        let mut r = [0.0; W];
        for ((r, a), b) in r.iter_mut().zip(self.0).zip(o.0) {
            *r = f(a, b);
        }
        Portable(r)
    }
}

impl F32x16 for Portable {
    #[inline(always)]
    fn splat(x: f32) -> Self {
        Portable([x; W])
    }
    #[inline(always)]
    fn load(x: &[f32; W]) -> Self {
        Portable(*x)
    }
    #[inline(always)]
    fn store(self, out: &mut [f32; W]) {
        *out = self.0;
    }
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| a * b)
    }
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| a / b)
    }
    #[inline(always)]
    fn max_c(self, c: Self) -> Self {
        self.zip(c, f32::max)
    }
    #[inline(always)]
    fn min_c(self, c: Self) -> Self {
        self.zip(c, f32::min)
    }
    #[inline(always)]
    fn select_tiny(self, t: Self, other: Self) -> Self {
        let mut r = other.0;
        for ((r, x), t) in r.iter_mut().zip(self.0).zip(t.0) {
            if x.abs() < t {
                *r = x;
            }
        }
        Portable(r)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    //! The x86-64 implementations. `_mm*_max_ps(a, b)` returns `b` when
    //! either operand is NaN, which is the scalar `a.max(b)` for a NaN `a`
    //! and a non-NaN constant `b`.

    use std::arch::x86_64::*;

    use super::{F32x16, W};

    /// Four SSE2 registers (always available on x86-64).
    #[derive(Clone, Copy)]
    pub(crate) struct Sse2(__m128, __m128, __m128, __m128);

    /// Two AVX registers; used only where AVX2 was detected.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(__m256, __m256);

    /// One AVX-512 register; used only where AVX-512F was detected.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(__m512);

    // The registers are named fields, not arrays built with closures, so
    // that every operation inlines into straight-line code in registers.
    macro_rules! lanes_impl {
        ($t:ident, $step:literal, [$($i:tt),+], $loadu:ident, $storeu:ident, $set1:ident, $add:ident, $sub:ident,
         $mul:ident, $div:ident, $max:ident, $min:ident, $and:ident, $cmplt:expr, $blendv:expr, $abs_mask:expr) => {
            impl F32x16 for $t {
                #[inline(always)]
                fn splat(x: f32) -> Self {
                    // SAFETY: the instruction set is enabled in every caller (module docs).
                    unsafe {
                        let v = $set1(x);
                        $t($({ let _ = $i; v }),+)
                    }
                }
                #[inline(always)]
                fn load(x: &[f32; W]) -> Self {
                    // SAFETY: each pointer covers $step of the array's 16 floats; unaligned loads.
                    unsafe { $t($($loadu(x.as_ptr().add($i * $step))),+) }
                }
                #[inline(always)]
                fn store(self, out: &mut [f32; W]) {
                    // SAFETY: as in `load`.
                    unsafe { $($storeu(out.as_mut_ptr().add($i * $step), self.$i);)+ }
                }
                #[inline(always)]
                fn add(self, o: Self) -> Self {
                    // SAFETY: instruction set enabled in every caller.
                    unsafe { $t($($add(self.$i, o.$i)),+) }
                }
                #[inline(always)]
                fn sub(self, o: Self) -> Self {
                    // SAFETY: as above.
                    unsafe { $t($($sub(self.$i, o.$i)),+) }
                }
                #[inline(always)]
                fn mul(self, o: Self) -> Self {
                    // SAFETY: as above.
                    unsafe { $t($($mul(self.$i, o.$i)),+) }
                }
                #[inline(always)]
                fn div(self, o: Self) -> Self {
                    // SAFETY: as above.
                    unsafe { $t($($div(self.$i, o.$i)),+) }
                }
                #[inline(always)]
                fn max_c(self, c: Self) -> Self {
                    // SAFETY: as above.
                    unsafe { $t($($max(self.$i, c.$i)),+) }
                }
                #[inline(always)]
                fn min_c(self, c: Self) -> Self {
                    // SAFETY: as above.
                    unsafe { $t($($min(self.$i, c.$i)),+) }
                }
                #[inline(always)]
                fn select_tiny(self, t: Self, other: Self) -> Self {
                    // SAFETY: as above.
                    unsafe {
                        let mask = $abs_mask;
                        $t($({
                            let tiny = $cmplt($and(self.$i, mask), t.$i);
                            $blendv(other.$i, self.$i, tiny)
                        }),+)
                    }
                }
            }
        };
    }

    lanes_impl!(
        Sse2,
        4,
        [0, 1, 2, 3],
        _mm_loadu_ps,
        _mm_storeu_ps,
        _mm_set1_ps,
        _mm_add_ps,
        _mm_sub_ps,
        _mm_mul_ps,
        _mm_div_ps,
        _mm_max_ps,
        _mm_min_ps,
        _mm_and_ps,
        _mm_cmplt_ps,
        // SSE2 has no blend: (mask & b) | (!mask & a).
        |a, b, m| _mm_or_ps(_mm_and_ps(m, b), _mm_andnot_ps(m, a)),
        _mm_castsi128_ps(_mm_set1_epi32(0x7fff_ffff))
    );

    lanes_impl!(
        Avx2,
        8,
        [0, 1],
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_set1_ps,
        _mm256_add_ps,
        _mm256_sub_ps,
        _mm256_mul_ps,
        _mm256_div_ps,
        _mm256_max_ps,
        _mm256_min_ps,
        _mm256_and_ps,
        |a, b| _mm256_cmp_ps::<_CMP_LT_OQ>(a, b),
        |a, b, m| _mm256_blendv_ps(a, b, m),
        _mm256_castsi256_ps(_mm256_set1_epi32(0x7fff_ffff))
    );

    impl F32x16 for Avx512 {
        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: AVX-512F is enabled in every caller (module docs).
            unsafe { Avx512(_mm512_set1_ps(x)) }
        }
        #[inline(always)]
        fn load(x: &[f32; W]) -> Self {
            // SAFETY: the pointer covers the 16 floats; unaligned load.
            unsafe { Avx512(_mm512_loadu_ps(x.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, out: &mut [f32; W]) {
            // SAFETY: as in `load`.
            unsafe { _mm512_storeu_ps(out.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: as above.
            unsafe { Avx512(_mm512_add_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: as above.
            unsafe { Avx512(_mm512_sub_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: as above.
            unsafe { Avx512(_mm512_mul_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            // SAFETY: as above.
            unsafe { Avx512(_mm512_div_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn max_c(self, c: Self) -> Self {
            // SAFETY: as above. `_mm512_max_ps` returns the second operand for NaN.
            unsafe { Avx512(_mm512_max_ps(self.0, c.0)) }
        }
        #[inline(always)]
        fn min_c(self, c: Self) -> Self {
            // SAFETY: as above.
            unsafe { Avx512(_mm512_min_ps(self.0, c.0)) }
        }
        #[inline(always)]
        fn select_tiny(self, t: Self, other: Self) -> Self {
            // SAFETY: as above.
            unsafe {
                let abs = _mm512_abs_ps(self.0);
                let tiny = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(abs, t.0);
                Avx512(_mm512_mask_blend_ps(tiny, other.0, self.0))
            }
        }
    }
}

//! Sixteen f32 lanes as one value, for the batch kernel, with an
//! implementation per instruction set: AVX-512 (one `__m512`), AVX2 (two
//! `__m256`), SSE2 (four `__m128`, the x86-64 baseline), NEON (four
//! `float32x4_t`, AArch64) and portable arrays.
//!
//! Every operation is the IEEE operation of the scalar code, lane by lane,
//! so a kernel written once over [`F32x16`] gives the same bits on every
//! instruction set and the same bits as the scalar path. In particular
//! [`F32x16::fma`] is always the IEEE fused multiply-add (one rounding,
//! `f32::mul_add`) and `mul` then `add` always two roundings, and `max`
//! / `min` follow the scalar `f32::max(x, c)` / `f32::min(x, c)` for a NaN
//! `x` and a constant `c`: they return `c`.
//!
//! Hand-written rather than through a SIMD crate (`pulp`, `wide`) because
//! those choices, exact operation order and the NaN behaviour of `max`/`min`,
//! are what the bit-for-bit guarantee rests on; the whole layer is small.

#![allow(unsafe_code)]

use glam::Vec3;

/// Number of lanes.
pub(crate) const W: usize = 16;

/// Sixteen f32 lanes.
///
/// # Safety
/// Implementations for an instruction set may only be used inside
/// functions compiled with that instruction set enabled, on a CPU that has
/// it; [`crate::kernel`] guarantees this by runtime detection.
pub(crate) trait F32x16: Copy {
    /// Outputs per layer tile (10 or 5): their accumulators, an input and a
    /// broadcast weight must fit the 16 lanes' registers (10 in AVX-512's
    /// 32, 5 in AVX2's 16; 5 also measured faster on SSE2 and portable).
    const TILE: usize;
    fn splat(x: f32) -> Self;
    fn load(x: &[f32; W]) -> Self;
    fn store(self, out: &mut [f32; W]);
    fn add(self, o: Self) -> Self;
    fn sub(self, o: Self) -> Self;
    fn mul(self, o: Self) -> Self;
    fn div(self, o: Self) -> Self;
    /// `self·b + c` rounded once, lane by lane (`f32::mul_add`).
    fn fma(self, b: Self, c: Self) -> Self;
    /// `f32::max(self, c)` per lane: `c` where `self` is NaN.
    fn max_c(self, c: Self) -> Self;
    /// `f32::min(self, c)` per lane: `c` where `self` is NaN.
    fn min_c(self, c: Self) -> Self;
    /// Stores three channels as 16 consecutive `Vec3`s: `out[l] = (r[l],
    /// g[l], b[l])`.
    #[inline(always)]
    fn store_rgb(r: Self, g: Self, b: Self, out: &mut [Vec3; W]) {
        let (mut x, mut y, mut z) = ([0.0; W], [0.0; W], [0.0; W]);
        r.store(&mut x);
        g.store(&mut y);
        b.store(&mut z);
        for (l, o) in out.iter_mut().enumerate() {
            *o = Vec3::new(x[l], y[l], z[l]);
        }
    }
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
    const TILE: usize = 5;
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
    fn fma(self, b: Self, c: Self) -> Self {
        let mut r = [0.0; W];
        for (((r, a), b), c) in r.iter_mut().zip(self.0).zip(b.0).zip(c.0) {
            *r = a.mul_add(b, c);
        }
        Portable(r)
    }
    #[inline(always)]
    fn max_c(self, c: Self) -> Self {
        self.zip(c, f32::max)
    }
    #[inline(always)]
    fn min_c(self, c: Self) -> Self {
        self.zip(c, f32::min)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) mod x86 {
    //! The x86-64 implementations. `_mm*_max_ps(a, b)` returns `b` when
    //! either operand is NaN, which is the scalar `a.max(b)` for a NaN `a`
    //! and a non-NaN constant `b`.

    use std::arch::x86_64::*;

    use glam::Vec3;

    use super::{F32x16, W};

    // `store_rgb` writes `Vec3`s as floats: glam's `Vec3` is `#[repr(C)]`
    // `{ x, y, z }` of `f32`.
    const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

    /// For output vector `v` of `store_rgb`, element `e` is channel
    /// `(16v + e) % 3` of sample `(16v + e) / 3`: indices into `r ‖ g` (red
    /// `i`, green `16 + i`) and, where the channel is blue, into `b`.
    const fn rgb_indices(v: usize) -> ([i32; W], [i32; W], u16) {
        let (mut rg, mut bl, mut mask) = ([0i32; W], [0i32; W], 0u16);
        let mut e = 0;
        while e < W {
            let p = 16 * v + e;
            let (i, c) = ((p / 3) as i32, p % 3);
            match c {
                0 => rg[e] = i,
                1 => rg[e] = 16 + i,
                _ => {
                    bl[e] = i;
                    mask |= 1 << e;
                }
            }
            e += 1;
        }
        (rg, bl, mask)
    }
    const RGB: [([i32; W], [i32; W], u16); 3] = [rgb_indices(0), rgb_indices(1), rgb_indices(2)];

    /// Four SSE2 registers (always available on x86-64).
    #[derive(Clone, Copy)]
    pub(crate) struct Sse2(__m128, __m128, __m128, __m128);

    /// Two AVX registers; used only where AVX2 and FMA3 were detected.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx2(__m256, __m256);

    /// One AVX-512 register; used only where AVX-512F was detected.
    #[derive(Clone, Copy)]
    pub(crate) struct Avx512(__m512);

    // The registers are named fields, not arrays built with closures, so
    // that every operation inlines into straight-line code in registers.
    macro_rules! lanes_impl {
        ($t:ident, $tile:literal, $step:literal, [$($i:tt),+], $loadu:ident, $storeu:ident, $set1:ident, $add:ident, $sub:ident,
         $mul:ident, $div:ident, $fma:expr, $max:ident, $min:ident $(, { $($extra:tt)* })?) => {
            impl F32x16 for $t {
                const TILE: usize = $tile;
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
                fn fma(self, b: Self, c: Self) -> Self {
                    // SAFETY: as above (the AVX2 lanes are only used where FMA3 was detected too).
                    unsafe { $t($($fma(self.$i, b.$i, c.$i)),+) }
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
                $($($extra)*)?
            }
        };
    }

    lanes_impl!(
        Sse2,
        5,
        4,
        [0, 1, 2, 3],
        _mm_loadu_ps,
        _mm_storeu_ps,
        _mm_set1_ps,
        _mm_add_ps,
        _mm_sub_ps,
        _mm_mul_ps,
        _mm_div_ps,
        // FMA3 has 128-bit forms, but the SSE2 lanes also run on CPUs without
        // it: the fused multiply-add is `f32::mul_add` per lane, which the
        // compiler turns into FMA instructions where the caller enables FMA3
        // (`kernel::dispatch`) and into the C library's `fmaf` elsewhere.
        |a: __m128, b: __m128, c: __m128| {
            let (mut x, mut y, mut z) = ([0.0f32; 4], [0.0f32; 4], [0.0f32; 4]);
            _mm_storeu_ps(x.as_mut_ptr(), a);
            _mm_storeu_ps(y.as_mut_ptr(), b);
            _mm_storeu_ps(z.as_mut_ptr(), c);
            for ((x, y), z) in x.iter_mut().zip(y).zip(z) {
                *x = x.mul_add(y, z);
            }
            _mm_loadu_ps(x.as_ptr())
        },
        _mm_max_ps,
        _mm_min_ps
    );

    lanes_impl!(
        Avx2,
        5,
        8,
        [0, 1],
        _mm256_loadu_ps,
        _mm256_storeu_ps,
        _mm256_set1_ps,
        _mm256_add_ps,
        _mm256_sub_ps,
        _mm256_mul_ps,
        _mm256_div_ps,
        _mm256_fmadd_ps,
        _mm256_max_ps,
        _mm256_min_ps,
        {
            #[inline(always)]
            fn store_rgb(r: Self, g: Self, b: Self, out: &mut [Vec3; W]) {
                // Three permutes and two blends per 8 floats instead of 48
                // scalar moves (as the AVX-512 `store_rgb`).
                // SAFETY: AVX2 is enabled in every caller; `out` is 16 `Vec3`s
                // = 48 contiguous f32 (checked above), written by six unaligned
                // 8-float stores.
                unsafe {
                    let dst = out.as_mut_ptr().cast::<f32>();
                    for (h, (r, g, b)) in [(r.0, g.0, b.0), (r.1, g.1, b.1)].into_iter().enumerate() {
                        macro_rules! vector {
                            ($v:literal) => {{
                                let (ir, ig, ib) = &RGB8[$v];
                                let pr = _mm256_permutevar8x32_ps(r, _mm256_loadu_si256(ir.as_ptr().cast()));
                                let pg = _mm256_permutevar8x32_ps(g, _mm256_loadu_si256(ig.as_ptr().cast()));
                                let pb = _mm256_permutevar8x32_ps(b, _mm256_loadu_si256(ib.as_ptr().cast()));
                                let x = _mm256_blend_ps::<{ rgb8_mask($v, 1) }>(pr, pg);
                                let x = _mm256_blend_ps::<{ rgb8_mask($v, 2) }>(x, pb);
                                _mm256_storeu_ps(dst.add(24 * h + 8 * $v), x);
                            }};
                        }
                        vector!(0);
                        vector!(1);
                        vector!(2);
                    }
                }
            }
        }
    );

    /// Output vector `v` (of three per 8 samples) of the AVX2 `store_rgb`:
    /// element `e` is channel `(8v + e) % 3` of sample `(8v + e) / 3`; the
    /// permute indices that bring that sample to `e` in each channel.
    const fn rgb8_indices(v: usize) -> ([i32; 8], [i32; 8], [i32; 8]) {
        let mut idx = [[0i32; 8]; 3];
        let mut e = 0;
        while e < 8 {
            let p = 8 * v + e;
            idx[p % 3][e] = (p / 3) as i32;
            e += 1;
        }
        (idx[0], idx[1], idx[2])
    }
    const RGB8: [([i32; 8], [i32; 8], [i32; 8]); 3] = [rgb8_indices(0), rgb8_indices(1), rgb8_indices(2)];

    /// The elements of output vector `v` that hold channel `c`, as a blend mask.
    const fn rgb8_mask(v: usize, c: usize) -> i32 {
        let (mut mask, mut e) = (0, 0);
        while e < 8 {
            if (8 * v + e) % 3 == c {
                mask |= 1 << e;
            }
            e += 1;
        }
        mask
    }

    impl F32x16 for Avx512 {
        const TILE: usize = 10;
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
        fn fma(self, b: Self, c: Self) -> Self {
            // SAFETY: as above (AVX-512F has the fused multiply-add).
            unsafe { Avx512(_mm512_fmadd_ps(self.0, b.0, c.0)) }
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
        fn store_rgb(r: Self, g: Self, b: Self, out: &mut [Vec3; W]) {
            // Two permutes per 16 floats instead of 48 scalar moves.
            // SAFETY: as above; `out` is 16 `Vec3`s = 48 contiguous f32
            // (checked above), written by three unaligned 16-float stores.
            unsafe {
                let dst = out.as_mut_ptr().cast::<f32>();
                for (v, (rg, bl, mask)) in RGB.iter().enumerate() {
                    let rg = _mm512_loadu_si512(rg.as_ptr().cast());
                    let bl = _mm512_loadu_si512(bl.as_ptr().cast());
                    let x = _mm512_permutex2var_ps(r.0, rg, g.0);
                    let x = _mm512_mask_permutexvar_ps(x, *mask, bl, b.0);
                    _mm512_storeu_ps(dst.add(16 * v), x);
                }
            }
        }
    }
}

#[cfg(target_arch = "aarch64")]
pub(crate) mod arm {
    //! The AArch64 implementation: Advanced SIMD (NEON), part of every
    //! AArch64 CPU, so it needs no runtime detection. `vfmaq_f32` is the
    //! fused multiply-add (one rounding), and `vmaxnmq_f32`/`vminnmq_f32`
    //! are IEEE 754 maxNum/minNum, which return the non-NaN operand: the
    //! scalar `f32::max`/`f32::min`, which compile to the same `fmaxnm`/
    //! `fminnm` on AArch64.

    use std::arch::aarch64::*;

    use glam::Vec3;

    use super::{F32x16, W};

    // `store_rgb` writes `Vec3`s as floats: glam's `Vec3` is `#[repr(C)]`
    // `{ x, y, z }` of `f32` (on AArch64 too; only `Vec3A` is a SIMD type).
    const _: () = assert!(std::mem::size_of::<Vec3>() == 12 && std::mem::align_of::<Vec3>() == 4);

    /// Four 128-bit NEON registers (every AArch64 CPU).
    #[derive(Clone, Copy)]
    pub(crate) struct Neon(float32x4_t, float32x4_t, float32x4_t, float32x4_t);

    impl Neon {
        /// `f` on each of the four registers.
        #[inline(always)]
        fn map2(self, o: Self, f: impl Fn(float32x4_t, float32x4_t) -> float32x4_t) -> Self {
            Neon(f(self.0, o.0), f(self.1, o.1), f(self.2, o.2), f(self.3, o.3))
        }
    }

    impl F32x16 for Neon {
        // Five accumulators of four registers, an input (four) and a
        // broadcast weight take 25 of the 32 NEON registers; ten
        // accumulators' 40 would not. (Chosen by that count, not measured:
        // there was no AArch64 machine.)
        const TILE: usize = 5;
        #[inline(always)]
        fn splat(x: f32) -> Self {
            // SAFETY: NEON is a baseline feature of every AArch64 target
            // (module docs); this and the arithmetic below touch no memory.
            let v = unsafe { vdupq_n_f32(x) };
            Neon(v, v, v, v)
        }
        #[inline(always)]
        fn load(x: &[f32; W]) -> Self {
            let p = x.as_ptr();
            // SAFETY: NEON as in `splat`; each pointer covers 4 of the
            // array's 16 floats, and `vld1q_f32` needs only f32 alignment.
            unsafe { Neon(vld1q_f32(p), vld1q_f32(p.add(4)), vld1q_f32(p.add(8)), vld1q_f32(p.add(12))) }
        }
        #[inline(always)]
        fn store(self, out: &mut [f32; W]) {
            let p = out.as_mut_ptr();
            // SAFETY: as in `load`.
            unsafe {
                vst1q_f32(p, self.0);
                vst1q_f32(p.add(4), self.1);
                vst1q_f32(p.add(8), self.2);
                vst1q_f32(p.add(12), self.3);
            }
        }
        #[inline(always)]
        fn add(self, o: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(o, |a, b| unsafe { vaddq_f32(a, b) })
        }
        #[inline(always)]
        fn sub(self, o: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(o, |a, b| unsafe { vsubq_f32(a, b) })
        }
        #[inline(always)]
        fn mul(self, o: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(o, |a, b| unsafe { vmulq_f32(a, b) })
        }
        #[inline(always)]
        fn div(self, o: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(o, |a, b| unsafe { vdivq_f32(a, b) })
        }
        #[inline(always)]
        fn fma(self, b: Self, c: Self) -> Self {
            // `vfmaq_f32(c, a, b)` = c + a·b, rounded once.
            // SAFETY: as in `splat`.
            let f = |a, b, c| unsafe { vfmaq_f32(c, a, b) };
            Neon(f(self.0, b.0, c.0), f(self.1, b.1, c.1), f(self.2, b.2, c.2), f(self.3, b.3, c.3))
        }
        #[inline(always)]
        fn max_c(self, c: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(c, |a, b| unsafe { vmaxnmq_f32(a, b) })
        }
        #[inline(always)]
        fn min_c(self, c: Self) -> Self {
            // SAFETY: as in `splat`.
            self.map2(c, |a, b| unsafe { vminnmq_f32(a, b) })
        }
        #[inline(always)]
        fn store_rgb(r: Self, g: Self, b: Self, out: &mut [Vec3; W]) {
            // One interleaving store per 4 samples instead of 48 scalar moves.
            let dst = out.as_mut_ptr().cast::<f32>();
            let quads = [(r.0, g.0, b.0), (r.1, g.1, b.1), (r.2, g.2, b.2), (r.3, g.3, b.3)];
            for (q, (r, g, b)) in quads.into_iter().enumerate() {
                // SAFETY: NEON as in `splat`; `out` is 16 `Vec3`s = 48
                // contiguous f32 (checked above), and quad `q` writes the 12
                // floats of samples 4q..4q+4.
                unsafe { vst3q_f32(dst.add(12 * q), float32x4x3_t(r, g, b)) }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    //! Each lane type against the scalar operation it stands for, on edge
    //! values: every instruction set compiled for this target (NEON on
    //! AArch64; SSE2, and AVX2 and AVX-512 where detected, on x86-64) and
    //! the portable lanes.

    use std::hint::black_box;

    use super::*;

    const EPS: f32 = f32::EPSILON;

    /// NaN, ±inf, ±0, subnormals, the extremes, and values whose fused and
    /// separate multiply-adds differ.
    fn edges() -> Vec<f32> {
        let mut v = vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            1.0 + EPS,
            1.0 - EPS,
            -(1.0 + EPS),
            0.1,
            -7.5,
            3.0,
            1e20,
            -1e-20,
            f32::MIN_POSITIVE,
            f32::MIN_POSITIVE / 3.0,
            -f32::MIN_POSITIVE / 7.0,
            f32::from_bits(1),
            -f32::from_bits(1),
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            2.0f32.powi(-46),
        ];
        // And random bit patterns (every class: normal, subnormal, NaN).
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        for _ in 0..40 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            v.push(f32::from_bits((s >> 32) as u32));
        }
        v
    }

    /// The same value, or both NaN (NaN payloads are not part of IEEE
    /// arithmetic's result).
    fn same(got: f32, want: f32) -> bool {
        got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan())
    }

    fn lanes<V: F32x16>(x: &[f32]) -> V {
        V::load(&std::array::from_fn(|l| x[l % x.len()]))
    }

    fn out<V: F32x16>(v: V) -> [f32; W] {
        let mut o = [0.0; W];
        v.store(&mut o);
        o
    }

    /// Checks `got` lane by lane against `want` on the lanes' inputs.
    fn check<const N: usize>(op: &str, inputs: [&[f32; W]; N], got: [f32; W], want: impl Fn([f32; N]) -> f32) {
        for l in 0..W {
            let args = inputs.map(|x| x[l]);
            let w = want(args.map(black_box));
            assert!(
                same(got[l], w),
                "{op}{args:?}: lanes {} ({:#x}), scalar {w} ({:#x})",
                got[l],
                got[l].to_bits(),
                w.to_bits()
            );
        }
    }

    /// Every operation of `V` against the scalar code on all pairs and, for
    /// the multiply-add, all triples of [`edges`].
    #[inline(always)]
    fn operations_are_the_scalar_ones<V: F32x16>() {
        let e = edges();
        // Lanes of `a` run through the edges, `b` and `c` are held per block.
        let blocks: Vec<[f32; W]> = e.chunks(W).map(|c| std::array::from_fn(|l| c[l % c.len()])).collect();
        for a in &blocks {
            let va = V::load(a);
            assert_eq!(out(va).map(f32::to_bits), a.map(f32::to_bits), "load/store");
            for &y in &e {
                assert_eq!(out(V::splat(y)).map(f32::to_bits), [y.to_bits(); W], "splat");
                let b = [y; W];
                let vb = V::splat(y);
                check("add", [a, &b], out(va.add(vb)), |[x, y]| x + y);
                check("sub", [a, &b], out(va.sub(vb)), |[x, y]| x - y);
                check("mul", [a, &b], out(va.mul(vb)), |[x, y]| x * y);
                check("div", [a, &b], out(va.div(vb)), |[x, y]| x / y);
                // Also with the operands swapped, lanes varying in `b`.
                check("add'", [&b, a], out(vb.add(va)), |[x, y]| x + y);
                check("sub'", [&b, a], out(vb.sub(va)), |[x, y]| x - y);
                check("div'", [&b, a], out(vb.div(va)), |[x, y]| x / y);
                // `max_c`/`min_c` take a constant: never NaN, and in the
                // kernel never zero (its constants are ±1 and ±the tanh
                // clamp), so the sign of a zero result is not asked for.
                if !y.is_nan() && y != 0.0 {
                    check("max_c", [a, &b], out(va.max_c(vb)), |[x, c]| x.max(c));
                    check("min_c", [a, &b], out(va.min_c(vb)), |[x, c]| x.min(c));
                }
                for &z in &e {
                    let c = [z; W];
                    let vc = V::splat(z);
                    check("fma", [a, &b, &c], out(va.fma(vb, vc)), |[x, y, z]| x.mul_add(y, z));
                    check("fma'", [&b, a, &c], out(vb.fma(va, vc)), |[x, y, z]| x.mul_add(y, z));
                    check("fma''", [&b, &c, a], out(vb.fma(vc, va)), |[x, y, z]| x.mul_add(y, z));
                    check("mul+add", [a, &b, &c], out(va.mul(vb).add(vc)), |[x, y, z]| x * y + z);
                }
            }
            // NaN lanes in `x` of `max_c`/`min_c` give the constant.
            let nan = [f32::NAN; W];
            assert_eq!(out(V::load(&nan).max_c(V::splat(-1.0))), [-1.0; W], "max_c(NaN, -1)");
            assert_eq!(out(V::load(&nan).min_c(V::splat(1.0))), [1.0; W], "min_c(NaN, 1)");
        }
        // (1 + 2⁻²³)(1 − 2⁻²³) − 1 = −2⁻⁴⁶ exactly when fused; the product
        // alone rounds to 1, so separately it is 0.
        let (a, b, c) = (V::splat(1.0 + EPS), V::splat(1.0 - EPS), V::splat(-1.0));
        assert_eq!(out(a.fma(b, c)), [-(2.0f32.powi(-46)); W], "fused");
        assert_eq!(out(a.mul(b).add(c)), [0.0; W], "separate");
        // A subnormal product survives the fused multiply-add exactly.
        let tiny = f32::MIN_POSITIVE;
        assert_eq!(out(V::splat(tiny).fma(V::splat(0.5), V::splat(0.0))), [tiny / 2.0; W], "subnormal");
    }

    /// `store_rgb` interleaves the three channels (every override agrees
    /// with the trait's default).
    #[inline(always)]
    fn store_rgb_interleaves<V: F32x16>() {
        let ch = |k: f32| -> [f32; W] { std::array::from_fn(|l| k * 100.0 + l as f32) };
        let (r, g, b) = (ch(1.0), ch(2.0), ch(3.0));
        let mut got = [Vec3::NAN; W];
        V::store_rgb(lanes::<V>(&r), lanes::<V>(&g), lanes::<V>(&b), &mut got);
        for (l, v) in got.iter().enumerate() {
            assert_eq!(*v, Vec3::new(r[l], g[l], b[l]), "sample {l}");
        }
        let mut want = [Vec3::NAN; W];
        Portable::store_rgb(lanes(&r), lanes(&g), lanes(&b), &mut want);
        assert_eq!(got, want);
    }

    fn all<V: F32x16>() {
        operations_are_the_scalar_ones::<V>();
        store_rgb_interleaves::<V>();
    }

    #[test]
    fn portable_lanes_are_the_scalar_operations() {
        all::<Portable>();
    }

    #[cfg(target_arch = "aarch64")]
    #[test]
    fn neon_lanes_are_the_scalar_operations() {
        all::<arm::Neon>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn x86_lanes_are_the_scalar_operations() {
        all::<x86::Sse2>();
        if std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma") {
            // SAFETY: AVX2 and FMA3 were detected.
            unsafe { on_avx2() }
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: AVX-512F was detected.
            unsafe { on_avx512() }
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn on_avx2() {
        all::<x86::Avx2>();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn on_avx512() {
        all::<x86::Avx512>();
    }
}

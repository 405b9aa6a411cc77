//! The fused batch kernel: blocks of 16 samples of one leaf, normalised,
//! pushed through every layer and de-normalised without leaving the block,
//! in SIMD registers of the best instruction set the CPU has.
//!
//! The arithmetic is exactly that of the scalar path ([`crate::model::Leaf`]), in
//! the model's [`Arithmetic`]: each pre-activation starts at the bias and
//! adds `w·x` products in input order, fused or as separate multiplies and
//! adds, and the fast `tanh` is the same Horner scheme, so every instruction
//! set gives the scalar path's bits. (Both arithmetics are IEEE operations,
//! so the bits also agree across CPUs for a given arithmetic.)
//!
//! What each part of it gained, and what was tried and not kept:
//! `docs/experiments.md`, "The batch evaluation kernel".

#![allow(unsafe_code)]

use glam::Vec3;

use crate::MAX_WIDTH;
use crate::arith::{Arithmetic, Fused, Madd, Separate, hardware_fma};
use crate::isa::Isa;
use crate::leaf::Leaf;
use crate::minmax::{YMAX, YMIN};
use crate::mlp::{Dense, Mlp, Tile};
use crate::simd::{F32x16, Portable, W};
use crate::tanh::{self as consts, Tanh};

/// Activations of one block: `block[k][lane]`.
pub(crate) type Block = [[f32; W]; MAX_WIDTH];

/// The two activation blocks a forward pass alternates between (16 KiB;
/// callers keep it on their stack).
pub(crate) struct Scratch {
    a: Block,
    b: Block,
}

impl Scratch {
    pub(crate) fn new() -> Self {
        Self { a: [[0.0; W]; MAX_WIDTH], b: [[0.0; W]; MAX_WIDTH] }
    }
}

/// What follows a layer's sums, as a const parameter so that each layer
/// is compiled for its activation: none, the fast `tanh`, the exact `tanh`.
const LINEAR: u8 = 0;
const FAST: u8 = 1;
const EXACT: u8 = 2;

#[inline(always)]
fn fast_tanh<V: F32x16, M: Madd>(x: V) -> V {
    let c = x.max_c(V::splat(-consts::CLAMP)).min_c(V::splat(consts::CLAMP));
    let t = c.mul(c);
    let mut p = V::splat(consts::ALPHA[0]);
    for &a in &consts::ALPHA[1..] {
        p = M::v(p, t, V::splat(a));
    }
    let mut q = V::splat(consts::BETA[0]);
    for &b in &consts::BETA[1..] {
        q = M::v(q, t, V::splat(b));
    }
    c.mul(p).div(q)
}

#[inline(always)]
fn activate<V: F32x16, M: Madd, const A: u8>(v: V, out: &mut [f32; W]) {
    match A {
        LINEAR => v.store(out),
        FAST => fast_tanh::<V, M>(v).store(out),
        _ => {
            v.store(out);
            for x in out.iter_mut() {
                *x = x.tanh();
            }
        }
    }
}

/// The `T` outputs of tile `t` of a layer for one block: `T` accumulators
/// stay in registers while the inputs the tile reads stream past.
#[inline(always)]
fn tile<V: F32x16, M: Madd, const T: usize, const A: u8>(d: &Dense, t: &Tile, x: &[[f32; W]], y: &mut [[f32; W]]) {
    let (n_out, j0) = (d.n_out(), usize::from(t.first));
    let (k0, k1) = (usize::from(t.inputs[0]), usize::from(t.inputs[1]));
    let bias = d.bias();
    let mut acc: [V; T] = std::array::from_fn(|u| V::splat(bias[j0 + u]));
    for (xk, col) in x[k0..k1].iter().zip(d.weights_by_input()[k0 * n_out..k1 * n_out].chunks_exact(n_out)) {
        let xv = V::load(xk);
        let w = &col[j0..j0 + T];
        for u in 0..T {
            acc[u] = M::v(V::splat(w[u]), xv, acc[u]);
        }
    }
    for (u, a) in acc.into_iter().enumerate() {
        activate::<V, M, A>(a, &mut y[j0 + u]);
    }
}

/// One layer in the tiles [`Dense::tiles`] makes for the lane type: of
/// [`F32x16::TILE`] (10 or 5), then 4, 3, 2 and 1 outputs. Tiles of 10 or 5
/// cover the default 20-10 hidden layers with one load of each input per 10
/// or 5 multiply-adds; 5 where 10 accumulators of 16 lanes would not fit
/// the registers (AVX2: 16 × 256 bits), and the output layer's tile of 3
/// keeps its three sums in flight together (`docs/experiments.md`). Each
/// tile reads only the inputs its rows of weights do not skip (the zero
/// blocks of an averaged ensemble).
#[inline(always)]
fn layer<V: F32x16, M: Madd, const A: u8>(d: &Dense, x: &[[f32; W]], y: &mut [[f32; W]]) {
    for t in d.tiles(V::TILE) {
        match t.width {
            10 if V::TILE >= 10 => tile::<V, M, 10, A>(d, t, x, y),
            5 => tile::<V, M, 5, A>(d, t, x, y),
            4 => tile::<V, M, 4, A>(d, t, x, y),
            3 => tile::<V, M, 3, A>(d, t, x, y),
            2 => tile::<V, M, 2, A>(d, t, x, y),
            _ => tile::<V, M, 1, A>(d, t, x, y),
        }
    }
}

/// The network on one block whose inputs are in `s.a[..n_in]`; the outputs
/// go to `y[..n_out]`.
#[inline(always)]
fn forward<V: F32x16, M: Madd>(mlp: &Mlp, tanh: Tanh, s: &mut Scratch, y: &mut [[f32; W]]) {
    let layers = mlp.layers();
    let last = layers.len() - 1;
    let (mut cur, mut next) = (&mut s.a, &mut s.b);
    for d in &layers[..last] {
        match tanh {
            Tanh::Fast => layer::<V, M, FAST>(d, &cur[..d.n_in()], &mut next[..d.n_out()]),
            Tanh::Exact => layer::<V, M, EXACT>(d, &cur[..d.n_in()], &mut next[..d.n_out()]),
        }
        std::mem::swap(&mut cur, &mut next);
    }
    let d = &layers[last];
    layer::<V, M, LINEAR>(d, &cur[..d.n_in()], &mut y[..d.n_out()]);
}

/// Which samples a run evaluates: a contiguous range, or listed indices.
#[derive(Clone, Copy)]
pub(crate) enum Rows<'a> {
    /// Samples `start..start + len`.
    Range { start: usize, len: usize },
    /// The listed samples.
    Indices(&'a [u32]),
}

impl Rows<'_> {
    fn len(&self) -> usize {
        match self {
            Rows::Range { len, .. } => *len,
            Rows::Indices(i) => i.len(),
        }
    }

    /// Sample index of row `r` (`r < len()`).
    #[inline(always)]
    fn at(&self, r: usize) -> usize {
        match self {
            Rows::Range { start, .. } => start + r,
            Rows::Indices(i) => i[r] as usize,
        }
    }
}

/// Evaluates `leaf` on the `rows` of `columns` (raw attributes, structure of
/// arrays), writing `out[sample]`. Short final blocks repeat their first
/// sample in the unused lanes; those results are discarded.
#[inline(always)]
fn run<V: F32x16, M: Madd>(
    leaf: &Leaf,
    tanh: Tanh,
    columns: &[&[f32]],
    rows: Rows<'_>,
    out: &mut [Vec3],
    s: &mut Scratch,
) {
    let mask = leaf.mask();
    let input = leaf.input_normalisation();
    let output = leaf.output_normalisation();
    let encoding = leaf.output_encoding();
    let (ymin, ymax) = (V::splat(YMIN), V::splat(YMAX));
    let mut y = [[0.0f32; W]; 3];
    // The columns the network reads, by input slot.
    let mut cols: [&[f32]; MAX_WIDTH] = [&[]; MAX_WIDTH];
    for (c, k) in cols.iter_mut().zip(mask.kept()) {
        *c = columns[k];
    }
    let cols = &cols[..mask.kept().len()];
    let (gains, xoffsets) = (input.gain(), input.xoffset());
    let n = rows.len();
    let mut r0 = 0;
    while r0 < n {
        let m = W.min(n - r0);
        // A full block whose samples are consecutive is loaded directly;
        // listed indices are increasing and distinct (the grouping keeps
        // sample order within a leaf), so a block spanning exactly W − 1 is
        // a consecutive run, as in image-coherent input.
        let contiguous = match rows {
            Rows::Range { start, .. } if m == W => Some(start + r0),
            Rows::Indices(ix) if m == W && ix[r0 + W - 1].checked_sub(ix[r0]) == Some(W as u32 - 1) => {
                Some(ix[r0] as usize)
            }
            _ => None,
        };
        for (slot, (col, (&gain, &xoffset))) in s.a.iter_mut().zip(cols.iter().zip(gains.iter().zip(xoffsets))) {
            let raw = match contiguous.and_then(|c| col.get(c..c + W)).and_then(|s| <&[f32; W]>::try_from(s).ok()) {
                Some(block) => V::load(block),
                None => V::load(&std::array::from_fn(|l| col[rows.at(r0 + if l < m { l } else { 0 })])),
            };
            // gain·(x − xoffset) + YMIN, then clamped like the scalar path.
            let v = V::splat(gain).mul(raw.sub(V::splat(xoffset))).add(ymin);
            v.max_c(ymin).min_c(ymax).store(slot);
        }
        forward::<V, M>(leaf.mlp(), tanh, s, &mut y);
        let (g, o) = (output.gain(), output.xoffset());
        let mut r = V::load(&y[0]).sub(ymin).div(V::splat(g[0])).add(V::splat(o[0]));
        let mut gr = V::load(&y[1]).sub(ymin).div(V::splat(g[1])).add(V::splat(o[1]));
        let mut b = V::load(&y[2]).sub(ymin).div(V::splat(g[2])).add(V::splat(o[2]));
        if encoding != crate::leaf::OutputEncoding::Linear {
            // OutputEncoding::decode lane by lane: max(y, 0)^k, the same operations as the scalar path.
            let zero = V::splat(0.0);
            for v in [&mut r, &mut gr, &mut b] {
                let z = v.max_c(zero);
                *v = z;
                for _ in 1..encoding.power() {
                    *v = v.mul(z);
                }
            }
        }
        match contiguous.and_then(|c| out.get_mut(c..c + W)).and_then(|d| <&mut [Vec3; W]>::try_from(d).ok()) {
            Some(dst) => V::store_rgb(r, gr, b, dst),
            None => {
                let mut block = [Vec3::ZERO; W];
                V::store_rgb(r, gr, b, &mut block);
                for (l, v) in block.iter().enumerate().take(m) {
                    out[rows.at(r0 + l)] = *v;
                }
            }
        }
        r0 += W;
    }
}

/// A piece of work generic over the lane type and the arithmetic, run by
/// [`dispatch`] on a chosen instruction set.
pub(crate) trait Job {
    /// Does the work with lanes `V` and arithmetic `M`. Implementations are
    /// `#[inline(always)]` so that they are compiled with the instruction
    /// set of the caller.
    fn call<V: F32x16, M: Madd>(self);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn on_avx2<J: Job, M: Madd>(job: J) {
    job.call::<crate::simd::x86::Avx2, M>();
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn on_avx512<J: Job, M: Madd>(job: J) {
    job.call::<crate::simd::x86::Avx512, M>();
}

/// The SSE2 lanes with FMA3 enabled, so that their per-lane `mul_add`
/// compiles to FMA instructions.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn on_sse2_fma<J: Job>(job: J) {
    job.call::<crate::simd::x86::Sse2, Fused>();
}

/// The portable lanes with FMA3 enabled (as [`on_sse2_fma`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn on_portable_fma<J: Job>(job: J) {
    job.call::<Portable, Fused>();
}

/// Runs `job` on `isa` in `arithmetic`; an instruction set this CPU lacks
/// falls back to the portable lanes (callers check [`Isa::is_available`] to
/// report it).
pub(crate) fn dispatch<J: Job>(isa: Isa, arithmetic: Arithmetic, job: J) {
    match arithmetic {
        Arithmetic::Fused => dispatch_in::<J, Fused>(isa, job),
        Arithmetic::Separate => dispatch_in::<J, Separate>(isa, job),
    }
}

fn dispatch_in<J: Job, M: Madd>(isa: Isa, job: J) {
    let fused_in_hardware = M::FUSED && hardware_fma();
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 and FMA3 were detected at run time.
        Isa::Avx2 if isa.is_available() => unsafe { on_avx2::<J, M>(job) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX-512F was detected at run time.
        Isa::Avx512 if isa.is_available() => unsafe { on_avx512::<J, M>(job) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: FMA3 was detected at run time.
        Isa::Sse2 if fused_in_hardware => unsafe { on_sse2_fma(job) },
        #[cfg(target_arch = "x86_64")]
        Isa::Sse2 => job.call::<crate::simd::x86::Sse2, M>(),
        // NEON and its fused multiply-add are baseline on AArch64: no
        // detection, no target feature to enable.
        #[cfg(target_arch = "aarch64")]
        Isa::Neon => job.call::<crate::simd::arm::Neon, M>(),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        _ if fused_in_hardware => unsafe { on_portable_fma(job) },
        _ => {
            let _ = fused_in_hardware;
            job.call::<Portable, M>()
        }
    }
}

/// [`run`] as a [`Job`].
pub(crate) struct LeafRun<'a, 'b> {
    pub leaf: &'a Leaf,
    pub tanh: Tanh,
    pub columns: &'a [&'a [f32]],
    pub rows: Rows<'a>,
    pub out: &'b mut [Vec3],
    pub scratch: &'b mut Scratch,
}

impl Job for LeafRun<'_, '_> {
    #[inline(always)]
    fn call<V: F32x16, M: Madd>(self) {
        run::<V, M>(self.leaf, self.tanh, self.columns, self.rows, self.out, self.scratch);
    }
}

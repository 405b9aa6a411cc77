//! The fused batch kernel: blocks of 16 samples of one leaf, normalised,
//! pushed through every layer and de-normalised without leaving the block,
//! in SIMD registers of the best instruction set the CPU has.
//!
//! The arithmetic is exactly that of the scalar path ([`crate::Leaf`]):
//! each pre-activation starts at the bias and adds `w·x` products in input
//! order, with separate multiplies and adds, so every instruction set gives
//! the scalar path's bits. Fused multiply-add is not used for that reason:
//! it would make results depend on the CPU. (Measured on the AMD Zen 4
//! machine this was tuned on, 1 leaf, random inputs, two alternating runs of
//! `cargo run --release --example eval_speed -- --quick`: AVX-512 with
//! `vfmadd` for the layers' multiply-adds gave 39.2–39.6 M samples/s
//! against 37.9–38.2 unfused, and with the fast `tanh`'s Horner steps fused
//! as well 41.0–44.3. Zen 4 issues multiplies and adds on separate pipes,
//! so fusing frees only the add pipes; the multiply pipes, shared by the
//! products and the `tanh` polynomial, stay the limit. CPUs that issue both
//! on the FMA pipes would gain more.)

#![allow(unsafe_code)]

use glam::Vec3;

use crate::MAX_WIDTH;
use crate::leaf::Leaf;
use crate::minmax::{YMAX, YMIN};
use crate::mlp::{Dense, Mlp};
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

/// The instruction sets the batch kernel can run on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Isa {
    /// x86-64 AVX-512F: one 512-bit register per 16 lanes.
    Avx512,
    /// x86-64 AVX2: two 256-bit registers per 16 lanes.
    Avx2,
    /// x86-64 SSE2 (every x86-64 CPU): four 128-bit registers.
    Sse2,
    /// Plain arrays, whatever the compiler makes of them (every target).
    Portable,
}

impl Isa {
    /// The fastest instruction set available on this CPU: AVX-512, then
    /// AVX2, then SSE2 (`cargo run --release --example eval_speed` measures
    /// each).
    #[must_use]
    pub fn best() -> Isa {
        [Isa::Avx512, Isa::Avx2, Isa::Sse2].into_iter().find(|i| i.is_available()).unwrap_or(Isa::Portable)
    }

    /// Whether this CPU can run the instruction set.
    #[must_use]
    pub fn is_available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Sse2 => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// All instruction sets this CPU can run, fastest first.
    #[must_use]
    pub fn available() -> Vec<Isa> {
        [Isa::Avx512, Isa::Avx2, Isa::Sse2, Isa::Portable].into_iter().filter(|i| i.is_available()).collect()
    }
}

/// What follows a layer's sums.
#[derive(Clone, Copy, PartialEq)]
enum Act {
    Linear,
    Tanh(Tanh),
}

#[inline(always)]
fn fast_tanh<V: F32x16>(x: V) -> V {
    let c = x.max_c(V::splat(-consts::CLAMP)).min_c(V::splat(consts::CLAMP));
    let x2 = c.mul(c);
    let mut p = V::splat(consts::ALPHA[0]);
    for &a in &consts::ALPHA[1..] {
        p = p.mul(x2).add(V::splat(a));
    }
    p = p.mul(c);
    let mut q = V::splat(consts::BETA[0]);
    for &b in &consts::BETA[1..] {
        q = q.mul(x2).add(V::splat(b));
    }
    x.select_tiny(V::splat(consts::TINY), p.div(q))
}

#[inline(always)]
fn activate<V: F32x16>(v: V, act: Act, out: &mut [f32; W]) {
    match act {
        Act::Linear => v.store(out),
        Act::Tanh(Tanh::Fast) => fast_tanh(v).store(out),
        Act::Tanh(Tanh::Exact) => {
            v.store(out);
            for x in out.iter_mut() {
                *x = x.tanh();
            }
        }
    }
}

/// `T` outputs `j0..j0+T` of a layer for one block: `T` accumulators stay
/// in registers while the inputs stream past.
#[inline(always)]
fn tile<V: F32x16, const T: usize>(d: &Dense, j0: usize, x: &[[f32; W]], y: &mut [[f32; W]], act: Act) {
    let n_out = d.n_out();
    let wt = d.weights_by_input();
    let bias = d.bias();
    let mut acc: [V; T] = std::array::from_fn(|u| V::splat(bias[j0 + u]));
    for (k, xk) in x.iter().enumerate() {
        let xv = V::load(xk);
        let w = &wt[k * n_out + j0..k * n_out + j0 + T];
        for u in 0..T {
            acc[u] = acc[u].add(V::splat(w[u]).mul(xv));
        }
    }
    for (u, a) in acc.into_iter().enumerate() {
        activate(a, act, &mut y[j0 + u]);
    }
}

/// One layer in tiles of 10, 4, 3, 2 and 1 outputs. Tiles of 10 cover the
/// default 20-10 hidden layers with one load of each input per 10
/// multiply-adds; they measured 20 % faster on AVX-512 and 35 % on AVX2
/// than tiles of 4 (`cargo run --release --example eval_speed`, 1 leaf), and
/// the output layer's tile of 3 keeps its three sums in flight together.
#[inline(always)]
fn layer<V: F32x16>(d: &Dense, x: &[[f32; W]], y: &mut [[f32; W]], act: Act) {
    let n_out = d.n_out();
    let mut j = 0;
    while j + 10 <= n_out {
        tile::<V, 10>(d, j, x, y, act);
        j += 10;
    }
    while j + 4 <= n_out {
        tile::<V, 4>(d, j, x, y, act);
        j += 4;
    }
    if j + 3 <= n_out {
        tile::<V, 3>(d, j, x, y, act);
        j += 3;
    }
    if j + 2 <= n_out {
        tile::<V, 2>(d, j, x, y, act);
        j += 2;
    }
    if j < n_out {
        tile::<V, 1>(d, j, x, y, act);
    }
}

/// The network on one block whose inputs are in `s.a[..n_in]`; the outputs
/// go to `y[..n_out]`.
#[inline(always)]
fn forward<V: F32x16>(mlp: &Mlp, tanh: Tanh, s: &mut Scratch, y: &mut [[f32; W]]) {
    let layers = mlp.layers();
    let last = layers.len() - 1;
    let (mut cur, mut next) = (&mut s.a, &mut s.b);
    for d in &layers[..last] {
        layer::<V>(d, &cur[..d.n_in()], &mut next[..d.n_out()], Act::Tanh(tanh));
        std::mem::swap(&mut cur, &mut next);
    }
    let d = &layers[last];
    layer::<V>(d, &cur[..d.n_in()], &mut y[..d.n_out()], Act::Linear);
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
fn run<V: F32x16>(leaf: &Leaf, tanh: Tanh, columns: &[&[f32]], rows: Rows<'_>, out: &mut [Vec3], s: &mut Scratch) {
    let mask = leaf.mask();
    let input = leaf.input_normalisation();
    let output = leaf.output_normalisation();
    let (ymin, ymax) = (V::splat(YMIN), V::splat(YMAX));
    let mut y = [[0.0f32; W]; 3];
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
        for ((slot, k), (&gain, &xoffset)) in
            s.a.iter_mut().zip(mask.kept()).zip(input.gain().iter().zip(input.xoffset()))
        {
            let col = columns[k];
            let raw = match contiguous.and_then(|c| col.get(c..c + W)).and_then(|s| <&[f32; W]>::try_from(s).ok()) {
                Some(block) => V::load(block),
                None => V::load(&std::array::from_fn(|l| col[rows.at(r0 + if l < m { l } else { 0 })])),
            };
            // gain·(x − xoffset) + YMIN, then clamped like the scalar path.
            let v = V::splat(gain).mul(raw.sub(V::splat(xoffset))).add(ymin);
            v.max_c(ymin).min_c(ymax).store(slot);
        }
        forward::<V>(leaf.mlp(), tanh, s, &mut y);
        let mut rgb = [[0.0f32; W]; 3];
        for (c, (lane, out_c)) in y.iter().zip(rgb.iter_mut()).enumerate() {
            let (g, o) = (output.gain()[c], output.xoffset()[c]);
            V::load(lane).sub(ymin).div(V::splat(g)).add(V::splat(o)).store(out_c);
        }
        for l in 0..m {
            out[rows.at(r0 + l)] = Vec3::new(rgb[0][l], rgb[1][l], rgb[2][l]);
        }
        r0 += W;
    }
}

/// A piece of work generic over the lane type, run by [`dispatch`] on a
/// chosen instruction set.
pub(crate) trait Job {
    /// Does the work with lanes `V`. Implementations are `#[inline(always)]`
    /// so that they are compiled with the instruction set of the caller.
    fn call<V: F32x16>(self);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn on_avx2<J: Job>(job: J) {
    job.call::<crate::simd::x86::Avx2>();
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn on_avx512<J: Job>(job: J) {
    job.call::<crate::simd::x86::Avx512>();
}

/// Runs `job` on `isa`; an instruction set this CPU lacks falls back to
/// the portable lanes (callers check [`Isa::is_available`] to report it).
pub(crate) fn dispatch<J: Job>(isa: Isa, job: J) {
    match isa {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX2 was detected at run time.
        Isa::Avx2 if isa.is_available() => unsafe { on_avx2(job) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: AVX-512F was detected at run time.
        Isa::Avx512 if isa.is_available() => unsafe { on_avx512(job) },
        #[cfg(target_arch = "x86_64")]
        Isa::Sse2 => job.call::<crate::simd::x86::Sse2>(),
        _ => job.call::<Portable>(),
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
    fn call<V: F32x16>(self) {
        run::<V>(self.leaf, self.tanh, self.columns, self.rows, self.out, self.scratch);
    }
}

/// A bare network over structure-of-arrays columns, for [`Mlp::forward_batch`].
struct MlpBatch<'a, 'b, 'c> {
    mlp: &'a Mlp,
    tanh: Tanh,
    inputs: &'a [&'a [f32]],
    outputs: &'b mut [&'c mut [f32]],
    n: usize,
}

impl Job for MlpBatch<'_, '_, '_> {
    #[inline(always)]
    fn call<V: F32x16>(self) {
        let mut s = Scratch::new();
        let mut y = [[0.0f32; W]; MAX_WIDTH];
        let n_out = self.mlp.n_out();
        for start in (0..self.n).step_by(W) {
            let m = W.min(self.n - start);
            for (slot, col) in s.a.iter_mut().zip(self.inputs) {
                *slot = std::array::from_fn(|l| col[start + if l < m { l } else { 0 }]);
            }
            forward::<V>(self.mlp, self.tanh, &mut s, &mut y[..n_out]);
            for (col, lanes) in self.outputs.iter_mut().zip(&y) {
                col[start..start + m].copy_from_slice(&lanes[..m]);
            }
        }
    }
}

/// Evaluates `mlp` on `n` samples of structure-of-arrays columns whose
/// shapes the caller has checked.
pub(crate) fn mlp_batch(isa: Isa, mlp: &Mlp, tanh: Tanh, inputs: &[&[f32]], outputs: &mut [&mut [f32]], n: usize) {
    dispatch(isa, MlpBatch { mlp, tanh, inputs, outputs, n });
}

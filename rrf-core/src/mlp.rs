//! The multilayer perceptron of an RRF leaf, in f32.

use crate::arith::{self, Madd, MaddFn};
use crate::error::{check_finite, check_len};
use crate::options::EvalOptions;
use crate::tanh::Tanh;
use crate::{CoreError, MAX_WIDTH, Result};

/// Bound on any pre-activation (partial sums included) that a valid network
/// can produce from inputs in `[−1, 1]`. Rejecting larger weights at
/// construction is what makes every evaluation finite: `f32::MAX` is about
/// 3.4e38, and real networks are many orders of magnitude below this.
pub const ACTIVATION_LIMIT: f64 = 1e37;

/// A fully connected layer `y = W x + b`.
///
/// [`Dense::new`] takes `W` row-major (`n_out` rows of `n_in` weights, the
/// parameter order of training); the layer stores it input-major (for each
/// input, its `n_out` weights), so that a single sample updates all output
/// sums of an input at once in independent, vectorisable chains. Each sum
/// still starts at the bias and adds the products in input order, the same
/// operations as the lane kernel, which is why batch and single evaluation
/// agree bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    n_in: u16,
    n_out: u16,
    /// `weights_by_input[k * n_out + j] = W[j][k]`.
    weights_by_input: Vec<f32>,
    bias: Vec<f32>,
    /// The outputs in the groups of the batch kernel: tiles of 10, then 4,
    /// 3, 2, 1 (AVX-512) ...
    tiles_10: Vec<Tile>,
    /// ... or of 5, then 4, 3, 2, 1 (the other lane types) ...
    tiles_5: Vec<Tile>,
    /// ... and the scalar path's groups of 8, 4 and 1.
    groups: Vec<Tile>,
}

/// Consecutive outputs `first..first + width` of a layer that an evaluator
/// computes together, and the inputs `inputs[0]..inputs[1]` they read: the
/// smallest range outside which their rows of `W` are zero.
///
/// Adding only these products skips the zero blocks of an averaged
/// ensemble (block-diagonal hidden layers) and gives the result of adding
/// every product: a skipped product is `±0·x` with `x` finite, which
/// changes a sum at most in the sign of a zero; `tanh` keeps a zero a zero
/// of the same sign, products with it are zeros again, and the output
/// layer's de-normalisation `(y − YMIN)/gain + xoffset` maps `+0` and `−0`
/// to the same value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Tile {
    pub(crate) first: u16,
    pub(crate) width: u8,
    pub(crate) inputs: [u16; 2],
}

/// The inputs `[first, end)` outside which row `j` of `W` (stored
/// input-major) is zero; `[0, 0]` for a zero row.
fn row_span(weights_by_input: &[f32], n_in: usize, n_out: usize, j: usize) -> [u16; 2] {
    let nonzero = |k: &usize| weights_by_input[k * n_out + j] != 0.0;
    match ((0..n_in).find(nonzero), (0..n_in).rev().find(nonzero)) {
        (Some(first), Some(last)) => [first as u16, last as u16 + 1],
        _ => [0, 0],
    }
}

/// Greedy tiling of `n_out` outputs in `widths` (largest first, each used
/// while it fits), with each tile's input range from `spans`.
fn tiling(n_out: usize, widths: &[usize], spans: &[[u16; 2]]) -> Vec<Tile> {
    let mut tiles = Vec::new();
    let mut j = 0;
    for &w in widths {
        while j + w <= n_out {
            let rows = &spans[j..j + w];
            let lo = rows.iter().filter(|s| s[0] < s[1]).map(|s| s[0]).min();
            let hi = rows.iter().map(|s| s[1]).max();
            let inputs = match (lo, hi) {
                (Some(lo), Some(hi)) => [lo, hi],
                _ => [0, 0],
            };
            tiles.push(Tile { first: j as u16, width: w as u8, inputs });
            j += w;
        }
    }
    tiles
}

impl Dense {
    /// A layer from its weights (row-major, `n_out × n_in`) and biases.
    ///
    /// # Errors
    /// [`CoreError::InvalidModel`] for `n_out == 0` or widths above
    /// [`MAX_WIDTH`], [`CoreError::DimensionMismatch`] for slices of the
    /// wrong length, [`CoreError::NonFinite`] for a NaN or infinite value.
    pub fn new(n_in: usize, n_out: usize, weights: Vec<f32>, bias: Vec<f32>) -> Result<Self> {
        if n_out == 0 || n_in > MAX_WIDTH || n_out > MAX_WIDTH {
            return Self::validated(n_in, n_out, weights, bias);
        }
        if weights.len() != n_in * n_out {
            return Err(CoreError::DimensionMismatch {
                what: format!("weights of a {n_in} → {n_out} layer"),
                expected: n_in * n_out,
                found: weights.len(),
            });
        }
        let mut by_input = Vec::with_capacity(weights.len());
        for k in 0..n_in {
            by_input.extend((0..n_out).map(|j| weights[j * n_in + k]));
        }
        Self::validated(n_in, n_out, by_input, bias)
    }

    fn validated(n_in: usize, n_out: usize, weights_by_input: Vec<f32>, bias: Vec<f32>) -> Result<Self> {
        if n_out == 0 || n_in > MAX_WIDTH || n_out > MAX_WIDTH {
            return Err(CoreError::InvalidModel {
                reason: format!("layer of {n_in} → {n_out}: widths must be in 1..={MAX_WIDTH} (inputs may be 0)"),
            });
        }
        check_len(|| format!("weights of a {n_in} → {n_out} layer"), n_in * n_out, weights_by_input.len())?;
        check_len(|| format!("biases of a {n_in} → {n_out} layer"), n_out, bias.len())?;
        check_finite(&weights_by_input, "layer weights")?;
        check_finite(&bias, "layer biases")?;
        let spans: Vec<[u16; 2]> = (0..n_out).map(|j| row_span(&weights_by_input, n_in, n_out, j)).collect();
        Ok(Self {
            n_in: n_in as u16,
            n_out: n_out as u16,
            weights_by_input,
            bias,
            tiles_10: tiling(n_out, &[10, 4, 3, 2, 1], &spans),
            tiles_5: tiling(n_out, &[5, 4, 3, 2, 1], &spans),
            groups: tiling(n_out, &[8, 4, 1], &spans),
        })
    }

    /// Number of inputs.
    #[inline]
    #[must_use]
    pub fn n_in(&self) -> usize {
        usize::from(self.n_in)
    }

    /// Number of outputs.
    #[inline]
    #[must_use]
    pub fn n_out(&self) -> usize {
        usize::from(self.n_out)
    }

    /// The weight from input `k` to output `j`, `None` out of range.
    #[inline]
    #[must_use]
    pub fn weight(&self, j: usize, k: usize) -> Option<f32> {
        if j < self.n_out() && k < self.n_in() { Some(self.weights_by_input[k * self.n_out() + j]) } else { None }
    }

    /// The weights row-major (`n_out × n_in`), the order [`Dense::new`] takes.
    #[must_use]
    pub fn weights_row_major(&self) -> Vec<f32> {
        let (n_in, n_out) = (self.n_in(), self.n_out());
        let mut w = Vec::with_capacity(n_in * n_out);
        for j in 0..n_out {
            w.extend((0..n_in).map(|k| self.weights_by_input[k * n_out + j]));
        }
        w
    }

    /// The biases.
    #[must_use]
    pub fn bias(&self) -> &[f32] {
        &self.bias
    }

    /// `|b_j| + Σ_k |W_jk|` per output: a bound on every partial sum of a
    /// pre-activation for inputs in `[−1, 1]`.
    pub(crate) fn row_bounds(&self) -> Vec<f64> {
        let mut bounds: Vec<f64> = self.bias.iter().map(|b| f64::from(b.abs())).collect();
        for col in self.weights_by_input.chunks_exact(self.n_out()) {
            for (s, w) in bounds.iter_mut().zip(col) {
                *s += f64::from(w.abs());
            }
        }
        bounds
    }

    /// The weights input-major: `[k * n_out + j]` is `W[j][k]`.
    #[inline]
    pub(crate) fn weights_by_input(&self) -> &[f32] {
        &self.weights_by_input
    }

    /// The inputs `[first, end)` that output `j` reads (`j < n_out()`): the
    /// smallest range outside which its row of `W` is zero (see [`Tile`]).
    #[cfg(feature = "wgsl")]
    pub(crate) fn row_inputs(&self, j: usize) -> [u16; 2] {
        row_span(&self.weights_by_input, self.n_in(), self.n_out(), j)
    }

    /// The batch kernel's tiles of this layer, of at most `widest` (10 or 5)
    /// outputs.
    #[inline]
    pub(crate) fn tiles(&self, widest: usize) -> &[Tile] {
        if widest >= 10 { &self.tiles_10 } else { &self.tiles_5 }
    }

    /// One sample: `y = act(W x + b)`, `y.len() == n_out`; `act` is `None`
    /// for the linear output layer. Each sum starts at the bias and adds the
    /// products in input order (as the batch kernel does); outputs are done
    /// in groups of 8, 4 and 1 whose sums stay in registers.
    #[inline(always)]
    fn forward_one<M: Madd>(&self, x: &[f32], y: &mut [f32], act: Option<Tanh>) {
        for t in &self.groups {
            match t.width {
                8 => self.outputs::<M, 8>(t, x, y),
                4 => self.outputs::<M, 4>(t, x, y),
                _ => self.outputs::<M, 1>(t, x, y),
            }
        }
        if let Some(t) = act {
            for acc in y {
                *acc = t.apply_in::<M>(*acc);
            }
        }
    }

    /// The outputs of group `t` (of width `G`) of [`Dense::forward_one`]
    /// before the activation.
    #[inline(always)]
    fn outputs<M: Madd, const G: usize>(&self, t: &Tile, x: &[f32], y: &mut [f32]) {
        let (n_out, j0) = (self.n_out(), usize::from(t.first));
        let (k0, k1) = (usize::from(t.inputs[0]), usize::from(t.inputs[1]));
        let mut acc = [0.0; G];
        acc.copy_from_slice(&self.bias[j0..j0 + G]);
        for (col, &xk) in self.weights_by_input[k0 * n_out..k1 * n_out].chunks_exact(n_out).zip(&x[k0..k1]) {
            let w = &col[j0..j0 + G];
            for u in 0..G {
                acc[u] = M::s(w[u], xk, acc[u]);
            }
        }
        y[j0..j0 + G].copy_from_slice(&acc);
    }
}

/// A multilayer perceptron: `tanh` hidden layers and a linear output layer
/// (the RRF network of Ren et al. 2013, §4; default 20 and 10 hidden units).
///
/// Parameters are ordered layer by layer, each layer's weights row-major and
/// then its biases; [`Mlp::from_parameters`] and [`Mlp::parameters`] use this
/// order, and so does training.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    layers: Vec<Dense>,
}

/// Stack buffers for one sample's activations.
pub(crate) type Activations = [f32; MAX_WIDTH];

impl Mlp {
    /// Hidden layer sizes of the RRF paper's network.
    pub const DEFAULT_HIDDEN: [usize; 2] = [20, 10];

    /// A network from its layers.
    ///
    /// # Errors
    /// [`CoreError::InvalidModel`] for no layers, consecutive layers whose
    /// sizes do not chain, or weights so large that a pre-activation could
    /// exceed [`ACTIVATION_LIMIT`].
    pub fn new(layers: Vec<Dense>) -> Result<Self> {
        if layers.is_empty() {
            return Err(CoreError::InvalidModel { reason: "a network needs at least one layer".into() });
        }
        for (i, w) in layers.windows(2).enumerate() {
            if w[0].n_out() != w[1].n_in() {
                return Err(CoreError::InvalidModel {
                    reason: format!(
                        "layer {i} has {} outputs but layer {} has {} inputs",
                        w[0].n_out(),
                        i + 1,
                        w[1].n_in()
                    ),
                });
            }
        }
        for (i, layer) in layers.iter().enumerate() {
            if let Some(b) = layer.row_bounds().into_iter().find(|&b| b > ACTIVATION_LIMIT) {
                return Err(CoreError::InvalidModel {
                    reason: format!("layer {i} can reach |pre-activation| {b:e} > {ACTIVATION_LIMIT:e}"),
                });
            }
        }
        Ok(Self { layers })
    }

    /// A network of the given shape with all parameters zero.
    ///
    /// # Errors
    /// As [`Dense::new`].
    pub fn zeros(n_in: usize, hidden: &[usize], n_out: usize) -> Result<Self> {
        if n_in > MAX_WIDTH || hidden.iter().chain([&n_out]).any(|&w| w == 0 || w > MAX_WIDTH) {
            return Err(CoreError::InvalidModel {
                reason: format!("a {n_in} → {hidden:?} → {n_out} network: widths must be in 1..={MAX_WIDTH}"),
            });
        }
        let n = Self::parameter_count(n_in, hidden, n_out);
        Self::from_parameters(n_in, hidden, n_out, &vec![0.0; n])
    }

    /// Number of parameters of a network of this shape (saturating at
    /// `usize::MAX` for shapes far beyond [`MAX_WIDTH`]).
    #[must_use]
    pub fn parameter_count(n_in: usize, hidden: &[usize], n_out: usize) -> usize {
        let mut prev = n_in;
        let mut count: usize = 0;
        for &h in hidden.iter().chain(std::iter::once(&n_out)) {
            count = count.saturating_add(prev.saturating_add(1).saturating_mul(h));
            prev = h;
        }
        count
    }

    /// A network of the given shape from its parameters in the documented
    /// order.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when `params` has the wrong length,
    /// otherwise as [`Dense::new`] and [`Mlp::new`].
    pub fn from_parameters(n_in: usize, hidden: &[usize], n_out: usize, params: &[f32]) -> Result<Self> {
        let expected = Self::parameter_count(n_in, hidden, n_out);
        if params.len() != expected {
            return Err(CoreError::DimensionMismatch {
                what: "network parameters".into(),
                expected,
                found: params.len(),
            });
        }
        let mut layers = Vec::with_capacity(hidden.len() + 1);
        let mut rest = params;
        let mut prev = n_in;
        for &h in hidden.iter().chain(std::iter::once(&n_out)) {
            let (w, r) = rest.split_at(prev * h);
            let (b, r) = r.split_at(h);
            layers.push(Dense::new(prev, h, w.to_vec(), b.to_vec())?);
            rest = r;
            prev = h;
        }
        Self::new(layers)
    }

    /// The conversion from training (f64) to runtime (f32): each parameter
    /// is rounded to the nearest f32.
    ///
    /// # Errors
    /// [`CoreError::NonFinite`] for a parameter that is not finite in f64 or
    /// overflows f32, otherwise as [`Mlp::from_parameters`].
    pub fn from_f64_parameters(n_in: usize, hidden: &[usize], n_out: usize, params: &[f64]) -> Result<Self> {
        let mut p32 = Vec::with_capacity(params.len());
        for (index, &p) in params.iter().enumerate() {
            let q = p as f32;
            if !q.is_finite() {
                return Err(CoreError::NonFinite { what: "network parameters (as f32)".into(), index, value: p });
            }
            p32.push(q);
        }
        Self::from_parameters(n_in, hidden, n_out, &p32)
    }

    /// All parameters in the documented order.
    #[must_use]
    pub fn parameters(&self) -> Vec<f32> {
        let mut p = Vec::with_capacity(self.n_params());
        for l in &self.layers {
            p.extend(l.weights_row_major());
            p.extend_from_slice(&l.bias);
        }
        p
    }

    /// All parameters widened exactly to f64 (for warm-starting training).
    #[must_use]
    pub fn parameters_f64(&self) -> Vec<f64> {
        self.parameters().into_iter().map(f64::from).collect()
    }

    /// Number of parameters (weights and biases).
    #[must_use]
    pub fn n_params(&self) -> usize {
        self.layers.iter().map(|l| l.weights_by_input.len() + l.bias.len()).sum()
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_in(&self) -> usize {
        self.layers[0].n_in()
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_out(&self) -> usize {
        self.layers[self.layers.len() - 1].n_out()
    }

    /// Sizes of the hidden layers.
    #[must_use]
    pub fn hidden(&self) -> Vec<usize> {
        self.layers[..self.layers.len() - 1].iter().map(Dense::n_out).collect()
    }

    /// The layers, input first.
    #[must_use]
    pub fn layers(&self) -> &[Dense] {
        &self.layers
    }

    /// Bound on the magnitude of output `j` for inputs in `[−1, 1]`.
    pub(crate) fn output_bound(&self, j: usize) -> f64 {
        self.layers[self.layers.len() - 1].row_bounds().get(j).copied().unwrap_or(0.0)
    }

    /// Evaluates one sample without allocating, with `options.tanh` in
    /// `options.arithmetic` (`options.isa` is not used).
    ///
    /// The result is finite for inputs in `[−1, 1]` (the normalised range);
    /// see [`ACTIVATION_LIMIT`].
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] when `input.len() != n_in()` or
    /// `output.len() != n_out()`.
    pub fn forward(&self, options: EvalOptions, input: &[f32], output: &mut [f32]) -> Result<()> {
        check_len("network input", self.n_in(), input.len())?;
        check_len("network output", self.n_out(), output.len())?;
        struct Forward<'a, 'b> {
            mlp: &'a Mlp,
            tanh: Tanh,
            input: &'a [f32],
            output: &'b mut [f32],
        }
        impl MaddFn<()> for Forward<'_, '_> {
            #[inline(always)]
            fn call<M: Madd>(self) {
                let mut a = [0.0; MAX_WIDTH];
                let mut b = [0.0; MAX_WIDTH];
                a[..self.input.len()].copy_from_slice(self.input);
                self.mlp.forward_in_place::<M>(self.tanh, &mut a, &mut b, self.output);
            }
        }
        arith::with(options.arithmetic, Forward { mlp: self, tanh: options.tanh, input, output });
        Ok(())
    }

    /// Evaluates one sample whose input is in `a[..n_in()]`; `b` is scratch
    /// and `y` receives `n_out()` values.
    #[inline(always)]
    pub(crate) fn forward_in_place<M: Madd>(
        &self,
        tanh: Tanh,
        a: &mut Activations,
        b: &mut Activations,
        y: &mut [f32],
    ) {
        let (mut cur, mut next) = (a, b);
        let last = self.layers.len() - 1;
        for layer in &self.layers[..last] {
            layer.forward_one::<M>(&cur[..layer.n_in()], &mut next[..layer.n_out()], Some(tanh));
            std::mem::swap(&mut cur, &mut next);
        }
        let out = &self.layers[last];
        out.forward_one::<M>(&cur[..out.n_in()], y, None);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Arithmetic;
    use approx::assert_relative_eq;

    /// Deterministic parameters in [-1, 1] without an RNG.
    fn params(n: usize) -> Vec<f32> {
        (0..n).map(|i| (i as f32 * 0.618_034).fract() * 2.0 - 1.0).collect()
    }

    fn reference_forward(m: &Mlp, x: &[f32]) -> Vec<f64> {
        let mut cur: Vec<f64> = x.iter().map(|&v| f64::from(v)).collect();
        for (i, l) in m.layers().iter().enumerate() {
            let mut next = vec![0.0; l.n_out()];
            for (j, out) in next.iter_mut().enumerate() {
                let mut acc = f64::from(l.bias()[j]);
                for (k, &c) in cur.iter().enumerate() {
                    acc += f64::from(l.weight(j, k).unwrap()) * c;
                }
                *out = if i + 1 < m.layers().len() { acc.tanh() } else { acc };
            }
            cur = next;
        }
        cur
    }

    #[test]
    fn forward_matches_an_f64_reference() {
        let n = Mlp::parameter_count(15, &[20, 10], 3);
        assert_eq!(n, 16 * 20 + 21 * 10 + 11 * 3);
        let m = Mlp::from_parameters(15, &[20, 10], 3, &params(n)).unwrap();
        let x: Vec<f32> = (0..15).map(|i| (i as f32 / 7.0) - 1.0).collect();
        let mut y = [0.0; 3];
        m.forward(EvalOptions::reference(), &x, &mut y).unwrap();
        let r = reference_forward(&m, &x);
        for j in 0..3 {
            assert_relative_eq!(f64::from(y[j]), r[j], epsilon = 1e-5, max_relative = 1e-5);
        }
    }

    #[test]
    fn parameter_order_round_trips_and_f64_conversion_rounds_to_nearest() {
        let shape = (4, [3usize, 2], 3);
        let n = Mlp::parameter_count(shape.0, &shape.1, shape.2);
        let p = params(n);
        let m = Mlp::from_parameters(shape.0, &shape.1, shape.2, &p).unwrap();
        assert_eq!(m.parameters(), p);
        assert_eq!(m.layers()[0].weight(0, 1), Some(p[1]));
        assert_eq!(m.layers()[0].weight(1, 0), Some(p[4]));
        assert_eq!(m.layers()[0].weight(3, 0), None);
        assert_eq!(m.layers()[0].bias()[0], p[12]);
        let wide = m.parameters_f64();
        assert_eq!(Mlp::from_f64_parameters(4, &[3, 2], 3, &wide).unwrap(), m);
        let mut near: Vec<f64> = wide.iter().map(|&w| w + 1e-12).collect();
        near[0] = 0.1;
        let m2 = Mlp::from_f64_parameters(4, &[3, 2], 3, &near).unwrap();
        assert_eq!(m2.parameters()[0], 0.1f32);
        assert_eq!(&m2.parameters()[1..], &p[1..]);
        near[5] = 1e39;
        assert!(matches!(Mlp::from_f64_parameters(4, &[3, 2], 3, &near), Err(CoreError::NonFinite { index: 5, .. })));
        near[5] = f64::NAN;
        assert!(Mlp::from_f64_parameters(4, &[3, 2], 3, &near).is_err());
    }

    #[test]
    fn tiles_read_only_the_inputs_of_their_blocks() {
        // Two 20-10 networks averaged: a 40 → 20 layer, block-diagonal.
        let mut w = vec![0.0f32; 20 * 40];
        for j in 0..20 {
            for k in 0..40 {
                if (j < 10) == (k < 20) {
                    w[j * 40 + k] = 0.25 + (j * 40 + k) as f32;
                }
            }
        }
        w[3 * 40 + 2] = 0.0; // a zero inside a block is still read
        for j in 15..20 {
            w[j * 40 + 39] = if j == 19 { -0.0 } else { 0.0 }; // the last input unread by the last five rows
        }
        let d = Dense::new(40, 20, w, vec![0.0; 20]).unwrap();
        let spans = |tiles: &[Tile]| -> Vec<(u16, u8, [u16; 2])> {
            tiles.iter().map(|t| (t.first, t.width, t.inputs)).collect()
        };
        assert_eq!(spans(d.tiles(10)), [(0, 10, [0, 20]), (10, 10, [20, 40])]);
        assert_eq!(spans(d.tiles(5)), [(0, 5, [0, 20]), (5, 5, [0, 20]), (10, 5, [20, 40]), (15, 5, [20, 39])]);
        assert_eq!(spans(&d.groups), [(0, 8, [0, 20]), (8, 8, [0, 40]), (16, 4, [20, 39])]);
        // A zero row reads nothing; widths that do not divide the layer
        // end in the smaller tiles, as the loops of the evaluators did.
        let mut w = vec![1.0f32; 7 * 3];
        w[3..6].fill(0.0);
        let d = Dense::new(3, 7, w, vec![0.0; 7]).unwrap();
        assert_eq!(spans(d.tiles(5)), [(0, 5, [0, 3]), (5, 2, [0, 3])]);
        assert_eq!(spans(&d.groups), [(0, 4, [0, 3]), (4, 1, [0, 3]), (5, 1, [0, 3]), (6, 1, [0, 3])]);
        let d = Dense::new(3, 1, vec![0.0; 3], vec![0.5]).unwrap();
        assert_eq!(spans(d.tiles(10)), [(0, 1, [0, 0])]);
        let mut y = [0.0];
        Mlp::new(vec![d]).unwrap().forward(EvalOptions::default(), &[1.0, 2.0, 3.0], &mut y).unwrap();
        assert_eq!(y, [0.5]);
    }

    #[test]
    fn shapes_are_validated() {
        assert!(Mlp::new(vec![]).is_err());
        let l0 = Dense::new(2, 3, vec![0.0; 6], vec![0.0; 3]).unwrap();
        let l1 = Dense::new(4, 1, vec![0.0; 4], vec![0.0]).unwrap();
        assert!(Mlp::new(vec![l0, l1]).is_err());
        assert!(Dense::new(2, 0, vec![], vec![]).is_err());
        assert!(Dense::new(2, 2, vec![0.0; 3], vec![0.0; 2]).is_err());
        assert!(Dense::new(MAX_WIDTH + 1, 1, vec![0.0; MAX_WIDTH + 1], vec![0.0]).is_err());
        // Shapes whose weight counts overflow are errors, not panics.
        assert!(Dense::new(usize::MAX, usize::MAX, vec![], vec![]).is_err());
        assert!(Mlp::zeros(usize::MAX, &[usize::MAX], 3).is_err());
        assert_eq!(Mlp::parameter_count(usize::MAX, &[usize::MAX], 3), usize::MAX);
        let huge = Dense::new(2, 1, vec![3e38, 3e38], vec![0.0]).unwrap();
        assert!(Mlp::new(vec![huge]).is_err());
        assert!(Mlp::zeros(3, &[4], 3).unwrap().forward(EvalOptions::default(), &[0.0; 2], &mut [0.0; 3]).is_err());
    }

    #[test]
    fn a_network_without_inputs_is_a_constant() {
        let m = Mlp::from_parameters(0, &[2], 1, &[0.5, -0.5, 2.0, 3.0, 1.0]).unwrap();
        let mut y = [0.0];
        for a in [Arithmetic::Fused, Arithmetic::Separate] {
            let options = EvalOptions { arithmetic: a, ..EvalOptions::reference() };
            m.forward(options, &[], &mut y).unwrap();
            let expected = a.mul_add(3.0, (-0.5f32).tanh(), a.mul_add(2.0, 0.5f32.tanh(), 1.0));
            assert_eq!(y[0], expected);
        }
    }
}

//! The f64 training network: forward pass and back-propagated Jacobian.
//!
//! Same function and parameter order as [`rrf_core::model::Mlp`] (tanh hidden
//! layers, linear output; layer by layer, each layer's weights row-major
//! `n_out × n_in`, then its biases), in f64.

use nalgebra::DMatrix;

use crate::error::{Result, TrainError, check_len};

/// The shape of a multilayer perceptron, and its f64 evaluation.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Network {
    /// Width of each layer, inputs first, outputs last.
    widths: Vec<usize>,
    /// Offset of each layer's parameters.
    offsets: Vec<usize>,
    count: usize,
}

/// Per-layer activations of one sample: `a[0]` the input, `a[ℓ + 1]` the
/// output of layer ℓ (tanh for hidden layers, linear for the last).
#[derive(Debug, Clone, PartialEq)]
pub struct Activations {
    a: Vec<Vec<f64>>,
    delta: Vec<f64>,
    next: Vec<f64>,
}

impl Activations {
    /// The network's outputs after [`Network::forward`].
    #[must_use]
    pub fn output(&self) -> &[f64] {
        self.a.last().map_or(&[], Vec::as_slice)
    }
}

impl Network {
    /// A network with `n_in` inputs, the given hidden widths and `n_out`
    /// outputs.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for a zero-width hidden layer or no
    /// outputs, or widths above [`rrf_core::MAX_WIDTH`] (what the runtime
    /// model accepts).
    pub fn new(n_in: usize, hidden: &[usize], n_out: usize) -> Result<Self> {
        if n_out == 0 || hidden.contains(&0) {
            return Err(TrainError::InvalidParameter {
                parameter: "hidden",
                value: format!("{hidden:?} with {n_out} outputs"),
                reason: "every layer needs at least one unit",
            });
        }
        let widths: Vec<usize> =
            std::iter::once(n_in).chain(hidden.iter().copied()).chain(std::iter::once(n_out)).collect();
        if widths.iter().any(|&w| w > rrf_core::MAX_WIDTH) {
            return Err(TrainError::InvalidParameter {
                parameter: "hidden",
                value: format!("{widths:?}"),
                reason: "layer widths are limited to rrf_core::MAX_WIDTH",
            });
        }
        let mut offsets = Vec::with_capacity(widths.len() - 1);
        let mut count = 0;
        for w in widths.windows(2) {
            offsets.push(count);
            count += (w[0] + 1) * w[1];
        }
        Ok(Self { widths, offsets, count })
    }

    /// Number of inputs.
    #[must_use]
    pub fn n_in(&self) -> usize {
        self.widths[0]
    }

    /// Number of outputs.
    #[must_use]
    pub fn n_out(&self) -> usize {
        self.widths[self.widths.len() - 1]
    }

    /// Hidden layer widths.
    #[must_use]
    pub fn hidden(&self) -> &[usize] {
        &self.widths[1..self.widths.len() - 1]
    }

    /// Number of weight layers (hidden layers + 1).
    #[must_use]
    pub fn layers(&self) -> usize {
        self.offsets.len()
    }

    /// `(n_in, n_out, offset)` of layer `l`.
    #[must_use]
    pub fn layer(&self, l: usize) -> (usize, usize, usize) {
        (self.widths[l], self.widths[l + 1], self.offsets[l])
    }

    /// Number of parameters (equals [`rrf_core::model::Mlp::parameter_count`]).
    #[must_use]
    pub fn parameter_count(&self) -> usize {
        self.count
    }

    /// Buffers for [`forward`](Self::forward).
    #[must_use]
    pub fn activations(&self) -> Activations {
        let max = self.widths.iter().copied().max().unwrap_or(0);
        Activations {
            a: self.widths.iter().map(|&w| vec![0.0; w]).collect(),
            delta: vec![0.0; max],
            next: vec![0.0; max],
        }
    }

    /// Forward pass of one sample; the outputs are in `acts.output()`.
    /// `params` and `x` must have the lengths of this shape (callers in this
    /// crate check them once per dataset).
    pub fn forward(&self, params: &[f64], x: &[f64], acts: &mut Activations) {
        acts.a[0].copy_from_slice(x);
        let last = self.layers() - 1;
        for l in 0..=last {
            let (n_in, n_out, off) = self.layer(l);
            let (w, b) = params[off..off + (n_in + 1) * n_out].split_at(n_in * n_out);
            let (before, after) = acts.a.split_at_mut(l + 1);
            let input = &before[l];
            for (j, out) in after[0].iter_mut().enumerate() {
                let row = &w[j * n_in..(j + 1) * n_in];
                let z = b[j] + row.iter().zip(input).map(|(wk, xk)| wk * xk).sum::<f64>();
                *out = if l < last { z.tanh() } else { z };
            }
        }
    }

    /// After [`forward`](Self::forward), writes `∂y_o/∂params` into `grad`
    /// (length [`parameter_count`](Self::parameter_count)): one backward
    /// pass for output `o` (Hagan & Menhaj 1994, "Training feedforward
    /// networks with the Marquardt algorithm", IEEE TNN 5(6),
    /// doi:10.1109/72.329697).
    pub fn output_gradient(&self, params: &[f64], acts: &mut Activations, o: usize, grad: &mut [f64]) {
        let last = self.layers() - 1;
        // Output layer: only row o depends on the weights.
        let (n_in, n_out, off) = self.layer(last);
        let block = &mut grad[off..off + (n_in + 1) * n_out];
        block.fill(0.0);
        block[o * n_in..(o + 1) * n_in].copy_from_slice(&acts.a[last]);
        block[n_in * n_out + o] = 1.0;
        if last == 0 {
            return;
        }
        // δ for the last hidden layer: W_L[o, j]·(1 − a_j²).
        let w_last = &params[off..off + n_in * n_out];
        for (j, d) in acts.delta[..n_in].iter_mut().enumerate() {
            let a = acts.a[last][j];
            *d = w_last[o * n_in + j] * (1.0 - a * a);
        }
        for l in (0..last).rev() {
            let (n_in, n_out, off) = self.layer(l);
            let (gw, gb) = grad[off..off + (n_in + 1) * n_out].split_at_mut(n_in * n_out);
            let input = &acts.a[l];
            for j in 0..n_out {
                let d = acts.delta[j];
                gb[j] = d;
                for (g, &x) in gw[j * n_in..(j + 1) * n_in].iter_mut().zip(input) {
                    *g = d * x;
                }
            }
            if l > 0 {
                let w = &params[off..off + n_in * n_out];
                for k in 0..n_in {
                    let s: f64 = (0..n_out).map(|j| w[j * n_in + k] * acts.delta[j]).sum();
                    let a = input[k];
                    acts.next[k] = s * (1.0 - a * a);
                }
                std::mem::swap(&mut acts.delta, &mut acts.next);
            }
        }
    }

    /// The `n_out × parameter_count` Jacobian of the outputs at one input.
    ///
    /// # Errors
    /// [`TrainError::DimensionMismatch`] for slices of the wrong length.
    pub fn jacobian(&self, params: &[f64], x: &[f64]) -> Result<DMatrix<f64>> {
        check_len("network parameters", self.count, params.len())?;
        check_len("network inputs", self.n_in(), x.len())?;
        let mut acts = self.activations();
        self.forward(params, x, &mut acts);
        let mut j = DMatrix::zeros(self.n_out(), self.count);
        let mut g = vec![0.0; self.count];
        for o in 0..self.n_out() {
            self.output_gradient(params, &mut acts, o, &mut g);
            for (c, &v) in g.iter().enumerate() {
                j[(o, c)] = v;
            }
        }
        Ok(j)
    }

    /// The outputs at one input.
    ///
    /// # Errors
    /// [`TrainError::DimensionMismatch`] for slices of the wrong length.
    pub fn eval(&self, params: &[f64], x: &[f64]) -> Result<Vec<f64>> {
        check_len("network parameters", self.count, params.len())?;
        check_len("network inputs", self.n_in(), x.len())?;
        let mut acts = self.activations();
        self.forward(params, x, &mut acts);
        Ok(acts.output().to_vec())
    }
}

impl Network {
    /// The network that outputs the mean of `k` networks of this shape, `k`
    /// times as wide: hidden layers side by side (each member's units read
    /// only its own units of the layer below: block-diagonal weights, zero
    /// elsewhere), the output layer the members' output weights and biases
    /// divided by `k`. `members` holds the `k` parameter vectors in this
    /// shape's order; the result's parameters are in the merged shape's.
    /// Averaging the members of an ensemble reduces the variance of a fit to
    /// noisy targets (Breiman 1996, "Bagging predictors", Machine Learning
    /// 24, doi:10.1007/BF00058655; here the members differ by their initial
    /// weights), and the merged network is one dense network that the
    /// runtime evaluates like any other.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for no members or a merged width
    /// above [`rrf_core::MAX_WIDTH`]; [`TrainError::DimensionMismatch`] for a
    /// parameter vector of the wrong length.
    pub fn average(&self, members: &[&[f64]]) -> Result<(Network, Vec<f64>)> {
        let k = members.len();
        if k == 0 {
            return Err(TrainError::InvalidParameter {
                parameter: "members",
                value: "0".into(),
                reason: "an ensemble needs at least one network",
            });
        }
        for m in members {
            check_len("ensemble member parameters", self.count, m.len())?;
        }
        let hidden: Vec<usize> = self.hidden().iter().map(|&h| h * k).collect();
        let merged = Network::new(self.n_in(), &hidden, self.n_out())?;
        let mut out = vec![0.0; merged.count];
        let last = self.layers() - 1;
        for l in 0..=last {
            let (n_in, n_out, off) = self.layer(l);
            let (m_in, _, m_off) = merged.layer(l);
            for (member, p) in members.iter().enumerate() {
                let (w, b) = p[off..off + (n_in + 1) * n_out].split_at(n_in * n_out);
                // Where this member's units sit among the merged layer's
                // inputs (all of them for the first layer) and outputs (all
                // of them, averaged, for the last).
                let col0 = if l == 0 { 0 } else { member * n_in };
                let row0 = if l == last { 0 } else { member * n_out };
                let scale = if l == last { 1.0 / k as f64 } else { 1.0 };
                let (mw, mb) =
                    out[m_off..m_off + (m_in + 1) * merged.widths[l + 1]].split_at_mut(m_in * merged.widths[l + 1]);
                for j in 0..n_out {
                    for i in 0..n_in {
                        mw[(row0 + j) * m_in + col0 + i] += scale * w[j * n_in + i];
                    }
                    mb[row0 + j] += scale * b[j];
                }
            }
        }
        Ok((merged, out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_count_matches_rrf_core() {
        for (n_in, hidden, n_out) in [(15, vec![20, 10], 3), (0, vec![2], 1), (4, vec![], 3), (3, vec![5, 4, 2], 2)] {
            let net = Network::new(n_in, &hidden, n_out).unwrap();
            assert_eq!(net.parameter_count(), rrf_core::model::Mlp::parameter_count(n_in, &hidden, n_out));
        }
        assert_eq!(Network::new(15, &[20, 10], 3).unwrap().parameter_count(), 563);
        assert!(Network::new(3, &[0], 3).is_err());
        assert!(Network::new(3, &[2], 0).is_err());
        assert!(Network::new(3, &[rrf_core::MAX_WIDTH + 1], 3).is_err());
    }

    /// A deterministic stream of numbers in [−1, 1) from `seed`
    /// (xorshift64), for the property tests' weights and inputs.
    fn uniform_stream(seed: u64) -> impl FnMut() -> f64 {
        let mut s = seed | 1;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }
    }

    #[test]
    fn average_of_one_network_is_itself_and_bad_members_are_refused() {
        let net = Network::new(3, &[4, 2], 2).unwrap();
        let p: Vec<f64> = (0..net.parameter_count()).map(|i| (i as f64 * 0.37).sin()).collect();
        let (merged, q) = net.average(&[&p]).unwrap();
        assert_eq!(merged, net);
        assert_eq!(q, p);
        assert!(net.average(&[]).is_err());
        assert!(net.average(&[&p[1..]]).is_err());
        let wide = Network::new(3, &[rrf_core::MAX_WIDTH / 2 + 1], 1).unwrap();
        let w = vec![0.0; wide.parameter_count()];
        assert!(wide.average(&[&w, &w]).is_err(), "merged width past MAX_WIDTH");
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 64,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0x5eed),
            ..Default::default()
        })]

        /// Back-propagation against central differences of the forward
        /// pass, over random shapes (0–5 inputs, 0–3 hidden layers of 1–6
        /// units, 1–3 outputs), weights in [−2, 2] and inputs in [−1, 1].
        /// Tolerance: 1e-7 absolute plus 1e-6 relative per entry, far above
        /// the ~1e-10 of the differences' truncation and rounding error.
        #[test]
        fn backprop_matches_central_differences(
            n_in in 0usize..6,
            hidden in proptest::collection::vec(1usize..7, 0..4),
            n_out in 1usize..4,
            seed in proptest::prelude::any::<u64>(),
        ) {
            let net = Network::new(n_in, &hidden, n_out).unwrap();
            let mut next = uniform_stream(seed);
            let p: Vec<f64> = (0..net.parameter_count()).map(|_| 2.0 * next()).collect();
            let x: Vec<f64> = (0..n_in).map(|_| next()).collect();
            let jac = net.jacobian(&p, &x).unwrap();
            let h = 1e-5;
            let mut q = p.clone();
            for c in 0..p.len() {
                q[c] = p[c] + h;
                let plus = net.eval(&q, &x).unwrap();
                q[c] = p[c] - h;
                let minus = net.eval(&q, &x).unwrap();
                q[c] = p[c];
                for o in 0..n_out {
                    let num = (plus[o] - minus[o]) / (2.0 * h);
                    let tol = 1e-7 + 1e-6 * num.abs();
                    proptest::prop_assert!((jac[(o, c)] - num).abs() <= tol, "output {o} param {c}: {} vs {num}", jac[(o, c)]);
                }
            }
        }
    }

    #[test]
    fn forward_matches_rrf_core_in_f64_and_f32() {
        let net = Network::new(4, &[5, 3], 3).unwrap();
        let p: Vec<f64> = (0..net.parameter_count()).map(|i| ((i as f64) * 0.731).sin()).collect();
        let x = [0.3, -0.7, 0.1, 0.9];
        let y = net.eval(&p, &x).unwrap();
        let mlp = rrf_core::model::Mlp::from_f64_parameters(4, &[5, 3], 3, &p).unwrap();
        let mut y32 = [0.0f32; 3];
        mlp.forward(rrf_core::EvalOptions::reference(), &x.map(|v| v as f32), &mut y32).unwrap();
        for (a, b) in y.iter().zip(y32) {
            assert!((a - f64::from(b)).abs() < 1e-5, "{a} {b}");
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::test_runner::Config {
            cases: 64,
            rng_seed: proptest::test_runner::RngSeed::Fixed(0xa7e5),
            ..Default::default()
        })]

        /// The merged network's outputs are the mean of its members', over
        /// random shapes (0–4 inputs, 0–3 hidden layers of 1–5 units, 1–3
        /// outputs), 1–4 members, weights in [−2, 2], inputs in [−1, 1];
        /// tolerance 1e-12 (the sums differ only in rounding order).
        #[test]
        fn average_outputs_the_mean_of_the_members(
            n_in in 0usize..5,
            hidden in proptest::collection::vec(1usize..6, 0..4),
            n_out in 1usize..4,
            k in 1usize..5,
            seed in proptest::prelude::any::<u64>(),
        ) {
            let net = Network::new(n_in, &hidden, n_out).unwrap();
            let mut next = uniform_stream(seed);
            let members: Vec<Vec<f64>> = (0..k).map(|_| (0..net.parameter_count()).map(|_| 2.0 * next()).collect()).collect();
            let refs: Vec<&[f64]> = members.iter().map(Vec::as_slice).collect();
            let (merged, q) = net.average(&refs).unwrap();
            proptest::prop_assert_eq!(merged.hidden().to_vec(), hidden.iter().map(|h| h * k).collect::<Vec<_>>());
            for _ in 0..4 {
                let x: Vec<f64> = (0..n_in).map(|_| next()).collect();
                let got = merged.eval(&q, &x).unwrap();
                for (o, g) in got.iter().enumerate() {
                    let mean = members.iter().map(|m| net.eval(m, &x).unwrap()[o]).sum::<f64>() / k as f64;
                    proptest::prop_assert!((g - mean).abs() < 1e-12, "output {}: {} vs {}", o, g, mean);
                }
            }
        }
    }
}

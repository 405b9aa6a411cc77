//! MLP training as a streaming least-squares problem: back-propagated
//! Jacobian rows accumulated into `JᵀJ` and `Jᵀe` block by block.

use crate::error::{Result, TrainError, check_finite, check_len};
use crate::{NormalEquations, NormalEquationsProblem, accumulate_blocks, sum_blocks};

use super::Network;

/// Samples per block by default: 256 samples × 3 outputs = 768 Jacobian
/// rows, enough for the matrix-multiply kernel to run near its peak, and
/// `768 × W` doubles of scratch per thread (1.3 MB for the 20-10 network).
pub const DEFAULT_BLOCK_SAMPLES: usize = 256;

/// Normalised samples: row-major inputs and targets.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    inputs: Values,
    targets: Values,
    n_in: usize,
    n_out: usize,
}

/// Row-major values, as given or as f32 (half the memory; each read widens
/// exactly to f64, so the arithmetic is the same).
#[derive(Debug, Clone, PartialEq)]
enum Values {
    F64(Vec<f64>),
    F32(Vec<f32>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::F32(v) => v.len(),
        }
    }

    /// Row `range` as f64: borrowed, or widened into `buf`.
    fn row<'a>(&'a self, range: std::ops::Range<usize>, buf: &'a mut [f64]) -> &'a [f64] {
        match self {
            Values::F64(v) => &v[range],
            Values::F32(v) => {
                let out = &mut buf[..range.len()];
                for (o, x) in out.iter_mut().zip(&v[range]) {
                    *o = f64::from(*x);
                }
                out
            }
        }
    }

    /// [`TrainError::NonFinite`] at the first NaN or infinite value.
    fn check_finite(&self, what: &str) -> Result<()> {
        match self {
            Values::F64(v) => check_finite(v, what),
            Values::F32(v) => match v.iter().position(|x| !x.is_finite()) {
                None => Ok(()),
                Some(index) => Err(TrainError::NonFinite { what: what.to_owned(), index, value: f64::from(v[index]) }),
            },
        }
    }
}

impl Samples {
    /// Samples from row-major `inputs` (`len × n_in`) and `targets`
    /// (`len × n_out`).
    ///
    /// # Errors
    /// [`TrainError::DimensionMismatch`] when the lengths do not agree,
    /// [`TrainError::NonFinite`] for NaN or infinite values.
    pub fn new(inputs: Vec<f64>, targets: Vec<f64>, n_in: usize, n_out: usize) -> Result<Self> {
        Self::checked(Values::F64(inputs), Values::F64(targets), n_in, n_out)
    }

    /// As [`new`](Self::new) from f32 values, kept as f32: half the memory
    /// of f64 values (what the leaf trainer uses: its normalised samples are
    /// f32, as the runtime leaf computes them), widened exactly when read.
    ///
    /// # Errors
    /// As [`new`](Self::new).
    pub fn from_f32(inputs: Vec<f32>, targets: Vec<f32>, n_in: usize, n_out: usize) -> Result<Self> {
        Self::checked(Values::F32(inputs), Values::F32(targets), n_in, n_out)
    }

    fn checked(inputs: Values, targets: Values, n_in: usize, n_out: usize) -> Result<Self> {
        let len = targets.len().checked_div(n_out).unwrap_or(0);
        check_len("targets (samples × outputs)", len * n_out, targets.len())?;
        check_len("inputs (samples × inputs)", len * n_in, inputs.len())?;
        inputs.check_finite("inputs")?;
        targets.check_finite("targets")?;
        Ok(Self { inputs, targets, n_in, n_out })
    }

    /// Number of samples.
    #[must_use]
    pub fn len(&self) -> usize {
        self.targets.len().checked_div(self.n_out).unwrap_or(0)
    }

    /// Whether there are no samples.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Inputs of sample `i`.
    #[must_use]
    pub fn input(&self, i: usize) -> Vec<f64> {
        let mut buf = vec![0.0; self.n_in];
        self.input_into(i, &mut buf).to_vec()
    }

    /// Targets of sample `i`.
    #[must_use]
    pub fn target(&self, i: usize) -> Vec<f64> {
        let mut buf = vec![0.0; self.n_out];
        self.target_into(i, &mut buf).to_vec()
    }

    /// Inputs of sample `i`, borrowed or widened into `buf` (`n_in` long).
    fn input_into<'a>(&'a self, i: usize, buf: &'a mut [f64]) -> &'a [f64] {
        self.inputs.row(i * self.n_in..(i + 1) * self.n_in, buf)
    }

    /// Targets of sample `i`, borrowed or widened into `buf`.
    fn target_into<'a>(&'a self, i: usize, buf: &'a mut [f64]) -> &'a [f64] {
        self.targets.row(i * self.n_out..(i + 1) * self.n_out, buf)
    }
}

/// An MLP fitted to samples by least squares,
/// `E(w) = Σ_i ‖Φ(x_i, w) − y_i‖² + decay·‖w‖²`, in streaming form: each block of samples is forwarded,
/// its Jacobian rows back-propagated (one backward pass per output) into an
/// `W × 3B` buffer, and `JᵀJ`, `Jᵀe` accumulated by
/// [`accumulate_blocks`] (in parallel with the `rayon` feature, with
/// bit-identical results). Memory is `O(W² + B·W)` for any number of
/// samples.
#[derive(Debug, Clone)]
pub struct MlpProblem {
    net: Network,
    train: Samples,
    validation: Option<Samples>,
    decay: f64,
    block: usize,
}

impl MlpProblem {
    /// The problem of fitting `net` to `train`, with optional validation
    /// samples.
    ///
    /// # Errors
    /// [`TrainError::DimensionMismatch`] when the samples' widths differ
    /// from the network's; [`TrainError::InvalidParameter`] for no training
    /// samples.
    pub fn new(net: Network, train: Samples, validation: Option<Samples>) -> Result<Self> {
        for s in std::iter::once(&train).chain(validation.as_ref()) {
            check_len("sample inputs", net.n_in(), s.n_in)?;
            check_len("sample targets", net.n_out(), s.n_out)?;
        }
        if train.is_empty() {
            return Err(TrainError::InvalidParameter {
                parameter: "train",
                value: "0 samples".into(),
                reason: "training needs samples",
            });
        }
        Ok(Self { net, train, validation, decay: 0.0, block: DEFAULT_BLOCK_SAMPLES })
    }

    /// L2 weight decay: adds `decay·‖w‖²` to the cost (≥ 0).
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for a negative or non-finite value.
    pub fn with_weight_decay(mut self, decay: f64) -> Result<Self> {
        if !(decay >= 0.0 && decay.is_finite()) {
            return Err(TrainError::InvalidParameter {
                parameter: "weight_decay",
                value: decay.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        self.decay = decay;
        Ok(self)
    }

    /// Samples per block (≥ 1; default [`DEFAULT_BLOCK_SAMPLES`]). The block
    /// partition, and therefore the rounding of the sums, depends on it.
    ///
    /// # Errors
    /// [`TrainError::InvalidParameter`] for 0.
    pub fn with_block_samples(mut self, block: usize) -> Result<Self> {
        if block == 0 {
            return Err(TrainError::InvalidParameter {
                parameter: "block_samples",
                value: "0".into(),
                reason: "must be at least 1",
            });
        }
        self.block = block;
        Ok(self)
    }

    /// The network shape.
    #[must_use]
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The training samples.
    #[must_use]
    pub fn train(&self) -> &Samples {
        &self.train
    }

    /// The validation samples, if any.
    #[must_use]
    pub fn validation(&self) -> Option<&Samples> {
        self.validation.as_ref()
    }

    fn blocks(&self, s: &Samples) -> usize {
        s.len().div_ceil(self.block)
    }

    /// `Σ ‖Φ(x_i) − y_i‖²` over `s`, in blocks (no weight decay).
    fn sum_of_squares(&self, params: &[f64], s: &Samples) -> f64 {
        let block = self.block;
        sum_blocks(self.blocks(s), |b| {
            let mut acts = self.net.activations();
            let (mut x, mut t) = (vec![0.0; s.n_in], vec![0.0; s.n_out]);
            let mut sum = 0.0;
            for i in b * block..((b + 1) * block).min(s.len()) {
                self.net.forward(params, s.input_into(i, &mut x), &mut acts);
                // One square at a time, in the order of `add_block`, so that
                // the cost equals the normal equations' bit for bit.
                for (y, t) in acts.output().iter().zip(s.target_into(i, &mut t)) {
                    sum += (y - t) * (y - t);
                }
            }
            sum
        })
    }

    fn decay_cost(&self, params: &[f64]) -> f64 {
        if self.decay > 0.0 { self.decay * params.iter().map(|w| w * w).sum::<f64>() } else { 0.0 }
    }
}

impl NormalEquationsProblem for MlpProblem {
    fn parameter_count(&self) -> usize {
        self.net.parameter_count()
    }

    fn cost(&mut self, params: &[f64]) -> f64 {
        self.sum_of_squares(params, &self.train) + self.decay_cost(params)
    }

    fn normal_equations(&mut self, params: &[f64], ne: &mut NormalEquations) {
        let (net, s, block) = (&self.net, &self.train, self.block);
        let n_out = net.n_out();
        let w = net.parameter_count();
        accumulate_blocks(ne, block * n_out, self.blocks(s), |b, jt, e| {
            let mut acts = net.activations();
            let (mut x, mut t) = (vec![0.0; s.n_in], vec![0.0; n_out]);
            let cols = jt.as_mut_slice();
            let range = b * block..((b + 1) * block).min(s.len());
            let rows = range.len() * n_out;
            for (k, i) in range.enumerate() {
                net.forward(params, s.input_into(i, &mut x), &mut acts);
                let target = s.target_into(i, &mut t);
                for (o, t) in target.iter().enumerate() {
                    let c = k * n_out + o;
                    e[c] = acts.output()[o] - t;
                    net.output_gradient(params, &mut acts, o, &mut cols[c * w..(c + 1) * w]);
                }
            }
            rows
        });
        if self.decay > 0.0 {
            // decay·‖w‖² as the residuals √decay·w: JᵀJ += decay·I, Jᵀe += decay·w.
            for (j, &p) in params.iter().enumerate() {
                ne.jtj[(j, j)] += self.decay;
                ne.jte[j] += self.decay * p;
            }
            ne.cost += self.decay_cost(params);
        }
    }

    fn validation_cost(&mut self, params: &[f64]) -> Option<f64> {
        self.validation.as_ref().map(|v| self.sum_of_squares(params, v))
    }
}

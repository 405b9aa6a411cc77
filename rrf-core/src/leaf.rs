//! One leaf of an RRF: input mask, normalisation and network.

use glam::Vec3;

use crate::arith::{self, Madd, MaddFn};
use crate::error::check_len;
use crate::layout::InputMask;
use crate::minmax::MinMax;
use crate::minmax::{self, YMAX, YMIN};
use crate::mlp::Activations;
use crate::mlp::Mlp;
use crate::options::EvalOptions;
use crate::tanh::Tanh;
use crate::{CoreError, MAX_WIDTH, Result};

/// Bound on any output a valid leaf can produce, after de-normalisation.
pub const OUTPUT_LIMIT: f64 = 1e37;

/// How a leaf's de-normalised network outputs `y` map to radiance.
///
/// Training fits the network to the encoded targets; evaluation decodes.
/// The roots are variance-stabilising transforms (Bartlett 1947; the cube
/// root is Wilson and Hilferty's 1931 for gamma-like data): a
/// squared-error fit of `L^(1/k)` weighs dim and bright radiance more
/// evenly than a fit of `L`, and the decoded output cannot be negative.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]
pub enum OutputEncoding {
    /// The outputs are the radiance: `L = y` (code 0; every model before
    /// this encoding existed).
    #[default]
    Linear,
    /// The outputs are the square root of the radiance: `L = max(y, 0)²`
    /// (code 1).
    Sqrt,
    /// The outputs are the cube root of the radiance: `L = max(y, 0)³`,
    /// computed as `(z·z)·z` (code 2).
    Cbrt,
}

impl OutputEncoding {
    /// The code stored in the model file (section `OENC`).
    #[must_use]
    pub fn code(self) -> u32 {
        self.power() - 1
    }

    /// The encoding of a code, `None` for a code this version does not know.
    #[must_use]
    pub fn from_code(code: u32) -> Option<Self> {
        match code {
            0 => Some(OutputEncoding::Linear),
            1 => Some(OutputEncoding::Sqrt),
            2 => Some(OutputEncoding::Cbrt),
            _ => None,
        }
    }

    /// `k`: the output is the `k`-th root of the radiance (1 for linear).
    #[must_use]
    pub fn power(self) -> u32 {
        match self {
            OutputEncoding::Linear => 1,
            OutputEncoding::Sqrt => 2,
            OutputEncoding::Cbrt => 3,
        }
    }

    /// The value training fits for a radiance target `t`: `t`, `√t` or
    /// `∛t` (the cube root in f64, rounded to f32). `None` where the
    /// encoding cannot represent `t` (a negative or NaN target under a
    /// root).
    #[must_use]
    pub fn encode(self, t: f32) -> Option<f32> {
        match self {
            OutputEncoding::Linear => Some(t),
            OutputEncoding::Sqrt => (t >= 0.0).then(|| t.sqrt()),
            OutputEncoding::Cbrt => (t >= 0.0).then(|| f64::from(t).cbrt() as f32),
        }
    }

    /// The radiance of a de-normalised output `y` (the inverse of
    /// [`OutputEncoding::encode`] on its range): `y`, or `z^k` with
    /// `z = max(y, 0)`, multiplied left to right.
    #[inline(always)]
    #[must_use]
    pub fn decode(self, y: f32) -> f32 {
        if self == OutputEncoding::Linear {
            return y;
        }
        let z = y.max(0.0);
        let mut r = z;
        for _ in 1..self.power() {
            r *= z;
        }
        r
    }

    /// The bound on the decoded output of an output bounded by `bound`.
    fn decoded_bound(self, bound: f64) -> f64 {
        bound.powi(self.power() as i32)
    }
}

/// The network of one kd-tree leaf together with everything needed to feed
/// it raw attributes: which columns it reads ([`InputMask`]), how they are
/// scaled, and how its three outputs map back to RGB radiance.
///
/// # Evaluation semantics
/// Each kept raw attribute is normalised with the leaf's [`MinMax`] and then
/// **clamped to `[−1, 1]`**, i.e. to the range seen in training: outside it a
/// network's extrapolation is unreliable, and clamping makes the output
/// finite for any input. A NaN attribute becomes −1 (the low end of its
/// range). Because the weights are bounded at construction (see
/// [`crate::mlp::ACTIVATION_LIMIT`] and [`OUTPUT_LIMIT`]), the result is
/// always finite. The de-normalised outputs are then decoded by the leaf's
/// [`OutputEncoding`]: a [`OutputEncoding::Linear`] leaf's outputs are not
/// clamped to be non-negative (a renderer may clamp the summed radiance); a
/// root encoding's are powers of non-negative values.
#[derive(Debug, Clone, PartialEq)]
pub struct Leaf {
    mask: InputMask,
    input: MinMax,
    output: MinMax,
    mlp: Mlp,
    encoding: OutputEncoding,
}

/// Clamps to `[YMIN, YMAX]`, sending NaN to `YMIN`.
///
/// Not `f32::clamp`, which passes NaN through: `max` returns its non-NaN
/// operand, so NaN becomes `YMIN` and the output stays finite.
#[inline(always)]
#[allow(clippy::manual_clamp)]
fn clamp_unit(y: f32) -> f32 {
    y.max(YMIN).min(YMAX)
}

impl Leaf {
    /// A leaf from its parts.
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] unless the mask, the input
    /// normalisation and the network's inputs have the same width and the
    /// network has 3 outputs with a 3-column output normalisation;
    /// [`CoreError::InvalidModel`] when an output could exceed
    /// [`OUTPUT_LIMIT`].
    pub fn new(mask: InputMask, input: MinMax, output: MinMax, mlp: Mlp) -> Result<Self> {
        check_len("input normalisation columns", mask.len(), input.len())?;
        check_len("network inputs", mask.len(), mlp.n_in())?;
        check_len("network outputs (RGB)", 3, mlp.n_out())?;
        check_len("output normalisation columns", 3, output.len())?;
        let leaf = Self { mask, input, output, mlp, encoding: OutputEncoding::Linear };
        leaf.check_bounds()?;
        Ok(leaf)
    }

    /// The same leaf with its outputs decoded by `encoding`.
    ///
    /// # Errors
    /// [`CoreError::InvalidModel`] when a decoded output could exceed
    /// [`OUTPUT_LIMIT`].
    pub fn with_output_encoding(mut self, encoding: OutputEncoding) -> Result<Self> {
        self.encoding = encoding;
        self.check_bounds()?;
        Ok(self)
    }

    fn check_bounds(&self) -> Result<()> {
        for (j, (gain, xoffset)) in self.output.columns().enumerate() {
            let linear =
                (self.mlp.output_bound(j) + f64::from(YMIN).abs()) / f64::from(gain) + f64::from(xoffset).abs();
            let bound = self.encoding.decoded_bound(linear);
            if bound > OUTPUT_LIMIT {
                return Err(CoreError::InvalidModel {
                    reason: format!("output {j} can reach {bound:e} > {OUTPUT_LIMIT:e}"),
                });
            }
        }
        Ok(())
    }

    /// How the de-normalised outputs map to radiance.
    #[must_use]
    pub fn output_encoding(&self) -> OutputEncoding {
        self.encoding
    }

    /// Which raw columns the network reads.
    #[must_use]
    pub fn mask(&self) -> &InputMask {
        &self.mask
    }

    /// Normalisation of the kept input columns.
    #[must_use]
    pub fn input_normalisation(&self) -> &MinMax {
        &self.input
    }

    /// Normalisation of the RGB outputs.
    #[must_use]
    pub fn output_normalisation(&self) -> &MinMax {
        &self.output
    }

    /// The network.
    #[must_use]
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// Evaluates the leaf on a raw input vector of length `mask().dim()`
    /// (training measures its leaves with [`EvalOptions::reference`], the
    /// same bits on every CPU; `options.isa` is not used).
    ///
    /// # Errors
    /// [`CoreError::DimensionMismatch`] for a vector of the wrong length.
    pub fn eval_raw(&self, options: EvalOptions, raw: &[f32]) -> Result<Vec3> {
        check_len("raw input vector", self.mask.dim(), raw.len())?;
        Ok(self.eval_raw_unchecked(options, raw))
    }

    /// As [`Leaf::eval_raw`]; `raw` must be at least `mask().dim()` long.
    #[inline]
    pub(crate) fn eval_raw_unchecked(&self, options: EvalOptions, raw: &[f32]) -> Vec3 {
        struct Eval<'a> {
            leaf: &'a Leaf,
            tanh: Tanh,
            raw: &'a [f32],
        }
        impl MaddFn<Vec3> for Eval<'_> {
            #[inline(always)]
            fn call<M: Madd>(self) -> Vec3 {
                self.leaf.eval_raw_generic::<M>(self.tanh, self.raw)
            }
        }
        arith::with(options.arithmetic, Eval { leaf: self, tanh: options.tanh, raw })
    }

    #[inline(always)]
    fn eval_raw_generic<M: Madd>(&self, tanh: Tanh, raw: &[f32]) -> Vec3 {
        let mut a: Activations = [0.0; MAX_WIDTH];
        let mut b: Activations = [0.0; MAX_WIDTH];
        for (slot, (&k, (gain, xoffset))) in a.iter_mut().zip(self.mask.kept_raw().iter().zip(self.input.columns())) {
            *slot = clamp_unit(minmax::apply(gain, xoffset, raw[usize::from(k)]));
        }
        let mut y = [0.0; 3];
        self.mlp.forward_in_place::<M>(tanh, &mut a, &mut b, &mut y);
        self.denormalise(y)
    }

    #[inline]
    fn denormalise(&self, y: [f32; 3]) -> Vec3 {
        let g = self.output.gain();
        let o = self.output.xoffset();
        let e = self.encoding;
        Vec3::new(
            e.decode(minmax::reverse(g[0], o[0], y[0])),
            e.decode(minmax::reverse(g[1], o[1], y[1])),
            e.decode(minmax::reverse(g[2], o[2], y[2])),
        )
    }
}

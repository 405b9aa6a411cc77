//! How a model evaluates: one value for every setting.

use crate::arith::Arithmetic;
use crate::isa::Isa;
use crate::tanh::Tanh;

/// How [`crate::Rrf::eval`] and [`crate::Rrf::eval_batch`] evaluate a model:
/// which `tanh`, how multiply-adds round, and the instruction set of the
/// batch kernel. A setting of the model in memory, not stored in the model
/// file. For every value, `eval` and `eval_batch` agree bit for bit, and
/// the result does not depend on `isa`; with a fixed `arithmetic` it does
/// not depend on the CPU either.
///
/// ```
/// use rrf_core::{Arithmetic, EvalOptions, Tanh};
///
/// let default = EvalOptions::default(); // fast tanh, native arithmetic, best instruction set
/// assert_eq!(default.tanh, Tanh::Fast);
/// // The same bits on every machine, at the cost of some speed where the CPU has FMA:
/// let portable = EvalOptions { arithmetic: Arithmetic::Separate, ..default };
/// assert_ne!(portable, EvalOptions::reference());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct EvalOptions {
    /// The hidden layers' activation (default [`Tanh::Fast`]).
    pub tanh: Tanh,
    /// How multiply-adds round (default [`Arithmetic::native`]: fused where
    /// the CPU has FMA). The default differs between CPUs with and without
    /// FMA, so set one explicitly for results that must not depend on the
    /// machine ([`Arithmetic::Separate`] is fast everywhere).
    pub arithmetic: Arithmetic,
    /// The batch kernel's instruction set (default [`Isa::best`]); every one
    /// gives the same bits, so this is for measurement and testing.
    /// [`crate::Rrf::eval_batch`] refuses one the CPU lacks.
    pub isa: Isa,
}

impl EvalOptions {
    /// The reference evaluation: the exact `tanh` and separate multiply-adds,
    /// the same bits on every CPU with the same C library (what training
    /// measures its leaves with), on the best instruction set (which does
    /// not change the bits).
    #[must_use]
    pub fn reference() -> Self {
        Self { tanh: Tanh::Exact, arithmetic: Arithmetic::Separate, isa: Isa::best() }
    }
}

impl Default for EvalOptions {
    fn default() -> Self {
        Self { tanh: Tanh::Fast, arithmetic: Arithmetic::native(), isa: Isa::best() }
    }
}

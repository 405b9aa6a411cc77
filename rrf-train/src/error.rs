//! The error type of `rrf-train`.

use std::path::PathBuf;

use thiserror::Error;

/// Invalid input or configuration.
///
/// Numerical trouble during a fit (a failed factorisation, NaN residuals,
/// no progress) is never an error: it is reported as data in
/// [`crate::Termination`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum TrainError {
    /// A configuration value is out of its allowed range.
    #[error("{parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name, e.g. `"lambda"`.
        parameter: &'static str,
        /// Its value, as given.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },

    /// Two things that must have the same size do not.
    #[error("{what}: expected {expected}, found {found}")]
    DimensionMismatch {
        /// What was compared, e.g. `"initial parameters"`.
        what: String,
        /// The size required.
        expected: usize,
        /// The size given.
        found: usize,
    },

    /// A value that must be finite is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFinite {
        /// Which array.
        what: String,
        /// Index of the value.
        index: usize,
        /// The value.
        value: f64,
    },

    /// A dataset is too small to fit a network of the requested size.
    #[error("{samples} samples cannot determine {weights} network weights (need at least as many samples as weights)")]
    TooFewSamples {
        /// Samples in the dataset.
        samples: usize,
        /// Weights and biases of the network.
        weights: usize,
    },

    /// A NIST StRD file is malformed; `line` is 1-based.
    #[error("{}: line {line}: {reason}", path.display())]
    NistFormat {
        /// The file.
        path: PathBuf,
        /// Line number, 1-based (0 when the problem concerns the whole file).
        line: usize,
        /// What is wrong.
        reason: String,
    },

    /// A target the leaves' output encoding cannot represent: a negative
    /// (or NaN) radiance under a root ([`rrf_core::model::OutputEncoding`]).
    #[error(
        "sample {sample} (0-based; line {} of a CSV sample file), column {column} = {value}: the root output \
         encodings need targets >= 0; train with the linear one (OutputEncoding::Linear, `rrf train --output-encoding linear`)",
        .sample + 2
    )]
    UnencodableTarget {
        /// Index of the sample in the dataset (for a CSV sample file, line `sample + 2`).
        sample: usize,
        /// The target column, `"r"`, `"g"` or `"b"`.
        column: &'static str,
        /// The value.
        value: f32,
    },

    /// Reading a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },

    /// Building the runtime model failed (see the wrapped error).
    #[error("building the rrf-core leaf: {0}")]
    Core(#[from] rrf_core::CoreError),

    /// The kd-tree build of an object failed ([`crate::train_scene`]).
    #[error("object {object}: {source}")]
    Build {
        /// The object id.
        object: u32,
        /// What failed.
        #[source]
        source: Box<rrf_kdtree::BuildError<TrainError>>,
    },
}

/// `Result` with [`TrainError`].
pub type Result<T> = std::result::Result<T, TrainError>;

/// Checks that every value is finite.
pub(crate) fn check_finite(values: &[f64], what: &str) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(TrainError::NonFinite { what: what.to_owned(), index, value: values[index] }),
    }
}

/// Checks a length.
pub(crate) fn check_len(what: &str, expected: usize, found: usize) -> Result<()> {
    if expected == found {
        Ok(())
    } else {
        Err(TrainError::DimensionMismatch { what: what.to_owned(), expected, found })
    }
}

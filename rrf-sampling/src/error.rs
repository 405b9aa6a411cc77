//! The error type of `rrf-sampling`.

use thiserror::Error;

/// Everything that can be wrong with the input of this crate.
///
/// Builders validate once and return this error; once a builder or sampler
/// exists, sampling cannot fail. Metrics validate the point set they are
/// given.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SamplingError {
    /// A count that must be positive (number of points, dimensions, loop
    /// sizes, an iteration budget) was too small.
    #[error("{parameter} is {value}, it must be at least {minimum}")]
    CountTooSmall {
        /// The parameter (`"n"`, `"dims"`, `"max_iterations"`, ...).
        parameter: &'static str,
        /// The value that was given.
        value: u64,
        /// The smallest accepted value.
        minimum: u64,
    },

    /// Two lengths that must agree do not.
    #[error("{what} has length {found}, expected {expected}")]
    DimensionMismatch {
        /// What had the wrong length (`"hi"`, `"points"`, ...).
        what: &'static str,
        /// The expected length.
        expected: usize,
        /// The length that was given.
        found: usize,
    },

    /// A box bound is not finite, or `lo > hi` on an axis.
    #[error("dimension {dim}: bounds lo = {lo} and hi = {hi} must be finite with lo <= hi")]
    InvalidBounds {
        /// The offending dimension.
        dim: usize,
        /// The lower bound given for it.
        lo: f64,
        /// The upper bound given for it.
        hi: f64,
    },

    /// A real-valued parameter is out of its range.
    #[error("{parameter} = {value} is invalid: {reason}")]
    InvalidParameter {
        /// The parameter (`"p"`, `"tolerance"`, ...).
        parameter: &'static str,
        /// The value that was given.
        value: f64,
        /// What the parameter must satisfy.
        reason: &'static str,
    },

    /// A time budget of zero was given.
    #[error("{parameter} must be a positive duration")]
    ZeroDuration {
        /// The parameter (`"max_time"`).
        parameter: &'static str,
    },

    /// A coordinate of a point set is not finite, or lies outside the unit
    /// cube where a metric needs the unit cube.
    #[error("point {row}, coordinate {column}: {value} is {reason}")]
    InvalidCoordinate {
        /// Index of the point (row).
        row: usize,
        /// Index of the coordinate (column).
        column: usize,
        /// The value found there.
        value: f64,
        /// `"not finite"` or `"outside [0, 1]"`.
        reason: &'static str,
    },

    /// A metric needs more points than it was given.
    #[error("{metric} needs at least {needed} points, got {found}")]
    TooFewPoints {
        /// The metric (`"minimum distance"`, ...).
        metric: &'static str,
        /// The number of points it needs.
        needed: usize,
        /// The number of points given.
        found: usize,
    },

    /// A column has zero variance, so its correlation is undefined.
    #[error("column {column} is constant, its correlation is undefined")]
    ConstantColumn {
        /// The constant column.
        column: usize,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, SamplingError>;

/// Checks that a count is at least `minimum`.
pub(crate) fn check_count(parameter: &'static str, value: u64, minimum: u64) -> Result<()> {
    if value < minimum {
        return Err(SamplingError::CountTooSmall { parameter, value, minimum });
    }
    Ok(())
}

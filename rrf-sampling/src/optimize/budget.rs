//! How long an optimiser may run, and what it reports.

use std::time::{Duration, Instant};

use crate::error::{Result, SamplingError, check_count};

/// An iteration and/or wall-clock budget for an optimiser. At least one limit
/// is always set; when both are, the first reached stops the run.
///
/// ```
/// use std::time::Duration;
/// use rrf_sampling::optimize::Budget;
///
/// let budget = Budget::iterations(50_000)?.and_time(Duration::from_millis(200))?;
/// assert_eq!(budget.max_iterations(), Some(50_000));
/// assert!(Budget::iterations(0).is_err());
/// # Ok::<(), rrf_sampling::SamplingError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    max_iterations: Option<u64>,
    max_time: Option<Duration>,
}

impl Budget {
    /// At most `n` iterations (what one iteration is depends on the
    /// optimiser).
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for `n = 0`.
    pub fn iterations(n: u64) -> Result<Self> {
        check_count("max_iterations", n, 1)?;
        Ok(Self { max_iterations: Some(n), max_time: None })
    }

    /// At most `t` of wall-clock time (checked every few iterations).
    ///
    /// # Errors
    /// [`SamplingError::ZeroDuration`] for a zero duration.
    pub fn time(t: Duration) -> Result<Self> {
        check_time(t)?;
        Ok(Self { max_iterations: None, max_time: Some(t) })
    }

    /// An iteration budget from a positive constant.
    pub(crate) const fn fixed_iterations(n: u64) -> Self {
        Self { max_iterations: Some(if n == 0 { 1 } else { n }), max_time: None }
    }

    /// Adds a time limit to this budget.
    ///
    /// # Errors
    /// [`SamplingError::ZeroDuration`] for a zero duration.
    pub fn and_time(mut self, t: Duration) -> Result<Self> {
        check_time(t)?;
        self.max_time = Some(t);
        Ok(self)
    }

    /// Adds an iteration limit to this budget.
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`] for `n = 0`.
    pub fn and_iterations(mut self, n: u64) -> Result<Self> {
        check_count("max_iterations", n, 1)?;
        self.max_iterations = Some(n);
        Ok(self)
    }

    /// The iteration limit, if any.
    #[must_use]
    pub fn max_iterations(&self) -> Option<u64> {
        self.max_iterations
    }

    /// The time limit, if any.
    #[must_use]
    pub fn max_time(&self) -> Option<Duration> {
        self.max_time
    }

    /// Starts the clock for one run.
    pub(crate) fn start(&self) -> Clock {
        Clock { start: Instant::now(), budget: *self }
    }
}

fn check_time(t: Duration) -> Result<()> {
    if t.is_zero() {
        return Err(SamplingError::ZeroDuration { parameter: "max_time" });
    }
    Ok(())
}

/// A running budget.
pub(crate) struct Clock {
    start: Instant,
    budget: Budget,
}

impl Clock {
    /// Whether the run must stop before iteration `done + 1`; reading the
    /// clock costs tens of nanoseconds, so callers ask only every few
    /// iterations when `check_time` is false.
    pub(crate) fn exhausted(&self, done: u64, check_time: bool) -> Option<StopReason> {
        if self.budget.max_iterations.is_some_and(|m| done >= m) {
            return Some(StopReason::IterationLimit);
        }
        if check_time && self.budget.max_time.is_some_and(|t| self.start.elapsed() >= t) {
            return Some(StopReason::TimeLimit);
        }
        None
    }

    /// Time since the run started.
    pub(crate) fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }
}

/// Why an optimiser stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum StopReason {
    /// The iteration limit of the [`Budget`] was reached.
    IterationLimit,
    /// The time limit of the [`Budget`] was reached.
    TimeLimit,
    /// No improvement for the optimiser's stall limit of consecutive
    /// iterations.
    Stalled {
        /// The stall limit that was reached.
        iterations: u64,
    },
    /// The optimiser ran all its scheduled loops.
    Completed,
    /// Nothing to optimise: the criterion cannot change under column
    /// exchanges (one point or one dimension).
    Trivial,
}

/// The outcome of an optimisation run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimizationReport {
    /// The criterion of the starting design (CD² or φ_p; lower is better;
    /// φ_p of a single point is 0).
    pub initial: f64,
    /// The criterion of the returned design, recomputed from scratch.
    pub best: f64,
    /// Iterations run (tried exchanges for [`CdOptimizer`](super::CdOptimizer),
    /// inner-loop steps for [`MaximinOptimizer`](super::MaximinOptimizer)).
    pub iterations: u64,
    /// Exchanges accepted.
    pub accepted: u64,
    /// Restarts after a stall ([`CdOptimizer::with_restarts`](super::CdOptimizer::with_restarts)).
    pub restarts: u64,
    /// Wall-clock time of the run.
    pub elapsed: Duration,
    /// Why the run stopped.
    pub stop: StopReason,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zero_budgets_are_errors() {
        assert!(matches!(Budget::iterations(0), Err(SamplingError::CountTooSmall { parameter: "max_iterations", .. })));
        assert!(matches!(Budget::time(Duration::ZERO), Err(SamplingError::ZeroDuration { .. })));
        assert!(Budget::iterations(3).unwrap().and_time(Duration::ZERO).is_err());
        assert!(Budget::time(Duration::from_secs(1)).unwrap().and_iterations(0).is_err());
    }

    #[test]
    fn the_clock_stops_on_iterations_and_time() {
        let clock = Budget::iterations(10).unwrap().start();
        assert_eq!(clock.exhausted(9, true), None);
        assert_eq!(clock.exhausted(10, true), Some(StopReason::IterationLimit));
        let clock = Budget::time(Duration::from_nanos(1)).unwrap().start();
        std::thread::sleep(Duration::from_millis(1));
        assert_eq!(clock.exhausted(0, false), None);
        assert_eq!(clock.exhausted(0, true), Some(StopReason::TimeLimit));
    }
}

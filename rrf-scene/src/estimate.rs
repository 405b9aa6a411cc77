//! Monte Carlo estimates: the mean of independent RGB samples and the
//! variance of that mean, for the targets of extraction and their
//! uncertainty.

use glam::DVec3;

/// Running mean and variance of RGB samples (`f64` per channel).
///
/// The mean is the plain sum divided by the count, so a target computed
/// through `MeanVar` has the same bits as `sum / n`. The variance uses
/// Welford's update (Welford, "Note on a Method for Calculating Corrected
/// Sums of Squares and Products", Technometrics 4(3), 1962), which does not
/// lose precision to cancellation the way `Σx² − n·mean²` does. The variance
/// of the mean is the unbiased sample variance divided by the count
/// (`s² / n`), the squared standard error of the estimate.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct MeanVar {
    count: u64,
    sum: DVec3,
    /// Welford's running mean.
    running: DVec3,
    /// Welford's sum of squared deviations from the running mean.
    m2: DVec3,
}

impl MeanVar {
    /// No samples yet.
    #[must_use]
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// Adds one sample.
    #[inline]
    pub(crate) fn push(&mut self, x: DVec3) {
        self.count += 1;
        self.sum += x;
        let delta = x - self.running;
        self.running += delta / self.count as f64;
        self.m2 += delta * (x - self.running);
    }

    /// Samples added.
    #[must_use]
    #[allow(dead_code, reason = "part of the accumulator's interface; extraction reads the mean and its variance")]
    pub(crate) fn count(&self) -> u64 {
        self.count
    }

    /// The mean, `sum / n`; zero when no sample was added.
    #[must_use]
    pub(crate) fn mean(&self) -> DVec3 {
        if self.count == 0 { DVec3::ZERO } else { self.sum / self.count as f64 }
    }

    /// The unbiased sample variance per channel, `Σ (x − mean)² / (n − 1)`;
    /// `None` for fewer than two samples.
    #[must_use]
    pub(crate) fn variance(&self) -> Option<DVec3> {
        (self.count >= 2).then(|| (self.m2 / (self.count - 1) as f64).max(DVec3::ZERO))
    }

    /// The variance of the mean per channel, [`MeanVar::variance`] `/ n`;
    /// `None` for fewer than two samples.
    #[must_use]
    pub(crate) fn variance_of_mean(&self) -> Option<DVec3> {
        self.variance().map(|v| v / self.count as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The textbook two-pass computation.
    fn two_pass(xs: &[DVec3]) -> (DVec3, DVec3) {
        let n = xs.len() as f64;
        let mean = xs.iter().copied().sum::<DVec3>() / n;
        let ss: DVec3 = xs.iter().map(|&x| (x - mean) * (x - mean)).sum();
        (mean, ss / (n - 1.0) / n)
    }

    fn of(xs: &[DVec3]) -> MeanVar {
        let mut m = MeanVar::new();
        for &x in xs {
            m.push(x);
        }
        m
    }

    #[test]
    fn agrees_with_the_two_pass_computation() {
        let mut rng = rand::rngs::SmallRng::seed_from_u64(3);
        for n in [2usize, 3, 10, 1000] {
            // An offset large against the spread: where Σx² − n·mean² would lose digits.
            let xs: Vec<DVec3> = (0..n)
                .map(|_| DVec3::new(1e4 + rng.random::<f64>(), rng.random::<f64>() * 1e-3, -5.0 * rng.random::<f64>()))
                .collect();
            let m = of(&xs);
            let (mean, var_of_mean) = two_pass(&xs);
            assert_eq!(m.count(), n as u64);
            assert_eq!(m.mean(), xs.iter().copied().sum::<DVec3>() / n as f64, "the mean is sum / n");
            assert!((m.mean() - mean).abs().max_element() <= 1e-12 * mean.abs().max_element());
            let v = m.variance_of_mean().unwrap();
            for c in 0..3 {
                assert!(
                    (v[c] - var_of_mean[c]).abs() <= 1e-9 * var_of_mean[c],
                    "n {n}, channel {c}: {v} vs {var_of_mean}"
                );
            }
            assert!(
                (m.variance().unwrap() - var_of_mean * n as f64).abs().max_element()
                    <= 1e-9 * v.max_element() * n as f64
            );
        }
    }

    #[test]
    fn constant_input_has_zero_variance_and_few_samples_none() {
        let m = of(&[DVec3::new(0.1, 2.0, 1e-7); 37]);
        assert!((m.mean() - DVec3::new(0.1, 2.0, 1e-7)).abs().max_element() < 1e-15);
        assert_eq!(m.variance(), Some(DVec3::ZERO));
        assert_eq!(m.variance_of_mean(), Some(DVec3::ZERO));
        let one = of(&[DVec3::ONE]);
        assert_eq!((one.mean(), one.variance(), one.variance_of_mean()), (DVec3::ONE, None, None));
        let none = MeanVar::new();
        assert_eq!((none.count(), none.mean(), none.variance_of_mean()), (0, DVec3::ZERO, None));
    }

    #[test]
    fn two_samples_give_half_their_squared_difference() {
        let m = of(&[DVec3::new(1.0, 0.0, 3.0), DVec3::new(3.0, 0.0, -1.0)]);
        assert_eq!(m.variance(), Some(DVec3::new(2.0, 0.0, 8.0)));
        assert_eq!(m.variance_of_mean(), Some(DVec3::new(1.0, 0.0, 4.0)));
    }
}

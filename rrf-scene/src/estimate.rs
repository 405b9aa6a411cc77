//! The mean of Monte Carlo estimates and the variance of that mean.

use glam::DVec3;

/// Accumulates estimates and gives their mean and the variance of the mean
/// per channel (the unbiased sample variance over `n`), in f64 with Welford's
/// update (Welford, "Note on a Method for Calculating Corrected Sums of
/// Squares and Products", Technometrics 4(3), 1962), which keeps the spread
/// of estimates much smaller than their mean exact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct MeanVar {
    n: u64,
    mean: DVec3,
    m2: DVec3,
}

impl MeanVar {
    /// Adds one estimate.
    pub(crate) fn add(&mut self, x: DVec3) {
        self.n += 1;
        let delta = x - self.mean;
        self.mean += delta / self.n as f64;
        self.m2 += delta * (x - self.mean);
    }

    /// The mean (zero before any estimate).
    pub(crate) fn mean(&self) -> DVec3 {
        self.mean
    }

    /// The variance of the mean, `s² / n`; `None` for fewer than two
    /// estimates.
    pub(crate) fn variance_of_mean(&self) -> Option<DVec3> {
        (self.n >= 2).then(|| (self.m2 / (self.n - 1) as f64 / self.n as f64).max(DVec3::ZERO))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_two_passes() {
        let xs: Vec<DVec3> = (0..37).map(|i| DVec3::new(i as f64, (i * i % 7) as f64, 1e6 + (i % 3) as f64)).collect();
        let mut acc = MeanVar::default();
        xs.iter().for_each(|&x| acc.add(x));
        let n = xs.len() as f64;
        let mean = xs.iter().copied().sum::<DVec3>() / n;
        let var = xs.iter().map(|&x| (x - mean) * (x - mean)).sum::<DVec3>() / (n - 1.0) / n;
        assert!((acc.mean() - mean).abs().max_element() < 1e-9);
        assert!((acc.variance_of_mean().unwrap() - var).abs().max_element() < 1e-9 * var.max_element());
    }

    #[test]
    fn constant_estimates_have_no_variance_and_one_has_none() {
        let mut acc = MeanVar::default();
        acc.add(DVec3::splat(0.3));
        assert_eq!(acc.variance_of_mean(), None);
        acc.add(DVec3::splat(0.3));
        assert_eq!(acc.variance_of_mean(), Some(DVec3::ZERO));
        assert_eq!(MeanVar::default().mean(), DVec3::ZERO);
    }
}

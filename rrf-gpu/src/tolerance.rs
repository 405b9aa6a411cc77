//! How closely GPU and CPU results agree, and how close is close enough.

use glam::Vec3;

/// The largest relative difference accepted between GPU and CPU results
/// with [`rrf_core::Tanh::Fast`] (per pixel, as [`Agreement`] defines it).
///
/// Both evaluate the same operations in the same order; what may differ is
/// rounding: a GPU may fuse `acc + w·x` into one rounding (Rust does not),
/// WGSL's division (in the de-normalisation and the tanh rational) is
/// accurate to 2.5 ulp instead of 0.5, and the light sum is in f32 instead
/// of f64. Each is a relative error of order 2⁻²⁴ ≈ 6e-8 per operation of
/// the magnitudes involved; through a leaf network (sums of up to 24
/// products whose magnitudes add up to a few tens, tanh, the next layer,
/// then de-normalisation) they grow to about 1e-6 of the output for
/// weights of order 1, and fusing or not (the CPU fuses where it has FMA)
/// moves a trained network's output by up to several 1e-5 relative on dim
/// pixels (`docs/experiments.md`, "GPU against CPU", has the measurements).
/// 1e-4 covers that, and still catches every real error: a wrong weight,
/// input, leaf or tanh branch changes results by percents.
///
/// With [`rrf_core::Tanh::Exact`] the builtin `tanh` has the
/// implementation's accuracy, and no tolerance can be promised for every
/// GPU.
pub const RELATIVE_TOLERANCE: f64 = 1e-4;

/// A reference value counts as tiny below this fraction of the largest
/// reference value of the comparison: there a relative difference measures
/// cancellation in the network's last layer rather than an error, so the
/// difference is measured against this floor instead.
pub const TINY_FRACTION: f64 = 1e-3;

/// The comparison of GPU results with CPU references, pixel by pixel.
///
/// Per pixel the relative difference is `‖gpu − cpu‖∞ / max(‖cpu‖∞, floor)`
/// with `floor = TINY_FRACTION · max_pixels ‖cpu‖∞`: the relative
/// difference where the reference is not tiny, the absolute difference in
/// units of the floor where it is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Agreement {
    /// Pixels compared.
    pub compared: usize,
    /// Of which tiny (reference below the floor).
    pub tiny: usize,
    /// Largest `‖cpu‖∞` over the pixels.
    pub peak: f64,
    /// Largest per-pixel relative difference.
    pub max_relative: f64,
    /// The pixel where it occurs.
    pub worst: usize,
    /// Largest `‖gpu − cpu‖∞`.
    pub max_absolute: f64,
    /// Number of non-finite GPU values (never expected).
    pub non_finite: usize,
}

impl Agreement {
    /// Whether every pixel is within `tolerance` and finite.
    #[must_use]
    pub fn within(&self, tolerance: f64) -> bool {
        self.non_finite == 0 && self.max_relative <= tolerance
    }
}

fn norm(v: Vec3) -> f64 {
    f64::from(v.abs().max_element())
}

/// Compares GPU results with CPU references (the shorter length decides).
#[must_use]
pub fn compare(gpu: &[Vec3], cpu: &[Vec3]) -> Agreement {
    let peak = cpu.iter().map(|&c| norm(c)).fold(0.0, f64::max);
    let floor = (TINY_FRACTION * peak).max(f64::from(f32::MIN_POSITIVE));
    let mut a = Agreement { peak, ..Agreement::default() };
    for (i, (&g, &c)) in gpu.iter().zip(cpu).enumerate() {
        a.compared += 1;
        if !g.is_finite() {
            a.non_finite += 1;
            continue;
        }
        let reference = norm(c);
        if reference < floor {
            a.tiny += 1;
        }
        let diff = (0..3).map(|k| (f64::from(g[k]) - f64::from(c[k])).abs()).fold(0.0, f64::max);
        a.max_absolute = a.max_absolute.max(diff);
        let relative = diff / reference.max(floor);
        if relative > a.max_relative {
            a.max_relative = relative;
            a.worst = i;
        }
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_where_large_absolute_against_the_floor_where_tiny() {
        let cpu = [Vec3::new(1.0, 0.5, 0.0), Vec3::new(1e-6, 0.0, 0.0), Vec3::ZERO];
        let gpu = [Vec3::new(1.0, 0.5001, 0.0), Vec3::new(2e-6, 0.0, 0.0), Vec3::new(0.0, 5e-8, 0.0)];
        let a = compare(&gpu, &cpu);
        assert_eq!((a.compared, a.tiny, a.peak), (3, 2, 1.0));
        let (first, second) = ((0.5001f32 - 0.5) as f64, (2e-6f32 - 1e-6) as f64 / 1e-3);
        assert!((a.max_relative - first.max(second)).abs() < 1e-12, "{a:?}");
        assert!(a.within(2e-3) && !a.within(1e-4));
        let bad = compare(&[Vec3::NAN], &[Vec3::ONE]);
        assert!(!bad.within(1.0));
    }
}

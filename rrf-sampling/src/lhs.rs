//! Latin hypercube sampling (McKay, Beckman, Conover, "A comparison of three
//! methods for selecting values of input variables in the analysis of output
//! from a computer code", Technometrics 21(2), 1979,
//! doi:10.1080/00401706.1979.10489755).

use rand::seq::SliceRandom;
use rand::{Rng, RngExt};

use crate::design::{Design, check_box};
use crate::error::{Result, check_count};

/// Where a point sits inside its stratum.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Placement {
    /// Uniformly at random inside the stratum (McKay et al.; scipy's
    /// default `scramble=True`, pyDOE's `criterion=None`).
    #[default]
    Random,
    /// At the stratum's centre `(k + ½)/N` (scipy's `scramble=False`).
    Centred,
}

/// A Latin hypercube of N points over a box `[lo_i, hi_i]^D`: each dimension
/// is cut into N equal strata and every stratum holds exactly one point;
/// the strata are matched across dimensions by independent uniform random
/// permutations.
///
/// The builder validates once; [`LatinHypercube::sample`] cannot fail. The
/// caller passes the random number generator, so a design is reproducible
/// from a seed.
///
/// ```
/// use rand::SeedableRng;
/// use rrf_sampling::{LatinHypercube, Placement};
///
/// let mut rng = rand::rngs::Xoshiro256PlusPlus::seed_from_u64(7);
/// let lhs = LatinHypercube::new(8, &[-1.0, 0.0], &[1.0, 10.0])?
///     .with_placement(Placement::Centred);
/// let design = lhs.sample(&mut rng);
/// assert!(design.is_latin_hypercube());
/// assert!(design.rows().all(|p| (-1.0..=1.0).contains(&p[0]) && (0.0..=10.0).contains(&p[1])));
/// # Ok::<(), rrf_sampling::SamplingError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LatinHypercube {
    n: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    placement: Placement,
}

impl LatinHypercube {
    /// N points over the box with corners `lo` and `hi` (one entry per
    /// dimension).
    ///
    /// # Errors
    /// [`SamplingError::CountTooSmall`](crate::SamplingError::CountTooSmall)
    /// for `n = 0` or no dimensions,
    /// [`SamplingError::DimensionMismatch`](crate::SamplingError::DimensionMismatch)
    /// when `lo` and `hi` differ in length, and
    /// [`SamplingError::InvalidBounds`](crate::SamplingError::InvalidBounds)
    /// for a non-finite bound or `lo > hi` (`lo == hi` is allowed: that
    /// coordinate is constant).
    pub fn new(n: usize, lo: &[f64], hi: &[f64]) -> Result<Self> {
        check_count("n", n as u64, 1)?;
        check_box(lo, hi)?;
        Ok(Self { n, lo: lo.to_vec(), hi: hi.to_vec(), placement: Placement::Random })
    }

    /// N points in the unit cube `[0, 1]^dims`.
    ///
    /// # Errors
    /// As [`LatinHypercube::new`].
    pub fn unit(n: usize, dims: usize) -> Result<Self> {
        Self::new(n, &vec![0.0; dims], &vec![1.0; dims])
    }

    /// Sets where points sit inside their strata (default
    /// [`Placement::Random`]).
    #[must_use]
    pub fn with_placement(mut self, placement: Placement) -> Self {
        self.placement = placement;
        self
    }

    /// Number of points N.
    #[must_use]
    pub fn n(&self) -> usize {
        self.n
    }

    /// Number of dimensions D.
    #[must_use]
    pub fn dims(&self) -> usize {
        self.lo.len()
    }

    /// Draws a design. Per dimension it takes one shuffle of `0..N`
    /// ([`SliceRandom::shuffle`]) and, for [`Placement::Random`], N
    /// uniforms in `[0, 1)`.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Design {
        let (n, dims) = (self.n, self.dims());
        let mut unit = vec![0.0; n * dims];
        let mut perm: Vec<usize> = (0..n).collect();
        for j in 0..dims {
            perm.shuffle(rng);
            for (row, &k) in unit.chunks_exact_mut(dims).zip(&perm) {
                let offset = match self.placement {
                    Placement::Random => rng.random::<f64>(),
                    Placement::Centred => 0.5,
                };
                row[j] = in_stratum(k, offset, n);
            }
        }
        Design::from_parts(n, unit, self.lo.clone(), self.hi.clone())
    }
}

/// `(k + u)/n` for `u` in `[0, 1)`, moved by a few ulps where rounding
/// would put it outside stratum `k` as the floating-point test
/// `floor(x · n)` sees it: for `u` just below 1, `k + u` rounds up to
/// `k + 1`, and `fl(k/n) · n` can round below `k`.
fn in_stratum(k: usize, u: f64, n: usize) -> f64 {
    let nf = n as f64;
    let mut x = (k as f64 + u) / nf;
    // One or two ulps always suffice; the bound only guarantees termination.
    for _ in 0..16 {
        match ((x * nf).floor() as usize).cmp(&k) {
            std::cmp::Ordering::Less => x = x.next_up(),
            std::cmp::Ordering::Greater => x = x.next_down(),
            std::cmp::Ordering::Equal => break,
        }
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SamplingError;
    use rand::SeedableRng;
    use rand::rngs::Xoshiro256PlusPlus;

    #[test]
    fn bad_input_is_an_error() {
        assert!(matches!(LatinHypercube::unit(0, 2), Err(SamplingError::CountTooSmall { parameter: "n", .. })));
        assert!(matches!(LatinHypercube::unit(4, 0), Err(SamplingError::CountTooSmall { parameter: "dims", .. })));
        assert!(matches!(
            LatinHypercube::new(4, &[0.0, 2.0], &[1.0, 1.0]),
            Err(SamplingError::InvalidBounds { dim: 1, .. })
        ));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(LatinHypercube::new(4, &[bad], &[1.0]), Err(SamplingError::InvalidBounds { dim: 0, .. })));
            assert!(matches!(LatinHypercube::new(4, &[0.0], &[bad]), Err(SamplingError::InvalidBounds { dim: 0, .. })));
        }
        assert!(matches!(LatinHypercube::new(4, &[0.0], &[1.0, 1.0]), Err(SamplingError::DimensionMismatch { .. })));
    }

    #[test]
    fn centred_points_sit_at_stratum_centres() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let d = LatinHypercube::unit(5, 3).unwrap().with_placement(Placement::Centred).sample(&mut rng);
        for &x in d.unit_points() {
            let k = (x * 5.0 - 0.5).round();
            assert!((x - (k + 0.5) / 5.0).abs() < 1e-15);
        }
        assert!(d.is_latin_hypercube());
    }

    #[test]
    fn a_degenerate_axis_is_constant() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
        let d = LatinHypercube::new(6, &[3.0, 0.0], &[3.0, 1.0]).unwrap().sample(&mut rng);
        assert!(d.rows().all(|p| p[0] == 3.0));
    }

    #[test]
    fn stratum_edges_survive_rounding() {
        let top = 1.0 - f64::EPSILON / 2.0;
        for n in (1usize..2000).chain([4093, 65_537, 1 << 20, 999_999_937]) {
            for k in [0, 1, n / 3, n / 2, n.saturating_sub(2), n - 1] {
                let k = k.min(n - 1);
                for u in [0.0, top, 0.5] {
                    let x = in_stratum(k, u, n);
                    assert_eq!((x * n as f64).floor() as usize, k, "n {n} k {k} u {u}");
                    assert!((0.0..1.0).contains(&x));
                }
            }
        }
    }

    #[test]
    fn the_top_stratum_never_reaches_one() {
        // An RNG of all-one bits gives the largest uniform below 1.
        struct Ones;
        impl rand::TryRng for Ones {
            type Error = std::convert::Infallible;
            fn try_next_u32(&mut self) -> std::result::Result<u32, Self::Error> {
                Ok(u32::MAX)
            }
            fn try_next_u64(&mut self) -> std::result::Result<u64, Self::Error> {
                Ok(u64::MAX)
            }
            fn try_fill_bytes(&mut self, dst: &mut [u8]) -> std::result::Result<(), Self::Error> {
                dst.fill(0xff);
                Ok(())
            }
        }
        let n = 1024;
        let d = LatinHypercube::unit(n, 1).unwrap().sample(&mut Ones);
        assert!(d.unit_points().iter().all(|&x| x < 1.0));
        assert!(d.is_latin_hypercube());
    }
}

//! Latin hypercube properties: stratification, bounds and determinism for
//! random sizes and boxes (proptest), kept by both optimisers; errors for
//! invalid input.

use proptest::prelude::*;
use rand::SeedableRng;
use rand::rngs::Xoshiro256PlusPlus;
use rrf_sampling::optimize::{Budget, CdOptimizer, MaximinOptimizer};
use rrf_sampling::{Design, LatinHypercube, Placement, SamplingError};

/// Every dimension hits every stratum `[k/N, (k+1)/N)` exactly once, checked
/// independently of `Design::is_latin_hypercube`.
fn assert_stratified(design: &Design) -> Result<(), TestCaseError> {
    let (n, d) = (design.n(), design.dims());
    for j in 0..d {
        let mut hits = vec![0u32; n];
        for row in design.unit_rows() {
            let x = row[j];
            prop_assert!((0.0..1.0).contains(&x), "unit coordinate {x} outside [0, 1)");
            hits[(x * n as f64).floor() as usize] += 1;
        }
        prop_assert!(hits.iter().all(|&h| h == 1), "dimension {j}: strata hit {hits:?}");
    }
    prop_assert!(design.is_latin_hypercube());
    Ok(())
}

fn boxes() -> impl Strategy<Value = (Vec<f64>, Vec<f64>)> {
    prop::collection::vec((-1e3..1e3f64, 0.0..1e3f64), 1..8)
        .prop_map(|axes| axes.into_iter().map(|(lo, w)| (lo, lo + w)).unzip())
}

proptest! {
    #[test]
    fn every_dimension_hits_every_stratum_once(
        n in 1usize..200,
        (lo, hi) in boxes(),
        centred in any::<bool>(),
        seed in any::<u64>(),
    ) {
        let placement = if centred { Placement::Centred } else { Placement::Random };
        let lhs = LatinHypercube::new(n, &lo, &hi).unwrap().with_placement(placement);
        let design = lhs.sample(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
        prop_assert_eq!((design.n(), design.dims()), (n, lo.len()));
        assert_stratified(&design)?;
        for row in design.rows() {
            for (j, x) in row.iter().enumerate() {
                prop_assert!(lo[j] <= *x && *x <= hi[j], "{} outside [{}, {}]", x, lo[j], hi[j]);
            }
        }
        // Determinism: the same seed gives the same design.
        let again = lhs.sample(&mut Xoshiro256PlusPlus::seed_from_u64(seed));
        prop_assert_eq!(&design, &again);
    }

    #[test]
    fn optimisers_keep_the_strata_and_the_box(
        n in 2usize..24,
        (lo, hi) in boxes(),
        seed in any::<u64>(),
    ) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let lhs = LatinHypercube::new(n, &lo, &hi).unwrap();
        let mut design = lhs.sample(&mut rng);
        let r = CdOptimizer::new()
            .with_budget(Budget::iterations(300).unwrap())
            .optimize(&mut design, &mut rng);
        prop_assert!(r.best <= r.initial + 1e-15);
        prop_assert!((r.best - design.centered_discrepancy()).abs() < 1e-12);
        assert_stratified(&design)?;
        let r = MaximinOptimizer::new()
            .with_outer_loops(2).unwrap()
            .with_inner_loops(10).unwrap()
            .optimize(&mut design, &mut rng);
        prop_assert!(r.best <= r.initial * (1.0 + 1e-12));
        assert_stratified(&design)?;
        for row in design.rows() {
            for (j, x) in row.iter().enumerate() {
                prop_assert!(lo[j] <= *x && *x <= hi[j]);
            }
        }
    }
}

#[test]
fn different_seeds_give_different_designs() {
    let lhs = LatinHypercube::unit(10, 3).unwrap();
    let a = lhs.sample(&mut Xoshiro256PlusPlus::seed_from_u64(1));
    let b = lhs.sample(&mut Xoshiro256PlusPlus::seed_from_u64(2));
    assert_ne!(a, b);
}

#[test]
fn invalid_input_is_an_error_not_a_panic() {
    let err = |r: Result<LatinHypercube, SamplingError>| r.unwrap_err();
    assert!(matches!(
        err(LatinHypercube::unit(0, 3)),
        SamplingError::CountTooSmall { parameter: "n", value: 0, minimum: 1 }
    ));
    assert!(matches!(
        err(LatinHypercube::unit(3, 0)),
        SamplingError::CountTooSmall { parameter: "dims", value: 0, minimum: 1 }
    ));
    assert!(matches!(
        err(LatinHypercube::new(3, &[0.0, 1.0], &[1.0, 0.5])),
        SamplingError::InvalidBounds { dim: 1, lo, hi } if lo == 1.0 && hi == 0.5
    ));
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert!(matches!(err(LatinHypercube::new(3, &[bad], &[1.0])), SamplingError::InvalidBounds { dim: 0, .. }));
        assert!(matches!(err(LatinHypercube::new(3, &[0.0], &[bad])), SamplingError::InvalidBounds { dim: 0, .. }));
    }
    assert!(matches!(err(LatinHypercube::new(3, &[], &[])), SamplingError::CountTooSmall { parameter: "dims", .. }));
    // Error messages say what and where.
    let msg = err(LatinHypercube::new(3, &[0.0, 1.0], &[1.0, 0.5])).to_string();
    assert_eq!(msg, "dimension 1: bounds lo = 1 and hi = 0.5 must be finite with lo <= hi");
}

#[test]
fn optimisation_improves_the_criteria() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let lhs = LatinHypercube::unit(24, 3).unwrap();
    let mut design = lhs.sample(&mut rng);
    let plain_cd = design.centered_discrepancy();
    let r = CdOptimizer::new().optimize(&mut design, &mut rng);
    assert!(design.centered_discrepancy() < 0.7 * plain_cd, "{r:?}");

    let mut design = lhs.sample(&mut rng);
    let plain_md = design.min_distance().unwrap();
    MaximinOptimizer::new().optimize(&mut design, &mut rng);
    assert!(design.min_distance().unwrap() > 1.3 * plain_md);
}

//! Value stability: the first samples of each sampler and the first design
//! for a fixed seed of Xoshiro256++ (an algorithm-defined generator, unlike
//! `StdRng`). A failure here means the stream changed: intended changes must
//! update these numbers and say so in the changelog.

use glam::{DVec3, Vec3};
use rand::SeedableRng;
use rand::distr::Distribution;
use rand::rngs::Xoshiro256PlusPlus;
use rrf_sampling::LatinHypercube;
use rrf_sampling::optimize::{Budget, CdOptimizer, MaximinOptimizer};
use rrf_sampling::sphere::{Cook, Marsaglia, Muller, SphereMap};

fn first<D: Distribution<DVec3> + Distribution<Vec3> + Copy>(d: D) -> (Vec<DVec3>, Vec<Vec3>) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let a: Vec<DVec3> = (0..3).map(|_| Distribution::<DVec3>::sample(&d, &mut rng)).collect();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let b: Vec<Vec3> = (0..3).map(|_| Distribution::<Vec3>::sample(&d, &mut rng)).collect();
    (a, b)
}

fn check(name: &str, got: (Vec<DVec3>, Vec<Vec3>), f64s: [[f64; 3]; 3], f32s: [[f32; 3]; 3]) {
    for (g, e) in got.0.iter().zip(f64s) {
        assert!((*g - DVec3::from(e)).abs().max_element() < 1e-13, "{name} f64: {got:?}");
    }
    for (g, e) in got.1.iter().zip(f32s) {
        assert!((*g - Vec3::from(e)).abs().max_element() < 1e-6, "{name} f32: {got:?}");
    }
}

#[test]
fn marsaglia_stream_is_stable() {
    check(
        "Marsaglia",
        first(Marsaglia),
        [
            [0.08899830925809503, -0.7471102797793313, 0.6587150603996008],
            [-0.8658008754203118, -0.26449757607629076, 0.42477038076022733],
            [0.6066522590031814, 0.7535759800019413, -0.2531724294042519],
        ],
        [
            [0.088998035, -0.7471104, 0.65871495],
            [-0.8658011, -0.26449758, 0.42476988],
            [0.60665226, 0.7535761, -0.25317216],
        ],
    );
}

#[test]
fn cook_stream_is_stable() {
    check(
        "Cook",
        first(Cook),
        [
            [0.1711252430448464, 0.43821540961368227, -0.8824303972381928],
            [-0.08208828163299899, -0.6752507212836184, 0.7330061237291914],
            [0.4451822245685618, -0.47634262753580053, 0.7582285197224358],
        ],
        [
            [0.17112552, 0.43821505, -0.88243043],
            [-0.08208858, -0.67525095, 0.73300594],
            [0.44518232, -0.4763422, 0.75822866],
        ],
    );
}

#[test]
fn muller_stream_is_stable() {
    check(
        "Muller",
        first(Muller),
        [
            [0.03999431964773193, -0.16179788228836198, -0.9860131336259756],
            [-0.2156441737094714, 0.4350244453247866, 0.8742146889151549],
            [0.8473534978980185, 0.367188219271156, -0.38362072575457956],
        ],
        [
            [0.31439063, 0.105694085, -0.9433914],
            [0.5513638, -0.8152079, -0.17729612],
            [0.19313157, 0.7878209, 0.5848406],
        ],
    );
}

#[test]
fn sphere_map_stream_is_stable() {
    check(
        "SphereMap",
        first(SphereMap),
        [
            [-0.27808883361505826, 0.9593117323092323, -0.0488630829203025],
            [-0.7565283103044029, 0.405710572166496, 0.5128975017879298],
            [0.3109253618830953, -0.8105133490538693, -0.4963804290494811],
        ],
        [
            [-0.27808866, 0.9593118, -0.048863053],
            [-0.7565282, 0.40571052, 0.5128976],
            [0.31092548, -0.8105134, -0.49638033],
        ],
    );
}

fn assert_points(got: &[f64], expected: &[f64]) {
    assert_eq!(got.len(), expected.len());
    for (g, e) in got.iter().zip(expected) {
        assert!((g - e).abs() < 1e-15, "{got:?}");
    }
}

#[test]
fn latin_hypercube_stream_is_stable() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let d = LatinHypercube::unit(4, 2).unwrap().sample(&mut rng);
    assert_points(
        d.unit_points(),
        &[
            0.0737263973667183,
            0.9946317160629615,
            0.8108878122765087,
            0.4157402979768431,
            0.6054140666390764,
            0.5237522616343294,
            0.43704755363118514,
            0.09559430828000556,
        ],
    );
}

#[test]
fn optimised_streams_are_stable() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let mut d = LatinHypercube::unit(6, 2).unwrap().sample(&mut rng);
    CdOptimizer::new().with_budget(Budget::iterations(500).unwrap()).optimize(&mut d, &mut rng);
    assert_points(
        d.unit_points(),
        &[
            0.9680498056785424,
            0.6361193717470912,
            0.8297544773753076,
            0.2650630735537054,
            0.4036093777593842,
            0.015834841089552965,
            0.2913650357541234,
            0.7564000648003926,
            0.049150931577812196,
            0.39706287218667036,
            0.5405918748510058,
            0.9162527875523746,
        ],
    );
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2024);
    let mut d = LatinHypercube::unit(6, 2).unwrap().sample(&mut rng);
    MaximinOptimizer::new().optimize(&mut d, &mut rng);
    assert_points(
        d.unit_points(),
        &[
            0.2913650357541234,
            0.015834841089552965,
            0.5405918748510058,
            0.39706287218667036,
            0.4036093777593842,
            0.9162527875523746,
            0.049150931577812196,
            0.6361193717470912,
            0.9680498056785424,
            0.2650630735537054,
            0.8297544773753076,
            0.7564000648003926,
        ],
    );
}

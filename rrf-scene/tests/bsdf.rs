//! BRDF checks: reciprocity, energy conservation and χ² tests that each
//! importance sampler draws from the density it states.
//!
//! χ² tests (after pbrt's `chi2test`): 200 000 samples binned over
//! `(cos θ, φ)` in 16 × 32 cells, expected counts from integrating the
//! stated pdf over each cell (64 × 4 midpoint rule), cells with expected
//! counts below 5 pooled; the test fails when the p-value is below 1e-4,
//! its false-failure rate for a correct sampler. Energy checks fail when
//! the directional albedo exceeds 1 by more than 4.5 standard errors
//! (false-failure rate 3e-6 per check for normal means).

use std::f32::consts::{PI, TAU};

use glam::{Vec2, Vec3};
use proptest::prelude::*;
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rrf_scene::microfacet::Ggx;
use rrf_scene::{Bsdf, BurleyGgx};
use statrs::distribution::{ChiSquared, ContinuousCDF};

const THETA_BINS: usize = 16;
const PHI_BINS: usize = 32;
const SAMPLES: usize = 200_000;

fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
}

fn cell_of(w: Vec3) -> Option<usize> {
    if w.z.is_nan() || w.z <= 0.0 {
        return None;
    }
    let i = ((w.z * THETA_BINS as f32) as usize).min(THETA_BINS - 1);
    let mut phi = w.y.atan2(w.x);
    if phi < 0.0 {
        phi += TAU;
    }
    let j = ((phi / TAU * PHI_BINS as f32) as usize).min(PHI_BINS - 1);
    Some(i * PHI_BINS + j)
}

/// The p-value of the χ² test of `sample` against `pdf` over the upper
/// hemisphere (samples that fail count as their own outcome).
fn chi2(sample: impl Fn(&mut SmallRng) -> Option<Vec3>, pdf: impl Fn(Vec3) -> f32, seed: u64) -> f64 {
    let mut observed = vec![0f64; THETA_BINS * PHI_BINS];
    let mut rng = SmallRng::seed_from_u64(seed);
    let mut missed = 0f64;
    for _ in 0..SAMPLES {
        match sample(&mut rng).and_then(cell_of) {
            Some(c) => observed[c] += 1.0,
            None => missed += 1.0,
        }
    }
    // Fine in cos θ, where microfacet densities peak; coarser in φ.
    let (sub_z, sub_phi) = (64, 4);
    let mut expected = vec![0f64; THETA_BINS * PHI_BINS];
    for (c, e) in expected.iter_mut().enumerate() {
        let (i, j) = (c / PHI_BINS, c % PHI_BINS);
        let (dz, dphi) = (1.0 / (THETA_BINS * sub_z) as f32, TAU / (PHI_BINS * sub_phi) as f32);
        let mut sum = 0.0f64;
        for a in 0..sub_z {
            for b in 0..sub_phi {
                let z = (i * sub_z + a) as f32 * dz + 0.5 * dz;
                let phi = (j * sub_phi + b) as f32 * dphi + 0.5 * dphi;
                let w = dir(z.acos(), phi);
                sum += f64::from(pdf(w) * dz * dphi);
            }
        }
        *e = sum * SAMPLES as f64;
    }
    let total: f64 = expected.iter().sum();
    let mut cells: Vec<(f64, f64)> = expected.into_iter().zip(observed).collect();
    cells.push(((SAMPLES as f64 - total).max(0.0), missed));
    cells.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut stat, mut dof, mut pool_e, mut pool_o) = (0.0, 0usize, 0.0, 0.0);
    for (e, o) in cells {
        if e < 5.0 {
            pool_e += e;
            pool_o += o;
            continue;
        }
        stat += (o - e) * (o - e) / e;
        dof += 1;
    }
    if pool_e > 0.0 {
        stat += (pool_o - pool_e) * (pool_o - pool_e) / pool_e.max(5.0);
        dof += 1;
    }
    1.0 - ChiSquared::new((dof - 1) as f64).unwrap().cdf(stat)
}

fn burley(albedo: f32, specular: f32, roughness: f32) -> Bsdf {
    Bsdf::BurleyGgx(BurleyGgx::new("test", Vec3::splat(albedo), Vec3::splat(specular), roughness).unwrap())
}

fn materials() -> Vec<Bsdf> {
    vec![
        Bsdf::lambert("l", Vec3::new(0.8, 0.5, 0.2)).unwrap(),
        burley(0.7, 0.04, 0.5),
        burley(0.3, 0.5, 0.8),
        burley(0.9, 0.02, 1.0),
    ]
}

#[test]
fn bsdf_samplers_draw_from_their_pdf() {
    for (k, bsdf) in materials().into_iter().enumerate() {
        for theta_o in [0.2f32, 1.0, 1.4] {
            let wo = dir(theta_o, 0.7);
            let sample = |rng: &mut SmallRng| {
                let u_lobe = rng.random();
                bsdf.sample(wo, u_lobe, Vec2::new(rng.random(), rng.random())).map(|s| s.wi)
            };
            let p = chi2(sample, |wi| bsdf.pdf(wo, wi), 17 + k as u64);
            assert!(p > 1e-4, "material {k}, theta_o {theta_o}: p = {p}");
        }
    }
}

#[test]
fn ggx_half_vector_sampler_draws_from_its_pdf() {
    for alpha in [0.25f32, 0.6, 1.0] {
        let g = Ggx::new(alpha);
        let p = chi2(|rng| Some(g.sample_h(Vec2::new(rng.random(), rng.random()))), |h| g.pdf_h(h), 3);
        assert!(p > 1e-4, "alpha {alpha}: p = {p}");
    }
}

/// The χ² test must be able to fail: a cosine sampler tested against the
/// uniform-hemisphere density.
#[test]
fn chi2_test_rejects_a_wrong_pdf() {
    let bsdf = Bsdf::lambert("l", Vec3::ONE).unwrap();
    let sample = |rng: &mut SmallRng| bsdf.sample(Vec3::Z, 0.5, Vec2::new(rng.random(), rng.random())).map(|s| s.wi);
    let p = chi2(sample, |w| if w.z > 0.0 { 1.0 / TAU } else { 0.0 }, 1);
    assert!(p < 1e-10, "p = {p}");
}

/// Directional albedo `∫ f(wo, wi) cos θ_i dω_i ≤ 1` (the BRDF's white
/// furnace), estimated by importance sampling, with white albedo; and the
/// sample weight `f cos / pdf` agrees with `eval` and `pdf`.
#[test]
fn energy_is_conserved() {
    let mut rng = SmallRng::seed_from_u64(5);
    let lambert = Bsdf::lambert("w", Vec3::ONE).unwrap();
    for bsdf in [lambert, burley(1.0, 0.04, 0.05), burley(1.0, 0.04, 1.0), burley(1.0, 1.0, 0.3), burley(1.0, 0.0, 1.0)]
    {
        for theta_o in [0.0f32, 0.7, 1.2, 1.5, 1.565] {
            let wo = dir(theta_o, 0.3);
            let n = 40_000;
            let mut xs = Vec::with_capacity(n);
            for _ in 0..n {
                let u_lobe = rng.random();
                let s = bsdf.sample(wo, u_lobe, Vec2::new(rng.random(), rng.random()));
                xs.push(s.map_or(0.0, |s| {
                    let direct = bsdf.eval(wo, s.wi) * s.wi.z / bsdf.pdf(wo, s.wi);
                    assert!((direct - s.weight).abs().max_element() <= 1e-4 * (1.0 + s.weight.max_element()));
                    f64::from(s.weight.max_element())
                }));
            }
            let mean = xs.iter().sum::<f64>() / n as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0);
            let err = (var / n as f64).sqrt();
            assert!(mean <= 1.0 + 4.5 * err, "{bsdf:?} at theta_o {theta_o}: albedo {mean} ± {err}");
            if matches!(bsdf, Bsdf::Lambert(_)) {
                assert!((mean - 1.0).abs() < 1e-6, "Lambert with albedo 1 reflects everything");
            }
        }
    }
}

fn unit(theta: f32, phi: f32) -> Vec3 {
    dir(theta.clamp(0.0, 0.5 * PI - 1e-3), phi)
}

proptest! {
    /// Helmholtz reciprocity `f(wo, wi) = f(wi, wo)`.
    #[test]
    fn brdfs_are_reciprocal(t1 in 0.0f32..1.57, p1 in 0.0f32..TAU, t2 in 0.0f32..1.57, p2 in 0.0f32..TAU,
                            albedo in 0.0f32..1.0, specular in 0.0f32..1.0, roughness in 0.01f32..1.0) {
        let (wo, wi) = (unit(t1, p1), unit(t2, p2));
        for bsdf in [Bsdf::lambert("l", Vec3::splat(albedo)).unwrap(), burley(albedo, specular, roughness)] {
            let (a, b) = (bsdf.eval(wo, wi), bsdf.eval(wi, wo));
            prop_assert!((a - b).abs().max_element() <= 1e-4 * a.max_element().max(1e-3), "{a} vs {b}");
            prop_assert!(a.min_element() >= 0.0 && a.is_finite());
        }
    }

    /// Below the horizon nothing is reflected and nothing is sampled.
    #[test]
    fn nothing_below_the_horizon(t in 0.0f32..1.5, p in 0.0f32..TAU, u in 0.0f32..1.0, v in 0.0f32..1.0) {
        let up = unit(t, p);
        let down = Vec3::new(up.x, up.y, -up.z);
        for bsdf in materials() {
            prop_assert_eq!(bsdf.eval(up, down), Vec3::ZERO);
            prop_assert_eq!(bsdf.pdf(up, down), 0.0);
            prop_assert!(bsdf.sample(down, u, Vec2::new(u, v)).is_none());
            if let Some(s) = bsdf.sample(up, u, Vec2::new(u, v)) {
                prop_assert!(s.wi.z > 0.0 && s.pdf > 0.0);
            }
        }
    }
}

#[test]
fn material_parameters_are_validated_and_laid_out() {
    assert!(
        BurleyGgx::new("m", Vec3::ONE, Vec3::splat(0.04), 0.005)
            .unwrap_err()
            .to_string()
            .contains("materials.m.roughness")
    );
    assert!(BurleyGgx::new("m", Vec3::splat(1.5), Vec3::ZERO, 0.5).is_err());
    assert!(Bsdf::lambert("m", Vec3::new(f32::NAN, 0.0, 0.0)).is_err());
    assert_eq!(burley(0.5, 0.04, 0.3).params(), vec![0.5, 0.5, 0.5, 0.04, 0.04, 0.04, 0.3]);
    assert_eq!(Bsdf::lambert("m", Vec3::new(0.1, 0.2, 0.3)).unwrap().params(), vec![0.1, 0.2, 0.3]);
}

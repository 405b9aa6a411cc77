//! Per-pixel extraction: one fixed pinhole camera, a few light positions,
//! one sample per covered pixel and light with the variance of its target.

mod common;

use common::{Uniform, cornell_path};
use glam::{DVec3, Vec3};
use rrf_core::PointLight;
use rrf_scene::rng::stream;
use rrf_scene::{GBuffer, InsideTest, Mode, PixelSettings, SceneFile, extract_pixels, is_inside, lhs_light_positions};

fn lights() -> Vec<Vec3> {
    vec![Vec3::new(0.2, 0.55, 0.1), Vec3::new(-0.5, 0.0, 0.4), Vec3::new(0.5, -0.55, -0.45)]
}

#[test]
fn one_sample_per_covered_pixel_and_light_with_its_variance() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let camera = f.camera.with_size(10, 8).unwrap();
    let lights = lights();
    let settings = PixelSettings { spp: 4, seed: 9, ..Default::default() };
    let done = std::sync::atomic::AtomicUsize::new(0);
    let (data, report) = extract_pixels(&f.scene, &camera, &lights, &settings, &|n| {
        done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    let g = GBuffer::trace(&f.scene, &camera);
    let covered: Vec<usize> = (0..g.len()).filter(|&p| g.points()[p].is_some()).collect();
    assert!(covered.len() > 40 && covered.len() < 80, "the box fills most of the view, not all of it");
    assert_eq!(report.covered, covered.len());
    assert_eq!((report.pixels, report.lights), (80, 3));
    assert_eq!(data.len(), covered.len() * lights.len());
    assert_eq!(report.samples, data.len());
    assert_eq!(done.into_inner(), 80 * 3, "progress counts every (light, pixel) pair");
    assert!(data.has_variance());
    let mut positive = 0;
    for i in 0..data.len() {
        // Light-major order, pixels row by row.
        let (k, p) = (i / covered.len(), covered[i % covered.len()]);
        let s = data.sample(i).unwrap();
        let inputs = g.inputs(&f.scene, p).unwrap();
        assert_eq!((s.object, s.x_p, s.v, s.n, &s.a[..]), (inputs.object, inputs.x_p, inputs.v, inputs.n, inputs.a));
        assert_eq!(s.l, lights[k]);
        assert!((camera.eye() - s.x_p).normalize().dot(s.v) > 0.9999, "v points toward the camera");
        assert!(s.rgb.is_finite() && s.rgb.min_element() >= 0.0);
        let var = s.var.unwrap();
        assert!(var.is_finite() && var.min_element() >= 0.0, "{var}");
        positive += usize::from(var.max_element() > 0.0);
    }
    assert!(positive > data.len() / 2, "4 paths rarely agree: {positive} of {}", data.len());
    // The dataset names the scene's objects and its material parameters.
    assert_eq!(data.object_names().count(), f.scene.objects().len());
    assert_eq!(data.material_params(), &f.scene.material_params()[..]);
}

#[test]
fn a_target_is_the_mean_of_its_own_stream_of_estimates() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let camera = f.camera.with_size(6, 6).unwrap();
    let lights = lights();
    let settings = PixelSettings { spp: 5, seed: 2, ..Default::default() };
    let (data, _) = extract_pixels(&f.scene, &camera, &lights, &settings, &|_| {}).unwrap();
    let g = GBuffer::trace(&f.scene, &camera);
    let covered: Vec<usize> = (0..g.len()).filter(|&p| g.points()[p].is_some()).collect();
    // Light 2, the middle covered pixel: stream index 2 · 36 + p.
    let (k, c) = (2, covered.len() / 2);
    let p = covered[c];
    let sp = g.points()[p].unwrap();
    let mut rng = stream(settings.seed, (k * g.len() + p) as u64);
    let light = [PointLight { position: lights[k], intensity: Vec3::ONE }];
    let estimates: Vec<DVec3> = (0..settings.spp)
        .map(|_| settings.tracer.radiance_at(&f.scene, &sp, g.view()[p], &light, Mode::Indirect, &mut rng).as_dvec3())
        .collect();
    let n = estimates.len() as f64;
    let mean = estimates.iter().copied().sum::<DVec3>() / n;
    let var_of_mean = estimates.iter().map(|&e| (e - mean) * (e - mean)).sum::<DVec3>() / (n - 1.0) / n;
    let s = data.sample(k * covered.len() + c).unwrap();
    assert_eq!(s.x_p, sp.p);
    assert_eq!(s.rgb, mean.as_vec3());
    assert!((s.var.unwrap().as_dvec3() - var_of_mean).abs().max_element() <= 1e-6 * var_of_mean.max_element() + 1e-30);
    assert!(mean.max_element() > 0.0);
}

#[test]
fn the_result_does_not_depend_on_the_thread_count() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let camera = f.camera.with_size(7, 5).unwrap();
    let settings = PixelSettings { spp: 3, seed: 4, ..Default::default() };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| extract_pixels(&f.scene, &camera, &lights(), &settings, &|_| {}).unwrap())
    };
    let (one, r1) = run(1);
    let (two, r2) = run(2);
    assert_eq!((one, r1), (two.clone(), r2));
    let other = PixelSettings { seed: 5, ..settings };
    let (reseeded, _) = extract_pixels(&f.scene, &camera, &lights(), &other, &|_| {}).unwrap();
    assert_ne!(reseeded.target(0).unwrap(), two.target(0).unwrap());
    assert_eq!(reseeded.input(0).unwrap(), two.input(0).unwrap(), "the same pixels, other paths");
}

#[test]
fn light_positions_are_a_latin_hypercube_outside_the_blocks() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let n = 24;
    let test = InsideTest::default();
    let (positions, replaced) = lhs_light_positions(&f.scene, &f.light_region, n, &test, 7).unwrap();
    assert_eq!(positions.len(), n);
    let mut rng = stream(0, 0);
    let region = &f.light_region;
    for p in &positions {
        assert!(!is_inside(&f.scene, *p, &test, &Uniform, &mut rng), "{p}");
        assert!(p.cmpge(region.min).all() && p.cmple(region.max).all());
    }
    // The positions kept keep their strata: each stratum of each axis holds
    // at most one of them, and only the replaced ones can be missing.
    for axis in 0..3 {
        let mut strata: Vec<usize> = positions
            .iter()
            .map(|p| {
                let u = (p[axis] - region.min[axis]) / (region.max[axis] - region.min[axis]);
                ((u * n as f32) as usize).min(n - 1)
            })
            .collect();
        strata.sort_unstable();
        strata.dedup();
        assert!(strata.len() >= n - replaced, "axis {axis}: {} strata, {replaced} replaced", strata.len());
    }
    assert_eq!(lhs_light_positions(&f.scene, &f.light_region, n, &test, 7).unwrap(), (positions.clone(), replaced));
    assert_ne!(lhs_light_positions(&f.scene, &f.light_region, n, &test, 8).unwrap().0, positions);
}

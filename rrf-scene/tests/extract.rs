//! Extraction of training samples.
//!
//! The statistical check compares a mean with its closed form within 4.5
//! standard errors plus 0.5 % for the tessellation (false-failure rate 7e-6
//! for a normal mean).

mod common;

use std::f64::consts::PI;

use common::{Uniform, closed_sphere, cornell_path, mean_and_error};
use glam::Vec3;
use rrf_core::{PointLight, data::Dataset};
use rrf_scene::rng::stream;
use rrf_scene::{
    ConfigDesign, Configuration, ExtractSettings, InsideTest, PathTracer, SceneFile, SphereMethod,
    designed_configurations, extract, extract_scene, extract_where, is_inside, lhs_configurations, replace_inside,
};

/// Inside the Cornell box's large and small blocks.
const IN_LARGE_BOX: Vec3 = Vec3::new(-0.33, -0.4, -0.28);
const IN_SMALL_BOX: Vec3 = Vec3::new(0.335, -0.7, 0.38);

#[test]
fn positions_inside_the_blocks_are_detected_and_replaced() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let test = InsideTest::default();
    let mut rng = stream(1, 0);
    assert!(is_inside(&f.scene, IN_LARGE_BOX, &test, &Uniform, &mut rng));
    assert!(is_inside(&f.scene, IN_SMALL_BOX, &test, &Uniform, &mut rng));
    assert!(!is_inside(&f.scene, Vec3::new(0.2, 0.55, 0.1), &test, &Uniform, &mut rng));
    assert!(!is_inside(&f.scene, Vec3::new(0.5, 0.0, 0.9), &test, &Uniform, &mut rng));
    let mut cameras = vec![Vec3::new(0.0, 0.0, 0.5), IN_LARGE_BOX, Vec3::new(-0.5, 0.5, 0.0), IN_SMALL_BOX];
    let replaced =
        replace_inside(&f.scene, "camera_region", &f.camera_region, &mut cameras, &test, &Uniform, 7).unwrap();
    assert_eq!(replaced, 2);
    assert_eq!(cameras[0], Vec3::new(0.0, 0.0, 0.5));
    for c in &cameras {
        assert!(!is_inside(&f.scene, *c, &test, &Uniform, &mut rng), "{c}");
        assert!(c.cmpge(f.camera_region.min).all() && c.cmple(f.camera_region.max).all());
    }
    // A region entirely inside a block has no valid position.
    let block = rrf_scene::Region::new("light_region", IN_LARGE_BOX - 0.05, IN_LARGE_BOX + 0.05).unwrap();
    let few = InsideTest { max_tries: 20, ..test };
    let e = replace_inside(&f.scene, "light_region", &block, &mut [IN_LARGE_BOX], &few, &Uniform, 1).unwrap_err();
    assert!(e.to_string().contains("light_region"), "{e}");
}

#[test]
fn samples_describe_the_visible_points_and_read_back() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let configs = [
        Configuration { camera: Vec3::new(0.0, 0.0, 0.5), light: Vec3::new(0.2, 0.55, 0.1) },
        Configuration { camera: Vec3::new(-0.5, 0.3, -0.2), light: Vec3::new(0.5, -0.5, 0.6) },
    ];
    let settings = ExtractSettings { dirs: 40, spp: 4, seed: 3, ..Default::default() };
    let (data, report) = extract(&f.scene, &configs, &Uniform, &settings, &|_| {}).unwrap();
    assert_eq!(report.samples + report.misses, 80);
    assert_eq!(data.len(), report.samples);
    // From inside the box only the open front lets rays escape.
    assert!(report.samples > 60, "{report:?}");
    for i in 0..data.len() {
        let s = data.sample(i).unwrap();
        assert!((s.v.length() - 1.0).abs() < 1e-5 && (s.n.length() - 1.0).abs() < 1e-5);
        assert!(s.n.dot(s.v) > -1e-6, "n faces the viewer");
        assert!(configs.iter().any(|c| c.light == s.l));
        assert!((s.object as usize) < f.scene.objects().len());
        assert!(f.scene.materials().iter().any(|m| m.bsdf.params() == s.a));
        assert!(s.rgb.is_finite() && s.rgb.min_element() >= 0.0);
        // The camera lies on the ray back from the point.
        let c = configs.iter().find(|c| c.light == s.l).unwrap().camera;
        assert!((c - s.x_p).normalize().dot(s.v) > 0.9999);
    }
    assert!(data.objects().is_some());
    // The dataset names the scene's objects and its material parameters.
    let names: Vec<(u32, &str)> = data.object_names().collect();
    assert_eq!(names.len(), f.scene.objects().len());
    assert_eq!(names[0], (0, f.scene.objects()[0].as_str()));
    assert_eq!(data.material_params(), &f.scene.material_params()[..]);
    assert_eq!(data.material_params()[0].meaning, "diffuse albedo, red");
    // The binary sample file keeps all of it; the CSV keeps the samples.
    let bin = std::env::temp_dir().join(format!("rrf-extract-{}.bin", std::process::id()));
    data.save_bin(&bin).unwrap();
    assert_eq!(Dataset::load_bin(&bin).unwrap(), data);
    let path = std::env::temp_dir().join(format!("rrf-extract-{}.csv", std::process::id()));
    data.write_csv(&path).unwrap();
    let back = Dataset::read_csv(&path).unwrap();
    assert_eq!(back.input_columns(), data.input_columns());
    assert_eq!((0..3).map(|c| back.target(c)).collect::<Vec<_>>(), (0..3).map(|c| data.target(c)).collect::<Vec<_>>());
    assert_eq!(back.objects(), data.objects());
    // Deterministic whatever the thread count.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let (again, _) = one.install(|| extract(&f.scene, &configs, &Uniform, &settings, &|_| {}).unwrap());
    assert_eq!(again, data);
    assert!(extract(&f.scene, &configs, &Uniform, &ExtractSettings { dirs: 0, ..settings }, &|_| {}).is_err());
}

/// In a closed Lambertian sphere the indirect radiance of a unit light is
/// `ρ² / (π R² (1 − ρ))` everywhere: the extracted targets average to it.
#[test]
fn targets_match_the_closed_sphere() {
    let rho = 0.5f32;
    let scene = closed_sphere(1.0, 48, rho, PointLight { position: Vec3::ZERO, intensity: Vec3::splat(5.0) });
    let configs: Vec<Configuration> = (0..8)
        .map(|k| {
            let t = k as f32;
            Configuration { camera: Vec3::new(0.3 * t.sin(), 0.2, -0.1), light: Vec3::new(-0.2, 0.4 * t.cos(), 0.3) }
        })
        .collect();
    let settings =
        ExtractSettings { dirs: 1000, spp: 8, seed: 1, tracer: PathTracer::new(100, 2).unwrap(), ..Default::default() };
    let (data, report) = extract(&scene, &configs, &Uniform, &settings, &|_| {}).unwrap();
    assert_eq!(report.misses, 0);
    let xs: Vec<f64> = data.target(1).unwrap().iter().map(|&g| f64::from(g)).collect();
    let (mean, err) = mean_and_error(&xs);
    let rho = f64::from(rho);
    let expected = rho * rho / (PI * (1.0 - rho));
    assert!((mean - expected).abs() < 4.5 * err + 0.005 * expected, "{mean} ± {err}, expected {expected}");
    assert!(err < 0.01 * expected);
}

#[test]
fn scene_extraction_draws_a_latin_hypercube_and_is_reproducible() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let n = 16;
    let configs = lhs_configurations(n, &f.camera_region, &f.light_region, &mut stream(4, 0)).unwrap();
    assert_eq!(configs.len(), n);
    // One point per stratum along every coordinate of both regions.
    for (region, pick) in [(&f.camera_region, 0), (&f.light_region, 1)] {
        for axis in 0..3 {
            let mut strata: Vec<usize> = configs
                .iter()
                .map(|c| {
                    let p = if pick == 0 { c.camera } else { c.light };
                    let u = (p[axis] - region.min[axis]) / (region.max[axis] - region.min[axis]);
                    ((u * n as f32) as usize).min(n - 1)
                })
                .collect();
            strata.sort_unstable();
            assert_eq!(strata, (0..n).collect::<Vec<_>>());
        }
    }
    let settings = ExtractSettings { dirs: 16, spp: 2, seed: 8, ..Default::default() };
    let run = |sphere| extract_scene(&f, n, sphere, &settings, &|_| {}).unwrap();
    let (data, report) = run(SphereMethod::Marsaglia);
    assert_eq!(report.samples + report.misses, n * 16);
    assert_eq!(data.len(), report.samples);
    assert_eq!(run(SphereMethod::Marsaglia).0, data);
    for sphere in [SphereMethod::Cook, SphereMethod::Muller] {
        let (other, r) = run(sphere);
        assert_eq!(r.samples + r.misses, n * 16);
        assert_ne!(other, data);
    }
    assert!(lhs_configurations(0, &f.camera_region, &f.light_region, &mut stream(4, 0)).is_err());
}

#[test]
fn the_optimised_design_is_a_latin_hypercube_of_lower_centred_discrepancy() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let n = 64;
    let (cam, light) = (&f.camera_region, &f.light_region);
    // The configurations mapped back to the unit cube, as an rrf-sampling design.
    let unit = |configs: &[Configuration]| {
        let mut u = Vec::new();
        for c in configs {
            for (p, r) in [(c.camera, cam), (c.light, light)] {
                u.extend((0..3).map(|k| f64::from((p[k] - r.min[k]) / (r.max[k] - r.min[k])).clamp(0.0, 1.0)));
            }
        }
        rrf_sampling::Design::from_unit(u, &[0.0; 6], &[1.0; 6]).unwrap()
    };
    let plain = designed_configurations(n, cam, light, ConfigDesign::Plain, &mut stream(4, 0)).unwrap();
    assert_eq!(plain, lhs_configurations(n, cam, light, &mut stream(4, 0)).unwrap());
    let optimised =
        designed_configurations(n, cam, light, ConfigDesign::CenteredDiscrepancy, &mut stream(4, 0)).unwrap();
    let (p, o) = (unit(&plain), unit(&optimised));
    assert!(o.is_latin_hypercube() && p.is_latin_hypercube());
    assert!(
        o.centered_discrepancy() < 0.8 * p.centered_discrepancy(),
        "{} against {}",
        o.centered_discrepancy(),
        p.centered_discrepancy()
    );
    // Extraction places its configurations as the settings say.
    let settings = ExtractSettings { dirs: 4, spp: 1, seed: 2, ..Default::default() };
    let run = |design| extract_scene(&f, 8, SphereMethod::Marsaglia, &ExtractSettings { design, ..settings }, &|_| {});
    assert_ne!(run(ConfigDesign::Plain).unwrap().0, run(ConfigDesign::CenteredDiscrepancy).unwrap().0);
}

#[test]
fn a_targeted_pass_fills_its_quotas_with_points_it_accepts_and_no_others() {
    let f = SceneFile::load(cornell_path()).unwrap();
    let settings = ExtractSettings { dirs: 8, spp: 4, seed: 3, ..Default::default() };
    // Quota 0: the floor's lower-left quarter under lights below the middle;
    // quota 1: any point on object 1; nothing else is wanted.
    let accept = |s: &rrf_core::data::Sample| {
        if s.object == 0 && s.x_p.x < 0.0 && s.x_p.z < 0.0 && s.l.y < 0.0 {
            Some(0)
        } else if s.object == 1 {
            Some(1)
        } else {
            None
        }
    };
    let run =
        |quotas: &[usize], max| extract_where(&f, quotas, &accept, &SphereMethod::Marsaglia, &settings, max, &|_| {});
    let (data, report) = run(&[30, 10], 100_000).unwrap();
    assert_eq!(report.filled, vec![30, 10]);
    assert_eq!(data.len(), 40);
    assert!(report.candidates >= 40 && report.configurations > 0);
    let mut counts = [0; 2];
    for i in 0..data.len() {
        let s = data.sample(i).unwrap();
        counts[accept(&s).expect("every sample is one the pass accepted")] += 1;
        assert!(s.rgb.is_finite() && s.rgb.min_element() >= 0.0);
        assert!(s.var.is_some(), "targets of 4 paths carry their variance");
        assert!(f.light_region.min.cmple(s.l).all() && s.l.cmple(f.light_region.max).all());
    }
    assert_eq!(counts, [30, 10]);
    // Reproducible, and the same whatever the thread count.
    assert_eq!(run(&[30, 10], 100_000).unwrap().0, data);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    assert_eq!(pool.install(|| run(&[30, 10], 100_000)).unwrap().0, data);
    // A quota nothing reaches stops the pass at the configuration limit (past
    // one round), the others filled.
    let (_, short) = run(&[5, 0, 7], 3000).unwrap();
    assert_eq!(short.filled, vec![5, 0, 0]);
    assert_eq!(short.configurations, 3000);
    assert!(run(&[1], 10).is_ok_and(|(d, r)| d.len() == r.samples()));
    let bad = ExtractSettings { spp: 0, ..settings };
    assert!(extract_where(&f, &[1], &accept, &SphereMethod::Marsaglia, &bad, 10, &|_| {}).is_err());
}

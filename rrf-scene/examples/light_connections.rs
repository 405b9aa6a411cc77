//! Noise and cost of the training targets with and without light
//! connections ([`PathTracer::with_light_connections`]), on the samples
//! extraction draws for the Cornell box.
//!
//! ```text
//! cargo run --release -p rrf-scene --example light_connections [-- SAMPLES PATHS]
//! ```
//!
//! At the visible points of `SAMPLES` random camera/light configurations of
//! the training design, both estimators trace `PATHS` indirect paths each, on
//! independent random streams. The table gives the pooled relative noise of
//! one path, `sqrt(Σ var_i / Σ mean_i²)` (what a target of `K` paths carries,
//! times `1/sqrt(K)`), the time per path, the efficiency ratio
//! `(var · time)_plain / (var · time)_connections`, and the difference of the
//! two overall means in standard errors (both are unbiased: it should be
//! small).
//!
//! `docs/experiments.md`, "Light connections", has the measurements.

// An example prints its table.
#![allow(clippy::print_stdout)]

use std::time::Instant;

use glam::Vec3;
use rrf_core::PointLight;
use rrf_sampling::sphere::Marsaglia;
use rrf_scene::rng::stream;
use rrf_scene::{Mode, PathTracer, SceneFile, SphericalCamera, SurfacePoint, is_inside, lhs_configurations};

struct Stats {
    means: Vec<f64>,
    vars: Vec<f64>,
    seconds: f64,
}

fn run(
    file: &SceneFile,
    points: &[(SurfacePoint, Vec3, PointLight)],
    tracer: &PathTracer,
    paths: u32,
    seed: u64,
) -> Stats {
    let t = Instant::now();
    let (mut means, mut vars) = (Vec::new(), Vec::new());
    for (k, (sp, v, light)) in points.iter().enumerate() {
        let mut rng = stream(seed, k as u64);
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for _ in 0..paths {
            let l = tracer.radiance_at(&file.scene, sp, *v, std::slice::from_ref(light), Mode::Indirect, &mut rng);
            let y = f64::from(l.element_sum()) / 3.0;
            s += y;
            s2 += y * y;
        }
        let n = f64::from(paths);
        let mean = s / n;
        means.push(mean);
        vars.push((s2 / n - mean * mean).max(0.0) * n / (n - 1.0));
    }
    Stats { means, vars, seconds: t.elapsed().as_secs_f64() }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let samples: usize = args.first().map_or(Ok(2000), |a| a.parse())?;
    let paths: u32 = args.get(1).map_or(Ok(256), |a| a.parse())?;
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let file = SceneFile::load(path)?;
    let mut rng = stream(7, u64::MAX);
    let configs = lhs_configurations(samples, &file.camera_region, &file.light_region, &mut rng)?;
    let mut points = Vec::new();
    for c in configs {
        let test = Default::default();
        if is_inside(&file.scene, c.camera, &test, &Marsaglia, &mut rng)
            || is_inside(&file.scene, c.light, &test, &Marsaglia, &mut rng)
        {
            continue;
        }
        let ray = SphericalCamera { position: c.camera }.ray(&Marsaglia, &mut rng);
        if let Some(sp) = file.scene.intersect(&ray) {
            points.push((sp, -ray.dir.normalize(), PointLight { position: c.light, intensity: Vec3::ONE }));
        }
    }
    println!("{} visible points, {paths} paths each", points.len());
    let plain = PathTracer::default();
    let a = run(&file, &points, &plain, paths, 1);
    let b = run(&file, &points, &plain.with_light_connections(true), paths, 2);
    let noise = |s: &Stats| (s.vars.iter().sum::<f64>() / s.means.iter().map(|m| m * m).sum::<f64>()).sqrt();
    let per_path = |s: &Stats| s.seconds / (points.len() as f64 * f64::from(paths));
    // Share of the sum of squared deviations carried by the noisiest 1 % of samples.
    let tail = |s: &Stats| {
        let mut v = s.vars.clone();
        v.sort_by(|x, y| y.total_cmp(x));
        v[..v.len().div_ceil(100)].iter().sum::<f64>() / v.iter().sum::<f64>()
    };
    println!("| estimator | relative noise of one path | top 1 % share of variance | µs per path |");
    println!("| --- | --- | --- | --- |");
    for (name, s) in [("plain path tracer", &a), ("with light connections", &b)] {
        println!("| {name} | {:.3} | {:.1} % | {:.2} |", noise(s), 100.0 * tail(s), 1e6 * per_path(s));
    }
    let var = |s: &Stats| s.vars.iter().sum::<f64>();
    println!(
        "variance ratio {:.2}, time ratio {:.2}, efficiency ratio {:.2}",
        var(&a) / var(&b),
        per_path(&b) / per_path(&a),
        var(&a) * per_path(&a) / (var(&b) * per_path(&b))
    );
    let n = f64::from(paths);
    let diff: f64 = a.means.iter().sum::<f64>() - b.means.iter().sum::<f64>();
    let se = ((var(&a) + var(&b)) / n).sqrt();
    println!("overall means differ by {:.2} standard errors", diff / se);
    Ok(())
}

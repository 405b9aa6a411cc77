//! How fast `rrf-scene` loads, builds the BVH of, casts rays in and path
//! traces a scene file (by default the 269 536-triangle breakfast room).
//!
//! ```text
//! cargo run --release -p rrf-scene --example scene_speed -- [--scene FILE] [--threads 1,2]
//!     [--light X,Y,Z] [--intensity R,G,B] [--width W] [--height H] [--spp N]
//!     [--max-depth D] [--rr-depth R] [--builds K] [--render-reps K] [--json FILE] [--image FILE] [--hits FILE]
//! ```
//!
//! Prints the CPU and the instruction sets it has (and those this build
//! uses), the triangle count and the degenerate triangles `Scene::new`
//! dropped, the time of `SceneFile::load` (parsing plus BVH build), the
//! median of `--builds` BVH builds over the scene's triangles, the
//! closest-hit ([`Bvh::intersect`]) and any-hit ([`Bvh::occluded`])
//! throughput in million rays per second on one thread and on each
//! `--threads` count (one thread: its CPU time, so that a busy machine
//! disturbs the numbers less; more threads: wall time) for three ray sets (camera rays through jittered pixel
//! positions of a 640×480 image; cosine-distributed diffuse-bounce rays from
//! the points those hit; shadow rays from those points to the light), and
//! the time of a full path-traced render (`rrf_scene::render`, box filter)
//! at `--width`×`--height`, `--spp` and `--max-depth` on each thread count
//! (`--render-reps` times; defaults: 160×120, 64 spp, max_depth 32,
//! rr_depth 5, the light (1, 3.5, 2) of intensity 50), in wall time and in
//! CPU seconds of the process (all threads: what a machine shared with
//! other jobs distorts least). `--image` writes
//! the render (PFM or EXR). Each ray set's line ends with a hash of its
//! closest hits (triangle and `t` bits), to check that a change to the BVH
//! finds the same hits; `--hits` writes them (per ray of the three sets in
//! turn, the triangle as a little-endian u32, `u32::MAX` for none, then `t`
//! as an f32) for a closer look at any difference.
//!
//! `tools/scene_speed_mitsuba.py` runs this with `--json` and Mitsuba 3 on
//! the same file; README.md ("Speed on the breakfast room against Mitsuba
//! 3") and `docs/experiments.md` have the measurements.

// An example prints its table.
#![allow(clippy::print_stdout)]

use std::path::PathBuf;
use std::time::Instant;

use glam::{Vec2, Vec3};
use rand::RngExt;
use rayon::prelude::*;
use rrf_core::{Isa, PointLight};
use rrf_scene::rng::stream;
use rrf_scene::warp::sample_cosine_hemisphere;
use rrf_scene::{Bvh, Frame, Mode, PathTracer, PixelFilter, Ray, RenderSettings, SceneFile, render};
use serde_json::json;

/// Command-line options.
struct Args {
    scene: PathBuf,
    threads: Vec<usize>,
    light: Vec3,
    intensity: Vec3,
    width: u32,
    height: u32,
    spp: u32,
    max_depth: u32,
    rr_depth: u32,
    builds: usize,
    render_reps: usize,
    image: Option<PathBuf>,
    hits: Option<PathBuf>,
    json: Option<PathBuf>,
}

fn parse_list<T: std::str::FromStr>(s: &str) -> Result<Vec<T>, String> {
    s.split(',').map(|x| x.trim().parse::<T>().map_err(|_| format!("cannot parse {x:?} in {s:?}"))).collect()
}

fn parse_vec3(s: &str) -> Result<Vec3, String> {
    match parse_list::<f32>(s)?.as_slice() {
        &[x, y, z] => Ok(Vec3::new(x, y, z)),
        _ => Err(format!("expected x,y,z, got {s:?}")),
    }
}

fn parse_args() -> Result<Args, String> {
    let all = std::thread::available_parallelism().map_or(1, usize::from);
    let mut a = Args {
        scene: PathBuf::from("scenes/breakfast-room/scene.xml"),
        threads: if all > 1 { vec![1, all] } else { vec![1] },
        light: Vec3::new(1.0, 3.5, 2.0),
        intensity: Vec3::splat(50.0),
        width: 160,
        height: 120,
        spp: 64,
        max_depth: 32,
        rr_depth: 5,
        builds: 5,
        render_reps: 1,
        image: None,
        hits: None,
        json: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        let num = |v: String| v.parse::<u32>().map_err(|_| format!("{flag}: not a number: {v:?}"));
        match flag.as_str() {
            "--scene" => a.scene = PathBuf::from(value()?),
            "--threads" => a.threads = parse_list(&value()?)?,
            "--light" => a.light = parse_vec3(&value()?)?,
            "--intensity" => a.intensity = parse_vec3(&value()?)?,
            "--width" => a.width = num(value()?)?,
            "--height" => a.height = num(value()?)?,
            "--spp" => a.spp = num(value()?)?,
            "--max-depth" => a.max_depth = num(value()?)?,
            "--rr-depth" => a.rr_depth = num(value()?)?,
            "--builds" => a.builds = num(value()?)?.max(1) as usize,
            "--render-reps" => a.render_reps = num(value()?)?.max(1) as usize,
            "--json" => a.json = Some(PathBuf::from(value()?)),
            "--image" => a.image = Some(PathBuf::from(value()?)),
            "--hits" => a.hits = Some(PathBuf::from(value()?)),
            "--help" | "-h" => return Err("see the module documentation at the top of scene_speed.rs".into()),
            _ => return Err(format!("unknown option {flag}")),
        }
    }
    if a.threads.is_empty() || a.threads.contains(&0) {
        return Err("--threads: thread counts must be at least 1".into());
    }
    Ok(a)
}

/// The CPU's model name (Linux), else the architecture.
fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .map(|l| l.split(':').nth(1).unwrap_or("").trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// The SIMD features this binary was compiled to use (what the BVH and
/// the path tracer run on; `rrf-core`'s batch kernels pick theirs at run
/// time).
fn compiled_features() -> Vec<&'static str> {
    let mut f = Vec::new();
    if cfg!(target_feature = "sse2") {
        f.push("sse2");
    }
    if cfg!(target_feature = "sse4.1") {
        f.push("sse4.1");
    }
    if cfg!(target_feature = "avx2") {
        f.push("avx2");
    }
    if cfg!(target_feature = "fma") {
        f.push("fma");
    }
    if cfg!(target_feature = "avx512f") {
        f.push("avx512f");
    }
    if cfg!(target_feature = "neon") {
        f.push("neon");
    }
    f
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Seconds of one call of `f`: the best of 15 rounds of enough calls to
/// last 0.1 s (one call at least), after one warm-up call.
/// On a pool of one thread the clock is that thread's CPU time (Linux
/// schedstat), so that time the machine gives to other processes does not
/// count; otherwise wall time.
fn time_best(mut f: impl FnMut()) -> f64 {
    f();
    let t = Instant::now();
    let mut calls = 0u32;
    while calls == 0 || t.elapsed().as_secs_f64() < 0.1 {
        f();
        calls += 1;
    }
    // Many short rounds: the best of them is what the other jobs of a
    // shared machine disturb least.
    (0..15)
        .map(|_| {
            let t = Clock::start();
            for _ in 0..calls {
                f();
            }
            t.seconds() / f64::from(calls)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A stopwatch: the calling thread's CPU time when it is alone in its rayon
/// pool and Linux reports it, else wall time.
enum Clock {
    Cpu(f64),
    Wall(Instant),
}

impl Clock {
    fn start() -> Self {
        match thread_cpu_seconds() {
            Some(s) if rayon::current_num_threads() == 1 => Clock::Cpu(s),
            _ => Clock::Wall(Instant::now()),
        }
    }

    fn seconds(&self) -> f64 {
        match self {
            Clock::Cpu(s) => thread_cpu_seconds().map_or(f64::NAN, |now| now - s),
            Clock::Wall(t) => t.elapsed().as_secs_f64(),
        }
    }
}

/// Seconds this thread has run on a CPU (`/proc/thread-self/schedstat`).
fn thread_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    Some(s.split_whitespace().next()?.parse::<f64>().ok()? * 1e-9)
}

/// CPU seconds of the whole process, all threads, user and system
/// (`/proc/self/stat`, in the kernel's clock ticks of 1/100 s).
fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The fields after the command name (which may hold spaces) in parentheses.
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let (utime, stime) = (f.get(11)?.parse::<f64>().ok()?, f.get(12)?.parse::<f64>().ok()?);
    Some((utime + stime) / 100.0)
}

/// What [`Clock`] measures on a pool of `threads`.
fn clock_name(threads: usize) -> &'static str {
    if threads == 1 && thread_cpu_seconds().is_some() { "thread CPU time" } else { "wall time" }
}

/// A set of rays with their `t_max`.
struct RaySet {
    name: &'static str,
    rays: Vec<(Ray, f32)>,
}

/// The three ray sets: camera rays, diffuse bounces from their hits, shadow
/// rays from their hits to the light.
fn ray_sets(file: &SceneFile, light: Vec3) -> Result<Vec<RaySet>, String> {
    let camera = file.camera.with_size(640, 480).map_err(|e| e.to_string())?;
    let mut rng = stream(17, 0);
    let camera_rays: Vec<(Ray, f32)> = (0..480u32)
        .flat_map(|j| (0..640u32).map(move |i| (i, j)))
        .map(|(i, j)| {
            let xy = Vec2::new(i as f32 + rng.random::<f32>(), j as f32 + rng.random::<f32>());
            (camera.ray(xy), f32::INFINITY)
        })
        .collect();
    let hits: Vec<_> = camera_rays.iter().filter_map(|(r, _)| file.scene.intersect(r)).collect();
    let bounce = hits
        .iter()
        .map(|sp| {
            let w = Frame::from_normal(sp.ng).to_world(sample_cosine_hemisphere(Vec2::new(rng.random(), rng.random())));
            (Ray::new(sp.spawn_origin(w), w), f32::INFINITY)
        })
        .collect();
    let shadow = hits
        .iter()
        .map(|sp| {
            let origin = sp.spawn_origin(light - sp.p);
            (Ray::new(origin, light - origin), 1.0 - 1e-4)
        })
        .collect();
    Ok(vec![
        RaySet { name: "camera", rays: camera_rays },
        RaySet { name: "diffuse bounce", rays: bounce },
        RaySet { name: "shadow (to the light)", rays: shadow },
    ])
}

/// Closest-hit and any-hit: hits found and seconds per pass over the set.
fn trace(bvh: &Bvh, set: &RaySet, any: bool) -> (usize, f64) {
    let one = |&(ray, t_max): &(Ray, f32)| {
        if any { bvh.occluded(&ray, t_max) } else { bvh.intersect(&ray, t_max).is_some() }
    };
    let hits = set.rays.par_iter().filter(|r| one(r)).count();
    let seconds = time_best(|| {
        let n = set.rays.par_chunks(1024).map(|c| c.iter().filter(|r| one(r)).count()).sum::<usize>();
        assert_eq!(n, hits, "a BVH query is deterministic");
    });
    (hits, seconds)
}

/// FNV-1a over the closest hits' triangles and `t` bits, in ray order.
fn hit_hash(bvh: &Bvh, set: &RaySet) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for (ray, t_max) in &set.rays {
        let (tri, t) = bvh.intersect(ray, *t_max).map_or((u32::MAX, 0), |hit| (hit.triangle, hit.at.t.to_bits()));
        for x in [tri, t] {
            h = (h ^ u64::from(x)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| e.to_string())
}

fn main() -> Result<(), String> {
    let a = parse_args()?;
    let cpu = cpu_name();
    let available: Vec<String> = Isa::available().iter().map(|i| format!("{i:?}")).collect();
    let compiled = compiled_features();
    println!("CPU: {cpu}");
    println!("instruction sets available: {}; this build uses: {}", available.join(", "), compiled.join(", "));

    let t = Instant::now();
    let mut file = SceneFile::load(&a.scene).map_err(|e| format!("{}: {e}", a.scene.display()))?;
    let load_s = t.elapsed().as_secs_f64();
    let n_tri = file.scene.triangles().len();
    let degenerate = file.scene.degenerate_triangles();
    println!(
        "{}: {n_tri} triangles ({degenerate} degenerate dropped), SceneFile::load {load_s:.3} s (parsing and BVH build, {} threads available)",
        a.scene.display(),
        rayon::current_num_threads()
    );

    let positions: Vec<[Vec3; 3]> = file.scene.triangles().iter().map(|t| t.positions).collect();
    let mut json_builds = Vec::new();
    let mut bvh = None;
    for &threads in &a.threads {
        let p = pool(threads)?;
        let times: Vec<f64> = (0..a.builds)
            .map(|_| {
                let (b, s) = p.install(|| {
                    let t = Clock::start();
                    let b = Bvh::build(&positions);
                    (b, t.seconds())
                });
                bvh = Some(b);
                s
            })
            .collect();
        let m = median(times);
        let clock = clock_name(threads);
        println!("BVH build, {threads} thread(s): median of {} builds {:.1} ms ({clock})", a.builds, m * 1e3);
        json_builds.push(json!({"threads": threads, "seconds": m, "clock": clock}));
    }
    let bvh = bvh.ok_or("no BVH was built")?;
    println!("BVH: {} nodes over {} triangles", bvh.node_count(), bvh.len());

    let sets = ray_sets(&file, a.light)?;
    let head: Vec<String> = a.threads.iter().map(|&t| format!("{t} thread(s), M rays/s ({})", clock_name(t))).collect();
    println!("\n| rays | query | hits | {} | hash of the closest hits |", head.join(" | "));
    println!("| --- | --- | ---: |{} --- |", " ---: |".repeat(a.threads.len()));
    if let Some(path) = &a.hits {
        let mut bytes = Vec::new();
        for set in &sets {
            for (ray, t_max) in &set.rays {
                let (tri, t) = bvh.intersect(ray, *t_max).map_or((u32::MAX, 0.0), |h| (h.triangle, h.at.t));
                bytes.extend(tri.to_le_bytes());
                bytes.extend(t.to_le_bytes());
            }
        }
        std::fs::write(path, bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let mut json_rays = Vec::new();
    for set in &sets {
        for any in [false, true] {
            let query = if any { "any hit" } else { "closest hit" };
            let mut cells = Vec::new();
            let mut hits = 0;
            for &threads in &a.threads {
                let (h, s) = pool(threads)?.install(|| trace(&bvh, set, any));
                hits = h;
                let mrays = set.rays.len() as f64 / s / 1e6;
                cells.push(format!("{mrays:.2}"));
                json_rays.push(json!({"rays": set.name, "query": query, "threads": threads, "count": set.rays.len(), "hits": h, "mrays_per_s": mrays, "clock": clock_name(threads)}));
            }
            let hash = if any { String::new() } else { format!("{:016x}", hit_hash(&bvh, set)) };
            println!("| {} | {query} | {hits} / {} | {} | {hash} |", set.name, set.rays.len(), cells.join(" | "));
        }
    }

    file.scene.set_lights(vec![PointLight { position: a.light, intensity: a.intensity }]).map_err(|e| e.to_string())?;
    let camera = file.camera.with_size(a.width, a.height).map_err(|e| e.to_string())?;
    let tracer = PathTracer::new(a.max_depth, a.rr_depth).map_err(|e| e.to_string())?;
    let settings = RenderSettings { spp: a.spp, mode: Mode::Full, seed: 1, tracer, filter: PixelFilter::Box };
    let samples = f64::from(a.width) * f64::from(a.height) * f64::from(a.spp);
    println!(
        "\npath tracing, full light, {}x{} at {} spp, max_depth {}, rr_depth {}, light {:?}:",
        a.width, a.height, a.spp, a.max_depth, a.rr_depth, a.light
    );
    let mut json_render = Vec::new();
    for &threads in &a.threads {
        let p = pool(threads)?;
        let mut seconds = Vec::new();
        let mut clocked = Vec::new();
        let mut process_seconds = Vec::new();
        let mut mean = 0.0;
        for _ in 0..a.render_reps {
            let t = Instant::now();
            let process = process_cpu_seconds();
            let (image, cpu) = p.install(|| {
                let c = Clock::start();
                (render(&file.scene, &camera, &settings, &|_| {}), c.seconds())
            });
            let image = image.map_err(|e| e.to_string())?;
            seconds.push(t.elapsed().as_secs_f64());
            clocked.push(cpu);
            if let (Some(before), Some(after)) = (process, process_cpu_seconds()) {
                process_seconds.push(after - before);
            }
            let px = image.pixels();
            mean = px.iter().map(|c| f64::from(c.element_sum()) / 3.0).sum::<f64>() / px.len() as f64;
            if let Some(path) = &a.image {
                image.write(path).map_err(|e| format!("{}: {e}", path.display()))?;
            }
        }
        let best = seconds.iter().copied().fold(f64::INFINITY, f64::min);
        let best_clocked = clocked.iter().copied().fold(f64::INFINITY, f64::min);
        let clock = clock_name(threads);
        println!(
            "  {threads} thread(s): best of {} {best:.3} s wall, {:.3} M samples/s ({best_clocked:.3} s {clock}, {:.3} M samples/s; image mean {mean:.5})",
            a.render_reps,
            samples / best / 1e6,
            samples / best_clocked / 1e6
        );
        json_render.push(
            json!({"threads": threads, "seconds": seconds, "clocked_seconds": clocked, "clock": clock, "process_cpu_seconds": process_seconds, "mean": mean}),
        );
    }

    if let Some(path) = &a.json {
        let out = json!({
            "cpu": cpu,
            "isa_available": available,
            "isa_compiled": compiled,
            "scene": a.scene,
            "triangles": n_tri,
            "degenerate": degenerate,
            "load_seconds": load_s,
            "bvh_nodes": bvh.node_count(),
            "bvh_build": json_builds,
            "rays": json_rays,
            "render": {"width": a.width, "height": a.height, "spp": a.spp, "max_depth": a.max_depth,
                       "rr_depth": a.rr_depth, "runs": json_render},
        });
        std::fs::write(path, serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?)
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(())
}

//! Rendering the Cornell box: decomposition into direct and indirect light,
//! reproducibility, and the checks of the three modes.
//!
//! The statistical check uses 4.5 standard errors per pixel over 12 pixels:
//! a false-failure rate below 1e-4 for normally distributed means.

mod common;

use common::{cornell_path, mean_and_error};
use glam::{Vec2, Vec3};
use rand::rngs::SmallRng;
use rand::{RngExt, SeedableRng};
use rrf_scene::rng::stream;
use rrf_scene::{GBuffer, Image, Mode, PathTracer, RenderSettings, SceneFile, relative_l2, render};

fn small(mode: Mode, seed: u64) -> (SceneFile, Image) {
    small_spp(mode, seed, 4)
}

fn small_spp(mode: Mode, seed: u64, spp: u32) -> (SceneFile, Image) {
    let file = SceneFile::load(cornell_path()).unwrap();
    let camera = file.camera.with_size(24, 24).unwrap();
    let settings = RenderSettings { spp, mode, seed, ..Default::default() };
    let image = render(&file.scene, &camera, &settings, &|_| {}).unwrap();
    (file, image)
}

/// With the same seed the three modes trace the same paths, so the
/// decomposition holds pixel by pixel up to rounding.
#[test]
fn full_is_direct_plus_indirect_for_the_same_paths() {
    let (_, full) = small(Mode::Full, 3);
    let (_, direct) = small(Mode::Direct, 3);
    let (_, indirect) = small(Mode::Indirect, 3);
    let sum: Vec<Vec3> = direct.pixels().iter().zip(indirect.pixels()).map(|(d, i)| *d + *i).collect();
    let sum = Image::from_pixels(24, 24, sum).unwrap();
    let err = relative_l2(&sum, &full, None).unwrap();
    assert!(err < 1e-5, "relative difference {err}");
    let mean = |img: &Image| img.pixels().iter().map(|p| p.element_sum()).sum::<f32>();
    assert!(mean(&direct) > 0.0 && mean(&indirect) > 0.0);
    assert!(mean(&indirect) < mean(&full));
}

/// With independent paths the decomposition holds in expectation: at random
/// pixels, `E[full] − E[direct] − E[indirect]` is zero within the noise.
#[test]
fn full_is_direct_plus_indirect_within_noise_on_random_pixels() {
    let file = SceneFile::load(cornell_path()).unwrap();
    let camera = file.camera.with_size(32, 32).unwrap();
    let tracer = PathTracer::default();
    let mut pick = SmallRng::seed_from_u64(1);
    for p in 0..12u64 {
        let px = Vec2::new(pick.random_range(4.0..28.0), pick.random_range(4.0..28.0));
        let ray = camera.ray(px);
        let n = 4000;
        let mut diff = Vec::with_capacity(n);
        for k in 0..n as u64 {
            // Three independent streams per sample.
            let f = tracer.radiance(&file.scene, &ray, Mode::Full, &mut stream(100 + p, 3 * k));
            let d = tracer.radiance(&file.scene, &ray, Mode::Direct, &mut stream(100 + p, 3 * k + 1));
            let i = tracer.radiance(&file.scene, &ray, Mode::Indirect, &mut stream(100 + p, 3 * k + 2));
            diff.push(f64::from((f - d - i).element_sum()));
        }
        let (mean, err) = mean_and_error(&diff);
        assert!(mean.abs() < 4.5 * err.max(1e-9), "pixel {px}: {mean} ± {err}");
    }
}

/// The same seed gives the same image whatever the number of threads.
#[test]
fn renders_are_identical_on_one_and_two_threads() {
    let file = SceneFile::load(cornell_path()).unwrap();
    let camera = file.camera.with_size(16, 12).unwrap();
    let settings = RenderSettings { spp: 3, mode: Mode::Indirect, seed: 9, ..Default::default() };
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| render(&file.scene, &camera, &settings, &|_| {}).unwrap())
    };
    assert_eq!(run(1), run(2));
    let other = render(&file.scene, &camera, &RenderSettings { seed: 10, ..settings }, &|_| {}).unwrap();
    assert_ne!(run(2), other);
}

/// The Cornell box renders as the README says: red wall on the left, green on
/// the right, indirect light everywhere in the box.
#[test]
fn cornell_box_looks_right_in_all_modes() {
    let (file, full) = small(Mode::Full, 1);
    let (_, indirect) = small_spp(Mode::Indirect, 1, 32);
    let camera = file.camera.with_size(24, 24).unwrap();
    let covered = GBuffer::trace(&file.scene, &camera).coverage();
    assert!(covered.iter().filter(|&&c| c).count() > 24 * 24 * 8 / 10);
    let left = full.get(2, 12).unwrap();
    let right = full.get(21, 12).unwrap();
    assert!(left.x > 2.0 * left.y, "red wall on the left: {left}");
    assert!(right.y > 2.0 * right.x, "green wall on the right: {right}");
    let mut lit = 0;
    for (k, p) in indirect.pixels().iter().enumerate() {
        assert!(p.is_finite() && p.min_element() >= 0.0);
        lit += usize::from(covered[k] && p.element_sum() > 0.0);
    }
    // A path from near the open front often escapes or ends in shadow; with
    // 32 of them nearly every pixel gets some indirect light.
    let n_covered = covered.iter().filter(|&&c| c).count();
    assert!(lit as f64 > 0.99 * n_covered as f64, "{lit} of {n_covered} covered pixels get indirect light");
    assert_eq!(full.get(24, 0), None);
}

/// With the centre filter every path of a pixel starts at the point seen
/// through the pixel centre: the direct term of a point-lit scene is then
/// exactly `direct_light` there (what an RRF renderer adds), the background
/// is exactly the pixels that `GBuffer::coverage` leaves out, and the box filter's
/// image differs at the edges where a pixel straddles two surfaces.
#[test]
fn centre_filter_starts_every_path_at_the_pixel_centre() {
    use rrf_scene::{PixelFilter, direct_light};
    let file = SceneFile::load(cornell_path()).unwrap();
    let camera = file.camera.with_size(24, 24).unwrap();
    let settings = |filter| RenderSettings { spp: 2, mode: Mode::Direct, seed: 5, filter, ..Default::default() };
    let centre = render(&file.scene, &camera, &settings(PixelFilter::Centre), &|_| {}).unwrap();
    let boxed = render(&file.scene, &camera, &settings(PixelFilter::Box), &|_| {}).unwrap();
    let mask = GBuffer::trace(&file.scene, &camera).coverage();
    let mut differ = 0;
    for (p, (&c, &b)) in centre.pixels().iter().zip(boxed.pixels()).enumerate() {
        let (i, j) = ((p % 24) as f32, (p / 24) as f32);
        let ray = camera.ray(Vec2::new(i + 0.5, j + 0.5));
        let expected = file
            .scene
            .intersect(&ray)
            .map_or(Vec3::ZERO, |sp| direct_light(&file.scene, &sp, -ray.dir.normalize(), file.scene.lights()));
        assert!(
            (c - expected).abs().max_element() <= 1e-6 * expected.max_element().max(1.0),
            "pixel {p}: {c} vs {expected}"
        );
        if !mask[p] {
            assert_eq!(c, Vec3::ZERO, "pixel {p} sees no geometry through its centre");
        }
        differ += usize::from((c - b).abs().max_element() > 1e-3 * c.max_element().max(1e-3));
    }
    assert!(differ > 0, "a box filter samples elsewhere in the pixel");
}

/// The Cornell box's wall-to-wall edges project onto the diagonals of a
/// square image through the scene's camera: the pixels whose centres lie on
/// them are flagged, few others.
#[test]
fn edge_pixels_are_those_centred_on_an_edge_between_objects() {
    let file = SceneFile::load(cornell_path()).unwrap();
    let camera = file.camera.with_size(64, 64).unwrap();
    let edges = rrf_scene::edge_pixels(&file.scene, &camera, 1e-3);
    let mask = GBuffer::trace(&file.scene, &camera).coverage();
    let flagged: Vec<(usize, usize)> = (0..64 * 64).filter(|&p| edges[p]).map(|p| (p % 64, p / 64)).collect();
    assert!(flagged.len() >= 8 && flagged.len() < 64, "{} flagged: {flagged:?}", flagged.len());
    for &(i, j) in &flagged {
        assert!(mask[j * 64 + i], "a flagged pixel sees geometry");
        assert!(i == j || i + j == 63, "pixel ({i}, {j}) is off the diagonals");
    }
    // A wider band catches the pixels next to the edges too.
    let wide = rrf_scene::edge_pixels(&file.scene, &camera, 0.5).iter().filter(|&&e| e).count();
    assert!(wide > 4 * flagged.len(), "{wide}");
}

//! The main job end to end at a tiny size: extraction, training, held-out
//! renders, the error curve and the report, all written and sensible.

use rrf_lab::{DemoConfig, Quiet, run};

#[test]
fn the_whole_pipeline_runs_and_writes_its_report() {
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.json");
    let out = std::env::temp_dir().join(format!("rrf-pipeline-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let report = run(&DemoConfig::tiny(scene), &out, &Quiet).unwrap();

    assert!(report.samples > 1000, "{} samples", report.samples);
    assert_eq!(report.train.objects, 7);
    assert!(report.held_out.len() >= 4, "3 held-out lights and the two-light image");
    for h in &report.held_out {
        assert!(h.indirect_error.is_finite() && h.full_error.is_finite(), "{h:?}");
        // A loose bound: the tiny model is trained on a few thousand noisy
        // samples, but it must be far better than no indirect light (100 %).
        assert!(h.indirect_error < 0.9, "{}: indirect error {}", h.name, h.indirect_error);
        assert!(h.full_error < h.indirect_error, "direct light is exact, so the full image is closer");
        // The box-filtered reference adds the edge aliasing of one sample
        // per pixel and has more noise (half the paths): on this tiny
        // configuration (24×24, many edge pixels) it is farther from the RRF.
        assert!(h.box_indirect_error.is_finite() && h.box_reference_noise.is_finite(), "{h:?}");
        assert!(h.box_indirect_error > h.indirect_error, "{}: {h:?}", h.name);
        assert_eq!(h.missing_pixels, 0);
        assert!(h.rrf_seconds > 0.0 && h.reference_seconds > 0.0);
    }
    // Where the error sits: the box's large objects (walls, floor, ceiling,
    // blocks) each cover at least 1 % of the pixels, together nearly all.
    assert!(report.objects.len() >= 5, "{:?}", report.objects);
    let object_pixels: usize = report.objects.iter().map(|o| o.pixels).sum();
    assert!(object_pixels <= report.measured_pixels && object_pixels * 10 >= report.measured_pixels * 9);
    assert!(report.objects.windows(2).all(|w| w[0].pixels >= w[1].pixels), "most pixels first");
    for h in &report.held_out {
        assert_eq!(h.object_errors.len(), report.objects.len());
        // Where the listed objects hold every measured pixel, the image's
        // error is a mean of theirs (weighted by their references' energy),
        // so it lies between the smallest and the largest.
        let min = h.object_errors.iter().copied().fold(f64::INFINITY, f64::min);
        let max = h.object_errors.iter().copied().fold(0.0, f64::max);
        assert!(min.is_finite() && max.is_finite(), "{h:?}");
        if object_pixels == report.measured_pixels {
            let tol = 1e-9 * h.indirect_error;
            assert!(min <= h.indirect_error + tol && h.indirect_error <= max + tol, "{h:?}");
        }
    }
    // The path tracer's error falls as its sample count doubles.
    for c in [&report.curve, &report.curve_connected] {
        assert!(c.len() >= 4 && c.first().unwrap().error > 2.0 * c.last().unwrap().error, "{c:?}");
    }
    // The tiny model's error is high: both tracers reach it within the curve.
    let (plain, connected) = report.equal_error_speedups();
    let (a, b) = (plain.expect("plain tracer reaches the RRF's error"), connected.expect("so does the other"));
    assert_eq!(report.equal_error_speedup(), Some(a.min(b)), "the speed-up is against the faster tracer");

    let mut expected = vec![
        "samples.csv".to_owned(),
        "model.rrf".into(),
        "leaves.csv".into(),
        "report.md".into(),
        "error_vs_time.svg".into(),
        "training_trace.svg".into(),
    ];
    for h in &report.held_out {
        for part in ["rrf_full", "rrf_indirect", "reference_full", "reference_indirect"] {
            expected.push(format!("{}_{part}.png", h.name));
            expected.push(format!("{}_{part}.exr", h.name));
        }
        expected.push(format!("{}_indirect_error.png", h.name));
    }
    for name in &expected {
        let meta = std::fs::metadata(out.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(meta.len() > 0, "{name} is empty");
    }
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "training samples",
        "extraction time",
        "training time",
        "weights",
        "model file",
        "indirect error",
        "speed-up",
        "Where the error sits",
    ] {
        assert!(md.contains(needle), "report.md lacks '{needle}'");
    }
    let svg = std::fs::read_to_string(out.join("error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("polyline"), "not an SVG line plot");
    // The saved model is the one that was evaluated, and loads.
    let model = rrf::SceneRrf::load(out.join("model.rrf")).unwrap();
    assert_eq!(model.n_params(), report.train.weights);
    std::fs::remove_dir_all(&out).unwrap();
}

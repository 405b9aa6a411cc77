//! Ten million samples in one leaf: a small network, a few iterations, and
//! the process's peak memory (Linux `VmHWM`) at most twice the samples'
//! own size. Alone in its test binary so that no other test's memory is
//! counted. `cargo test --release -p rrf-train --test ten_million --
//! --nocapture` prints the measurement.

#![allow(clippy::print_stderr)]

use rrf_core::glam::Vec3;
use rrf_core::model::OutputEncoding;
use rrf_core::{
    Layout,
    data::{Dataset, Sample},
};
use rrf_kdtree::BuildConfig;
use rrf_train::mlp::MlpTrainer;
use rrf_train::{LevenbergMarquardt, TrainConfig, ViewInput, train_scene};

/// `VmHWM` (peak resident set) of this process in bytes; `None` off Linux.
fn peak_rss() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn ten_million_samples_in_one_leaf() {
    const N: usize = 10_000_000;
    let layout = Layout::new(3).unwrap();
    let mut data = Dataset::new(layout, false);
    // A cheap deterministic sequence (a Weyl sequence per input) keeps the
    // generation short next to the training.
    let frac = |i: usize, k: f64| ((i as f64 + 0.5) * k).fract() as f32 * 2.0 - 1.0;
    for i in 0..N {
        let x_p = Vec3::new(frac(i, 0.618_033_988_7), frac(i, 0.754_877_666_2), frac(i, 0.569_840_290_9));
        // 100 000 light positions of 100 samples each, as extraction's
        // configurations share theirs.
        let c = i / 100;
        let l = Vec3::new(frac(c, 0.839_286_755_2), frac(c, 0.445_041_867_9), frac(c, 0.6));
        let s = Sample {
            object: 0,
            x_p,
            v: Vec3::Z,
            l,
            n: Vec3::Y,
            a: vec![0.5, 0.5, 0.5],
            rgb: Vec3::splat(1.0 + 0.3 * x_p.x + 0.2 * (l - x_p).length()),
            var: None,
        };
        data.push(&s).unwrap();
    }
    // The samples' own size: 15 input and 3 target f32 per sample.
    let data_bytes = (N * (layout.dim() + 3) * 4) as u64;
    let before = peak_rss();
    let config = TrainConfig {
        build: BuildConfig { max_depth: 0, min_samples: Some(1000), ..BuildConfig::default() },
        split_unfitted_above: None,
        view: ViewInput::Ignore,
        leaf: MlpTrainer::new()
            .with_hidden(&[4])
            .with_ensemble(1)
            .with_output_encoding(OutputEncoding::Cbrt)
            .with_solver(LevenbergMarquardt::new().with_fallback(None).with_max_iterations(3)),
        ..TrainConfig::default()
    };
    let start = std::time::Instant::now();
    let (model, report) = train_scene(&data, &config, &|_| {}).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    assert_eq!(report.leaves.len(), 1);
    assert_eq!(report.leaves[0].samples, N);
    assert!(report.leaves[0].train_error < 0.2, "{}", report.leaves[0].train_error);
    let p = model.eval(0, Vec3::ZERO, Vec3::Z, Vec3::splat(0.1), Vec3::Y, &[0.5; 3]).unwrap();
    assert!(p.is_finite() && p.min_element() > 0.5, "{p}");
    if let (Some(before), Some(peak)) = (before, peak_rss()) {
        eprintln!(
            "{N} samples ({:.0} MB of f32): peak RSS {:.0} MB after building them ({:.0} MB), \
             {:.2}× the samples; training {seconds:.1} s, training error {:.4}",
            data_bytes as f64 / 1e6,
            peak as f64 / 1e6,
            before as f64 / 1e6,
            peak as f64 / data_bytes as f64,
            report.leaves[0].train_error
        );
        assert!(peak <= 2 * data_bytes, "peak {peak} B against {data_bytes} B of samples");
    }
}

//! `fast_tanh` against f64 `tanh` on every f32 input, in both arithmetics:
//! the documented error bounds hold, the function is exactly odd, and it
//! never returns NaN. (About 40 s on two cores; rrf-core is built with
//! opt-level 2 in tests.)

#![allow(clippy::print_stderr)] // the test reports the error it measured

use rrf_core::{
    Arithmetic,
    model::{FAST_TANH_MAX_ABS_ERROR, FAST_TANH_MAX_ULPS, fast_tanh},
};

#[derive(Default)]
struct Worst {
    abs: f64,
    abs_at: f32,
    ulps: u32,
    ulps_at: f32,
    not_odd: u64,
    nan: u64,
}

/// Checks the bit patterns `lo..hi` with the sign bit clear, and their
/// negatives.
fn check(lo: u32, hi: u32, arithmetic: Arithmetic) -> Worst {
    let mut w = Worst::default();
    for bits in lo..hi {
        let x = f32::from_bits(bits);
        let y = fast_tanh(x, arithmetic);
        let neg = fast_tanh(-x, arithmetic);
        if y.is_nan() || neg.is_nan() {
            w.nan += 1;
            continue;
        }
        if x.is_nan() {
            continue;
        }
        if neg.to_bits() != (-y).to_bits() {
            w.not_odd += 1;
        }
        let exact = f64::from(x).tanh();
        let err = (f64::from(y) - exact).abs();
        if err > w.abs {
            w.abs = err;
            w.abs_at = x;
        }
        let rounded = exact as f32;
        let ulps = (i64::from(y.to_bits()) - i64::from(rounded.to_bits())).unsigned_abs() as u32;
        if ulps > w.ulps {
            w.ulps = ulps;
            w.ulps_at = x;
        }
    }
    w
}

fn over_all_f32(arithmetic: Arithmetic) -> Worst {
    // Every pattern with the sign bit clear: +0 .. +inf and the NaNs.
    let end: u64 = 1 << 31;
    let threads = std::thread::available_parallelism().map_or(2, |n| n.get()).clamp(1, 16) as u64;
    let parts: Vec<Worst> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let (lo, hi) = (end * t / threads, end * (t + 1) / threads);
                s.spawn(move || check(lo as u32, hi as u32, arithmetic))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut w = Worst::default();
    for p in parts {
        if p.abs > w.abs {
            w.abs = p.abs;
            w.abs_at = p.abs_at;
        }
        if p.ulps > w.ulps {
            w.ulps = p.ulps;
            w.ulps_at = p.ulps_at;
        }
        w.not_odd += p.not_odd;
        w.nan += p.nan;
    }
    eprintln!(
        "fast_tanh ({arithmetic:?}) over all f32: max abs error {:e} at {}, max {} ulps at {}",
        w.abs, w.abs_at, w.ulps, w.ulps_at
    );
    assert_eq!(w.nan, 0, "fast_tanh returned NaN");
    assert_eq!(w.not_odd, 0, "fast_tanh(-x) != -fast_tanh(x)");
    assert!(
        w.abs <= FAST_TANH_MAX_ABS_ERROR,
        "max abs error {:e} at {} exceeds the documented {:e}",
        w.abs,
        w.abs_at,
        FAST_TANH_MAX_ABS_ERROR
    );
    assert!(w.ulps <= FAST_TANH_MAX_ULPS, "max error {} ulps at {}", w.ulps, w.ulps_at);
    w
}

#[test]
fn fast_tanh_error_over_all_f32() {
    let fused = over_all_f32(Arithmetic::Fused);
    let separate = over_all_f32(Arithmetic::Separate);
    // The bounds are tight, not loose: the worse arithmetic attains them to within 1 %.
    let abs = fused.abs.max(separate.abs);
    assert!(abs > 0.99 * FAST_TANH_MAX_ABS_ERROR, "documented bound is loose: measured {abs:e}");
    assert_eq!(fused.ulps.max(separate.ulps), FAST_TANH_MAX_ULPS);
}

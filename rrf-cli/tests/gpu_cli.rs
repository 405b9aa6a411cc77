//! `rrf render --model … --gpu`: the same image as the CPU render within
//! the GPU tolerance, on whatever adapter exists (skipped, saying so, only
//! when there is none).
#![cfg(feature = "gpu")]
#![allow(clippy::print_stderr)]

#[path = "../../rrf-core/tests/common/mod.rs"]
mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rrf::gpu::{RELATIVE_TOLERANCE, compare};
use rrf::rrf_scene::Image;

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

fn render(model: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["render", "--scene"])
        .arg(cornell())
        .arg("--model")
        .arg(model)
        .args(["--width", "40", "--height", "32", "--light", "0.3,0.6,-0.2", "--light", "-0.5,0,0.4"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn gpu_render_matches_the_cpu_render() {
    let dir = std::env::temp_dir().join(format!("rrf-gpu-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A random model with the Cornell box's layout (n_p = 3) for objects 0,
    // 3 and 6; the other objects have none and get no indirect light.
    let model = dir.join("model.rrf");
    common::random_scene(11, 3, 3).save(&model).unwrap();
    for mode in ["full", "indirect"] {
        let (cpu, gpu) = (dir.join(format!("cpu-{mode}.pfm")), dir.join(format!("gpu-{mode}.pfm")));
        let o = render(&model, &cpu, &["--mode", mode]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let o = render(&model, &gpu, &["--mode", mode, "--gpu"]);
        let stderr = String::from_utf8_lossy(&o.stderr);
        if !o.status.success() && stderr.contains("no GPU adapter") {
            assert!(std::env::var_os("RRF_REQUIRE_GPU").is_none(), "RRF_REQUIRE_GPU is set, but {stderr}");
            eprintln!("SKIPPED: {stderr}");
            return;
        }
        assert!(o.status.success(), "{stderr}");
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(stdout.contains("on the GPU ("), "{stdout}");
        assert!(stdout.contains("pixels without a model: "), "{stdout}");
        let (cpu, gpu) = (Image::read_pfm(&cpu).unwrap(), Image::read_pfm(&gpu).unwrap());
        let agreement = compare(gpu.pixels(), cpu.pixels());
        eprintln!("rrf render --gpu --mode {mode}: {agreement:?}");
        assert!(agreement.within(RELATIVE_TOLERANCE), "{mode}: {agreement:?}");
        assert!(agreement.peak > 0.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn gpu_without_a_model_is_refused() {
    let out = std::env::temp_dir().join(format!("rrf-gpu-cli-refused-{}.pfm", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["render", "--scene"])
        .arg(cornell())
        .args(["--gpu", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--gpu") && stderr.contains("--model"), "{stderr}");
    assert!(!out.exists());
}

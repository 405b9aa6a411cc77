//! `rrf extract --per-pixel`: the scene file's camera and a few light
//! positions; and the usage errors of mixing its options with the
//! spherical-camera mode's.

use std::path::PathBuf;
use std::process::{Command, Output};

use rrf::Dataset;
use rrf::rrf_scene::{GBuffer, SceneFile};

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

fn out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rrf-cli-per-pixel-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// `rrf extract` of the Cornell box with `args` into `path`.
fn extract(args: &[&str], path: &std::path::Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["extract", "--scene"])
        .arg(cornell())
        .args(args)
        .arg("--out")
        .arg(path)
        .output()
        .unwrap()
}

/// Pixels of the Cornell camera at `w`×`h` whose centre sees geometry.
fn covered(w: u32, h: u32) -> usize {
    let f = SceneFile::load(cornell()).unwrap();
    GBuffer::trace(&f.scene, &f.camera.with_size(w, h).unwrap()).coverage().iter().filter(|&&c| c).count()
}

#[test]
fn per_pixel_extraction_writes_covered_pixels_times_lights() {
    let path = out("lhs.csv");
    let args = ["--per-pixel", "--lights", "3", "--width", "9", "--height", "7", "--spp", "2", "--seed", "4"];
    let o = extract(&args, &path);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let data = Dataset::read_csv(&path).unwrap();
    assert_eq!(data.len(), covered(9, 7) * 3);
    assert!(data.has_variance(), "two paths per sample give a variance");
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("{} samples", data.len())));
    let light = |i: usize| (0..3).map(|k| data.input(6 + k).unwrap()[i]).collect::<Vec<f32>>();
    let mut distinct: Vec<Vec<f32>> = (0..data.len()).map(light).collect();
    distinct.dedup();
    assert_eq!(distinct.len(), 3, "three lights, light-major");

    // Lights given one by one; the binary form.
    let path = out("given.bin");
    let args = ["--per-pixel", "--light", "0.2,0.55,0.1", "--light", "-0.5,0,0.4", "--width", "5", "--height", "5"];
    let o = extract(&[&args[..], &["--spp", "1"]].concat(), &path);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let data = Dataset::load_bin(&path).unwrap();
    assert_eq!(data.len(), covered(5, 5) * 2);
    assert!(!data.has_variance(), "one path per sample has none");
    assert_eq!(data.input(6).unwrap()[0], 0.2);
    assert_eq!(data.input(6).unwrap()[data.len() - 1], -0.5);
}

#[test]
fn mixing_the_modes_is_a_usage_error() {
    let spherical = ["--configs", "2", "--dirs", "4"];
    let bad: Vec<Vec<&str>> = vec![
        // Per-pixel with the spherical mode's options.
        vec!["--per-pixel", "--lights", "2", "--configs", "2", "--spp", "1"],
        vec!["--per-pixel", "--lights", "2", "--dirs", "4", "--spp", "1"],
        // Per-pixel without lights, or with both kinds.
        vec!["--per-pixel", "--spp", "1"],
        vec!["--per-pixel", "--lights", "2", "--light", "0,0,0", "--spp", "1"],
        // Per-pixel options without --per-pixel.
        [&spherical[..], &["--lights", "2", "--spp", "1"]].concat(),
        [&spherical[..], &["--width", "8", "--spp", "1"]].concat(),
        // Neither mode.
        vec!["--spp", "1"],
    ];
    for args in bad {
        let path = out("mixed.csv");
        let o = extract(&args, &path);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).starts_with("error: "), "{args:?}");
        assert!(!path.exists(), "{args:?}");
    }
    let o = extract(&["--per-pixel", "--lights", "0", "--spp", "1"], &out("zero.csv"));
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--lights"));
}

/// `rrf train` on per-pixel samples of a few lights holds whole lights out
/// and refits on every sample by default (the report's `refit_iterations`
/// column is filled); `--refit never` leaves it empty and keeps other
/// weights; `--max-fail` is read.
#[test]
fn training_on_a_few_lights_refits_unless_told_not_to() {
    let samples = out("few.csv");
    let args = ["--per-pixel", "--lights", "8", "--width", "24", "--height", "24", "--spp", "2", "--seed", "3"];
    let o = extract(&args, &samples);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let train = |name: &str, extra: &[&str]| {
        let (model, report) = (out(&format!("{name}.rrf")), out(&format!("{name}.csv")));
        let o = Command::new(env!("CARGO_BIN_EXE_rrf"))
            .args(["train", "--samples"])
            .arg(&samples)
            .args(["--max-depth", "0", "--hidden", "4", "--ensemble", "1", "--max-iterations", "15", "--seed", "1"])
            .args(["--samples-per-weight", "1", "--view", "ignore"])
            .args(extra)
            .arg("--out")
            .arg(&model)
            .arg("--report")
            .arg(&report)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&report).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        let column = header.iter().position(|c| *c == "refit_iterations").unwrap();
        let refits: Vec<String> = text.lines().skip(1).map(|l| l.split(',').nth(column).unwrap().to_owned()).collect();
        (std::fs::read(&model).unwrap(), refits)
    };
    let (refitted, refits) = train("refit", &["--max-fail", "3"]);
    assert!(
        !refits.is_empty() && refits.iter().all(|r| r.parse::<usize>().is_ok_and(|n| (1..=15).contains(&n))),
        "{refits:?}"
    );
    let (kept, none) = train("never", &["--max-fail", "3", "--refit", "never"]);
    assert!(none.iter().all(String::is_empty), "{none:?}");
    assert_ne!(refitted, kept);
}

/// Per-pixel samples are seen from one eye: `rrf train` (default `--view auto`) gives every
/// object the camera's eye as its view anchor, `rrf inspect` reports it, and the model reads the
/// direction toward it whatever view direction it is given. Spherical-camera samples do not.
#[test]
fn per_pixel_training_anchors_the_view_at_the_camera_eye() {
    let path = out("anchor.csv");
    let o = extract(
        &["--per-pixel", "--lights", "3", "--width", "16", "--height", "16", "--spp", "2", "--seed", "2"],
        &path,
    );
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let eye = SceneFile::load(cornell()).unwrap().camera.eye();
    let data = Dataset::read_csv(&path).unwrap();
    let found = rrf::rrf_train::common_eye(&data).expect("one eye");
    assert!((found - eye).length() < 1e-3, "{found} against the camera's {eye}");
    let model = out("anchor.rrf");
    let small = ["--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--max-iterations", "5", "--json"];
    let o = Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["train", "--samples"])
        .arg(&path)
        .arg("--out")
        .arg(&model)
        .args(small)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let anchor: Vec<f32> = json["view_anchor"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap() as f32).collect();
    assert_eq!(anchor, found.to_array());
    assert_eq!(json["ignored_view"], false);
    let scene = rrf::SceneRrf::load(&model).unwrap();
    let s = data.sample(0).unwrap();
    let rrf = scene.get(s.object).unwrap();
    assert_eq!(rrf.view_anchor(), Some(found));
    assert_eq!(rrf.eval(s.x_p, s.v, s.l, s.n, &s.a), rrf.eval(s.x_p, -s.v, s.l, s.n, &s.a));
    let o = Command::new(env!("CARGO_BIN_EXE_rrf")).args(["inspect", "--json"]).arg(&model).output().unwrap();
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["objects"].as_array().unwrap().iter().all(|o| o["view_anchor"].is_array()), "{json}");
    let o = Command::new(env!("CARGO_BIN_EXE_rrf")).arg("inspect").arg(&model).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("view input: the direction toward"));

    // `--view keep` reads the given v: no anchor.
    let o = Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["train", "--view", "keep", "--samples"])
        .arg(&path)
        .arg("--out")
        .arg(out("keep.rrf"))
        .args(small)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(json["view_anchor"].is_null(), "{json}");

    // Spherical-camera samples: directions from many cameras, no anchor.
    let path = out("spherical.csv");
    let o = extract(&["--configs", "16", "--dirs", "16", "--spp", "1", "--seed", "2"], &path);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(rrf::rrf_train::common_eye(&Dataset::read_csv(&path).unwrap()), None);
}

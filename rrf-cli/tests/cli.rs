//! The `rrf` command-line tool: `render` in its three modes and `extract`
//! (CSV and binary), and their exit statuses.

use std::path::PathBuf;
use std::process::Command;

use rrf::Dataset;

fn rrf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rrf"))
}

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

fn out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("rrf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn render_writes_all_three_modes_and_formats() {
    for (mode, ext) in [("full", "png"), ("direct", "exr"), ("indirect", "pfm")] {
        let path = out(&format!("cornell_{mode}.{ext}"));
        let o = rrf()
            .args(["render", "--scene"])
            .arg(cornell())
            .args(["--mode", mode, "--spp", "2", "--width", "12", "--height", "10", "--out"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{mode}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(std::fs::metadata(&path).unwrap().len() > 0);
    }
    let img = rrf::rrf_scene::Image::read_pfm(out("cornell_indirect.pfm")).unwrap();
    assert_eq!((img.width(), img.height()), (12, 10));
    // Lights from the command line replace the scene's.
    let path = out("moved.pfm");
    let o = rrf()
        .args(["render", "--scene"])
        .arg(cornell())
        .args(["--light", "-0.5,0.5,0.2", "--light", "0.5,0.5,0.2", "--intensity", "1,2,3", "--spp", "1"])
        .args(["--width", "4", "--height", "4", "--mode", "direct", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `rrf extract` of the Cornell box with `args` into `path`.
fn extract(args: &[&str], path: &std::path::Path) -> std::process::Output {
    rrf().args(["extract", "--scene"]).arg(cornell()).args(args).arg("--out").arg(path).output().unwrap()
}

#[test]
fn extract_writes_a_sample_file_the_trainer_reads() {
    let small = ["--configs", "4", "--dirs", "8", "--spp", "2", "--seed", "3", "--sphere", "cook"];
    let path = out("samples.csv");
    let o = extract(&small, &path);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let data = Dataset::read_csv(&path).unwrap();
    assert!(data.len() > 16 && data.len() <= 32);
    assert_eq!(data.layout().n_p(), 3);
    assert!(data.objects().is_some());

    // Light connections are on by default for extraction; turned off, the
    // same points get targets from the plain path tracer.
    let plain = out("samples_plain.csv");
    let o = extract(&[&small[..], &["--light-connections", "off"]].concat(), &plain);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let other = Dataset::read_csv(&plain).unwrap();
    assert_eq!(other.len(), data.len());
    for k in 0..data.layout().dim() {
        assert_eq!(other.input(k).unwrap(), data.input(k).unwrap(), "the same visible points");
    }
    assert_ne!(other.target(0).unwrap(), data.target(0).unwrap(), "other estimates");
    let bad = out("samples_bad.csv");
    let o = extract(&[&small[..], &["--light-connections", "maybe"]].concat(), &bad);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--light-connections"));
    assert!(!bad.exists());
}

#[test]
fn bad_input_fails_with_a_message_naming_it() {
    let o = rrf().args(["render", "--scene", "/nonexistent.json", "--out"]).arg(out("x.pfm")).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent.json"));
    let o = rrf()
        .args(["render", "--scene"])
        .arg(cornell())
        .args(["--out"])
        .arg(out("x.jpg"))
        .args(["--spp", "1"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("x.jpg"));
    let o = rrf()
        .args(["render", "--scene"])
        .arg(cornell())
        .args(["--light", "1,2", "--out"])
        .arg(out("x.pfm"))
        .output()
        .unwrap();
    assert!(!o.status.success());
}

/// The sample file `rrf extract` writes trains into a model (a tiny one here).
#[test]
fn extracted_samples_train() {
    let path = out("train.csv");
    let o = extract(&["--configs", "8", "--dirs", "128", "--spp", "2", "--seed", "5"], &path);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let data = Dataset::read_csv(&path).unwrap();
    let mut config = rrf::TrainConfig { samples_per_weight: 1, ..Default::default() };
    config.build.max_depth = 0;
    config.build.time_budget = Some(std::time::Duration::from_secs(5));
    config.leaf = config.leaf.with_hidden(&[3]);
    let (model, _) = rrf::train_scene(&data, &config, &|_| {}).unwrap();
    let predicted = model.predict(&data).unwrap();
    assert_eq!(predicted.len(), data.len());
    assert!(predicted.iter().all(|p| p.is_finite()));
}

/// `rrf extract --out x.bin` writes the binary sample file, the same
/// samples as the CSV extraction with the same seed; another extension is a
/// usage error naming the flag.
#[test]
fn extract_writes_the_binary_form_for_bin() {
    let args = ["--configs", "3", "--dirs", "8", "--spp", "2", "--seed", "11"];
    let (csv, bin) = (out("same-seed.csv"), out("same-seed.bin"));
    for path in [&csv, &bin] {
        let o = extract(&args, path);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).contains(&path.display().to_string()));
    }
    assert_eq!(&std::fs::read(&bin).unwrap()[..8], b"RRFSAMPL");
    let from_bin = Dataset::load_bin(&bin).unwrap();
    assert!(from_bin.len() > 12);
    // The same samples; the binary file also keeps the scene's object names
    // and what the material parameters mean, which the CSV cannot carry.
    let from_csv = Dataset::read_csv(&csv).unwrap();
    assert_eq!(from_bin.input_columns(), from_csv.input_columns());
    assert_eq!((from_bin.target(0), from_bin.objects()), (from_csv.target(0), from_csv.objects()));
    assert_eq!(from_bin.object_name(0), Some("floor"));
    assert_eq!(from_bin.material_params()[2].meaning, "diffuse albedo, blue");
    assert_eq!(from_csv.object_names().count(), 0);
    for bad in ["samples.txt", "samples"] {
        let path = out(bad);
        let o = extract(&args, &path);
        assert_eq!(o.status.code(), Some(2));
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(stderr.starts_with("error: --out ") && stderr.contains(".bin"), "{stderr}");
        assert!(!path.exists());
    }
}

/// Exit statuses of `render` and `extract`: 2 for what the user must fix
/// (clap errors, values checked later, a missing scene), 1 when writing the
/// result fails after the work succeeded: stdout is `/dev/full`, where every
/// write fails with "no space left on device", as on a full disk.
#[test]
fn render_and_extract_exit_statuses() {
    let status = |cmd: &mut Command| {
        let o = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(o.status.success() || (stderr.lines().count() == 1 && stderr.starts_with("error: ")), "{stderr}");
        o.status.code()
    };
    let image = out("status.pfm");
    let render = || {
        let mut c = rrf();
        c.args(["render", "--mode", "direct", "--width", "4", "--height", "4", "--scene"]).arg(cornell());
        c
    };
    assert_eq!(status(render().args(["--spp", "1", "--out"]).arg(&image)), Some(0));
    for bad in [&["--spp", "0"][..], &["--mode", "sideways"], &["--light", "1,2"], &["--width", "0"]] {
        let path = out("status-bad.pfm");
        assert_eq!(status(render().args(bad).arg("--out").arg(&path)), Some(2), "{bad:?}");
        assert!(!path.exists());
    }
    assert_eq!(status(rrf().args(["render", "--scene", "/nonexistent.json", "--out"]).arg(out("m.pfm"))), Some(2));

    let samples = out("status.csv");
    let small = ["--configs", "2", "--dirs", "4", "--spp", "1"];
    assert_eq!(extract(&small, &samples).status.code(), Some(0));
    for bad in [&["--configs", "0", "--dirs", "4", "--spp", "1"][..], &["--configs", "2", "--dirs", "4", "--spp", "0"]]
    {
        let path = out("status-bad.csv");
        assert_eq!(extract(bad, &path).status.code(), Some(2), "{bad:?}");
        assert!(!path.exists());
    }

    #[cfg(target_os = "linux")]
    {
        let full = || std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
        let o = render().args(["--spp", "1", "--out"]).arg(&image).stdout(full()).output().unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("writing to stdout"));
        let o = rrf()
            .args(["extract", "--scene"])
            .arg(cornell())
            .args(small)
            .arg("--out")
            .arg(&samples)
            .stdout(full())
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stderr).contains("writing to stdout"));
    }
}

/// `rrf --help` documents the exit statuses.
#[test]
fn help_documents_the_exit_statuses() {
    let o = rrf().arg("--help").output().unwrap();
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("Exit status:"), "{help}");
    for line in ["  0  success", "  1  the run failed", "  2  usage or input error"] {
        assert!(help.contains(line), "{line:?} not in {help}");
    }
}

#[test]
fn mitsuba_scenes_render_and_their_errors_name_the_line() {
    // The breakfast room (53 objects, 269 538 triangles) at 40×30: the smoke test of scene import.
    let room = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/breakfast-room/scene.xml");
    let path = out("room.pfm");
    let o = rrf()
        .args(["render", "--scene"])
        .arg(&room)
        .args(["--light", "1.0,3.5,2.0", "--intensity", "50,50,50", "--mode", "indirect", "--spp", "2"])
        .args(["--width", "40", "--height", "30", "--out"])
        .arg(&path)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = rrf::rrf_scene::Image::read_pfm(&path).unwrap();
    assert_eq!((img.width(), img.height()), (40, 30));
    assert!(img.pixels().iter().any(|p| p.max_element() > 0.0), "the room receives indirect light");
    // An unknown plugin: exit code 2, one line naming the file, the line and the element.
    let bad = out("bad.xml");
    std::fs::write(&bad, "<scene version=\"3.0.0\">\n  <shape type=\"serialized\" id=\"teapot\"/>\n</scene>\n")
        .unwrap();
    std::fs::write(
        out("bad.rrf.json"),
        r#"{"light_region":{"min":[0,0,0],"max":[1,1,1]},"camera_region":{"min":[0,0,0],"max":[1,1,1]}}"#,
    )
    .unwrap();
    let o = rrf().args(["render", "--scene"]).arg(&bad).args(["--out"]).arg(out("bad.pfm")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("bad.xml") && err.contains("line 2") && err.contains("serialized") && err.contains("teapot"),
        "{err}"
    );
    assert!(!out("bad.pfm").exists());
}

#[test]
fn textured_scenes_render_and_approximate_lists_what_it_replaced() {
    // The textured Cornell box (a PNG checker on the floor) renders.
    let tex = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell-textured/scene.xml");
    let o = rrf()
        .args(["render", "--scene"])
        .arg(&tex)
        .args(["--mode", "full", "--spp", "2", "--width", "24", "--height", "24", "--out"])
        .arg(out("tex.pfm"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A missing texture file: exit code 2, the file and the element's line, no output.
    let dir = out("approx");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let sensor = r#"<sensor type="perspective"><float name="fov" value="40"/><film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="6"/></film></sensor>"#;
    let side = r#"{"light_region":{"min":[0,0,2],"max":[1,1,3]},"camera_region":{"min":[0,0,0],"max":[1,1,1]}}"#;
    let scene = |name: &str, body: &str| {
        std::fs::write(
            dir.join(format!("{name}.xml")),
            format!("<scene version=\"3.0.0\">\n{sensor}\n{body}\n</scene>\n"),
        )
        .unwrap();
        std::fs::write(dir.join(format!("{name}.rrf.json")), side).unwrap();
        dir.join(format!("{name}.xml"))
    };
    let missing = scene(
        "missing",
        r#"<shape type="rectangle"><bsdf type="diffuse"><texture type="bitmap" name="reflectance"><string name="filename" value="wood.jpg"/></texture></bsdf></shape>"#,
    );
    let o = rrf().args(["render", "--scene"]).arg(&missing).arg("--out").arg(dir.join("m.pfm")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("missing.xml") && err.contains("line 3") && err.contains("wood.jpg"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!dir.join("m.pfm").exists());
    // An unsupported BSDF fails, and --approximate replaces it and says so.
    let rough = scene(
        "rough",
        r#"<shape type="rectangle" id="table"><transform name="to_world"><translate z="-3"/></transform><bsdf type="roughplastic" id="varnish"><rgb name="diffuse_reflectance" value="0.3, 0.2, 0.1"/></bsdf></shape>"#,
    );
    let args = ["--light", "0,0,2", "--spp", "1", "--out"];
    let o = rrf().args(["render", "--scene"]).arg(&rough).args(args).arg(dir.join("r.pfm")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--approximate"));
    let o = rrf()
        .args(["render", "--approximate", "--scene"])
        .arg(&rough)
        .args(args)
        .arg(dir.join("r.pfm"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("approximate: ")
            && err.contains("rough.xml:3")
            && err.contains("roughplastic")
            && err.contains("(0.3000, 0.2000, 0.1000)"),
        "{err}"
    );
    assert!(dir.join("r.pfm").exists());
}

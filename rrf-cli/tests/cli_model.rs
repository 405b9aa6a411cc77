//! The `rrf` command-line tool on models: `train`, `eval`, `inspect`,
//! `render --model`, their `--json` documents against what the library
//! computes, and their error paths (one line on stderr, no output file;
//! exit status 2 for input errors, 1 for failures while running).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rrf::glam::Vec3;
use rrf::{Dataset, Layout, Sample, SceneRrf};

fn rrf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rrf"))
}

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

/// A fresh directory per test (tests run in parallel).
fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rrf-cli-model-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command) -> (Output, String) {
    let o = cmd.output().unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{cmd:?} failed: {}{stdout}", String::from_utf8_lossy(&o.stderr));
    (o, stdout)
}

/// Two flat objects (a floor and a wall) with a smooth indirect term; the
/// light, the view and the material are fixed, so training drops those
/// columns. `offset` in (0, 1) moves the grid between the training points.
fn synthetic(path: &Path, offset: f32) {
    let mut d = Dataset::new(Layout::new(3).unwrap(), true);
    for object in 0..2u32 {
        for i in 0..400 {
            let u = ((i % 20) as f32 + offset) / 20.0 * 2.0 - 1.0;
            let w = ((i / 20) as f32 + offset) / 20.0 * 2.0 - 1.0;
            let (x_p, n) =
                if object == 0 { (Vec3::new(u, -1.0, w), Vec3::Y) } else { (Vec3::new(-1.0, u, w), Vec3::X) };
            let rgb = Vec3::new(0.10 + 0.03 * u * u, 0.08 + 0.02 * w, 0.05 + 0.01 * u * w) * (1 + object) as f32;
            let s = Sample { object, x_p, v: Vec3::Y, l: Vec3::new(0.0, 0.9, 0.0), n, a: vec![0.7; 3], rgb, var: None };
            d.push(&s).unwrap();
        }
    }
    d.write_csv(path).unwrap();
}

fn train_synthetic(d: &Path) -> PathBuf {
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let model = d.join("model.rrf");
    run(rrf()
        .args(["train", "--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--samples"])
        .arg(&samples)
        .arg("--out")
        .arg(&model));
    model
}

/// The number after `key` on the first line that has it.
fn number_after(text: &str, key: &str) -> f64 {
    let line = text.lines().find(|l| l.contains(key)).unwrap_or_else(|| panic!("no {key:?} in {text}"));
    let rest = &line[line.find(key).unwrap() + key.len()..];
    rest.split_whitespace().next().unwrap().parse().unwrap()
}

#[test]
fn train_writes_a_model_and_a_report_that_eval_and_inspect_read() {
    let d = dir("train");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let (model, report) = (d.join("model.rrf"), d.join("leaves.csv"));
    let (_, out) = run(rrf()
        .args(["train", "--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--threshold", "0"])
        .args(["--schedule", "nielsen"])
        .args(["--max-iterations", "200", "--seed", "7", "--threads", "2", "--samples"])
        .arg(&samples)
        .arg("--out")
        .arg(&model)
        .arg("--report")
        .arg(&report));
    let loaded = SceneRrf::load(&model).unwrap();
    assert_eq!(loaded.objects().len(), 2);
    // Threshold 0: every object splits down to --max-depth.
    assert_eq!(loaded.leaf_count(), 4);
    assert!(out.contains(&format!("{} leaves", loaded.leaf_count())), "{out}");
    assert!(out.contains("object 0: ") && out.contains("object 1: "), "{out}");
    let leaves = std::fs::read_to_string(&report).unwrap();
    assert!(leaves.starts_with("object,leaf,depth,samples,"));
    assert_eq!(leaves.lines().count(), 1 + loaded.leaf_count());
    let bytes = std::fs::metadata(&model).unwrap().len();
    assert!(out.contains(&format!("{}: {bytes} bytes", model.display())), "{out}");

    // eval on held-out samples between the training points.
    let test = d.join("test.csv");
    synthetic(&test, 0.25);
    let predictions = d.join("predictions.csv");
    let (_, out) =
        run(rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&test).arg("--out").arg(&predictions));
    let error = number_after(&out, "relative_l2_error:");
    assert!(error.is_finite() && error < 0.05, "{out}");
    let data = Dataset::read_csv(&test).unwrap();
    let expected = loaded.evaluate(&data).unwrap();
    assert!((error - expected.overall.value()).abs() < 1e-6, "{out}");
    for (id, e) in &expected.per_object {
        let line = format!("object {id}: relative_l2_error: {:.6} ({} samples)", e.value(), e.count);
        assert!(out.contains(&line), "{line:?} not in {out}");
    }
    // The binary form of the sample file gives the same numbers.
    let binary = d.join("test.rrfs");
    data.save_bin(&binary).unwrap();
    let (_, out_bin) = run(rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&binary));
    assert_eq!(out_bin.lines().next(), out.lines().next());
    let written = Dataset::read_csv(&predictions).unwrap();
    assert_eq!(written.len(), data.len());
    assert_eq!(written.objects(), data.objects());
    assert_eq!(written.input_columns(), data.input_columns());
    let predicted = loaded.predict(&data).unwrap();
    assert!((0..data.len()).all(|i| written.target_rgb(i) == Some(predicted[i])));

    // inspect: the header, the objects and the constant columns dropped in every leaf.
    let (_, out) = run(rrf().arg("inspect").arg(&model).arg("--leaves"));
    assert!(out.contains(&format!("{bytes} bytes")), "{out}");
    assert!(out.contains("layout: n_p = 3, 15 inputs: px,py,pz,vx,vy,vz,lx,ly,lz,nx,ny,nz,a0,a1,a2"), "{out}");
    let n = loaded.leaf_count();
    assert!(out.contains(&format!("objects: 2, leaves: {n}, weights: {}", loaded.n_params())), "{out}");
    for column in ["vx", "lx", "nz", "a0", "a2"] {
        assert!(out.contains(&format!("{column} {n}/{n}")), "{column} not dropped everywhere: {out}");
    }
    assert_eq!(out.lines().filter(|l| l.trim_start().starts_with("leaf ")).count(), n, "{out}");
    // The floor (object 0) is split along x, the wall (object 1) along y.
    assert!(out.contains("box: px [-0.9500, 0.0000]") && out.contains("box: py [0.0000, 0.9500]"), "{out}");
}

#[test]
fn render_with_a_model_adds_the_rrf_term_to_direct_light() {
    let d = dir("render");
    let samples = d.join("cornell.csv");
    run(rrf()
        .args(["extract", "--configs", "8", "--dirs", "128", "--spp", "2", "--seed", "5", "--scene"])
        .arg(cornell())
        .arg("--out")
        .arg(&samples));
    let model = d.join("cornell.rrf");
    run(rrf()
        .args(["train", "--hidden", "3", "--min-samples", "60", "--max-depth", "0", "--max-iterations", "50"])
        .arg("--samples")
        .arg(&samples)
        .arg("--out")
        .arg(&model));
    let mut images = Vec::new();
    for mode in ["full", "indirect"] {
        let path = d.join(format!("{mode}.pfm"));
        let (_, out) = run(rrf()
            .args(["render", "--mode", mode, "--width", "12", "--height", "10", "--scene"])
            .arg(cornell())
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&path));
        assert!(out.contains("pixels without a model: 0"), "{out}");
        assert!(out.contains("RRF") && out.contains(" ms"), "{out}");
        let img = rrf::rrf_scene::Image::read_pfm(&path).unwrap();
        assert_eq!((img.width(), img.height()), (12, 10));
        images.push(img);
    }
    // Same G-buffer and network: full − indirect is the direct light, ≥ 0.
    let (mut full_sum, mut indirect_sum) = (0.0, 0.0);
    for j in 0..10 {
        for i in 0..12 {
            let (f, ind) = (images[0].get(i, j).unwrap(), images[1].get(i, j).unwrap());
            assert!(f.is_finite() && ind.is_finite());
            assert!(f.cmpge(ind).all(), "pixel ({i}, {j}): full {f} < indirect {ind}");
            full_sum += f.element_sum();
            indirect_sum += ind.element_sum();
        }
    }
    assert!(full_sum > indirect_sum);
    // PNG output and lights from the command line.
    let path = d.join("two.png");
    let (_, out) = run(rrf()
        .args(["render", "--light", "-0.3,0.5,0.2", "--light", "0.3,0.5,0.2", "--intensity", "2,2,2"])
        .args(["--width", "8", "--height", "6", "--scene"])
        .arg(cornell())
        .arg("--model")
        .arg(&model)
        .arg("--out")
        .arg(&path));
    assert!(out.contains("2 point light(s)"), "{out}");
    assert!(std::fs::metadata(&path).unwrap().len() > 0);
}

#[test]
fn objects_without_a_model_are_counted() {
    let d = dir("missing");
    let model = train_synthetic(&d);
    let path = d.join("partial.pfm");
    let (_, out) = run(rrf()
        .args(["render", "--mode", "indirect", "--width", "8", "--height", "8", "--scene"])
        .arg(cornell())
        .arg("--model")
        .arg(&model)
        .arg("--out")
        .arg(&path));
    assert!(number_after(&out, "pixels without a model:") > 0.0, "{out}");
    assert!(out.contains("scene objects without a model"), "{out}");
}

/// Runs a command that must fail: exit code 2, one line on stderr that
/// contains every `needles`, and none of `outputs` created.
fn fails(cmd: &mut Command, needles: &[&str], outputs: &[&Path]) {
    let o = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{cmd:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{cmd:?}: not one line: {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
    }
    for path in outputs {
        assert!(!path.exists(), "{cmd:?} left {}", path.display());
    }
}

#[test]
fn bad_input_gives_one_line_exit_code_2_and_no_output() {
    let d = dir("errors");
    let good = d.join("good.csv");
    synthetic(&good, 0.5);
    let out = d.join("out.rrf");
    let missing = d.join("missing.csv");
    fails(rrf().args(["train", "--samples"]).arg(&missing).arg("--out").arg(&out), &["missing.csv"], &[&out]);

    let bad = d.join("bad.csv");
    let mut text = std::fs::read_to_string(&good).unwrap();
    let second = text.lines().nth(2).unwrap().to_owned();
    let mut fields: Vec<&str> = second.split(',').collect();
    fields[4] = "oops"; // column 5 of line 3 (object,px,py,pz,vx: vx)
    text = text.replacen(&second, &fields.join(","), 1);
    std::fs::write(&bad, text).unwrap();
    let report = d.join("leaves.csv");
    fails(
        rrf().args(["train", "--samples"]).arg(&bad).arg("--out").arg(&out).arg("--report").arg(&report),
        &["bad.csv", "line 3, column 5", "vx", "oops"],
        &[&out, &report],
    );
    fails(
        rrf().args(["train", "--hidden", "4,x", "--samples"]).arg(&good).arg("--out").arg(&out),
        &["--hidden", "4,x"],
        &[&out],
    );
    fails(
        rrf().args(["train", "--hidden", "0", "--samples"]).arg(&good).arg("--out").arg(&out),
        &["--hidden"],
        &[&out],
    );
    fails(
        rrf().args(["train", "--threshold", "-1", "--samples"]).arg(&good).arg("--out").arg(&out),
        &["--threshold"],
        &[&out],
    );
    fails(
        rrf().args(["train", "--split-dims", "px,foo", "--samples"]).arg(&good).arg("--out").arg(&out),
        &["--split-dims", "foo"],
        &[&out],
    );
    fails(rrf().args(["train", "--samples"]).arg(&good), &["--out"], &[]);
    let nowhere = d.join("no/such/dir/model.rrf");
    fails(rrf().args(["train", "--samples"]).arg(&good).arg("--out").arg(&nowhere), &["does not exist"], &[&nowhere]);

    // A failed run leaves an existing model untouched: training that cannot
    // start (more weights than samples) and a bad sample file.
    let model = train_synthetic(&d);
    let model_bytes = std::fs::read(&model).unwrap();
    fails(
        rrf()
            .args(["train", "--hidden", "100", "--ensemble", "1", "--min-samples", "10", "--samples"])
            .arg(&good)
            .arg("--out")
            .arg(&model),
        &["good.csv", "weights"],
        &[],
    );
    fails(rrf().args(["train", "--samples"]).arg(&bad).arg("--out").arg(&model), &["line 3"], &[]);
    assert_eq!(std::fs::read(&model).unwrap(), model_bytes);

    // Files that are not models.
    let not_model = d.join("not-a-model.rrf");
    std::fs::write(&not_model, "px,py\n1,2\n").unwrap();
    let predictions = d.join("predictions.csv");
    fails(
        rrf().args(["eval", "--model"]).arg(&not_model).arg("--samples").arg(&good).arg("--out").arg(&predictions),
        &["not-a-model.rrf", "not an RRF model file"],
        &[&predictions],
    );
    fails(rrf().arg("inspect").arg(&not_model), &["not-a-model.rrf"], &[]);
    fails(rrf().arg("inspect").arg(d.join("absent.rrf")), &["absent.rrf"], &[]);
    let image = d.join("image.png");
    fails(
        rrf()
            .args(["render", "--width", "4", "--height", "4", "--scene"])
            .arg(cornell())
            .arg("--model")
            .arg(&not_model)
            .arg("--out")
            .arg(&image),
        &["not-a-model.rrf"],
        &[&image],
    );
    fails(
        rrf()
            .args(["render", "--mode", "direct", "--scene"])
            .arg(cornell())
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&image),
        &["--mode direct"],
        &[&image],
    );

    // eval: a bad sample file, another layout, overwriting its own input.
    fails(
        rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&bad).arg("--out").arg(&predictions),
        &["line 3, column 5"],
        &[&predictions],
    );
    let other = d.join("n_p2.csv");
    let mut two = Dataset::new(Layout::new(2).unwrap(), false);
    let s = Sample {
        object: 0,
        x_p: Vec3::ONE,
        v: Vec3::Y,
        l: Vec3::Y,
        n: Vec3::Y,
        a: vec![0.5; 2],
        rgb: Vec3::ONE,
        var: None,
    };
    two.push(&s).unwrap();
    two.write_csv(&other).unwrap();
    fails(
        rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&other).arg("--out").arg(&predictions),
        &["n_p2.csv", "2 material parameters"],
        &[&predictions],
    );
    let stranger = d.join("object9.csv");
    let mut nine = Dataset::new(Layout::new(3).unwrap(), true);
    nine.push(&Sample { object: 9, a: vec![0.5; 3], ..s }).unwrap();
    nine.write_csv(&stranger).unwrap();
    fails(
        rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&stranger).arg("--out").arg(&predictions),
        &["object9.csv", "object 9 has no model"],
        &[&predictions],
    );
    fails(
        rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&good).arg("--out").arg(&good),
        &["same file"],
        &[],
    );
    assert!(Dataset::read_csv(&good).is_ok());
}

#[test]
fn every_subcommand_has_help() {
    for sub in ["render", "extract", "train", "eval", "inspect"] {
        let (_, out) = run(rrf().args([sub, "--help"]));
        assert!(out.contains("Usage: rrf ") && out.contains(sub), "{out}");
    }
}

#[test]
fn train_with_an_ensemble_stores_wider_networks_and_render_takes_a_pixel_filter() {
    let d = dir("ensemble");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let model = d.join("model.rrf");
    run(rrf()
        .args(["train", "--hidden", "4,2", "--ensemble", "3", "--min-samples", "100", "--max-depth", "0", "--samples"])
        .arg(&samples)
        .arg("--out")
        .arg(&model));
    let loaded = SceneRrf::load(&model).unwrap();
    // Three 4-2 networks side by side in each leaf: 12-6.
    let (_, out) = run(rrf().arg("inspect").arg(&model));
    assert!(out.contains("hidden 12,6"), "{out}");
    assert_eq!(loaded.leaf_count(), 2);
    let out_model = d.join("bad.rrf");
    fails(
        rrf().args(["train", "--ensemble", "0", "--samples"]).arg(&samples).arg("--out").arg(&out_model),
        &["--ensemble"],
        &[&out_model],
    );
    for filter in ["box", "centre"] {
        let image = d.join(format!("{filter}.pfm"));
        run(rrf()
            .args(["render", "--scene"])
            .arg(cornell())
            .args(["--filter", filter, "--mode", "direct", "--spp", "1", "--width", "6", "--height", "6", "--out"])
            .arg(&image));
        assert!(image.exists());
    }
    let image = d.join("odd.pfm");
    fails(
        rrf().args(["render", "--scene"]).arg(cornell()).args(["--filter", "gauss", "--out"]).arg(&image),
        &["--filter"],
        &[&image],
    );
}

/// Runs a command that must fail with exit `status`: one line on stderr
/// that contains every `needles`, nothing on stdout.
fn fails_with(status: i32, cmd: &mut Command, needles: &[&str]) -> String {
    let o = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(status), "{cmd:?}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{cmd:?}: not one line: {stderr}");
    assert!(stderr.starts_with("error: "), "{stderr}");
    for needle in needles {
        assert!(stderr.contains(needle), "{needle:?} not in {stderr}");
    }
    stderr
}

/// The whole of stdout as one JSON document (it fails on anything else).
fn json(stdout: &str) -> serde_json::Value {
    serde_json::from_str(stdout).unwrap_or_else(|e| panic!("stdout is not one JSON document ({e}): {stdout}"))
}

/// The maps whose keys are data (column names, stop reasons), not fields.
const DATA_MAPS: [&str; 3] = ["dropped_columns", "box", "stop_reasons"];

/// Every field name of a JSON document, at any depth.
fn field_names(value: &serde_json::Value, names: &mut Vec<String>) {
    match value {
        serde_json::Value::Object(map) => {
            for (k, v) in map {
                names.push(k.clone());
                if !DATA_MAPS.contains(&k.as_str()) {
                    field_names(v, names);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|v| field_names(v, names)),
        _ => {}
    }
}

/// Every field of `doc` is documented in `rrf <sub> --help`.
fn documented(sub: &str, doc: &serde_json::Value) {
    let (_, help) = run(rrf().args([sub, "--help"]));
    let mut names = Vec::new();
    field_names(doc, &mut names);
    assert!(names.len() > 5, "{names:?}");
    for name in names {
        assert!(help.contains(&name), "rrf {sub} --help does not document {name:?}: {help}");
    }
}

fn number(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("{v} is not a number"))
}

fn count(v: &serde_json::Value) -> usize {
    v.as_u64().unwrap_or_else(|| panic!("{v} is not a count")) as usize
}

/// `rrf eval --json`: one document whose errors are those `SceneRrf::evaluate`
/// computes for the same model and samples, bit for bit.
#[test]
fn eval_json_has_the_errors_the_library_computes() {
    let d = dir("eval-json");
    let model = train_synthetic(&d);
    let test = d.join("test.csv");
    synthetic(&test, 0.25);
    let predictions = d.join("predictions.csv");
    let (_, out) = run(rrf()
        .args(["eval", "--json", "--model"])
        .arg(&model)
        .arg("--samples")
        .arg(&test)
        .arg("--out")
        .arg(&predictions));
    let doc = json(&out);
    let loaded = SceneRrf::load(&model).unwrap();
    let data = Dataset::read_csv(&test).unwrap();
    let expected = loaded.evaluate(&data).unwrap();
    assert_eq!(count(&doc["samples"]), data.len());
    assert_eq!(number(&doc["relative_l2_error"]), expected.overall.value());
    let objects = doc["objects"].as_array().unwrap();
    assert_eq!(objects.len(), expected.per_object.len());
    for (o, (&id, e)) in objects.iter().zip(&expected.per_object) {
        assert_eq!(o["object"], id);
        assert_eq!(count(&o["samples"]), e.count);
        assert_eq!(number(&o["relative_l2_error"]), e.value());
    }
    assert_eq!(doc["tanh"], "fast");
    assert!(number(&doc["seconds"]) >= 0.0);
    assert_eq!(doc["predictions"], predictions.display().to_string());
    assert!(predictions.exists());
    documented("eval", &doc);

    let (_, out) = run(rrf().args(["eval", "--json", "--model"]).arg(&model).arg("--samples").arg(&test));
    assert_eq!(json(&out)["predictions"], serde_json::Value::Null);

    // References that are all 0 against predictions that are not: the
    // relative error is +inf, written as null (the document stays JSON).
    let dark = d.join("dark.csv");
    let inputs = data.input_columns().iter().map(|c| c.to_vec()).collect();
    let targets = [0, 1, 2].map(|_| vec![0.0; data.len()]);
    Dataset::from_columns(data.layout(), inputs, targets, data.objects().map(<[u32]>::to_vec))
        .unwrap()
        .write_csv(&dark)
        .unwrap();
    let (_, out) = run(rrf().args(["eval", "--json", "--model"]).arg(&model).arg("--samples").arg(&dark));
    let doc = json(&out);
    assert_eq!(doc["relative_l2_error"], serde_json::Value::Null, "{out}");
    assert_eq!(doc["objects"][0]["relative_l2_error"], serde_json::Value::Null, "{out}");
    assert_eq!(count(&doc["samples"]), data.len());
}

/// The r,g,b fields of a predictions file as f32, read from the text
/// (not through `Dataset`), both directly and through f64 as a reader that
/// parses doubles (numpy) does.
fn predicted_rgb(path: &Path) -> Vec<[f32; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let at = |name: &str| header.iter().position(|&h| h == name).unwrap();
    let columns = [at("r"), at("g"), at("b")];
    lines
        .map(|line| {
            let fields: Vec<&str> = line.split(',').collect();
            columns.map(|c| {
                let x: f32 = fields[c].parse().unwrap();
                let via_f64 = fields[c].parse::<f64>().unwrap() as f32;
                assert_eq!(x.to_bits(), via_f64.to_bits(), "{:?} reads differently through f64", fields[c]);
                x
            })
        })
        .collect()
}

/// `rrf eval --out` writes f32 values that read back bit for bit to
/// `SceneRrf::predict`; `--tanh exact` gives `Tanh::Exact`'s predictions bit
/// for bit, within a tiny distance of the default (fast) ones but not equal
/// to them.
#[test]
fn eval_predictions_round_trip_and_tanh_chooses_the_activation() {
    let d = dir("eval-tanh");
    let model = train_synthetic(&d);
    let test = d.join("test.csv");
    synthetic(&test, 0.25);
    let data = Dataset::read_csv(&test).unwrap();
    let loaded = SceneRrf::load(&model).unwrap();
    let exact = rrf::rrf_core::EvalOptions { tanh: rrf::rrf_core::Tanh::Exact, ..Default::default() };
    let exact_model = loaded.clone().with_options(exact);
    let mut written = Vec::new();
    for (tanh, reference) in [("fast", &loaded), ("exact", &exact_model)] {
        let path = d.join(format!("{tanh}.csv"));
        let (_, out) = run(rrf()
            .args(["eval", "--json", "--tanh", tanh, "--model"])
            .arg(&model)
            .arg("--samples")
            .arg(&test)
            .arg("--out")
            .arg(&path));
        let doc = json(&out);
        assert_eq!(doc["tanh"], tanh);
        assert_eq!(number(&doc["relative_l2_error"]), reference.evaluate(&data).unwrap().overall.value());
        let expected = reference.predict(&data).unwrap();
        let rgb = predicted_rgb(&path);
        assert_eq!(rgb.len(), expected.len());
        for (i, (got, want)) in rgb.iter().zip(&expected).enumerate() {
            assert_eq!(got.map(f32::to_bits), want.to_array().map(f32::to_bits), "sample {i} ({tanh})");
        }
        written.push(rgb);
    }
    let (fast, exact) = (&written[0], &written[1]);
    let differ = fast.iter().zip(exact).filter(|(f, e)| f != e).count();
    let v = |p: &[f32; 3]| Vec3::from_array(*p);
    let distance =
        rrf::relative_l2(&fast.iter().map(v).collect::<Vec<_>>(), &exact.iter().map(v).collect::<Vec<_>>()).unwrap();
    assert!(differ > 0, "--tanh exact gave the fast predictions");
    // Each fast tanh is within 5.65e-7 of tanh; through the output weights
    // and the de-normalisation this model's predictions move by 3.2e-5
    // (relative L2, measured; every prediction differs): far below the
    // model's own error.
    assert!(distance < 2e-4, "{differ} differ, relative L2 distance {distance:e}");
    let o = rrf().args(["eval", "--tanh", "slow", "--model"]).arg(&model).arg("--samples").arg(&test).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--tanh"));
}

/// `rrf inspect --json` describes what `SceneRrf::load` reads from the file.
#[test]
fn inspect_json_describes_the_model() {
    let d = dir("inspect-json");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let model = d.join("model.rrf");
    run(rrf()
        .args(["train", "--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--threshold", "0", "--samples"])
        .arg(&samples)
        .arg("--out")
        .arg(&model));
    let loaded = SceneRrf::load(&model).unwrap();
    let layout = loaded.layout();
    let (_, out) = run(rrf().arg("inspect").arg(&model).arg("--leaves").arg("--json"));
    let doc = json(&out);
    assert_eq!(doc["file"], model.display().to_string());
    assert_eq!(doc["bytes"], std::fs::metadata(&model).unwrap().len());
    assert_eq!(doc["layout"]["n_p"], 3);
    let inputs: Vec<String> = (0..layout.dim()).map(|k| layout.column_name(k).unwrap()).collect();
    assert_eq!(doc["layout"]["inputs"], serde_json::json!(inputs));
    assert_eq!(count(&doc["leaves"]), loaded.leaf_count());
    assert_eq!(count(&doc["weights"]), loaded.n_params());
    let objects = doc["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 2);
    let mut dropped_total = std::collections::BTreeMap::<String, usize>::new();
    for (o, (id, rrf)) in objects.iter().zip(loaded.objects()) {
        let tree = rrf.tree();
        assert_eq!(o["object"], id);
        assert_eq!(count(&o["leaves"]), tree.leaf_count());
        assert_eq!(count(&o["depth"]), tree.depth());
        assert_eq!(count(&o["weights"]), rrf.n_params());
        // Two averaged networks of 4 units (the default ensemble) are stored as one of 8.
        assert_eq!(o["hidden"], serde_json::json!([{"widths": [8], "leaves": tree.leaf_count()}]));
        let leaves = o["leaf_list"].as_array().unwrap();
        assert_eq!(leaves.len(), tree.leaf_count());
        assert_eq!(count(&o["root_leaves"]), tree.leaf_count());
        let mut dropped_here = std::collections::BTreeMap::<String, usize>::new();
        for (l, info) in leaves.iter().zip(tree.leaves()) {
            let leaf = &tree.payloads()[info.payload];
            assert_eq!(count(&l["payload"]), info.payload);
            assert_eq!(count(&l["depth"]), info.depth);
            assert_eq!(count(&l["inputs"]), leaf.mask().len());
            assert_eq!(count(&l["weights"]), leaf.mlp().n_params());
            assert_eq!(l["hidden"], serde_json::json!(leaf.mlp().hidden()));
            // `rrf train` fits the cube root of the radiance by default.
            assert_eq!(leaf.output_encoding(), rrf::rrf_core::model::OutputEncoding::Cbrt);
            assert_eq!(l["output_encoding"], "cbrt");
            let kept: Vec<usize> = leaf.mask().kept().collect();
            let dropped: Vec<String> =
                (0..layout.dim()).filter(|k| !kept.contains(k)).map(|k| inputs[k].clone()).collect();
            assert_eq!(l["dropped_columns"], serde_json::json!(dropped));
            for name in dropped {
                *dropped_here.entry(name).or_default() += 1;
            }
            // Depth 1: one side bounded by the split, the other by the
            // object's box, as f32 values read back exactly.
            let sides = l["box"].as_object().unwrap();
            assert_eq!(sides.len(), 1, "{l}");
            let cut = info.cell.clip(tree.bounds()).unwrap();
            for (name, range) in sides {
                let k = layout.column_index(name).unwrap();
                assert!(info.cell.lo[k].is_finite() || info.cell.hi[k].is_finite(), "{name} is not split");
                let lo_hi = [number(&range[0]) as f32, number(&range[1]) as f32];
                assert_eq!(lo_hi, [cut.min()[k], cut.max()[k]], "{l}");
            }
        }
        let listed: std::collections::BTreeMap<String, usize> =
            serde_json::from_value(o["dropped_columns"].clone()).unwrap();
        assert_eq!(listed, dropped_here);
        for (k, n) in dropped_here {
            *dropped_total.entry(k).or_default() += n;
        }
    }
    let listed: std::collections::BTreeMap<String, usize> =
        serde_json::from_value(doc["dropped_columns"].clone()).unwrap();
    assert_eq!(listed, dropped_total);
    assert_eq!(listed["vx"], loaded.leaf_count(), "{doc}");
    documented("inspect", &doc);

    // Without --leaves there is no per-leaf list.
    let (_, out) = run(rrf().arg("inspect").arg(&model).arg("--json"));
    let doc = json(&out);
    assert!(doc["objects"][0].get("leaf_list").is_none(), "{doc}");
    assert_eq!(count(&doc["objects"][1]["leaves"]), 2);
}

/// `rrf train --json`: the summary after training, against the model file,
/// its evaluation by the library and the per-leaf report.
#[test]
fn train_json_summarises_the_model_and_the_report() {
    let d = dir("train-json");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let (model, report) = (d.join("model.rrf"), d.join("leaves.csv"));
    let o = rrf()
        .args(["train", "--json", "--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--threshold", "0.001"])
        .arg("--samples")
        .arg(&samples)
        .arg("--out")
        .arg(&model)
        .arg("--report")
        .arg(&report)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let doc = json(&String::from_utf8(o.stdout).unwrap());
    let loaded = SceneRrf::load(&model).unwrap();
    let data = Dataset::read_csv(&samples).unwrap();
    let errors = loaded.evaluate(&data).unwrap();
    assert_eq!(count(&doc["samples"]), data.len());
    assert_eq!(count(&doc["leaves"]), loaded.leaf_count());
    assert_eq!(count(&doc["weights"]), loaded.n_params());
    assert_eq!(doc["model_bytes"], std::fs::metadata(&model).unwrap().len());
    assert_eq!(number(&doc["threshold"]), 0.001);
    assert!(count(&doc["nodes_fitted"]) >= loaded.leaf_count());
    assert!(number(&doc["seconds"]) > 0.0);
    assert_eq!(number(&doc["relative_l2_error"]), errors.overall.value());
    assert_eq!(doc["model"], model.display().to_string());
    assert_eq!(doc["report"], report.display().to_string());

    // The per-leaf report: object,leaf,depth,samples,train_error,validation_error,lm_iterations,termination,stop,…
    let text = std::fs::read_to_string(&report).unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), loaded.leaf_count());
    let mut stops = std::collections::BTreeMap::<String, usize>::new();
    for r in &rows {
        *stops.entry(r[8].to_owned()).or_default() += 1;
    }
    let listed: std::collections::BTreeMap<String, usize> =
        serde_json::from_value(doc["stop_reasons"].clone()).unwrap();
    assert_eq!(listed, stops);
    for reason in listed.keys() {
        assert!(["Converged", "MaxDepth", "MinSamples", "TimeBudget"].contains(&reason.as_str()), "{reason}");
    }
    assert_eq!(count(&doc["converged_leaves"]), stops.get("Converged").copied().unwrap_or(0));
    let objects = doc["objects"].as_array().unwrap();
    assert_eq!(objects.len(), 2);
    for (o, (id, rrf)) in objects.iter().zip(loaded.objects()) {
        let mine: Vec<&Vec<&str>> = rows.iter().filter(|r| r[0] == id.to_string()).collect();
        let worst = |c: usize| mine.iter().map(|r| r[c].parse::<f64>().unwrap()).fold(0.0, f64::max);
        assert_eq!(o["object"], id);
        assert_eq!(count(&o["samples"]), mine.iter().map(|r| r[3].parse::<usize>().unwrap()).sum::<usize>());
        assert_eq!(count(&o["samples"]), data.indices_by_object()[&id].len());
        assert_eq!(count(&o["leaves"]), rrf.tree().leaf_count());
        assert_eq!(count(&o["converged_leaves"]), mine.iter().filter(|r| r[8] == "Converged").count());
        assert_eq!(count(&o["depth"]), rrf.tree().depth());
        assert_eq!(count(&o["weights"]), rrf.n_params());
        assert_eq!(number(&o["relative_l2_error"]), errors.per_object[&id].value());
        // The report writes errors with {:e}: the shortest form of the f64.
        assert_eq!(number(&o["worst_train_error"]), worst(4));
        assert_eq!(number(&o["worst_validation_error"]), worst(5));
    }
    // Leaves with fewer than 8 samples per weight of their network.
    let few = rows
        .iter()
        .filter(|r| {
            let rrf = loaded.get(r[0].parse().unwrap()).unwrap();
            let weights = rrf.tree().payloads()[r[1].parse::<usize>().unwrap()].mlp().n_params();
            r[3].parse::<usize>().unwrap() < rrf::rrf_train::mlp::SAMPLES_PER_WEIGHT * weights
        })
        .count();
    assert_eq!(count(&doc["few_samples_leaves"]), few);
    documented("train", &doc);
}

/// Every subcommand that reads a model or samples: input errors (exit 2)
/// print nothing on stdout with --json either.
#[test]
fn json_runs_that_fail_print_nothing_on_stdout() {
    let d = dir("json-fail");
    let model = train_synthetic(&d);
    let absent = d.join("absent.csv");
    for cmd in [
        rrf().args(["eval", "--json", "--model"]).arg(&model).arg("--samples").arg(&absent),
        rrf().args(["inspect", "--json"]).arg(&absent),
        rrf().args(["train", "--json", "--samples"]).arg(&absent).arg("--out").arg(d.join("m.rrf")),
    ] {
        let o = cmd.output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{cmd:?}");
        assert!(o.stdout.is_empty(), "{cmd:?}: {}", String::from_utf8_lossy(&o.stdout));
        assert!(String::from_utf8_lossy(&o.stderr).contains("absent.csv"));
    }
}

/// Exit status 1, a failure while training: the samples are valid (finite
/// f32 radiance, in the sample-file format) and accepted, but the red
/// targets span [0, 2e37], so the fitted network's de-normalised output
/// can exceed rrf-core's bound on what a leaf may produce
/// (`OUTPUT_LIMIT` = 1e37) and the trainer cannot form the runtime leaf
/// (`TrainError::Core`). Deterministic: the bound is at least the target
/// range times (1 + the network's output bound) / 2 > 1e37 for any fit.
/// Compare `--hidden 100` on 400 samples per object, which is a request the
/// data cannot satisfy (more weights than samples) and so exit status 2.
#[test]
fn a_training_failure_exits_1_and_leaves_no_model() {
    let d = dir("train-fails");
    let mut huge = Dataset::new(Layout::new(3).unwrap(), false);
    for i in 0..400 {
        let (u, w) = ((i % 20) as f32 / 10.0 - 1.0, (i / 20) as f32 / 10.0 - 1.0);
        let red = if i % 2 == 0 { 0.0 } else { 2e37 };
        let s = Sample {
            object: 0,
            x_p: Vec3::new(u, -1.0, w),
            v: Vec3::Y,
            l: Vec3::new(0.0, 0.9, 0.0),
            n: Vec3::Y,
            a: vec![0.7; 3],
            rgb: Vec3::new(red, 0.1 + 0.02 * w, 0.05),
            var: None,
        };
        huge.push(&s).unwrap();
    }
    let samples = d.join("huge.csv");
    huge.write_csv(&samples).unwrap();
    let (model, report) = (d.join("model.rrf"), d.join("leaves.csv"));
    fails_with(
        1,
        rrf()
            .args(["train", "--json", "--hidden", "4", "--max-depth", "0", "--samples"])
            .arg(&samples)
            .arg("--out")
            .arg(&model)
            .arg("--report")
            .arg(&report),
        &["huge.csv", "object 0", "output 0 can reach"],
    );
    assert!(!model.exists() && !report.exists());
    // The same file trains when the request is one the data cannot satisfy:
    // that is the user's to fix (exit status 2), not a failure of the run.
    fails_with(
        2,
        rrf()
            .args(["train", "--hidden", "100", "--ensemble", "1", "--max-depth", "0", "--samples"])
            .arg(&samples)
            .arg("--out")
            .arg(&model),
        &["huge.csv", "cannot determine", "weights"],
    );
    assert!(!model.exists());
}

/// Exit status 1 when writing the output fails after the work succeeded:
/// stdout is `/dev/full`, where every write fails with "no space left on
/// device", as on a full disk. The files written before stdout (the model
/// of `rrf train`) are complete.
#[cfg(target_os = "linux")]
#[test]
fn a_full_stdout_exits_1() {
    let full = || std::fs::OpenOptions::new().write(true).open("/dev/full").unwrap();
    let d = dir("full");
    let model = train_synthetic(&d);
    let samples = d.join("train.csv");
    let trained = d.join("again.rrf");
    for (cmd, needles) in [
        (rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&samples), &["stdout"][..]),
        (rrf().args(["eval", "--json", "--model"]).arg(&model).arg("--samples").arg(&samples), &["stdout"]),
        (rrf().arg("inspect").arg(&model), &["stdout"]),
        (rrf().args(["inspect", "--json", "--leaves"]).arg(&model), &["stdout"]),
        (
            rrf()
                .args(["train", "--hidden", "2", "--max-depth", "0", "--samples"])
                .arg(&samples)
                .arg("--out")
                .arg(&trained),
            &["stdout"],
        ),
    ] {
        fails_with(1, cmd.stdout(full()), needles);
    }
    assert_eq!(SceneRrf::load(&trained).unwrap().leaf_count(), 2);
}

/// `--gpu` in a build without the `gpu` feature is a usage error (exit 2):
/// the build cannot do what was asked.
#[cfg(not(feature = "gpu"))]
#[test]
fn gpu_without_the_feature_is_a_usage_error() {
    let d = dir("no-gpu");
    let model = train_synthetic(&d);
    let image = d.join("gpu.pfm");
    fails_with(
        2,
        rrf()
            .args(["render", "--gpu", "--width", "4", "--height", "4", "--scene"])
            .arg(cornell())
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&image),
        &["--gpu", "features gpu"],
    );
    assert!(!image.exists());
}

/// A model that names its objects and material parameters (as one trained
/// on extracted samples does): `inspect` shows both, as text and as JSON;
/// a model without them says so.
#[test]
fn inspect_shows_object_names_and_parameter_meanings() {
    let d = dir("inspect-names");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let unnamed = train_synthetic(&d);
    let params = ["red", "green", "blue"]
        .iter()
        .enumerate()
        .map(|(k, c)| rrf::rrf_core::model::MaterialParam::new(format!("a{k}"), format!("albedo {c}")))
        .collect();
    let named = SceneRrf::load(&unnamed)
        .unwrap()
        .with_object_names([(0, "floor"), (1, "red wall")])
        .unwrap()
        .with_material_params(params)
        .unwrap();
    let path = d.join("named.rrf");
    named.save(&path).unwrap();
    let (_, text) = run(rrf().arg("inspect").arg(&path));
    assert!(text.contains("material parameters: a0 (albedo red), a1 (albedo green), a2 (albedo blue)"), "{text}");
    assert!(text.contains("object 1 (red wall): "), "{text}");
    let (_, out) = run(rrf().arg("inspect").arg(&path).arg("--json"));
    let doc = json(&out);
    assert_eq!(doc["objects"][0]["name"], "floor");
    assert_eq!(doc["objects"][1]["name"], "red wall");
    assert_eq!(doc["layout"]["params"][2], serde_json::json!({"name": "a2", "meaning": "albedo blue"}));
    let (_, out) = run(rrf().arg("inspect").arg(&unnamed).arg("--json"));
    let doc = json(&out);
    assert!(doc["objects"][0]["name"].is_null());
    assert_eq!(doc["layout"]["params"][0], serde_json::json!({"name": "a0", "meaning": ""}));
}

/// `--arithmetic` chooses how multiply-adds round: `--tanh exact
/// --arithmetic separate` is `EvalOptions::reference()` bit for bit, and
/// `fused` is `Arithmetic::Fused` bit for bit; the JSON says which ran.
#[test]
fn eval_arithmetic_chooses_the_rounding() {
    use rrf::rrf_core::{Arithmetic, EvalOptions, Tanh};
    let d = dir("eval-arithmetic");
    let model = train_synthetic(&d);
    let test = d.join("test.csv");
    synthetic(&test, 0.25);
    let data = Dataset::read_csv(&test).unwrap();
    let loaded = SceneRrf::load(&model).unwrap();
    for (name, options) in [
        ("separate", EvalOptions::reference()),
        ("fused", EvalOptions { tanh: Tanh::Exact, arithmetic: Arithmetic::Fused, ..EvalOptions::default() }),
    ] {
        let path = d.join(format!("{name}.csv"));
        let (_, out) = run(rrf()
            .args(["eval", "--json", "--tanh", "exact", "--arithmetic", name, "--model"])
            .arg(&model)
            .arg("--samples")
            .arg(&test)
            .arg("--out")
            .arg(&path));
        assert_eq!(json(&out)["arithmetic"], name);
        let expected = loaded.clone().with_options(options).predict(&data).unwrap();
        for (i, (got, want)) in predicted_rgb(&path).iter().zip(&expected).enumerate() {
            assert_eq!(got.map(f32::to_bits), want.to_array().map(f32::to_bits), "sample {i} ({name})");
        }
    }
    let (_, out) = run(rrf().args(["eval", "--json", "--model"]).arg(&model).arg("--samples").arg(&test));
    let native = if Arithmetic::native() == Arithmetic::Fused { "fused" } else { "separate" };
    assert_eq!(json(&out)["arithmetic"], native);
}

/// A model file given where samples are expected is named as such (exit 2).
#[test]
fn a_model_file_is_not_a_sample_file() {
    let d = dir("model-as-samples");
    let model = train_synthetic(&d);
    let o = rrf().args(["eval", "--model"]).arg(&model).arg("--samples").arg(&model).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("this is a model file, not a sample file"), "{stderr}");
}

/// `rrf inspect --leaves` shows what training measured at each leaf, as
/// text and as JSON, for a model that records it (object 0 here) and as
/// nothing (text) or nulls (JSON) where it does not (object 1, and a model
/// without statistics).
#[test]
fn inspect_shows_leaf_stats_beside_the_noise_floor() {
    use rrf::rrf_core::model::LeafStats;
    let d = dir("inspect-stats");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    let model = d.join("model.rrf");
    run(rrf()
        .args(["train", "--hidden", "2", "--min-samples", "100", "--max-depth", "1", "--threshold", "0", "--samples"])
        .arg(&samples)
        .arg("--out")
        .arg(&model));
    let trained = SceneRrf::load(&model).unwrap();
    // Rebuilt from its objects, so that it has no statistics whatever the
    // trainer records.
    let plain = SceneRrf::new(trained.layout(), trained.objects().map(|(id, r)| (id, r.clone()))).unwrap();
    let (floor, wall) = (plain.get(0).unwrap().tree(), plain.get(1).unwrap().tree());
    assert!(floor.leaf_count() >= 2 && wall.leaf_count() >= 1);
    let stats: Vec<LeafStats> = (0..floor.leaf_count())
        .map(|k| LeafStats {
            samples: 1200 + k as u64,
            validation_samples: if k == 0 { 240 } else { 0 },
            train_error: 0.0125 * (1 + k) as f64,
            validation_error: (k == 0).then_some(0.02),
            noise_floor: (k == 0).then_some(0.0075),
            stop: if k == 0 { "Converged" } else { "TimeBudget" }.into(),
            budget_cut: k != 0,
        })
        .collect();
    let with = plain.clone().with_leaf_stats(0, stats.clone()).unwrap();
    let (with_path, plain_path) = (d.join("with.rrf"), d.join("plain.rrf"));
    with.save(&with_path).unwrap();
    plain.save(&plain_path).unwrap();

    let (_, text) = run(rrf().arg("inspect").arg(&with_path).arg("--leaves"));
    let lines: Vec<&str> = text.lines().collect();
    let object_line = |id: u32| lines.iter().position(|l| l.starts_with(&format!("object {id}"))).unwrap();
    let leaf_lines = |id: u32| -> Vec<&str> {
        lines[object_line(id) + 1..].iter().take_while(|l| l.starts_with("  leaf ")).copied().collect()
    };
    let floor_lines = leaf_lines(0);
    assert_eq!(floor_lines.len(), floor.leaf_count(), "{text}");
    for (line, info) in floor_lines.iter().zip(floor.leaves()) {
        let want = if info.payload == 0 {
            ", train 1.25%, validation 2.00%, noise floor 0.75%, stop Converged, 1200 samples (240 validation)"
                .to_owned()
        } else {
            let k = info.payload;
            format!(
                ", train {:.2}%, validation none, noise floor none, stop TimeBudget (budget cut), {} samples (0 validation)",
                1.25 * (1 + k) as f64,
                1200 + k
            )
        };
        assert!(line.starts_with(&format!("  leaf {}: ", info.payload)) && line.ends_with(&want), "{line}\n{want}");
    }
    for line in leaf_lines(1) {
        assert!(!line.contains("train") && !line.contains("samples"), "{line}");
    }

    let (_, out) = run(rrf().arg("inspect").arg(&with_path).arg("--leaves").arg("--json"));
    let doc = json(&out);
    documented("inspect", &doc);
    let keys =
        ["samples", "validation_samples", "train_error", "validation_error", "noise_floor", "stop", "budget_cut"];
    for (l, info) in doc["objects"][0]["leaf_list"].as_array().unwrap().iter().zip(floor.leaves()) {
        let s = &stats[info.payload];
        assert_eq!(count(&l["payload"]), info.payload);
        assert_eq!(l["samples"], s.samples);
        assert_eq!(l["validation_samples"], s.validation_samples);
        assert_eq!(number(&l["train_error"]), s.train_error);
        assert_eq!(l["validation_error"].as_f64(), s.validation_error);
        assert_eq!(l["noise_floor"].as_f64(), s.noise_floor);
        assert_eq!(l["stop"], s.stop.as_str());
        assert_eq!(l["budget_cut"], s.budget_cut);
    }
    let nulls = |doc: &serde_json::Value, object: usize| {
        let leaves = doc["objects"][object]["leaf_list"].as_array().unwrap().clone();
        assert!(!leaves.is_empty());
        for l in leaves {
            for key in keys {
                assert!(l.get(key).is_some_and(serde_json::Value::is_null), "{key}: {l}");
            }
        }
    };
    nulls(&doc, 1);

    // A model without statistics: the text lines end at the box, the JSON
    // fields are there and null.
    let (_, text) = run(rrf().arg("inspect").arg(&plain_path).arg("--leaves"));
    let leaf_count = text.lines().filter(|l| l.starts_with("  leaf ")).count();
    assert_eq!(leaf_count, plain.leaf_count(), "{text}");
    assert!(!text.contains("noise floor") && !text.contains("train "), "{text}");
    let (_, out) = run(rrf().arg("inspect").arg(&plain_path).arg("--leaves").arg("--json"));
    let doc = json(&out);
    nulls(&doc, 0);
    nulls(&doc, 1);
}

/// A negative target cannot be fitted as a square root: `rrf train` names
/// its line and column and writes nothing; the linear encoding trains it.
#[test]
fn a_negative_target_needs_the_linear_encoding() {
    let d = dir("negative-target");
    let samples = d.join("train.csv");
    synthetic(&samples, 0.5);
    // Sample 7 (line 9) gets g = -0.25.
    let text = std::fs::read_to_string(&samples).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let g = header.iter().position(|&c| c == "g").unwrap();
    let mut fields: Vec<String> = lines[8].split(',').map(str::to_owned).collect();
    fields[g] = "-0.25".into();
    lines[8] = fields.join(",");
    std::fs::write(&samples, lines.join("\n") + "\n").unwrap();
    let model = d.join("model.rrf");
    let train = |extra: &[&str]| {
        let mut c = rrf();
        c.args(["train", "--hidden", "4", "--min-samples", "100", "--max-depth", "1", "--samples"])
            .arg(&samples)
            .arg("--out")
            .arg(&model)
            .args(extra);
        c
    };
    fails(
        &mut train(&[]),
        &["train.csv", "sample 7", "line 9", "column g = -0.25", "--output-encoding linear"],
        &[&model],
    );
    run(&mut train(&["--output-encoding", "linear"]));
    let loaded = SceneRrf::load(&model).unwrap();
    for (_, rrf) in loaded.objects() {
        for leaf in rrf.tree().payloads() {
            assert_eq!(leaf.output_encoding(), rrf::rrf_core::model::OutputEncoding::Linear);
        }
    }
}

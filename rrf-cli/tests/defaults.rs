//! `rrf train` with its defaults trains the main job's model: the same
//! samples give the same model file, byte for byte, as the harness's
//! training configuration (`rrf_lab::DemoConfig`), at the tiny preset's
//! sizes (the only flags given are those sizes and the seed).

use std::path::PathBuf;
use std::process::Command;

use rrf::rrf_scene::{ExtractSettings, PathTracer, SceneFile, SphereMethod, extract_scene};
use rrf::{SceneRrf, train_scene};
use rrf_lab::DemoConfig;

fn cornell() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../scenes/cornell/scene.json")
}

#[test]
fn rrf_train_defaults_are_the_main_jobs_training() {
    let dir = std::env::temp_dir().join(format!("rrf-cli-defaults-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tiny = DemoConfig::tiny(cornell());
    // The harness's extraction of the tiny preset, written as a binary
    // sample file (it keeps the material parameters' meanings, from which
    // the trainer decides to leave the view direction out).
    let file = SceneFile::load(cornell()).unwrap();
    let settings = ExtractSettings {
        dirs: tiny.dirs,
        spp: tiny.extract_spp,
        seed: tiny.seed,
        tracer: PathTracer::default().with_light_connections(tiny.light_connections),
        ..Default::default()
    };
    let (samples, _) = extract_scene(&file, tiny.configs, SphereMethod::Marsaglia, &settings, &|_| {}).unwrap();
    assert!(samples.has_variance());
    let path = dir.join("samples.bin");
    samples.save_bin(&path).unwrap();

    let mut config = tiny.train.clone();
    config.build.seed = tiny.seed;
    let (expected, report) = train_scene(&samples, &config, &|_| {}).unwrap();
    assert!(report.ignored_view);
    assert!(report.leaf_count() > 1);

    let model = dir.join("model.rrf");
    let hidden: Vec<String> = tiny.train.leaf.hidden().iter().map(usize::to_string).collect();
    let o = Command::new(env!("CARGO_BIN_EXE_rrf"))
        .args(["train", "--samples"])
        .arg(&path)
        .arg("--out")
        .arg(&model)
        .args(["--seed", &tiny.seed.to_string(), "--hidden", &hidden.join(",")])
        .args(["--min-samples", &tiny.train.build.min_samples.unwrap().to_string()])
        .args(["--max-depth", &tiny.train.build.max_depth.to_string()])
        .args(["--max-iterations", &tiny.train.leaf.solver().max_iterations().to_string()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let trained = std::fs::read(&model).unwrap();
    assert_eq!(trained, expected.to_bytes().unwrap(), "rrf train's defaults differ from the main job's training");
    assert_eq!(SceneRrf::from_bytes(&trained, "model.rrf").unwrap().leaf_count(), report.leaf_count());
}

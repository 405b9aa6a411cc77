//! One function per parser: what a fuzz target runs on each input, and what
//! the stable corpus replay (`tests/fuzz_corpus.rs` of the `rrf` package)
//! runs on every file of `fuzz/corpus/<target>/`. Each must return, never
//! panic: bad input is an `Err`, which is dropped here.
//!
//! The file-based loaders (scene JSON, OBJ/MTL, PLY, Mitsuba XML, images)
//! read from a scratch directory of their own per process and thread, with
//! the Cornell box's meshes, a texture and a sidecar beside, so that inputs
//! that refer to them get past the references.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

use rrf_core::SceneRrf;
use rrf_core::data::Dataset;
use rrf_core::glam::Vec3;

/// A harness function: one input, no result (bad input is dropped).
pub type Target = fn(&[u8]);

/// Every target, by name: the fuzz binaries and the corpus folders.
pub const TARGETS: [(&str, Target); 9] = [
    ("model", model),
    ("samples_bin", samples_bin),
    ("samples_csv", samples_csv),
    ("scene_json", scene_json),
    ("obj", obj),
    ("ply", ply),
    ("mitsuba", mitsuba),
    ("image", image),
    ("nist", nist),
];

const FIXTURES: [(&str, &[u8]); 5] = [
    ("cornell.obj", include_bytes!("../scenes/cornell/cornell.obj")),
    ("cornell.mtl", include_bytes!("../scenes/cornell/cornell.mtl")),
    ("floor.obj", include_bytes!("../scenes/cornell-textured/floor.obj")),
    ("checker.png", include_bytes!("../scenes/cornell-textured/textures/checker.png")),
    ("scene.rrf.json", include_bytes!("../scenes/cornell/scene.rrf.json")),
];

/// This process's and thread's scratch directory, with the fixtures in it.
fn scratch() -> PathBuf {
    thread_local! {
        static DIR: PathBuf = {
            // In memory where the system has it: the loaders read files, and a
            // disk would make the fuzzer wait on it.
            let shm = Path::new("/dev/shm");
            let base = if shm.is_dir() { shm.to_path_buf() } else { std::env::temp_dir() };
            let dir = base
                .join(format!("rrf-fuzz-{}-{:?}", std::process::id(), std::thread::current().id()).replace(['(', ')'], ""));
            std::fs::create_dir_all(&dir).expect("scratch directory");
            for (name, bytes) in FIXTURES {
                std::fs::write(dir.join(name), bytes).expect("fixture");
            }
            dir
        };
    }
    DIR.with(Clone::clone)
}

fn write(name: &str, data: &[u8]) -> PathBuf {
    let path = scratch().join(name);
    std::fs::write(&path, data).expect("scratch file");
    path
}

/// A model file; a model that decodes is also evaluated once per object
/// and written again, which must decode to the same model.
pub fn model(data: &[u8]) {
    let Ok(m) = SceneRrf::from_bytes(data, "fuzz") else { return };
    let a = vec![0.5f32; m.n_params()];
    let ids: Vec<u32> = m.objects().map(|(id, _)| id).collect();
    for id in ids {
        let out = m.eval(id, Vec3::new(0.1, 0.2, 0.3), Vec3::Z, Vec3::new(0.0, 0.5, 0.0), Vec3::Y, &a);
        assert!(out.is_none_or(|c| c.is_finite()), "a decoded model evaluates to {out:?}");
    }
    let bytes = m.to_bytes().expect("encoding a decoded model");
    let again = SceneRrf::from_bytes(&bytes, "fuzz again").expect("a written model reads back");
    assert_eq!(again.to_bytes().expect("encoding"), bytes, "the model file does not round-trip");
}

/// The binary sample file.
pub fn samples_bin(data: &[u8]) {
    if let Ok(d) = Dataset::from_bytes(data, "fuzz") {
        let bytes = d.to_bytes().expect("encoding");
        Dataset::from_bytes(&bytes, "fuzz again").expect("a written sample file reads back");
    }
}

/// The CSV sample file.
pub fn samples_csv(data: &[u8]) {
    let _ = Dataset::from_csv_reader(data, "fuzz", None);
}

/// The project's scene JSON (next to `cornell.obj`).
pub fn scene_json(data: &[u8]) {
    let _ = rrf_scene::SceneFile::load(write("scene.json", data));
}

/// An OBJ file and its MTL file: the input up to its first 0xFF byte is
/// `in.obj`, the rest `in.mtl`.
pub fn obj(data: &[u8]) {
    let (obj, mtl) = data.split_at(data.iter().position(|&b| b == 0xFF).unwrap_or(data.len()));
    write("in.mtl", mtl.get(1..).unwrap_or_default());
    let _ = rrf_scene::load_obj(&write("in.obj", obj));
}

/// A PLY mesh.
pub fn ply(data: &[u8]) {
    let _ = rrf_scene::load_ply(&write("in.ply", data));
}

/// A Mitsuba 3 scene file, read strictly and with `--approximate`.
pub fn mitsuba(data: &[u8]) {
    let path = write("scene.xml", data);
    let _ = rrf_scene::mitsuba::load_with(&path, false);
    let _ = rrf_scene::mitsuba::load_with(&path, true);
}

/// An image: the first byte picks the reader (PNG, JPEG or EXR texture,
/// PFM or EXR image), the rest is the file.
pub fn image(data: &[u8]) {
    use rrf_scene::{Image, Texture, TextureFilter, WrapMode};
    let Some((&kind, file)) = data.split_first() else { return };
    let texture = |name: &str| {
        let path = write(name, file);
        let _ = Texture::load(&path, kind & 0x10 != 0, WrapMode::Repeat, TextureFilter::Bilinear);
    };
    match kind % 5 {
        0 => texture("in.png"),
        1 => texture("in.jpg"),
        2 => texture("in.exr"),
        3 => {
            let _ = Image::read_pfm(write("in.pfm", file));
        }
        _ => {
            let _ = Image::read_exr(write("in2.exr", file));
        }
    }
}

/// A NIST StRD data file.
pub fn nist(data: &[u8]) {
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = rrf_train::nist::NistProblem::parse(text, Path::new("fuzz.dat"));
    }
}

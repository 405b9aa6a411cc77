//! Hostile sizes: files whose headers or lines claim far more than they
//! hold — a binary sample file of 10¹² samples, a model file whose length
//! fields claim 10¹² bytes, a 2 GB line of CSV, a PLY mesh of 10⁹ vertices
//! and a PLY face of 10⁹ indices — are refused before anything that size is
//! allocated: each command runs as a child process under `ulimit -v` (2 GiB
//! of address space), and must end with one line `error: ...` and exit
//! status 2 (an input error), not with an allocation failure.

#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use rrf::Dataset;
use rrf::rrf_core::glam::Vec3;
use rrf::rrf_core::{Layout, data::Sample};

/// 2 GiB of address space, in ulimit's KiB.
const LIMIT_KIB: u64 = 2 * 1024 * 1024;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("rrf-hostile-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// `rrf ARGS` under the address-space limit, with `stdin_from` (a shell
/// command) piped in if given.
fn limited(args: &[&str], stdin_from: Option<&str>) -> Output {
    let mut line = format!("ulimit -v {LIMIT_KIB}; ");
    if let Some(source) = stdin_from {
        line.push_str(source);
        line.push_str(" | ");
    }
    line.push_str(&quote(env!("CARGO_BIN_EXE_rrf")));
    for a in args {
        line.push(' ');
        line.push_str(&quote(a));
    }
    Command::new("bash").args(["-c", &line]).output().unwrap()
}

fn refused(what: &str, o: &Output, needle: &str) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{what}: {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{what}: {stderr}");
    assert!(stderr.starts_with("error: ") && stderr.contains(needle), "{what}: {stderr}");
}

/// Overwrites the u64 at `at` and recomputes the container's CRC.
fn patch_u64(bytes: &mut [u8], at: usize, value: u64) {
    bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
    let end = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..end]);
    bytes[end..].copy_from_slice(&crc.to_le_bytes());
}

fn find(bytes: &[u8], tag: &[u8]) -> usize {
    bytes.windows(tag.len()).position(|w| w == tag).unwrap()
}

fn sample_file(path: &Path) -> Vec<u8> {
    let mut d = Dataset::new(Layout::new(3).unwrap(), false);
    for k in 0..4 {
        let s = Sample {
            object: 0,
            x_p: Vec3::splat(0.1 * k as f32),
            v: Vec3::Z,
            l: Vec3::Y,
            n: Vec3::X,
            a: vec![0.5; 3],
            rgb: Vec3::splat(0.5),
            var: None,
        };
        d.push(&s).unwrap();
    }
    d.save_bin(path).unwrap();
    std::fs::read(path).unwrap()
}

#[test]
fn a_sample_file_that_claims_a_trillion_samples() {
    let path = dir().join("trillion.bin");
    let mut bytes = sample_file(&path);
    // DATA's body starts with N, after the tag and the body length.
    let at = find(&bytes, b"DATA") + 12;
    patch_u64(&mut bytes, at, 1_000_000_000_000);
    std::fs::write(&path, &bytes).unwrap();
    let out = dir().join("m.rrf");
    let o = limited(&["train", "--samples", path.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    refused("N = 1e12", &o, "trillion.bin");
    // The section's own length claiming 1e12 bytes.
    let mut bytes = sample_file(&path);
    let at = find(&bytes, b"DATA") + 4;
    patch_u64(&mut bytes, at, 1_000_000_000_000);
    std::fs::write(&path, &bytes).unwrap();
    let o = limited(&["train", "--samples", path.to_str().unwrap(), "--out", out.to_str().unwrap()], None);
    refused("DATA length 1e12", &o, "trillion.bin");
    assert!(!out.exists());
}

#[test]
fn a_model_file_whose_lengths_claim_a_trillion_bytes() {
    let model = dir().join("huge.rrf");
    let good = concat!(env!("CARGO_MANIFEST_DIR"), "/../rrf-core/tests/data/golden/tiny-v2.rrf");
    // The container's total length L.
    let mut bytes = std::fs::read(good).unwrap();
    patch_u64(&mut bytes, 16, 1_000_000_000_000);
    std::fs::write(&model, &bytes).unwrap();
    refused("L = 1e12", &limited(&["inspect", model.to_str().unwrap()], None), "huge.rrf");
    // The first section's body length.
    let mut bytes = std::fs::read(good).unwrap();
    patch_u64(&mut bytes, 28, 1_000_000_000_000);
    std::fs::write(&model, &bytes).unwrap();
    refused("section length 1e12", &limited(&["inspect", model.to_str().unwrap()], None), "huge.rrf");
}

#[test]
fn a_two_gigabyte_line_of_csv() {
    // 2.2 GB of digits and no newline, through a pipe: nothing on disk.
    let source = "head -c 2200000000 /dev/zero | tr '\\0' 7";
    let out = dir().join("line.rrf");
    let o = limited(&["train", "--samples", "/dev/stdin", "--out", out.to_str().unwrap()], Some(source));
    refused("2 GB line", &o, "longer than");
    assert!(!out.exists());
}

/// A Mitsuba scene of one PLY shape, beside the Cornell box's sidecar.
fn ply_scene(name: &str, ply: &[u8]) -> PathBuf {
    let d = dir().join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("mesh.ply"), ply).unwrap();
    std::fs::copy(concat!(env!("CARGO_MANIFEST_DIR"), "/../scenes/cornell/scene.rrf.json"), d.join("scene.rrf.json"))
        .unwrap();
    let xml = r#"<scene version="3.0.0">
  <sensor type="perspective"><float name="fov" value="40"/>
    <transform name="to_world"><lookat origin="0, 0, 4" target="0, 0, 0" up="0, 1, 0"/></transform>
    <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/></film></sensor>
  <shape type="ply"><string name="filename" value="mesh.ply"/><bsdf type="diffuse"/></shape>
</scene>"#;
    std::fs::write(d.join("scene.xml"), xml).unwrap();
    d.join("scene.xml")
}

#[test]
fn a_ply_mesh_of_a_billion_vertices_or_indices() {
    let header = |vertices: u64, faces: u64| {
        format!(
            "ply\nformat binary_little_endian 1.0\nelement vertex {vertices}\nproperty float x\nproperty float y\n\
             property float z\nelement face {faces}\nproperty list uint int vertex_indices\nend_header\n"
        )
        .into_bytes()
    };
    // One triangle's three vertices and its face, of which the face says
    // it has `count` indices.
    let triangle = |vertices: u64, count: u32| {
        let mut ply = header(vertices, 1);
        for p in [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]] {
            ply.extend(p.iter().flat_map(|v| v.to_le_bytes()));
        }
        ply.extend(count.to_le_bytes());
        for i in 0..3i32 {
            ply.extend(i.to_le_bytes());
        }
        ply
    };
    let render = |scene: &Path| {
        let out = scene.with_file_name("out.pfm");
        limited(&["render", "--scene", scene.to_str().unwrap(), "--spp", "1", "--out", out.to_str().unwrap()], None)
    };
    // A billion vertices claimed, three given.
    let ply = triangle(1_000_000_000, 3);
    refused("1e9 vertices", &render(&ply_scene("vertices", &ply)), "mesh.ply");
    // One face of a billion indices, three given.
    let ply = triangle(3, 1_000_000_000);
    refused("a face of 1e9 indices", &render(&ply_scene("indices", &ply)), "mesh.ply");
}

//! Converged references kept beside the scene: the held-out set is fixed
//! (lights, camera, size), so its references are data, rendered once at
//! more paths than a run could afford (`examples/references.rs`) and read
//! by every run whose held-out configurations they match.

use std::path::{Path, PathBuf};

use rrf::PointLight;
use rrf::rrf_scene::{Image, Mode, PathTracer, PinholeCamera, PixelFilter, Scene};
use serde::{Deserialize, Serialize};

use crate::LabError;

/// The directory, beside the scene file, that holds stored references.
pub const STORED_DIR: &str = "references";

/// Bumped whenever the path tracer changes what it converges to, so that
/// references rendered before no longer match.
const RENDERER_VERSION: u32 = 1;

/// One stored reference image: what it shows (its key), how converged it is
/// and where its pixels are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoredEntry {
    /// The configuration's name in the run (`light0`, …, `two_lights`).
    pub name: String,
    /// [`reference_key`] of what was rendered.
    pub key: String,
    /// Paths per pixel.
    pub spp: u32,
    /// Its relative noise, from the difference of two independent halves.
    pub noise: f64,
    /// The EXR file, relative to the manifest's directory.
    pub file: String,
}

/// The manifest (`references/manifest.json`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Manifest {
    /// How the entries were made (the commands, one per preset stored,
    /// separated by `; `), for a reader.
    pub made_by: String,
    /// The entries.
    pub references: Vec<StoredEntry>,
}

/// A stored reference, read.
#[derive(Debug, Clone, PartialEq)]
pub struct Stored {
    /// The image.
    pub image: Image,
    /// Its relative noise.
    pub noise: f64,
    /// Its paths per pixel.
    pub spp: u32,
}

/// FNV-1a, 64 bits: a stable digest of the key's text (std's hasher is not
/// guaranteed stable across Rust versions, and nothing here needs a
/// cryptographic hash).
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3))
}

/// What a reference render depends on besides its path count: the scene's
/// triangles and materials, the camera and size, the lights, the mode, the
/// pixel filter, the tracer and the renderer's version, as a hex digest.
#[must_use]
pub fn reference_key(
    scene: &Scene,
    camera: &PinholeCamera,
    lights: &[PointLight],
    (mode, filter, tracer): (Mode, PixelFilter, PathTracer),
) -> String {
    let text = format!(
        "v{RENDERER_VERSION}|{:?}|{:?}|{camera:?}|{lights:?}|{mode:?}|{filter:?}|{tracer:?}",
        scene.triangles(),
        scene.materials()
    );
    format!("{:016x}", fnv1a(&text))
}

fn manifest_path(scene_file: &Path) -> PathBuf {
    scene_file.parent().unwrap_or(Path::new(".")).join(STORED_DIR).join("manifest.json")
}

fn bad(path: &Path, reason: String) -> LabError {
    LabError::StoredReference { path: path.to_owned(), reason }
}

/// Reads the manifest beside `scene_file`; `None` when there is none.
///
/// # Errors
/// [`LabError::StoredReference`] naming the file when it cannot be read or
/// parsed.
pub fn read_manifest(scene_file: &Path) -> Result<Option<Manifest>, LabError> {
    let path = manifest_path(scene_file);
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(bad(&path, e.to_string())),
    };
    serde_json::from_str(&text).map(Some).map_err(|e| bad(&path, e.to_string()))
}

/// The stored reference of `key` with at least `min_spp` paths per pixel,
/// from the manifest beside `scene_file`; `None` when there is none.
///
/// # Errors
/// [`LabError::StoredReference`] for an unreadable manifest or image, or an
/// image of the wrong size.
pub fn find_stored(scene_file: &Path, key: &str, min_spp: u32, size: (u32, u32)) -> Result<Option<Stored>, LabError> {
    let Some(manifest) = read_manifest(scene_file)? else { return Ok(None) };
    let Some(entry) = manifest.references.iter().find(|e| e.key == key && e.spp >= min_spp) else {
        return Ok(None);
    };
    let path = manifest_path(scene_file).with_file_name(&entry.file);
    let image = Image::read_exr(&path).map_err(|e| bad(&path, e.to_string()))?;
    if (image.width(), image.height()) != size {
        return Err(bad(
            &path,
            format!("{}×{} pixels, the key says {}×{}", image.width(), image.height(), size.0, size.1),
        ));
    }
    Ok(Some(Stored { image, noise: entry.noise, spp: entry.spp }))
}

/// Writes `image` and its entry beside `scene_file`, replacing an entry of
/// the same name and file; the other entries stay. `made_by` is added to
/// the manifest's commands unless it is there.
///
/// # Errors
/// [`LabError::StoredReference`] or [`LabError::Scene`] when a file cannot
/// be written.
pub fn store(scene_file: &Path, mut entry: StoredEntry, image: &Image, made_by: &str) -> Result<(), LabError> {
    let path = manifest_path(scene_file);
    let image_path = path.with_file_name(&entry.file);
    let dir = image_path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| bad(dir, e.to_string()))?;
    image.write_exr(&image_path)?;
    let mut manifest = read_manifest(scene_file)?.unwrap_or_default();
    if !manifest.made_by.split("; ").any(|c| c == made_by) {
        manifest.made_by =
            if manifest.made_by.is_empty() { made_by.to_owned() } else { format!("{}; {made_by}", manifest.made_by) };
    }
    manifest.references.retain(|e| !(e.name == entry.name && e.file == entry.file));
    entry.noise = (entry.noise * 1e6).round() / 1e6;
    manifest.references.push(entry);
    let text = serde_json::to_string_pretty(&manifest).map_err(|e| bad(&path, e.to_string()))?;
    std::fs::write(&path, text + "\n").map_err(|e| bad(&path, e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn storing_a_preset_keeps_the_others_entries() {
        let dir = std::env::temp_dir().join(format!("rrf-stored-{}", std::process::id()));
        let scene = dir.join("scene.json");
        let image = Image::new(2, 2);
        let entry =
            |file: &str| StoredEntry { name: "light0".into(), key: "k".into(), spp: 4, noise: 0.01, file: file.into() };
        store(&scene, entry("light0_indirect.exr"), &image, "made A").unwrap();
        store(&scene, entry("quality/light0_indirect.exr"), &image, "made B").unwrap();
        store(&scene, entry("quality/light0_indirect.exr"), &image, "made B").unwrap();
        let manifest = read_manifest(&scene).unwrap().unwrap();
        let files: Vec<&str> = manifest.references.iter().map(|e| e.file.as_str()).collect();
        assert_eq!(files, ["light0_indirect.exr", "quality/light0_indirect.exr"]);
        assert_eq!(manifest.made_by, "made A; made B");
        assert!(dir.join("references/quality/light0_indirect.exr").is_file());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_digest_is_fnv1a() {
        // The published FNV-1a 64 test vectors.
        assert_eq!(fnv1a(""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a("foobar"), 0x8594_4171_f739_67e8);
    }
}

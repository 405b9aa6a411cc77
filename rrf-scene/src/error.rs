//! The error type of `rrf-scene`.

use std::io;
use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong in `rrf-scene`.
///
/// Rendering itself never fails; these errors come from reading scene files
/// and meshes, from invalid parameters, and from writing images and sample
/// files. Every variant names the file (and line, where there is one).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SceneError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: io::Error,
    },

    /// The scene file is not valid JSON or does not follow the scene format
    /// (DESIGN §4), e.g. an unknown key; `line` and `column` are 1-based.
    #[error("{}: line {line}, column {column}: {message}", path.display())]
    Json {
        /// The scene file.
        path: PathBuf,
        /// Line, 1-based (0 when unknown).
        line: usize,
        /// Column, 1-based (0 when unknown).
        column: usize,
        /// What is wrong, as the JSON reader says it.
        message: String,
    },

    /// A Mitsuba 3 scene file (XML) is malformed or uses what `rrf-scene`
    /// does not support; the message names the element, its `id` if any,
    /// and `line` is 1-based (in the file that holds the element, which may
    /// be an included one).
    #[error("{}: line {line}: {message}", path.display())]
    Xml {
        /// The XML file.
        path: PathBuf,
        /// Line, 1-based.
        line: usize,
        /// What is wrong.
        message: String,
    },

    /// The sidecar file of a Mitsuba scene (`NAME.rrf.json` beside
    /// `NAME.xml`), which holds the settings that Mitsuba files do not
    /// carry, does not exist.
    #[error(
        "{}: missing: the Mitsuba scene {} needs this file beside it, a JSON object with \"light_region\" and \"camera_region\" (each {{\"min\": [x, y, z], \"max\": [x, y, z]}}) and optionally \"lights\" ([{{\"position\": [x, y, z], \"intensity\": [r, g, b]}}])",
        path.display(), scene.display()
    )]
    MissingSidecar {
        /// The sidecar file that was looked for.
        path: PathBuf,
        /// The scene file.
        scene: PathBuf,
    },

    /// A line of an OBJ or MTL file is malformed (a bad face, an index out of
    /// range, a number that does not parse or is not finite).
    #[error("{}: line {line}: {reason}", path.display())]
    Mesh {
        /// The OBJ or MTL file.
        path: PathBuf,
        /// Line, 1-based.
        line: usize,
        /// What is wrong.
        reason: String,
    },

    /// A PLY file is not PLY, is malformed, or uses what `rrf-scene` does
    /// not read; `reason` names the element and the place in it (the
    /// vertex or face number, the line for ASCII files), e.g. `element
    /// vertex: 1200 declared, file ends after 1000`.
    #[error("{}: {reason}", path.display())]
    Ply {
        /// The PLY file.
        path: PathBuf,
        /// What is wrong, and where.
        reason: String,
    },

    /// A material name is used but not defined: a `usemtl` that the MTL file
    /// does not define (`line` > 0 in the OBJ file), a scene-file material
    /// entry that names no MTL material, or an object without any material.
    #[error("{}{}: unknown material {name:?}", path.display(), line_suffix(*line))]
    UnknownMaterial {
        /// The file that uses the name.
        path: PathBuf,
        /// Line, 1-based; 0 when not on a specific line.
        line: usize,
        /// The material name.
        name: String,
    },

    /// A parameter is out of its allowed range.
    #[error("{parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name (for scene files, its JSON path, e.g.
        /// `camera.width` or `materials.white.roughness`).
        parameter: String,
        /// Its value, as given.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },

    /// Faces of an OBJ object have no `usemtl` material.
    #[error("{}: object {object:?} has faces without a material (no usemtl before them)", path.display())]
    MissingMaterial {
        /// The OBJ file.
        path: PathBuf,
        /// The object's name.
        object: String,
    },

    /// The mesh has no usable (non-degenerate) triangle.
    #[error("{}: the mesh has no non-degenerate triangle", path.display())]
    EmptyMesh {
        /// The OBJ or PLY file.
        path: PathBuf,
    },

    /// An image could not be encoded or has an unsupported file extension.
    #[error("{}: {reason}", path.display())]
    Image {
        /// The image file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },

    /// An error from `rrf-sampling` (a design that cannot be drawn).
    #[error(transparent)]
    Sampling(#[from] rrf_sampling::SamplingError),

    /// An error from `rrf-core` (sample files, datasets).
    #[error(transparent)]
    Core(#[from] rrf_core::CoreError),
}

fn line_suffix(line: usize) -> String {
    if line == 0 { String::new() } else { format!(": line {line}") }
}

/// `Result` with [`SceneError`].
pub type Result<T, E = SceneError> = std::result::Result<T, E>;

/// An [`SceneError::InvalidParameter`].
pub(crate) fn invalid(parameter: impl Into<String>, value: impl ToString, reason: &'static str) -> SceneError {
    SceneError::InvalidParameter { parameter: parameter.into(), value: value.to_string(), reason }
}

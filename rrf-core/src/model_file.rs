//! Model files and binary sample files on disk (byte layout in
//! [`crate::format`] and `docs/model-format.md`).

use std::path::Path;

use crate::dataset::Dataset;
use crate::error::FormatProblem;
use crate::format::{self, MAX_MODEL_BYTES, MAX_SAMPLE_BYTES, MODEL, SAMPLES};
use crate::{CoreError, Result, SceneRrf, atomic};

fn unsupported(found: u32, origin: &str) -> CoreError {
    CoreError::Format {
        origin: origin.to_owned(),
        problem: FormatProblem::UnsupportedVersion { found, supported: format::VERSION },
    }
}

impl SceneRrf {
    /// The model as model-file bytes, format [`format::VERSION`], with its
    /// metadata (object names, material parameters).
    ///
    /// # Errors
    /// None for a valid model; the `Result` is kept for compatibility.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        Ok(format::encode_scene(self))
    }

    /// A model from model-file bytes of format 1 or 2; `origin` names them
    /// in errors. A format-1 model has no object names and the default
    /// material parameter descriptions.
    ///
    /// # Errors
    /// [`CoreError::Format`] for bytes that are not a model file, of another
    /// version, truncated, corrupted, needing a section this build does not
    /// know, or describing an invalid model; the [`FormatProblem`] names the
    /// section, field and byte offset.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self> {
        match format::version(MODEL, bytes, origin)? {
            1 => format::decode_scene_v1(bytes, origin),
            format::VERSION => format::decode_scene(bytes, origin),
            v => Err(unsupported(v, origin)),
        }
    }

    /// Saves the model file atomically: a failed save leaves any existing
    /// file at `path` untouched.
    ///
    /// # Errors
    /// [`CoreError::Io`] naming the path.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        atomic::write_bytes(path.as_ref(), &self.to_bytes()?)
    }

    /// Loads a model file.
    ///
    /// # Errors
    /// [`CoreError::Io`] when it cannot be read, otherwise as
    /// [`SceneRrf::from_bytes`], and [`FormatProblem::TooLarge`] past
    /// [`MAX_MODEL_BYTES`].
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = format::read_file(path, MAX_MODEL_BYTES)?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }
}

impl Dataset {
    /// The samples in the binary sample-file form, format
    /// [`format::VERSION`]: the content of the CSV (variance included) and
    /// the metadata, read and written much faster.
    ///
    /// # Errors
    /// None; the `Result` is kept for compatibility.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        Ok(format::encode_dataset(self))
    }

    /// Samples from binary sample-file bytes of format 1 or 2.
    ///
    /// # Errors
    /// As [`SceneRrf::from_bytes`].
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self> {
        match format::version(SAMPLES, bytes, origin)? {
            1 => format::decode_dataset_v1(bytes, origin),
            format::VERSION => format::decode_dataset(bytes, origin),
            v => Err(unsupported(v, origin)),
        }
    }

    /// Saves a binary sample file atomically.
    ///
    /// # Errors
    /// [`CoreError::Io`] naming the path.
    pub fn save_bin(&self, path: impl AsRef<Path>) -> Result<()> {
        atomic::write_bytes(path.as_ref(), &self.to_bytes()?)
    }

    /// Loads a binary sample file.
    ///
    /// # Errors
    /// As [`SceneRrf::load`], with the limit [`MAX_SAMPLE_BYTES`].
    pub fn load_bin(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let bytes = format::read_file(path, MAX_SAMPLE_BYTES)?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }
}

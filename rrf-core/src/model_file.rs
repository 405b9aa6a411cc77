//! Model files and binary sample files on disk (layout in [`crate::container`]).

use std::path::Path;

use crate::container::{self, MODEL, SAMPLES};
use crate::{CoreError, Dataset, FormatProblem, Result, SceneRrf, atomic};

/// The largest model file [`SceneRrf::load`] reads (1 GiB).
pub const MAX_MODEL_BYTES: u64 = 1 << 30;
/// The largest binary sample file [`Dataset::load_bin`] reads (16 GiB).
pub const MAX_SAMPLE_BYTES: u64 = 16 << 30;

fn check_layout(header: u32, payload: u32, origin: &str) -> Result<()> {
    if header == payload {
        Ok(())
    } else {
        Err(CoreError::Format { origin: origin.to_owned(), problem: FormatProblem::LayoutMismatch { header, payload } })
    }
}

impl SceneRrf {
    /// The model as model-file bytes.
    ///
    /// # Errors
    /// [`CoreError::Format`] if encoding fails (it does not for valid models).
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        container::encode(MODEL, self.layout().n_p() as u32, self)
    }

    /// A model from model-file bytes; `origin` names them in errors.
    ///
    /// # Errors
    /// [`CoreError::Format`] for bytes that are not a model file, of another
    /// version, truncated, corrupted, or describing an invalid model.
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self> {
        let (n_p, scene): (u32, SceneRrf) = container::decode(MODEL, bytes, origin)?;
        check_layout(n_p, scene.layout().n_p() as u32, origin)?;
        Ok(scene)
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
        let bytes = container::read_file(path, MAX_MODEL_BYTES)?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }
}

impl Dataset {
    /// The samples in the binary sample-file form (the same content as the
    /// CSV, read and written much faster).
    ///
    /// # Errors
    /// [`CoreError::Format`] if encoding fails.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        container::encode(SAMPLES, self.layout().n_p() as u32, self)
    }

    /// Samples from binary sample-file bytes.
    ///
    /// # Errors
    /// As [`SceneRrf::from_bytes`].
    pub fn from_bytes(bytes: &[u8], origin: &str) -> Result<Self> {
        let (n_p, data): (u32, Dataset) = container::decode(SAMPLES, bytes, origin)?;
        check_layout(n_p, data.layout().n_p() as u32, origin)?;
        Ok(data)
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
        let bytes = container::read_file(path, MAX_SAMPLE_BYTES)?;
        Self::from_bytes(&bytes, &path.display().to_string())
    }
}

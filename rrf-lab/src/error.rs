//! Why the main job failed.

use rrf::rrf_scene::SceneError;
use rrf::{CoreError, RenderError, TrainError};

/// Why a run of the main job failed, by the stage that failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LabError {
    /// Reading the scene, extraction, a reference render or an image file.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// Training.
    #[error("training: {0}")]
    Train(#[from] TrainError),
    /// An RRF render.
    #[error("RRF render: {0}")]
    Render(#[from] RenderError),
    /// Writing the model, the samples, a report or the output directory.
    #[error(transparent)]
    Core(#[from] CoreError),
    /// A plot could not be drawn.
    #[error("plot {file}: {reason}")]
    Plot {
        /// The plot's file name.
        file: String,
        /// What the plotting library said.
        reason: String,
    },
    /// A stored reference or its manifest cannot be read or written.
    #[error("stored reference {}: {reason}", path.display())]
    StoredReference {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// A configuration value is unusable.
    #[error("{parameter} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter.
        parameter: &'static str,
        /// Its value.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
}

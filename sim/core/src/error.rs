//! Why a run fails.

use crate::output::OutputError;
use crate::rig::RigError;
use crate::scene::SceneError;
use radar_model::RadarError;

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The scene is invalid (exit code 2).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The rig failed (the message includes the rig's, so it is not a `source` too: a
    /// report of the chain would say it twice).
    #[error("acquisition failed: {0}")]
    Rig(RigError),
    /// Imaging failed.
    #[error("imaging failed: {0}")]
    Radar(#[from] RadarError),
    /// Writing the outputs failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The metrics could not be computed.
    #[error("image metrics failed: {0}")]
    Metrics(String),
}

impl From<RigError> for RunError {
    fn from(e: RigError) -> Self {
        RunError::Rig(e)
    }
}

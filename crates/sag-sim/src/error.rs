//! The crate's error type.

/// What can go wrong simulating, recording or drawing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A hardware-trait call failed.
    #[error(transparent)]
    Hal(#[from] sag_hal::HalError),
    /// Kinematics failed.
    #[error("kinematics: {0}")]
    Kinematics(#[from] sag_kinematics::KinematicsError),
    /// A file could not be read or written.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: String,
        /// What happened.
        message: String,
    },
    /// A recording line does not parse.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line.
        line: usize,
        /// What is wrong, with the field where serde names it.
        message: String,
    },
    /// The input cannot drive a run.
    #[error("{0}")]
    Input(String),
    /// Drawing failed.
    #[error("rendering: {0}")]
    Render(String),
}

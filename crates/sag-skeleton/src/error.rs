//! The error type of this crate.

use std::path::PathBuf;

use thiserror::Error;

/// Everything that can go wrong reading, writing, cleaning or grounding sequences.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SkeletonError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line of a file is malformed.
    #[error("{}:{line}: {field}: {message}", path.display())]
    Parse {
        /// The file (or `<memory>` for text parsed from a string).
        path: PathBuf,
        /// 1-based line number (0 when the file as a whole is at fault).
        line: usize,
        /// The field, e.g. `agent1.hand_left.y`.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// A sequence breaks an invariant (lengths, finiteness, order of time).
    #[error("{name}: invalid sequence: {message}")]
    Invalid {
        /// The sequence's name or file.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// A gap in a joint's track is longer than cleaning may fill.
    #[error(
        "agent {agent} joint {joint}: gap of {len} frames from frame {start} is longer than the {max} allowed"
    )]
    GapTooLong {
        /// 1 or 2.
        agent: usize,
        /// Joint name.
        joint: &'static str,
        /// First missing frame.
        start: usize,
        /// Frames missing.
        len: usize,
        /// The configured maximum.
        max: usize,
    },
    /// Grounding needs a joint that is missing.
    #[error("frame {frame}, agent {agent}: cannot ground without joint {joint}")]
    MissingJoint {
        /// Frame index.
        frame: usize,
        /// 1 or 2.
        agent: usize,
        /// Joint name.
        joint: &'static str,
    },
}

impl SkeletonError {
    pub(crate) fn parse(
        path: &std::path::Path,
        line: usize,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        SkeletonError::Parse {
            path: path.to_path_buf(),
            line,
            field: field.into(),
            message: message.into(),
        }
    }

    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        SkeletonError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Parses a finite f64, or says why not.
pub(crate) fn parse_finite(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(v) => Err(format!("{v} is not a finite number")),
        Err(_) => Err(format!("{text:?} is not a number")),
    }
}

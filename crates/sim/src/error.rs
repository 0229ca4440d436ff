//! The error type of the simulation layer.

use rollgrasp_geometry::GeometryError;
use rollgrasp_kinematics::KinematicsError;
use std::path::PathBuf;
use thiserror::Error;

/// Everything that can go wrong when a scene or a data file is read or a simulation is run.
///
/// Every message names where the problem is: the file (its path, or a name such as
/// `scene "figure6"` when the text did not come from a file), and the line and column for a
/// parse error, the field for a semantic error, or the time and finger for a motion that cannot
/// be carried out. Wrapped lower-layer errors are kept as typed fields (`error`), and their
/// text is part of this error's message, so printing this error alone says everything.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The operating system's reason.
        error: std::io::Error,
    },
    /// A file is not valid RON for the expected type: a syntax error, an unknown, missing or
    /// duplicated field, a value of the wrong type, or an early end of the text.
    #[error("{origin}:{line}:{column}: {message}")]
    Parse {
        /// The file (or name of the text) that failed to parse.
        origin: String,
        /// One-based line of the error.
        line: usize,
        /// One-based column of the error.
        column: usize,
        /// What the parser found wrong.
        message: String,
    },
    /// A scene parsed but one of its values is unusable.
    #[error("{origin}: {field}: {reason}")]
    InvalidScene {
        /// The file (or name) of the scene.
        origin: String,
        /// The field at fault, e.g. `sensing.interval` or `initial.u`.
        field: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A shape of the scene cannot be built.
    #[error("{origin}: {field}: {error}")]
    Shape {
        /// The file (or name) of the scene.
        origin: String,
        /// Which shape: `object`, `fingers.0` or `fingers.1`.
        field: &'static str,
        /// The geometry layer's reason.
        error: GeometryError,
    },
    /// The motion is invalid or cannot be carried out (contact lost, a collision, a singular
    /// gripper configuration): the kinematics error names the time and the finger.
    #[error("{origin}: {error}")]
    Motion {
        /// The file (or name) of the scene.
        origin: String,
        /// The kinematics layer's reason.
        error: KinematicsError,
    },
    /// A value could not be written as RON (not expected for the types of this crate).
    #[error("cannot format {what} as RON: {message}")]
    Format {
        /// What was being formatted.
        what: &'static str,
        /// The serializer's reason.
        message: String,
    },
}

impl SimError {
    /// A stable machine-readable name of the kind of error, in snake case, for tables and
    /// JSON outputs (the message is for people and may change):
    ///
    /// | code | variant |
    /// |---|---|
    /// | `read` | [`SimError::Read`] |
    /// | `parse` | [`SimError::Parse`] |
    /// | `invalid_scene` | [`SimError::InvalidScene`] |
    /// | `invalid_shape` | [`SimError::Shape`] |
    /// | `motion` | [`SimError::Motion`] |
    /// | `format` | [`SimError::Format`] |
    pub fn code(&self) -> &'static str {
        match self {
            SimError::Read { .. } => "read",
            SimError::Parse { .. } => "parse",
            SimError::InvalidScene { .. } => "invalid_scene",
            SimError::Shape { .. } => "invalid_shape",
            SimError::Motion { .. } => "motion",
            SimError::Format { .. } => "format",
        }
    }

    /// Turns a RON parse error into [`SimError::Parse`], naming `origin`.
    pub(crate) fn from_ron(origin: &str, error: ron::error::SpannedError) -> SimError {
        SimError::Parse {
            origin: origin.to_string(),
            line: error.span.start.line,
            column: error.span.start.col,
            message: error.code.to_string(),
        }
    }
}

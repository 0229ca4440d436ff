//! The error type of the study.

/// Why a study cannot run or its files cannot be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A setting is out of range.
    #[error("{field}: {reason}")]
    InvalidConfig {
        /// The setting (`--shard`, `noise_levels`).
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A rows file holds a line that is not a row.
    #[error("{origin}:{line}: {reason}")]
    BadRow {
        /// The file.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A row could not be written as CSV (not expected for the types of this crate).
    #[error("cannot write {what} as CSV: {reason}")]
    Format {
        /// What was being written.
        what: &'static str,
        /// The writer's reason.
        reason: String,
    },
    /// The given scene of a study is one the simulator refuses (the simulator's message, which
    /// names the scene and the field or time).
    #[error("{reason}")]
    Scene {
        /// The simulator's message.
        reason: String,
    },
    /// The worker threads could not be started.
    #[error("starting the worker threads: {reason}")]
    Threads {
        /// The operating system's reason.
        reason: String,
    },
}

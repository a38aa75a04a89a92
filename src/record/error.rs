//! Errors of the recording side.

use super::Topic;

/// An error while recording a log.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The log file, or the viewer layout of the run (`--layout-out`),
    /// could not be created or written.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// The MCAP writer failed (usually an I/O error: disk full, file removed).
    #[error("writing the log failed on {topic}: {source}")]
    Mcap {
        /// What was being written (a topic name, `summary`, `metadata`).
        topic: String,
        /// The writer's error.
        source: mcap::McapError,
    },
    /// A float field is NaN or infinite; the log stays valid and holds no NaN.
    #[error("non-finite value in {} field {field}{} at step {step}: {value} (the simulation diverged; the message was not written)",
        .topic.name(), .index.map(|i| format!("[{i}]")).unwrap_or_default())]
    NonFinite {
        /// The topic of the message.
        topic: Topic,
        /// The field name, as in the schema.
        field: &'static str,
        /// The index in a repeated field, `None` for a scalar.
        index: Option<usize>,
        /// The offending value.
        value: f64,
        /// The step of the message (0 for the scene).
        step: u64,
    },
    /// A message time cannot be a log time.
    #[error("{topic} message at step {step} has time {time} s, which is not a valid log time (must be finite and >= 0)")]
    BadTime {
        /// The topic of the message.
        topic: Topic,
        /// The step of the message.
        step: u64,
        /// The time in seconds.
        time: f64,
    },
    /// A message was written after `finish`.
    #[error("the log was already finished; cannot write {topic}")]
    Finished {
        /// What was being written.
        topic: String,
    },
    /// A message of a viewer topic (`/viz/*`, outside the slope contract) could not be built.
    #[error("viewer topic {topic}: {reason}")]
    Viewer {
        /// The MCAP topic name.
        topic: String,
        /// What went wrong.
        reason: String,
    },
}

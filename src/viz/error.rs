//! Errors of the offline export of viewer topics.

use crate::record::RecordError;
use crate::replay::ReplayError;

/// An error of `slope-topo export-viz`.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The input log could not be opened or read as a slope log.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// A frame of the input failed a finite guard, or a viewer message could not be built.
    #[error("{0}")]
    Record(#[from] RecordError),
    /// The input and output are the same file.
    #[error("the output {path} is the input; write the copy with viewer topics to another file")]
    SameFile {
        /// The path.
        path: String,
    },
    /// Reading the input or writing the output failed.
    #[error("{what} {path}: {source}")]
    Io {
        /// `reading` or `writing`.
        what: &'static str,
        /// The file.
        path: String,
        /// The error.
        source: std::io::Error,
    },
    /// The MCAP reader or writer failed.
    #[error("{what} {path}: {source}")]
    Mcap {
        /// `reading` or `writing`.
        what: &'static str,
        /// The file.
        path: String,
        /// The error.
        source: mcap::McapError,
    },
    /// Writing an output file failed.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
    /// A bad option.
    #[error("{0}")]
    Option(String),
    /// The window holds no frame.
    #[error(
        "{path} has no recorded frame in the window {window} (the log spans {start} s .. {end} s)"
    )]
    NoFrames {
        /// The log.
        path: String,
        /// The window as given.
        window: String,
        /// First log time, s.
        start: f64,
        /// Last log time, s.
        end: f64,
    },
}

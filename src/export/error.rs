//! Errors of `slope-topo export`: each names the problem, its values and the fix.

use crate::replay::window::SelectError;
use crate::replay::ReplayError;

/// An error of `slope-topo export`.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// Reading the log failed (includes missing topics).
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The window selects no frame.
    #[error(transparent)]
    Window(#[from] SelectError),
    /// A frame refers to a particle, wall or plate the scene does not have.
    #[error("{path}: the frame at {time:.6} s {what}; the log is inconsistent: check it with `slope-topo verify {path}`")]
    Inconsistent {
        /// The log.
        path: String,
        /// Frame time, s.
        time: f64,
        /// What does not fit.
        what: String,
    },
    /// Writing an output failed.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
}

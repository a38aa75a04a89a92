//! Errors of the analysis: each names the problem, its values and the fix.

use crate::replay::ReplayError;
use crate::topo::TopoError;

/// An error of `slope-topo analyze`.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// Reading the log failed (includes windows outside the log and missing topics).
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The persistence engine refused its input.
    #[error("persistence of the frame at {time:.6} s: {source}")]
    Topo {
        /// Frame time, s.
        time: f64,
        /// The engine's error.
        source: TopoError,
    },
    /// A region name the scene does not define.
    #[error("the log's scene has no region `{name}`; known regions: {known}; or give a box in mm as --region x0:x1,y0:y1")]
    UnknownRegion {
        /// The name asked for.
        name: String,
        /// The scene's regions, with their boxes.
        known: String,
    },
    /// A malformed `--region` box.
    #[error("--region `{text}` is neither a region name nor a box x0:x1,y0:y1 in mm ({reason}); write e.g. --region slope-top or --region 0:52.5,40:80")]
    BadRegion {
        /// The text given.
        text: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A malformed command-line value.
    #[error("{option} `{text}`: {reason}")]
    BadOption {
        /// The option.
        option: &'static str,
        /// The text given.
        text: String,
        /// What is wrong and how to write it.
        reason: String,
    },
    /// The window holds no recorded frame.
    #[error(transparent)]
    NoFrames(crate::replay::window::SelectError),
    /// An `analyze` output that cannot be read back.
    #[error("cannot read the analysis {path}: {reason}; give the barcodes.json (or its directory) that slope-topo analyze wrote")]
    ReadResults {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
    /// Writing an output failed.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
}

impl From<crate::replay::window::SelectError> for AnalysisError {
    fn from(e: crate::replay::window::SelectError) -> Self {
        use crate::replay::window::SelectError;
        match e {
            SelectError::Replay(e) => AnalysisError::Replay(e),
            e @ SelectError::NoFrames { .. } => AnalysisError::NoFrames(e),
        }
    }
}

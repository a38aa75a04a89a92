//! What an emitted study is (`study.json` beside its jobs): the inputs of a
//! paper study or a sweep, in the form `study collect` rebuilds the study from.

use super::options::StudyOptions;
use super::sweep::{Sweep, SweepSpec};
use super::StudyError;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What an emitted study is, so that `collect` can rebuild its report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "study", rename_all = "snake_case")]
pub enum StudySpec {
    /// `slope-sim study paper`.
    Paper(Box<StudyOptions>),
    /// `slope-sim study sensitivity|accuracy`.
    Sweep(Box<SweepEmitted>),
}

/// The inputs of a sweep: its spec and where its outputs and packings go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepEmitted {
    /// The spec as read.
    pub spec: SweepSpec,
    /// The sweep's directory.
    pub out: PathBuf,
    /// Its packings' directory.
    pub packings: PathBuf,
    /// Its records' directory (`None`: the sweep's directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records: Option<PathBuf>,
}

impl SweepEmitted {
    /// The sweep again (checked).
    pub fn sweep(&self) -> Result<Sweep, StudyError> {
        let mut s = Sweep::new(self.spec.clone(), self.out.clone())?;
        s.packings = self.packings.clone();
        s.records.dir = self.records.clone();
        Ok(s)
    }
}

//! What an emitted study is (`study.json` beside its jobs): the inputs of a
//! paper study or a sweep, in the form `study collect` rebuilds the study from.

use super::options::{parse_positions, StudyOptions};
use super::records::RecordsOptions;
use super::sweep::{Sweep, SweepSpec};
use super::StudyError;
use crate::presets::paper::Condition;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// What an emitted study is, so that `collect` can rebuild its report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "study", rename_all = "snake_case")]
pub enum StudySpec {
    /// `slope-sim study paper`.
    Paper(PaperSpec),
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

/// The inputs of a paper study (the serializable form of [`StudyOptions`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PaperSpec {
    /// Condition names, in order.
    pub conditions: Vec<String>,
    /// Rain seeds of the packings; `None`: one packing.
    pub seeds: Option<Vec<u64>>,
    /// The one packing every run starts from (with `seeds` `None`).
    pub from: Option<PathBuf>,
    /// Position letters, in order.
    pub positions: Vec<String>,
    /// Simulated loading time per run, s.
    pub duration_s: f64,
    /// Time between frames, s.
    pub frame_interval_s: f64,
    /// Moving average of E's peaks, s.
    pub smooth_s: f64,
    /// The study's directory.
    pub out: PathBuf,
    /// The command that emitted it (shown on the page).
    pub command: String,
    /// Its records' directory (`None`: the study's directory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records: Option<PathBuf>,
}

impl PaperSpec {
    /// The spec of a study's options.
    pub fn of(o: &StudyOptions) -> PaperSpec {
        PaperSpec {
            conditions: o.conditions.iter().map(|c| c.name().to_string()).collect(),
            seeds: o.seeds.clone(),
            from: o.from.clone(),
            positions: o.positions.iter().map(|p| p.letter.clone()).collect(),
            duration_s: o.duration,
            frame_interval_s: o.frame_interval,
            smooth_s: o.smooth,
            out: o.out.clone(),
            command: o.command.clone(),
            records: o.records.dir.clone(),
        }
    }

    /// The options again (checked).
    pub fn options(&self) -> Result<StudyOptions, StudyError> {
        let conditions = self
            .conditions
            .iter()
            .map(|c| {
                Condition::parse(c).map_err(|reason| StudyError::BadOption {
                    option: "study.json conditions",
                    text: c.clone(),
                    reason,
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let o = StudyOptions {
            conditions,
            seeds: self.seeds.clone(),
            from: self.from.clone(),
            positions: parse_positions(&self.positions.join(","))?,
            duration: self.duration_s,
            frame_interval: self.frame_interval_s,
            smooth: self.smooth_s,
            out: self.out.clone(),
            jobs: 1,
            progress: false,
            command: self.command.clone(),
            records: RecordsOptions {
                dir: self.records.clone(),
                ..RecordsOptions::default()
            },
        };
        o.validate()?;
        Ok(o)
    }
}

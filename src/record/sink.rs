//! The `Sink` trait: where the simulation sends its frames and events.

use super::{pb, RecordError, Topic};
use std::collections::BTreeMap;

/// How a run ended, written in the `slope.run` metadata of the log.
#[derive(Debug, Clone, PartialEq)]
pub enum RunOutcome {
    /// The run reached its end time.
    Complete,
    /// The run was stopped early (Ctrl-C, or the sink was dropped unfinished).
    Interrupted,
    /// The run stopped on an error (divergence, I/O, ...), with its message.
    Failed(String),
    /// The log was rebuilt by `slope-topo recover` from a truncated file.
    Recovered,
}

impl RunOutcome {
    /// The `status` value in the metadata: `complete`, `interrupted`, `failed`, `recovered`.
    pub fn as_str(&self) -> &'static str {
        match self {
            RunOutcome::Complete => "complete",
            RunOutcome::Interrupted => "interrupted",
            RunOutcome::Failed(_) => "failed",
            RunOutcome::Recovered => "recovered",
        }
    }
}

/// The status of a run at its end.
#[derive(Debug, Clone, PartialEq)]
pub struct RunStatus {
    /// How the run ended.
    pub outcome: RunOutcome,
    /// Wall-clock seconds the run took.
    pub wall_time_s: f64,
    /// Time steps simulated.
    pub steps: u64,
    /// Further key/values to record (e.g. `threads`, `host`).
    pub extra: BTreeMap<String, String>,
}

impl RunStatus {
    /// A status with the given outcome and no timing.
    pub fn new(outcome: RunOutcome) -> Self {
        Self {
            outcome,
            wall_time_s: 0.0,
            steps: 0,
            extra: BTreeMap::new(),
        }
    }

    /// A run that reached its end, after `steps` steps and `wall_time_s` seconds.
    pub fn complete(steps: u64, wall_time_s: f64) -> Self {
        Self {
            steps,
            wall_time_s,
            ..Self::new(RunOutcome::Complete)
        }
    }

    /// The `slope.run` metadata map: `status`, `error` (empty unless failed),
    /// `code_version`, `schema_version`, `wall_time_s`, `steps`, plus `extra`.
    pub fn to_metadata(&self) -> BTreeMap<String, String> {
        let mut m = self.extra.clone();
        m.insert("status".into(), self.outcome.as_str().into());
        let error = match &self.outcome {
            RunOutcome::Failed(e) => e.clone(),
            _ => String::new(),
        };
        m.insert("error".into(), error);
        m.insert("code_version".into(), super::CODE_VERSION.into());
        m.insert("schema_version".into(), super::SCHEMA_VERSION.to_string());
        m.insert("wall_time_s".into(), format!("{}", self.wall_time_s));
        m.insert("steps".into(), self.steps.to_string());
        m
    }
}

/// Where the simulation sends what it records. Each method writes one
/// message; the topic's `time` field is its log time. Implementations:
/// [`McapSink`](super::McapSink) (the log file) and [`MemorySink`](super::MemorySink) (tests).
pub trait Sink {
    /// Whether this sink records `topic`; the simulation skips building frames nobody wants.
    fn wants(&self, topic: Topic) -> bool;
    /// The scene, once before any frame; log time = `Scene.start_time`.
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError>;
    /// A particle frame.
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError>;
    /// A contact frame.
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError>;
    /// A bond frame.
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError>;
    /// A plate frame.
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError>;
    /// Frame statistics.
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError>;
    /// One event, at its exact step (events are never decimated).
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError>;
    /// A restartable checkpoint.
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError>;
    /// Called after the frame topics of one step are written (a hook for
    /// sinks that derive messages from a whole frame, such as the viewer
    /// topics of [`crate::viz`]). Does nothing by default.
    fn end_frame(&mut self) -> Result<(), RecordError> {
        Ok(())
    }
    /// Ends the log: writes the `slope.run` metadata and the summary. Later writes fail.
    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError>;
    /// Bytes written to the file so far (for the progress bar).
    fn bytes_written(&self) -> u64;
}

/// A borrowed sink is a sink (so the simulation can take `&mut dyn Sink` or `&mut S`).
impl<S: Sink + ?Sized> Sink for &mut S {
    fn wants(&self, topic: Topic) -> bool {
        (**self).wants(topic)
    }
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError> {
        (**self).scene(s)
    }
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError> {
        (**self).particles(f)
    }
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError> {
        (**self).contacts(f)
    }
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError> {
        (**self).bonds(f)
    }
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError> {
        (**self).plate(f)
    }
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError> {
        (**self).stats(f)
    }
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError> {
        (**self).event(e)
    }
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError> {
        (**self).checkpoint(c)
    }
    fn end_frame(&mut self) -> Result<(), RecordError> {
        (**self).end_frame()
    }
    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError> {
        (**self).finish(status)
    }
    fn bytes_written(&self) -> u64 {
        (**self).bytes_written()
    }
}

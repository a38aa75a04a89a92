//! `Log`: an opened slope log. Opening reads only the footer, the summary
//! and the scene; messages are read by time window through the chunk index.
//!
//! - `open`: the footer, summary, metadata and scene checks of [`Log::open`].
//! - `messages`: decoding the messages of a window ([`Messages`]).
//! - `frames`: the joined per-step [`Frame`]s and the frame times.
//!
//! This file: the log itself and what it answers without reading a chunk.

mod frames;
mod messages;
mod open;

pub use frames::{Frame, Frames};
pub use messages::Messages;
pub(crate) use open::intact_summary;

use super::integrity::DamagedPart;
use super::ReplayError;
use crate::record::{pb, Topic, RUN_METADATA};
use mcap::Summary;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A half-open log-time window `[start_ns, end_ns)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// First log time included, ns.
    pub start_ns: u64,
    /// First log time excluded, ns.
    pub end_ns: u64,
}

impl Window {
    /// The whole log.
    pub const ALL: Window = Window {
        start_ns: 0,
        end_ns: u64::MAX,
    };

    /// The window `[start, end)` in seconds (negative times clamp to 0).
    pub fn seconds(start: f64, end: f64) -> Self {
        let ns = |t: f64| crate::record::time_to_ns(t.max(0.0)).unwrap_or(u64::MAX);
        Window {
            start_ns: ns(start),
            end_ns: ns(end),
        }
    }

    /// Whether `log_time` lies in the window.
    pub fn contains(&self, log_time: u64) -> bool {
        self.start_ns <= log_time && log_time < self.end_ns
    }
}

/// A topic (channel) of the log with its message count.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// The MCAP topic name, e.g. `/dem/particles`.
    pub name: String,
    /// The slope topic, `None` for a foreign topic (e.g. `/viz/*`).
    pub topic: Option<Topic>,
    /// The schema name, e.g. `slope.v1.ParticleFrame`.
    pub schema_name: String,
    /// Messages on the topic.
    pub message_count: u64,
    /// The MCAP channel id.
    pub channel_id: u16,
}

/// How [`Log::open_with`] treats a damaged log.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct OpenOptions {
    /// Skip damaged chunks (reported on stderr and by [`Log::damage`])
    /// instead of refusing the log.
    pub allow_damaged: bool,
}

/// An opened slope log.
pub struct Log {
    path: PathBuf,
    display: String,
    file_size: u64,
    summary: Arc<Summary>,
    summary_bytes: u64,
    scene: pb::Scene,
    topics: Vec<TopicInfo>,
    channel_topics: HashMap<u16, Topic>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    chunks: Arc<HashMap<u64, ChunkMeta>>,
    damage: Vec<DamagedPart>,
}

/// What a CRC check of a chunk needs, by the offset of its compressed data.
#[derive(Debug, Clone)]
struct ChunkMeta {
    start: u64,
    compression: String,
    uncompressed_size: u64,
}

impl Log {
    /// The log path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file size in bytes.
    pub fn file_size(&self) -> u64 {
        self.file_size
    }

    /// Bytes read by `open` (footer, summary, metadata and the scene's chunk).
    pub fn open_bytes_read(&self) -> u64 {
        self.summary_bytes
    }

    /// The damaged parts skipped when the log was opened with damaged reads
    /// allowed ([`super::set_allow_damaged`]); empty for an intact log.
    pub fn damage(&self) -> &[DamagedPart] {
        &self.damage
    }

    /// The scene of the run.
    pub fn scene(&self) -> &pb::Scene {
        &self.scene
    }

    /// The MCAP summary (channels, schemas, statistics, chunk indexes).
    pub fn summary(&self) -> &Summary {
        &self.summary
    }

    /// The topics of the log with their message counts: slope topics in
    /// [`Topic`] order, then foreign ones.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// Messages on `topic` (0 when not recorded).
    pub fn message_count(&self, topic: Topic) -> u64 {
        self.topics
            .iter()
            .filter(|t| t.topic == Some(topic))
            .map(|t| t.message_count)
            .sum()
    }

    /// First and last log time of any message, ns.
    pub fn time_range(&self) -> (u64, u64) {
        self.summary
            .stats
            .as_ref()
            .map(|s| (s.message_start_time, s.message_end_time))
            .unwrap_or((0, 0))
    }

    /// First and last log time of any message, s.
    pub fn time_range_s(&self) -> (f64, f64) {
        let (a, b) = self.time_range();
        (crate::record::ns_to_time(a), crate::record::ns_to_time(b))
    }

    /// All metadata records, by name.
    pub fn metadata(&self) -> &BTreeMap<String, BTreeMap<String, String>> {
        &self.metadata
    }

    /// The run status (`slope.run` metadata: `status`, `error`, `code_version`,
    /// `schema_version`, `wall_time_s`, `steps`, ...); `None` if absent.
    pub fn run_status(&self) -> Option<&BTreeMap<String, String>> {
        self.metadata.get(RUN_METADATA)
    }

    fn recorded(&self) -> String {
        let names: Vec<_> = self
            .topics
            .iter()
            .filter(|t| t.message_count > 0)
            .map(|t| t.name.as_str())
            .collect();
        names.join(", ")
    }

    fn check_window(&self, w: Window) -> Result<(), ReplayError> {
        if w.end_ns <= w.start_ns {
            return Err(ReplayError::EmptyWindow {
                start_ns: w.start_ns,
                end_ns: w.end_ns,
            });
        }
        let (a, b) = self.time_range();
        if w != Window::ALL && (w.end_ns <= a || w.start_ns > b) {
            return Err(ReplayError::WindowOutside {
                start_ns: w.start_ns,
                end_ns: w.end_ns,
                log_start_ns: a,
                log_end_ns: b,
            });
        }
        Ok(())
    }

    fn missing(&self, topic: Topic) -> ReplayError {
        ReplayError::MissingTopic {
            path: self.display.clone(),
            topic: topic.name(),
            short: topic.short_name(),
            recorded: self.recorded(),
        }
    }
}

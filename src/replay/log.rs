//! `Log`: an opened slope log. Opening reads only the footer, the summary
//! and the scene; messages are read by time window through the chunk index.

use super::integrity::{self, DamagedPart};
use super::ReplayError;
use crate::record::{pb, Record, Topic, CODE_VERSION, RUN_METADATA, SCHEMA_VERSION};
use mcap::records::{op, MessageIndex};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};
use mcap::Summary;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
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

/// One recorded frame: the per-frame messages of one step, joined.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The simulation step.
    pub step: u64,
    /// The simulated time, s.
    pub time: f64,
    /// The particle states.
    pub particles: pb::ParticleFrame,
    /// The contacts, when recorded.
    pub contacts: Option<pb::ContactFrame>,
    /// The intact bonds, when recorded.
    pub bonds: Option<pb::BondFrame>,
    /// The plate, when recorded.
    pub plate: Option<pb::PlateFrame>,
    /// The statistics, when recorded.
    pub stats: Option<pb::FrameStats>,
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

/// Checks the length fields of the summary section's records before the
/// MCAP reader parses them (see [`super::lengths`]).
fn check_summary_lengths(
    file: &mut File,
    display: &str,
    file_size: u64,
) -> Result<(), ReplayError> {
    let io = ReplayError::io(display);
    let footer_at = file_size - 8 - 29;
    let mut footer = [0u8; 29];
    file.seek(SeekFrom::Start(footer_at)).map_err(io)?;
    file.read_exact(&mut footer)
        .map_err(ReplayError::io(display))?;
    let start = u64::from_le_bytes(footer[9..17].try_into().unwrap_or_default());
    if footer[0] != op::FOOTER || start < 8 || start >= footer_at {
        return Ok(()); // no summary, or a bad footer the MCAP reader reports
    }
    let mut section = vec![0u8; (footer_at - start) as usize];
    file.seek(SeekFrom::Start(start))
        .map_err(ReplayError::io(display))?;
    file.read_exact(&mut section)
        .map_err(ReplayError::io(display))?;
    super::lengths::check_section(&section).map_err(|what| ReplayError::Damaged {
        path: display.to_string(),
        what: format!("summary section: {what}"),
    })
}

/// Checks the MCAP magic at both ends of a file long enough for a footer.
fn check_magics(file: &mut File, display: &str, file_size: u64) -> Result<(), ReplayError> {
    let io = ReplayError::io(display);
    let mut magic = [0u8; 8];
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    if file_size < 8 || file.read_exact(&mut magic).is_err() || magic != mcap::MAGIC {
        return Err(ReplayError::NotMcap {
            path: display.to_string(),
        });
    }
    file.seek(SeekFrom::Start(file_size.saturating_sub(8)))
        .map_err(ReplayError::io(display))?;
    file.read_exact(&mut magic)
        .map_err(ReplayError::io(display))?;
    if file_size < 16 + 29 || magic != mcap::MAGIC {
        return Err(ReplayError::Unfinished {
            path: display.to_string(),
            reason: "no footer: the file does not end with the MCAP magic".into(),
        });
    }
    Ok(())
}

/// Reads the summary of an MCAP file (footer first, then the summary
/// section), checking the magic at both ends. Returns it with the bytes read.
pub(crate) fn read_summary(
    file: &mut File,
    display: &str,
    file_size: u64,
) -> Result<(Summary, u64), ReplayError> {
    let io = |e| ReplayError::Io {
        path: display.to_string(),
        source: e,
    };
    check_magics(file, display, file_size)?;
    let unfinished = |reason: &str| ReplayError::Unfinished {
        path: display.to_string(),
        reason: reason.to_string(),
    };
    check_summary_lengths(file, display, file_size)?;
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    let mut reader = SummaryReader::new();
    let mut read = 0u64;
    while let Some(event) = reader.next_event() {
        match event.map_err(ReplayError::mcap(display, "footer and summary"))? {
            SummaryReadEvent::ReadRequest(n) => {
                let got = file.read(reader.insert(n)).map_err(io)?;
                read += got as u64;
                reader.notify_read(got);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = file.seek(to).map_err(io)?;
                reader.notify_seeked(pos);
            }
        }
    }
    let summary = reader
        .finish()
        .ok_or_else(|| unfinished("the footer points at no summary section"))?;
    Ok((summary, read))
}

impl Log {
    /// Opens a slope log: reads the footer and summary (no scan of the
    /// file), the scene and the metadata, and checks that the file is a slope
    /// log of a schema version this build reads.
    /// Damaged logs are refused unless the process allows them
    /// ([`super::set_allow_damaged`]); [`Log::open_with`] decides per call.
    pub fn open(path: impl AsRef<Path>) -> Result<Log, ReplayError> {
        Self::open_with(
            path,
            &OpenOptions {
                allow_damaged: integrity::allow_damaged(),
            },
        )
    }

    /// [`Log::open`] with explicit options.
    pub fn open_with(path: impl AsRef<Path>, opts: &OpenOptions) -> Result<Log, ReplayError> {
        let path = path.as_ref().to_path_buf();
        let display = path.display().to_string();
        let io = ReplayError::io(&display);
        let mut file = File::open(&path).map_err(io)?;
        let file_size = file.metadata().map_err(ReplayError::io(&display))?.len();
        check_magics(&mut file, &display, file_size)?;
        let allow = opts.allow_damaged;
        let sections = integrity::check_sections(&mut file, &display, file_size)?;
        if let Some(part) = sections.summary_fault {
            return Err(ReplayError::DamagedLog {
                path: display,
                part: Box::new(part),
                allow: "; --allow-damaged cannot help: the index of the chunks is in the damaged summary",
            });
        }
        let (mut summary, mut summary_bytes) = read_summary(&mut file, &display, file_size)?;
        let mut counts = summary
            .stats
            .as_ref()
            .map(|s| s.channel_message_counts.clone())
            .unwrap_or_default();
        let mut damage = Vec::new();
        let mut trust_metadata = true;
        if sections.data_fault.is_some() || !sections.data_crc_present {
            // Find which chunks are damaged: the refusal names them, and a
            // damaged read leaves them out.
            let verdicts = integrity::check_chunks(&mut file, &display, file_size, &summary)?;
            let mut kept = Vec::new();
            counts.clear();
            for (ci, verdict) in summary.chunk_indexes.drain(..).zip(verdicts) {
                match verdict {
                    Ok(c) => {
                        for (ch, n) in c {
                            *counts.entry(ch).or_default() += n;
                        }
                        kept.push(ci);
                    }
                    Err(part) => damage.push(part),
                }
            }
            summary.chunk_indexes = kept;
            if damage.is_empty() {
                if let Some(part) = sections.data_fault {
                    // Only records outside the chunks can be damaged, the
                    // run metadata among them.
                    trust_metadata = false;
                    damage.push(part);
                }
            }
        }
        if let Some(part) = damage.first() {
            if !allow {
                return Err(ReplayError::DamagedLog {
                    path: display,
                    part: Box::new(part.clone()),
                    allow: ", and --allow-damaged reads only the intact parts",
                });
            }
            for p in &damage {
                eprintln!("warning: {display} is damaged: skipped {p}");
            }
            if !trust_metadata {
                eprintln!(
                    "warning: {display}: the run metadata is not read (it may be the damaged part)"
                );
            }
        }
        let mut topics: Vec<TopicInfo> = summary
            .channels
            .values()
            .map(|c| TopicInfo {
                name: c.topic.clone(),
                topic: Topic::from_mcap_name(&c.topic),
                schema_name: c
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                message_count: counts.get(&c.id).copied().unwrap_or(0),
                channel_id: c.id,
            })
            .collect();
        topics.sort_by(|a, b| {
            (a.topic.is_none(), a.topic, &a.name).cmp(&(b.topic.is_none(), b.topic, &b.name))
        });
        let listing = || {
            if topics.is_empty() {
                "none".to_string()
            } else {
                topics
                    .iter()
                    .map(|t| format!("{} ({})", t.name, t.schema_name))
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        let not_slope = |reason: String| ReplayError::NotSlopeLog {
            path: display.clone(),
            reason,
            topics: listing(),
        };
        let mut channel_topics = HashMap::new();
        for t in &topics {
            let Some(topic) = t.topic else { continue };
            let encoding = summary.channels[&t.channel_id]
                .schema
                .as_ref()
                .map(|s| s.encoding.as_str());
            if t.schema_name != topic.schema_name() || encoding != Some("protobuf") {
                return Err(not_slope(format!(
                    "topic {} has schema `{}` ({}), expected `{}` (protobuf)",
                    t.name,
                    t.schema_name,
                    encoding.unwrap_or("no schema"),
                    topic.schema_name()
                )));
            }
            channel_topics.insert(t.channel_id, topic);
        }
        if !topics
            .iter()
            .any(|t| t.topic == Some(Topic::Scene) && t.message_count > 0)
        {
            return Err(not_slope("it has no /dem/scene message".into()));
        }

        let mut metadata = BTreeMap::new();
        let trusted = if trust_metadata {
            &summary.metadata_indexes[..]
        } else {
            &[]
        };
        for idx in trusted {
            let (bytes, body) = read_record(&mut file, &display, idx.offset, Some(idx.length))?;
            summary_bytes += bytes;
            super::lengths::check_record(op::METADATA, &body).map_err(|what| {
                ReplayError::Damaged {
                    path: display.clone(),
                    what,
                }
            })?;
            if let mcap::records::Record::Metadata(m) = mcap::parse_record(op::METADATA, &body)
                .map_err(ReplayError::mcap(&display, "metadata record"))?
            {
                metadata.insert(m.name, m.metadata);
            }
        }

        let chunks = summary
            .chunk_indexes
            .iter()
            .filter_map(|c| {
                let meta = ChunkMeta {
                    start: c.chunk_start_offset,
                    compression: c.compression.clone(),
                    uncompressed_size: c.uncompressed_size,
                };
                c.compressed_data_offset().ok().map(|at| (at, meta))
            })
            .collect();
        let mut log = Log {
            chunks: Arc::new(chunks),
            path,
            display,
            file_size,
            summary: Arc::new(summary),
            summary_bytes,
            scene: pb::Scene::default(),
            topics,
            channel_topics,
            metadata,
            damage,
        };
        let mut scenes = log.messages(Window::ALL, &[Topic::Scene])?;
        let scene = match scenes.next() {
            Some(Ok(Record::Scene(s))) => s,
            Some(Err(e)) => return Err(e),
            _ if !log.damage.is_empty() => {
                return Err(ReplayError::DamagedLog {
                    path: log.display.clone(),
                    part: Box::new(log.damage[0].clone()),
                    allow: ", which rebuilds the scene from a checkpoint: the damaged part holds the scene, without which the log cannot be read",
                })
            }
            _ => {
                return Err(not_slope_after(
                    &log,
                    "its /dem/scene topic holds no message",
                ))
            }
        };
        log.summary_bytes += scenes.bytes_read();
        if scene.schema_version > SCHEMA_VERSION {
            return Err(ReplayError::NewerSchema {
                path: log.display.clone(),
                found: scene.schema_version,
                supported: SCHEMA_VERSION,
                code: CODE_VERSION,
            });
        }
        log.scene = scene;
        Ok(log)
    }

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

    /// The messages of `topics` with log time in `window`, in log-time order
    /// (messages of equal time in file order). Only the chunks that hold
    /// such messages are read.
    pub fn messages(&self, window: Window, topics: &[Topic]) -> Result<Messages, ReplayError> {
        self.check_window(window)?;
        let opts = IndexedReaderOptions::new()
            .starting_at(window.start_ns)
            .ending_before(window.end_ns)
            .include_topics(topics.iter().map(|t| t.name()));
        let reader = IndexedReader::new_with_options(&self.summary, opts)
            .map_err(ReplayError::mcap(&self.display, "chunk index"))?;
        let file = File::open(&self.path).map_err(ReplayError::io(&self.display))?;
        Ok(Messages {
            file,
            path: self.display.clone(),
            summary: self.summary.clone(),
            bond_key: None,
            expand_bonds: true,
            reader,
            channel_topics: self.channel_topics.clone(),
            bond_model: self.scene.bonds,
            check_crcs: false,
            chunks: self.chunks.clone(),
            buf: Vec::new(),
            bytes_read: 0,
            chunks_read: 0,
            done: false,
        })
    }

    /// The joined frames (particles with the contacts, bonds, plate and
    /// stats of the same step) in `window`. Steps without a particle frame
    /// (e.g. cut by the window edge in a recovered log) are skipped.
    pub fn frames(&self, window: Window) -> Result<Frames, ReplayError> {
        if self.message_count(Topic::Particles) == 0 {
            return Err(self.missing(Topic::Particles));
        }
        let topics = [
            Topic::Particles,
            Topic::Contacts,
            Topic::Bonds,
            Topic::Plate,
            Topic::Stats,
        ];
        Ok(Frames {
            inner: self.messages(window, &topics)?,
            pending: None,
        })
    }

    fn missing(&self, topic: Topic) -> ReplayError {
        ReplayError::MissingTopic {
            path: self.display.clone(),
            topic: topic.name(),
            short: topic.short_name(),
            recorded: self.recorded(),
        }
    }

    /// The log times (ns, ascending) of every message on `topic`, from the
    /// message indexes: no chunk is decompressed.
    pub fn frame_times(&self, topic: Topic) -> Result<Vec<u64>, ReplayError> {
        let ids: Vec<u16> = self
            .channel_topics
            .iter()
            .filter(|(_, t)| **t == topic)
            .map(|(id, _)| *id)
            .collect();
        let mut file = File::open(&self.path).map_err(ReplayError::io(&self.display))?;
        let mut times = Vec::new();
        for chunk in &self.summary.chunk_indexes {
            for id in &ids {
                let Some(&offset) = chunk.message_index_offsets.get(id) else {
                    continue;
                };
                let (_, body) = read_record(&mut file, &self.display, offset, None)?;
                super::lengths::check_record(op::MESSAGE_INDEX, &body).map_err(|what| {
                    ReplayError::Damaged {
                        path: self.display.clone(),
                        what,
                    }
                })?;
                match mcap::parse_record(op::MESSAGE_INDEX, &body) {
                    Ok(mcap::records::Record::MessageIndex(MessageIndex { records, .. })) => {
                        times.extend(records.iter().map(|e| e.log_time))
                    }
                    Ok(_) => {}
                    Err(e) => return Err(ReplayError::mcap(&self.display, "message index")(e)),
                }
            }
        }
        times.sort_unstable();
        let counted = self.message_count(topic);
        if times.len() as u64 != counted {
            return Err(ReplayError::Damaged {
                path: self.display.clone(),
                what: format!(
                    "the message indexes list {} {} messages, the statistics {counted}",
                    times.len(),
                    topic.name()
                ),
            });
        }
        Ok(times)
    }

    /// The message on `topic` whose log time is nearest to `time_s` (the
    /// earlier one on a tie); `None` if the topic has no messages.
    pub fn nearest_frame(&self, topic: Topic, time_s: f64) -> Result<Option<Record>, ReplayError> {
        let times = self.frame_times(topic)?;
        let t = crate::record::time_to_ns(time_s.max(0.0)).unwrap_or(u64::MAX);
        let i = times.partition_point(|&x| x < t);
        let best = match (i.checked_sub(1).map(|j| times[j]), times.get(i).copied()) {
            (Some(a), Some(b)) => Some(if t - a <= b - t { a } else { b }),
            (a, b) => a.or(b),
        };
        let Some(at) = best else { return Ok(None) };
        let mut it = self.messages(
            Window {
                start_ns: at,
                end_ns: at + 1,
            },
            &[topic],
        )?;
        it.next().transpose()
    }
}

fn not_slope_after(log: &Log, reason: &str) -> ReplayError {
    ReplayError::NotSlopeLog {
        path: log.display.clone(),
        reason: reason.to_string(),
        topics: log
            .topics
            .iter()
            .map(|t| t.name.clone())
            .collect::<Vec<_>>()
            .join(", "),
    }
}

/// Reads one record at `offset` (opcode, length, body); returns the bytes
/// read and the body. `length`, when known, is the whole record's length.
fn read_record(
    file: &mut File,
    display: &str,
    offset: u64,
    length: Option<u64>,
) -> Result<(u64, Vec<u8>), ReplayError> {
    let io = |e| ReplayError::Io {
        path: display.to_string(),
        source: e,
    };
    file.seek(SeekFrom::Start(offset)).map_err(io)?;
    let mut head = [0u8; 9];
    file.read_exact(&mut head).map_err(io)?;
    let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or_default());
    let size = file.metadata().map_err(io)?.len();
    let end = offset.checked_add(9).and_then(|o| o.checked_add(len));
    if length.is_some_and(|l| Some(l) != len.checked_add(9)) || end.is_none_or(|e| e > size) {
        return Err(ReplayError::mcap(
            display,
            &format!("record at byte {offset}"),
        )(mcap::McapError::BadIndex));
    }
    let mut body = vec![0u8; len as usize];
    file.read_exact(&mut body).map_err(io)?;
    Ok((9 + len, body))
}

/// Messages of a window, decoded, in log-time order (see [`Log::messages`]).
pub struct Messages {
    file: File,
    path: String,
    summary: Arc<Summary>,
    /// The last bond key frame seen or looked up: step, pairs.
    bond_key: Option<(u64, Vec<u32>, Vec<u32>)>,
    /// Fill in the pairs of bond frames from their key frame (off only for the key lookup).
    expand_bonds: bool,
    reader: IndexedReader,
    channel_topics: HashMap<u16, Topic>,
    /// To derive the bond ratios the writer omitted.
    bond_model: Option<pb::BondModel>,
    check_crcs: bool,
    chunks: Arc<HashMap<u64, ChunkMeta>>,
    buf: Vec<u8>,
    bytes_read: u64,
    chunks_read: u64,
    done: bool,
}

impl Messages {
    /// Also checks the CRC of every chunk as it is read (decompressing it a
    /// second time); a mismatch is a [`ReplayError::Crc`]. Off by default:
    /// [`Log::open`] has checked the CRCs of the whole file; this is for a
    /// file that may change under the reader.
    pub fn with_crc_check(mut self) -> Self {
        self.check_crcs = true;
        self
    }

    fn check_chunk_crc(&mut self, offset: u64) -> Result<(), ReplayError> {
        let Some(meta) = self.chunks.get(&offset) else {
            return Err(ReplayError::mcap(
                &self.path,
                &format!("chunk data at byte {offset}"),
            )(mcap::McapError::BadIndex));
        };
        // The chunk header: start time, end time, uncompressed size (u64 each), then the CRC.
        let mut crc = [0u8; 4];
        let io = |e| ReplayError::Io {
            path: self.path.clone(),
            source: e,
        };
        self.file
            .seek(SeekFrom::Start(meta.start + 9 + 24))
            .map_err(io)?;
        self.file
            .read_exact(&mut crc)
            .map_err(|e| ReplayError::Io {
                path: self.path.clone(),
                source: e,
            })?;
        let saved = u32::from_le_bytes(crc);
        if saved == 0 {
            return Ok(());
        }
        let computed = match meta.compression.as_str() {
            "zstd" => zstd::bulk::decompress(&self.buf, meta.uncompressed_size as usize)
                .map(|d| crc32fast::hash(&d))
                .unwrap_or(0),
            _ => crc32fast::hash(&self.buf),
        };
        if computed != saved {
            return Err(ReplayError::Crc {
                path: self.path.clone(),
                what: format!("the chunk at byte {}", meta.start),
                saved,
                computed,
            });
        }
        Ok(())
    }

    /// Bytes read from the file so far (chunk records).
    pub fn bytes_read(&self) -> u64 {
        self.bytes_read
    }

    /// Chunks read from the file so far.
    pub fn chunks_read(&self) -> u64 {
        self.chunks_read
    }

    /// The next message with its MCAP log time in ns.
    pub fn next_stamped(&mut self) -> Option<Result<(u64, Record), ReplayError>> {
        if self.done {
            return None;
        }
        let r = self.advance();
        if !matches!(r, Some(Ok(_))) {
            self.done = true;
        }
        r
    }

    fn advance(&mut self) -> Option<Result<(u64, Record), ReplayError>> {
        loop {
            let event = match self.reader.next_event()? {
                Ok(e) => e,
                Err(e) => return Some(Err(ReplayError::mcap(&self.path, "chunk")(e))),
            };
            match event {
                IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    // The chunk index gives the length: check it against the
                    // file before allocating it (a damaged index can claim any).
                    let size = self.file.metadata().map(|m| m.len()).unwrap_or(0);
                    let left = size.saturating_sub(offset);
                    if length as u64 > left {
                        return Some(Err(ReplayError::Damaged {
                            path: self.path.clone(),
                            what: format!("a chunk index claims {length} bytes at byte {offset}, but only {left} remain in the file"),
                        }));
                    }
                    self.buf.resize(length, 0);
                    let read = self
                        .file
                        .seek(SeekFrom::Start(offset))
                        .and_then(|_| self.file.read_exact(&mut self.buf));
                    if let Err(e) = read {
                        return Some(Err(ReplayError::Io {
                            path: self.path.clone(),
                            source: e,
                        }));
                    }
                    self.bytes_read += length as u64;
                    self.chunks_read += 1;
                    if self.check_crcs {
                        if let Err(e) = self.check_chunk_crc(offset) {
                            return Some(Err(e));
                        }
                    }
                    if let Err(e) = self.reader.insert_chunk_record_data(offset, &self.buf) {
                        return Some(Err(ReplayError::mcap(
                            &self.path,
                            &format!("chunk at byte {offset}"),
                        )(e)));
                    }
                }
                IndexedReadEvent::Message { header, data } => {
                    // Foreign channels are never requested, so this is one of ours.
                    let Some(&topic) = self.channel_topics.get(&header.channel_id) else {
                        continue;
                    };
                    let mut decoded = Record::decode(topic, data);
                    if let (Ok(Record::Bonds(f)), true) = (&mut decoded, self.expand_bonds) {
                        if let Err(e) = self.expand_bond_frame(f) {
                            return Some(Err(e));
                        }
                    }
                    if let (Ok(Record::Bonds(f)), Some(model)) = (&mut decoded, &self.bond_model) {
                        if crate::record::bond_ratios::ratios_omitted(f) {
                            crate::record::bond_ratios::fill_bond_ratios(model, f);
                        }
                    }
                    return Some(decoded.map(|r| (header.log_time, r)).map_err(|source| {
                        ReplayError::Decode {
                            path: self.path.clone(),
                            topic: topic.name(),
                            schema: topic.schema_name(),
                            log_time: header.log_time,
                            source,
                        }
                    }));
                }
            }
        }
    }
}

impl Messages {
    /// Fills in the pairs of a schema-v2 bond frame from its key frame (read
    /// from the log when this iterator has not passed it, e.g. in a window)
    /// and clears its bond-set fields.
    fn expand_bond_frame(&mut self, f: &mut pb::BondFrame) -> Result<(), ReplayError> {
        use crate::record::bond_set;
        if bond_set::is_key(f) {
            self.bond_key = Some((f.step, f.i.clone(), f.j.clone()));
        }
        if bond_set::needs_key(f) && self.bond_key.as_ref().map(|k| k.0) != Some(f.bond_set_step) {
            self.bond_key = Some(self.look_up_bond_key(f)?);
        }
        let (ki, kj) = match &self.bond_key {
            Some((_, i, j)) if bond_set::needs_key(f) => (i.as_slice(), j.as_slice()),
            _ => (&[][..], &[][..]),
        };
        bond_set::expand(f, ki, kj).map_err(|e| ReplayError::Damaged {
            path: self.path.clone(),
            what: e.to_string(),
        })
    }

    /// The key frame `f` refers to: the bond frame at its log time with its step.
    fn look_up_bond_key(
        &mut self,
        f: &pb::BondFrame,
    ) -> Result<(u64, Vec<u32>, Vec<u32>), ReplayError> {
        use crate::record::bond_set::BondSetError;
        let missing = || ReplayError::Damaged {
            path: self.path.clone(),
            what: BondSetError::MissingKey {
                step: f.step,
                key_step: f.bond_set_step,
            }
            .to_string(),
        };
        let at = crate::record::time_to_ns(f.bond_set_time).ok_or_else(missing)?;
        let opts = IndexedReaderOptions::new()
            .starting_at(at)
            .ending_before(at.saturating_add(1))
            .include_topics([Topic::Bonds.name()]);
        let reader = IndexedReader::new_with_options(&self.summary, opts)
            .map_err(ReplayError::mcap(&self.path, "chunk index"))?;
        let mut keys = Messages {
            file: self.file.try_clone().map_err(ReplayError::io(&self.path))?,
            path: self.path.clone(),
            summary: self.summary.clone(),
            bond_key: None,
            expand_bonds: false,
            reader,
            channel_topics: self.channel_topics.clone(),
            bond_model: None,
            check_crcs: self.check_crcs,
            chunks: self.chunks.clone(),
            buf: Vec::new(),
            bytes_read: 0,
            chunks_read: 0,
            done: false,
        };
        let mut found = None;
        for r in keys.by_ref() {
            if let Record::Bonds(k) = r? {
                if k.step == f.bond_set_step && crate::record::bond_set::is_key(&k) {
                    found = Some((k.step, k.i, k.j));
                    break;
                }
            }
        }
        self.bytes_read += keys.bytes_read;
        self.chunks_read += keys.chunks_read;
        found.ok_or_else(missing)
    }
}

impl Iterator for Messages {
    type Item = Result<Record, ReplayError>;
    fn next(&mut self) -> Option<Self::Item> {
        self.next_stamped().map(|r| r.map(|(_, rec)| rec))
    }
}

/// Joined frames of a window (see [`Log::frames`]).
pub struct Frames {
    inner: Messages,
    pending: Option<Record>,
}

impl Frames {
    /// Bytes read from the file so far.
    pub fn bytes_read(&self) -> u64 {
        self.inner.bytes_read()
    }
}

impl Iterator for Frames {
    type Item = Result<Frame, ReplayError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let first = match self.pending.take() {
                Some(r) => r,
                None => match self.inner.next()? {
                    Ok(r) => r,
                    Err(e) => return Some(Err(e)),
                },
            };
            let (step, time) = (first.step(), first.time());
            let mut parts = vec![first];
            loop {
                match self.inner.next() {
                    None => break,
                    Some(Err(e)) => return Some(Err(e)),
                    Some(Ok(r)) if r.step() == step => parts.push(r),
                    Some(Ok(r)) => {
                        self.pending = Some(r);
                        break;
                    }
                }
            }
            let (mut particles, mut contacts, mut bonds, mut plate, mut stats) =
                (None, None, None, None, None);
            for p in parts {
                match p {
                    Record::Particles(m) => particles = Some(m),
                    Record::Contacts(m) => contacts = Some(m),
                    Record::Bonds(m) => bonds = Some(m),
                    Record::Plate(m) => plate = Some(m),
                    Record::Stats(m) => stats = Some(m),
                    _ => {}
                }
            }
            if let Some(particles) = particles {
                return Some(Ok(Frame {
                    step,
                    time,
                    particles,
                    contacts,
                    bonds,
                    plate,
                    stats,
                }));
            }
        }
    }
}

/// The summary of the log at `path` when its footer and summary are intact
/// (CRC checked), whatever the state of its data section.
pub(crate) fn intact_summary(path: &Path) -> Option<Summary> {
    let display = path.display().to_string();
    let mut file = File::open(path).ok()?;
    let size = file.metadata().ok()?.len();
    check_magics(&mut file, &display, size).ok()?;
    let sections = integrity::check_sections(&mut file, &display, size).ok()?;
    if sections.summary_fault.is_some() {
        return None;
    }
    read_summary(&mut file, &display, size).ok().map(|s| s.0)
}

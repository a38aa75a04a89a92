//! Opening a log: the magics, the summary (length fields checked before the
//! MCAP reader parses it), the damaged chunks, the topics, the metadata and
//! the scene.

use super::{ChunkMeta, Log, OpenOptions, TopicInfo, Window};
use crate::record::{pb, Record, Topic, CODE_VERSION, SCHEMA_VERSION};
use crate::replay::integrity::{self, DamagedPart};
use crate::replay::ReplayError;
use mcap::records::op;
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader};
use mcap::Summary;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::Path;
use std::sync::Arc;

/// Checks the length fields of the summary section's records before the
/// MCAP reader parses them (see [`crate::replay::lengths`]).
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
    crate::replay::lengths::check_section(&section).map_err(|what| ReplayError::Damaged {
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
    let io = |e| ReplayError::read(display, e);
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
    /// ([`crate::replay::set_allow_damaged`]); [`Log::open_with`] decides per call.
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
        let sections = integrity::check_sections(&mut file, &display, file_size)?;
        if let Some(part) = sections.summary_fault {
            return Err(ReplayError::DamagedLog {
                path: display,
                part: Box::new(part),
                allow: "; --allow-damaged cannot help: the index of the chunks is in the damaged summary",
            });
        }
        let (mut summary, mut summary_bytes) = read_summary(&mut file, &display, file_size)?;
        let found = find_damage(&mut file, &display, file_size, sections, &mut summary)?;
        refuse_or_warn(&display, &found, opts.allow_damaged)?;
        let topics = topic_table(&summary, &found.counts);
        let channel_topics = slope_topics(&display, &summary, &topics)?;
        let trusted = if found.trust_metadata {
            &summary.metadata_indexes[..]
        } else {
            &[]
        };
        let (metadata, bytes) = read_metadata(&mut file, &display, trusted)?;
        summary_bytes += bytes;
        let mut log = Log {
            chunks: Arc::new(chunk_table(&summary)),
            path,
            display,
            file_size,
            summary: Arc::new(summary),
            summary_bytes,
            scene: pb::Scene::default(),
            topics,
            channel_topics,
            metadata,
            damage: found.damage,
        };
        log.scene = read_scene(&mut log)?;
        Ok(log)
    }
}

/// What the chunk CRCs say, and the message counts of the chunks kept.
struct Damage {
    damage: Vec<DamagedPart>,
    trust_metadata: bool,
    counts: BTreeMap<u16, u64>,
}

/// Finds which chunks are damaged when a section CRC fails or is absent: the
/// refusal names them, and a damaged read leaves them out of `summary`.
fn find_damage(
    file: &mut File,
    display: &str,
    file_size: u64,
    sections: integrity::Sections,
    summary: &mut Summary,
) -> Result<Damage, ReplayError> {
    let mut counts = summary
        .stats
        .as_ref()
        .map(|s| s.channel_message_counts.clone())
        .unwrap_or_default();
    let mut damage = Vec::new();
    let mut trust_metadata = true;
    if sections.data_fault.is_some() || !sections.data_crc_present {
        let verdicts = integrity::check_chunks(file, display, file_size, summary)?;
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
    Ok(Damage {
        damage,
        trust_metadata,
        counts,
    })
}

/// Refuses a damaged log unless `allow`, and then warns of each skipped part.
fn refuse_or_warn(display: &str, found: &Damage, allow: bool) -> Result<(), ReplayError> {
    let Some(part) = found.damage.first() else {
        return Ok(());
    };
    if !allow {
        return Err(ReplayError::DamagedLog {
            path: display.to_string(),
            part: Box::new(part.clone()),
            allow: ", and --allow-damaged reads only the intact parts",
        });
    }
    for p in &found.damage {
        eprintln!("warning: {display} is damaged: skipped {p}");
    }
    if !found.trust_metadata {
        eprintln!("warning: {display}: the run metadata is not read (it may be the damaged part)");
    }
    Ok(())
}

/// The log's topics, slope's in [`Topic`] order first, then the rest by name.
fn topic_table(summary: &Summary, counts: &BTreeMap<u16, u64>) -> Vec<TopicInfo> {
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
    topics
}

/// Checks that the log is a slope log (each slope topic with its protobuf
/// schema, a scene message present); the channel of each slope topic.
fn slope_topics(
    display: &str,
    summary: &Summary,
    topics: &[TopicInfo],
) -> Result<HashMap<u16, Topic>, ReplayError> {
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
        path: display.to_string(),
        reason,
        topics: listing(),
    };
    let mut channel_topics = HashMap::new();
    for t in topics {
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
    Ok(channel_topics)
}

/// The metadata records at `indexes`, and the bytes read for them.
type Metadata = BTreeMap<String, BTreeMap<String, String>>;
fn read_metadata(
    file: &mut File,
    display: &str,
    indexes: &[mcap::records::MetadataIndex],
) -> Result<(Metadata, u64), ReplayError> {
    let mut metadata = BTreeMap::new();
    let mut read = 0;
    for idx in indexes {
        let (bytes, body) = read_record(file, display, idx.offset, Some(idx.length))?;
        read += bytes;
        crate::replay::lengths::check_record(op::METADATA, &body).map_err(|what| {
            ReplayError::Damaged {
                path: display.to_string(),
                what,
            }
        })?;
        if let mcap::records::Record::Metadata(m) = mcap::parse_record(op::METADATA, &body)
            .map_err(ReplayError::mcap(display, "metadata record"))?
        {
            metadata.insert(m.name, m.metadata);
        }
    }
    Ok((metadata, read))
}

/// Where each chunk's compressed data starts, and how to read it.
fn chunk_table(summary: &Summary) -> HashMap<u64, ChunkMeta> {
    summary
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
        .collect()
}

/// The log's first scene message, which a log must hold in a schema version
/// this build reads.
fn read_scene(log: &mut Log) -> Result<pb::Scene, ReplayError> {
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
                log,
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
    Ok(scene)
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
pub(super) fn read_record(
    file: &mut File,
    display: &str,
    offset: u64,
    length: Option<u64>,
) -> Result<(u64, Vec<u8>), ReplayError> {
    let io = |e| ReplayError::read(display, e);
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

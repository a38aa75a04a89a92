//! `recover`: rebuilds a truncated, unfinished or damaged log from its
//! intact chunks into a valid, finished MCAP with run status `recovered`.
//! A damaged chunk is skipped and the pass goes on after it; the time spans
//! lost are reported and recorded in a [`DAMAGE_METADATA`] record, so that
//! `verify` never passes the result as clean. A lost scene is rebuilt from
//! the last intact checkpoint by the [`SceneRebuild`] the caller hands in
//! (the engine's, which restores a world, is in `runs::recover`).

use super::scan::{scan, ChunkFound, Place, ScanEnd, Stop, StopKind, Visitor};
use super::ReplayError;
use crate::record::{pb, Record, RunOutcome, RunStatus, Topic, RUN_METADATA};
use mcap::records::{MessageHeader, Metadata, Record as McapRecord};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// Builds the `/dem/scene` message of a run from one of its checkpoints,
/// for a run that started at the given time (s), or says why it cannot:
/// what [`recover`] writes for a log whose scene was lost.
pub type SceneRebuild<'a> = &'a dyn Fn(&pb::Checkpoint, f64) -> Result<pb::Scene, String>;

/// Name of the metadata record of a log rebuilt from a damaged one: `source`
/// (the input), `lost` (the parts skipped, with their log-time spans).
pub const DAMAGE_METADATA: &str = "slope.damage";

/// The damage of a summary or footer, which the copy rebuilds from the data.
const SUMMARY_REBUILT: &str =
    "the summary section or footer is damaged (rebuilt from the data; no message lost)";

/// A part of the input that `recover` could not keep.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct LostPart {
    /// File offset of the damaged chunk.
    pub offset: u64,
    /// Why it was skipped.
    pub reason: String,
    /// Last log time saved before it and first saved after it, ns: the
    /// messages lost lie strictly between (`None` at an end of the log).
    pub between_ns: (Option<u64>, Option<u64>),
    /// The log-time span of its messages by the input's (intact) chunk index, ns.
    pub span_ns: Option<(u64, u64)>,
}

impl std::fmt::Display for LostPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let s = |t: Option<u64>| match t {
            Some(ns) => format!("{:.6} s", crate::record::ns_to_time(ns)),
            None => "an end of the log".into(),
        };
        match (self.span_ns, self.between_ns) {
            (None, (None, None)) => return write!(f, "{}", self.reason),
            (Some((a, b)), _) => write!(f, "log time {} .. {}", s(Some(a)), s(Some(b)))?,
            (None, (a, b)) => write!(f, "log time between {} and {}", s(a), s(b))?,
        }
        write!(f, " (chunk at byte {}: {})", self.offset, self.reason)
    }
}

/// What `recover` saved.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct RecoverReport {
    /// Messages saved.
    pub messages: u64,
    /// Complete chunks read.
    pub chunks: u64,
    /// Messages saved per topic.
    pub topics: BTreeMap<String, u64>,
    /// First and last log time saved, ns.
    pub log_time: Option<(u64, u64)>,
    /// Bytes of the input that were usable (up to the first bad record).
    pub bytes_used: u64,
    /// Input size.
    pub input_size: u64,
    /// Why the read stopped before the end (`None` if the input was whole).
    pub stopped: Option<String>,
    /// Damaged chunks skipped, with the time spans lost.
    pub lost: Vec<LostPart>,
    /// Where the scene came from when its own chunk was lost.
    pub scene_rebuilt_from: Option<String>,
}

impl std::fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let span = match self.log_time {
            Some((a, b)) => format!(
                "log time {:.6} s .. {:.6} s",
                a as f64 * 1e-9,
                b as f64 * 1e-9
            ),
            None => "no messages".into(),
        };
        writeln!(
            f,
            "saved {} messages from {} complete chunks, {span}",
            self.messages, self.chunks
        )?;
        for (t, n) in &self.topics {
            writeln!(f, "  {t:<18} {n:>8}")?;
        }
        for l in &self.lost {
            writeln!(f, "lost {l}")?;
        }
        if let Some(from) = &self.scene_rebuilt_from {
            writeln!(
                f,
                "the scene's chunk was lost; the scene was rebuilt from {from}"
            )?;
        }
        match &self.stopped {
            Some(why) => write!(
                f,
                "used {} of {} bytes; stopped: {why}",
                self.bytes_used, self.input_size
            ),
            None if !self.lost.is_empty() => write!(
                f,
                "read all {} bytes of the input; {} damaged part(s) lost (above)",
                self.input_size,
                self.lost.len()
            ),
            None => write!(f, "the input was complete ({} bytes)", self.input_size),
        }
    }
}

struct Copy<W: std::io::Write + std::io::Seek> {
    out: mcap::Writer<W>,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    schema_map: HashMap<u16, u16>,
    channels: HashMap<u16, mcap::records::Channel>,
    channel_map: HashMap<u16, u16>,
    run_metadata: Option<BTreeMap<String, String>>,
    other_metadata: Vec<Metadata>,
    report: RecoverReport,
    error: Option<mcap::McapError>,
    /// Offset and first and last log time of every chunk kept.
    kept: Vec<(u64, Option<(u64, u64)>)>,
    /// The last checkpoint message saved.
    last_checkpoint: Option<Vec<u8>>,
}

impl<W: std::io::Write + std::io::Seek> Copy<W> {
    fn channel(&mut self, id: u16) -> Result<Option<u16>, mcap::McapError> {
        if let Some(&out) = self.channel_map.get(&id) {
            return Ok(Some(out));
        }
        let Some(c) = self.channels.get(&id).cloned() else {
            return Ok(None);
        };
        let schema = match self.schema_map.get(&c.schema_id) {
            Some(&s) => s,
            None => match self.schemas.get(&c.schema_id) {
                Some((name, encoding, data)) => {
                    let s = self.out.add_schema(name, encoding, data)?;
                    self.schema_map.insert(c.schema_id, s);
                    s
                }
                None => 0,
            },
        };
        let out = self
            .out
            .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)?;
        self.channel_map.insert(id, out);
        Ok(Some(out))
    }

    fn message(&mut self, header: &MessageHeader, data: &[u8]) -> Result<(), mcap::McapError> {
        let Some(channel_id) = self.channel(header.channel_id)? else {
            return Ok(());
        };
        self.out.write_to_known_channel(
            &MessageHeader {
                channel_id,
                ..*header
            },
            data,
        )?;
        let r = &mut self.report;
        r.messages += 1;
        let topic = self.channels[&header.channel_id].topic.clone();
        if topic == Topic::Checkpoint.name() {
            self.last_checkpoint = Some(data.to_vec());
        }
        if let Some((_, span)) = self.kept.last_mut() {
            let t = header.log_time;
            *span = Some(span.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        }
        *r.topics.entry(topic).or_default() += 1;
        let t = header.log_time;
        r.log_time = Some(r.log_time.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        Ok(())
    }
}

impl<W: std::io::Write + std::io::Seek> Visitor for Copy<W> {
    fn chunk(&mut self, c: &ChunkFound) {
        self.report.chunks += 1;
        self.kept.push((c.offset, None));
    }
    fn record(&mut self, place: Place, rec: &McapRecord<'_>) {
        if self.error.is_some() || matches!(place, Place::Summary(_)) {
            return;
        }
        let result = match rec {
            McapRecord::Schema { header, data } => {
                self.schemas.insert(
                    header.id,
                    (header.name.clone(), header.encoding.clone(), data.to_vec()),
                );
                Ok(())
            }
            McapRecord::Channel(c) => {
                self.channels.insert(c.id, c.clone());
                Ok(())
            }
            McapRecord::Message { header, data } => self.message(header, data),
            McapRecord::Metadata(m) if m.name == RUN_METADATA => {
                self.run_metadata = Some(m.metadata.clone());
                Ok(())
            }
            McapRecord::Metadata(m) => {
                self.other_metadata.push(m.clone());
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.error = Some(e);
        }
    }
}

/// Rebuilds the log at `input` into `output` from its intact chunks: reads
/// linearly with CRC checks, skips each damaged chunk whose framing is sound
/// and goes on after it, stops at a record it cannot frame, and writes a
/// finished log with run status `recovered` (the original status, if there
/// was one, is kept as `original_status`). Nothing is written when nothing
/// readable could be saved.
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
    rebuild: SceneRebuild,
) -> Result<RecoverReport, ReplayError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let in_display = input.display().to_string();
    let input_size = std::fs::metadata(input)
        .map_err(ReplayError::io(&in_display))?
        .len();
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(ReplayError::SameFile { path: in_display });
        }
    }
    // Written beside the output and renamed at the end, so a failure leaves
    // no file behind.
    let mut partial = output.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    let result = recover_into(input, &in_display, input_size, &partial, rebuild);
    match result {
        Ok(report) => {
            std::fs::rename(&partial, output)
                .map_err(ReplayError::io(&output.display().to_string()))?;
            Ok(report)
        }
        Err(e) => {
            let _ = std::fs::remove_file(&partial);
            Err(e)
        }
    }
}

fn recover_into(
    input: &Path,
    in_display: &str,
    input_size: u64,
    output: &Path,
    rebuild: SceneRebuild,
) -> Result<RecoverReport, ReplayError> {
    let out_display = output.display().to_string();
    let write_err = |source| ReplayError::Write {
        path: out_display.clone(),
        source,
    };
    // An intact summary knows every schema and channel (also those of a lost
    // chunk) and the time span of every chunk.
    let summary = super::log::intact_summary(input);
    // A file that ends with the magic was finished: whatever stops the pass
    // early, or a summary that fails its check, is damage, not a cut.
    let finished = ends_with_magic(input);
    let file = File::create(output).map_err(ReplayError::io(&out_display))?;
    let out = crate::record::copy_write_options()
        .create(BufWriter::new(file))
        .map_err(write_err)?;
    let mut copy = Copy::new(out, input_size, summary.as_ref());
    let end = scan(in_display, true, &mut copy)?;
    if let Some(e) = copy.error.take() {
        return Err(write_err(e));
    }
    copy.report.lost = lost_parts(&end.damaged, &copy.kept, summary.as_ref());
    note_unlisted_loss(&mut copy, &end, finished && summary.is_none(), finished);
    if !copy.report.topics.contains_key(Topic::Scene.name()) {
        rebuild_scene(&mut copy, summary.as_ref(), rebuild).map_err(|why| {
            ReplayError::NothingSaved {
                path: in_display.to_string(),
                why,
            }
        })?;
    }
    copy.report.bytes_used = match &end.stop {
        Some(s) => s.offset,
        None => input_size,
    };
    copy.report.stopped = stop_reason(end.stop, end.footer);
    let meta = recovered_status(&mut copy, in_display);
    let mut out = write_trailing_metadata(
        copy.out,
        &copy.other_metadata,
        &copy.report,
        in_display,
        meta,
    )
    .map_err(write_err)?;
    out.finish().map_err(write_err)?;
    let mut inner = out.into_inner();
    std::io::Write::flush(&mut inner).map_err(ReplayError::io(&out_display))?;
    Ok(copy.report)
}

impl<W: std::io::Write + std::io::Seek> Copy<W> {
    /// A copy into `out` that knows the schemas and channels of `summary`.
    fn new(out: mcap::Writer<W>, input_size: u64, summary: Option<&mcap::Summary>) -> Self {
        let mut copy = Copy {
            out,
            schemas: HashMap::new(),
            schema_map: HashMap::new(),
            channels: HashMap::new(),
            channel_map: HashMap::new(),
            run_metadata: None,
            other_metadata: Vec::new(),
            report: RecoverReport {
                input_size,
                ..Default::default()
            },
            error: None,
            kept: Vec::new(),
            last_checkpoint: None,
        };
        if let Some(s) = summary {
            for (id, sc) in &s.schemas {
                copy.schemas.insert(
                    *id,
                    (sc.name.clone(), sc.encoding.clone(), sc.data.to_vec()),
                );
            }
            for (id, c) in &s.channels {
                let c = mcap::records::Channel {
                    id: c.id,
                    schema_id: c.schema.as_ref().map(|s| s.id).unwrap_or(0),
                    topic: c.topic.clone(),
                    message_encoding: c.message_encoding.clone(),
                    metadata: c.metadata.clone(),
                };
                copy.channels.insert(*id, c);
            }
        }
        copy
    }
}

/// Adds to `lost` what the damaged chunks do not list: the damage a failing
/// data-section CRC alone reveals, the summary (rebuilt), and the tail past
/// a record the pass could not frame. `summary_lost`: the file was finished
/// but its summary is unreadable.
fn note_unlisted_loss<W: std::io::Write + std::io::Seek>(
    copy: &mut Copy<W>,
    end: &ScanEnd,
    summary_lost: bool,
    finished: bool,
) {
    let input_size = copy.report.input_size;
    let last_saved = copy.kept.iter().filter_map(|(_, s)| s.map(|s| s.1)).max();
    match &end.stop {
        // With chunks skipped, the data-section CRC must fail: they are listed.
        Some(s) if s.kind == StopKind::DataCrc && !end.damaged.is_empty() => {}
        Some(s) if s.kind == StopKind::DataCrc => copy.report.lost.push(LostPart {
            offset: 0,
            reason: "the data-section CRC fails though every chunk checks out: a record outside the chunks (header, metadata or the CRC itself) is damaged, and the metadata copied may be wrong".into(),
            ..Default::default()
        }),
        // Past DataEnd: only the summary, which the copy rebuilds.
        Some(_) if end.data_end => copy.report.lost.push(LostPart {
            offset: input_size,
            reason: SUMMARY_REBUILT.into(),
            ..Default::default()
        }),
        Some(s) if finished || s.kind != StopKind::Truncated => copy.report.lost.push(LostPart {
            offset: s.offset,
            reason: format!("{}; nothing after it could be read", s.reason),
            between_ns: (last_saved, None),
            span_ns: None,
        }),
        _ => {}
    }
    if summary_lost && end.stop.is_none() && end.damaged.is_empty() {
        copy.report.lost.push(LostPart {
            offset: input_size,
            reason: SUMMARY_REBUILT.into(),
            ..Default::default()
        });
    }
}

/// Why the pass stopped, in words; `None` when it read the whole file or
/// only the data-section CRC failed (the damage is listed in `lost`).
fn stop_reason(stop: Option<Stop>, footer: bool) -> Option<String> {
    match stop {
        Some(s) if s.kind == StopKind::DataCrc => None,
        Some(s) if s.kind == StopKind::Truncated => Some(format!(
            "{} (a partial record: the file was cut or the writer killed)",
            s.reason
        )),
        Some(s) => Some(s.reason),
        None if !footer => Some("the file has no footer".into()),
        None => None,
    }
}

/// The copy's run status: `recovered`, the original's metadata kept (its
/// status as `original_status`), and where and how far it was recovered.
fn recovered_status<W: std::io::Write + std::io::Seek>(
    copy: &mut Copy<W>,
    in_display: &str,
) -> BTreeMap<String, String> {
    let mut meta = RunStatus::new(RunOutcome::Recovered).to_metadata();
    // Unknown after a crash (the original status was at the end of the file).
    meta.remove("steps");
    meta.remove("wall_time_s");
    if let Some(orig) = copy.run_metadata.take() {
        let original_status = orig.get("status").cloned().unwrap_or_default();
        for (k, v) in orig {
            meta.entry(k).or_insert(v);
        }
        meta.insert("original_status".into(), original_status);
    }
    meta.insert("recovered_from".into(), in_display.to_string());
    meta.insert(
        "recovered_messages".into(),
        copy.report.messages.to_string(),
    );
    if let Some(stop) = &copy.report.stopped {
        meta.insert("recovered_stop".into(), stop.clone());
    }
    meta
}

/// Writes the other metadata records, the record of what was lost (after
/// any such record of a log this one was itself rebuilt from) and the run
/// status `meta`.
fn write_trailing_metadata<W: std::io::Write + std::io::Seek>(
    mut out: mcap::Writer<W>,
    other_metadata: &[Metadata],
    report: &RecoverReport,
    in_display: &str,
    meta: BTreeMap<String, String>,
) -> Result<mcap::Writer<W>, mcap::McapError> {
    for m in other_metadata {
        if m.name != DAMAGE_METADATA {
            out.write_metadata(m)?;
        }
    }
    let mut lost: Vec<String> = report.lost.iter().map(|l| l.to_string()).collect();
    // A log rebuilt from one that was itself rebuilt from damage keeps that record.
    if let Some(prior) = other_metadata
        .iter()
        .find(|m| m.name == DAMAGE_METADATA)
        .and_then(|m| m.metadata.get("lost"))
    {
        lost.insert(0, prior.clone());
    }
    if let Some(from) = &report.scene_rebuilt_from {
        lost.push(format!(
            "the scene's chunk (the scene was rebuilt from {from})"
        ));
    }
    if !lost.is_empty() {
        out.write_metadata(&Metadata {
            name: DAMAGE_METADATA.into(),
            metadata: BTreeMap::from([
                ("source".into(), in_display.to_string()),
                ("lost".into(), lost.join("; ")),
            ]),
        })?;
    }
    out.write_metadata(&Metadata {
        name: RUN_METADATA.into(),
        metadata: meta,
    })?;
    Ok(out)
}

fn ends_with_magic(path: &Path) -> bool {
    use std::io::{Read, Seek, SeekFrom};
    let mut tail = [0u8; 8];
    File::open(path)
        .and_then(|mut f| {
            f.seek(SeekFrom::End(-8))?;
            f.read_exact(&mut tail)
        })
        .is_ok()
        && tail == mcap::MAGIC
}

/// The damaged chunks with the log times around them.
fn lost_parts(
    damaged: &[Stop],
    kept: &[(u64, Option<(u64, u64)>)],
    summary: Option<&mcap::Summary>,
) -> Vec<LostPart> {
    damaged
        .iter()
        .map(|d| {
            let before = kept
                .iter()
                .filter(|(at, _)| *at < d.offset)
                .filter_map(|(_, span)| span.map(|s| s.1))
                .max();
            let after = kept
                .iter()
                .filter(|(at, _)| *at > d.offset)
                .filter_map(|(_, span)| span.map(|s| s.0))
                .min();
            let span_ns = summary.and_then(|s| {
                s.chunk_indexes
                    .iter()
                    .find(|c| c.chunk_start_offset == d.offset)
                    .map(|c| (c.message_start_time, c.message_end_time))
            });
            let prefix = format!("chunk at byte {}", d.offset);
            let reason = d.reason.strip_prefix(&prefix).unwrap_or(&d.reason);
            LostPart {
                offset: d.offset,
                reason: reason.trim_start_matches([':', ' ']).to_string(),
                between_ns: (before, after),
                span_ns,
            }
        })
        .collect()
}

/// Writes a `/dem/scene` rebuilt by `rebuild` from the last checkpoint
/// saved, for a log whose scene chunk was lost.
fn rebuild_scene<W: std::io::Write + std::io::Seek>(
    copy: &mut Copy<W>,
    summary: Option<&mcap::Summary>,
    rebuild: SceneRebuild,
) -> Result<(), String> {
    let no_scene = "no /dem/scene message survived";
    let Some(bytes) = copy.last_checkpoint.take() else {
        return Err(format!(
            "{no_scene} and no intact checkpoint holds the scene to rebuild it from ({} other messages could be read, but a slope log without its scene cannot be read)",
            copy.report.messages
        ));
    };
    let ck = match Record::decode(Topic::Checkpoint, &bytes) {
        Ok(Record::Checkpoint(c)) => c,
        _ => {
            return Err(format!(
                "{no_scene} and the last checkpoint does not decode"
            ))
        }
    };
    // The run started at the first log time of the input, when its summary tells.
    let start_ns = summary
        .and_then(|s| s.stats.as_ref().map(|s| s.message_start_time))
        .or(copy.report.log_time.map(|t| t.0))
        .unwrap_or(0);
    let msg = rebuild(&ck, crate::record::ns_to_time(start_ns))
        .map_err(|e| format!("{no_scene} and {e}"))?;
    let channel = match copy
        .channels
        .values()
        .find(|c| c.topic == Topic::Scene.name())
        .map(|c| c.id)
    {
        Some(id) => copy.channel(id),
        None => copy
            .out
            .add_schema(
                Topic::Scene.schema_name(),
                "protobuf",
                crate::record::SLOPE_FDS,
            )
            .and_then(|s| {
                copy.out
                    .add_channel(s, Topic::Scene.name(), "protobuf", &BTreeMap::new())
            })
            .map(Some),
    }
    .map_err(|e| format!("cannot write the rebuilt scene: {e}"))?
    .ok_or_else(|| "cannot write the rebuilt scene: no channel".to_string())?;
    let mut data = Vec::new();
    Record::Scene(msg).encode(&mut data);
    copy.out
        .write_to_known_channel(
            &MessageHeader {
                channel_id: channel,
                sequence: 0,
                log_time: start_ns,
                publish_time: start_ns,
            },
            &data,
        )
        .map_err(|e| format!("cannot write the rebuilt scene: {e}"))?;
    copy.report.messages += 1;
    *copy
        .report
        .topics
        .entry(Topic::Scene.name().to_string())
        .or_default() += 1;
    copy.report.scene_rebuilt_from = Some(format!(
        "the checkpoint at step {} (t = {:.6} s)",
        ck.step, ck.time
    ));
    Ok(())
}

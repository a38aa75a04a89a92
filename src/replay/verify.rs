//! `verify`: a CRC-validated linear pass over a log, plus checks that the
//! summary (statistics, chunk and message indexes) describes what is in the
//! file, that every message decodes with the compiled schema and holds no NaN.

use super::scan::{scan, ChunkFound, Place, ScanEnd, StopKind, Visitor};
use super::{Log, ReplayError};
use crate::record::{Record, Topic};
use mcap::records::{ChunkIndex, MessageIndex, Record as McapRecord, Statistics};
use std::collections::{BTreeMap, HashMap};

/// At most this many problems of one kind are listed (the rest are counted).
const MAX_LISTED: usize = 10;

/// What `verify` found.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct VerifyReport {
    /// The log path.
    pub path: String,
    /// File size in bytes.
    pub file_size: u64,
    /// Chunks read in the linear pass.
    pub chunks: u64,
    /// Messages read in the linear pass.
    pub messages: u64,
    /// Messages per topic.
    pub topics: BTreeMap<String, u64>,
    /// First and last log time, ns.
    pub log_time: Option<(u64, u64)>,
    /// Message index entries checked.
    pub indexed_messages: u64,
    /// The problems found; empty when the log is sound.
    pub problems: Vec<String>,
}

impl VerifyReport {
    /// Whether no problem was found.
    pub fn ok(&self) -> bool {
        self.problems.is_empty()
    }
}

impl std::fmt::Display for VerifyReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "{}: {} bytes, {} chunks, {} messages ({} indexed)",
            self.path, self.file_size, self.chunks, self.messages, self.indexed_messages
        )?;
        for (t, n) in &self.topics {
            writeln!(f, "  {t:<18} {n:>8}")?;
        }
        if let Some((a, b)) = self.log_time {
            writeln!(f, "  log time {a} .. {b} ns")?;
        }
        if self.ok() {
            write!(
                f,
                "OK: CRCs, indexes, statistics, decoding and finite values all check out"
            )
        } else {
            writeln!(f, "{} problem(s):", self.problems.len())?;
            for p in &self.problems {
                writeln!(f, "  - {p}")?;
            }
            Ok(())
        }
    }
}

#[derive(Default)]
struct Collect {
    schemas: HashMap<u16, String>,
    channels: HashMap<u16, (String, u16)>,
    chunks: Vec<ChunkFound>,
    /// Messages of each chunk: (channel, log_time, offset in chunk).
    chunk_messages: HashMap<u64, Vec<(u16, u64, u64)>>,
    message_indexes: HashMap<u64, MessageIndex>,
    chunk_indexes: Vec<ChunkIndex>,
    statistics: Option<Statistics>,
    counts: BTreeMap<u16, u64>,
    messages: u64,
    bounds: Option<(u64, u64)>,
    decode_problems: Vec<String>,
    decode_problem_count: usize,
    /// Pairs of the bond key frames read so far, by step (schema v2).
    bond_keys: HashMap<u64, (Vec<u32>, Vec<u32>)>,
}

impl Collect {
    /// A bond frame without pairs must fit the key frame it refers to,
    /// read before it (schema v2, see `record::bond_set`).
    fn bond_frame(&mut self, f: &mut crate::record::pb::BondFrame, t: u64) {
        use crate::record::bond_set;
        if bond_set::is_key(f) {
            self.bond_keys.insert(f.step, (f.i.clone(), f.j.clone()));
        }
        if !bond_set::needs_key(f) {
            return;
        }
        let Some((ki, kj)) = self.bond_keys.get(&f.bond_set_step) else {
            return self.problem(format!(
                "/dem/bonds message at log time {t} refers to a key frame at step {} that is not before it in the file",
                f.bond_set_step
            ));
        };
        if let Err(e) = bond_set::expand(f, ki, kj) {
            self.problem(format!("/dem/bonds message at log time {t}: {e}"));
        }
    }

    fn problem(&mut self, p: String) {
        self.decode_problem_count += 1;
        if self.decode_problems.len() < MAX_LISTED {
            self.decode_problems.push(p);
        }
    }

    fn message(&mut self, place: Place, header: &mcap::records::MessageHeader, data: &[u8]) {
        self.messages += 1;
        *self.counts.entry(header.channel_id).or_default() += 1;
        let t = header.log_time;
        self.bounds = Some(self.bounds.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        if let Place::Chunk { chunk, offset } = place {
            self.chunk_messages
                .entry(chunk)
                .or_default()
                .push((header.channel_id, t, offset));
        }
        let Some((topic_name, schema_id)) = self.channels.get(&header.channel_id).cloned() else {
            return self.problem(format!(
                "message at log time {t} on unknown channel {}",
                header.channel_id
            ));
        };
        let Some(topic) = Topic::from_mcap_name(&topic_name) else {
            return;
        };
        let schema = self.schemas.get(&schema_id).cloned().unwrap_or_default();
        if schema != topic.schema_name() {
            return self.problem(format!(
                "{topic_name} has schema `{schema}`, expected `{}`",
                topic.schema_name()
            ));
        }
        match Record::decode(topic, data) {
            Err(e) => self.problem(format!(
                "{topic_name} message at log time {t} does not decode as {schema}: {e}"
            )),
            Ok(mut r) => {
                if let Err(e) = r.check_finite() {
                    self.problem(format!("log time {t}: {e}"));
                }
                if let Record::Bonds(f) = &mut r {
                    self.bond_frame(f, t);
                }
                if crate::record::time_to_ns(r.time()) != Some(t) {
                    self.problem(format!(
                        "{topic_name} message at log time {t} has time field {} s",
                        r.time()
                    ));
                }
            }
        }
    }
}

impl Visitor for Collect {
    fn chunk(&mut self, c: &ChunkFound) {
        self.chunks.push(c.clone());
    }
    fn record(&mut self, place: Place, rec: &McapRecord<'_>) {
        match rec {
            McapRecord::Schema { header, .. } => {
                self.schemas.insert(header.id, header.name.clone());
            }
            McapRecord::Channel(c) => {
                self.channels.insert(c.id, (c.topic.clone(), c.schema_id));
            }
            McapRecord::Message { header, data } if !matches!(place, Place::Summary(_)) => {
                self.message(place, header, data)
            }
            McapRecord::MessageIndex(mi) => {
                if let Place::Data(at) = place {
                    self.message_indexes.insert(at, mi.clone());
                }
            }
            McapRecord::ChunkIndex(ci) => self.chunk_indexes.push(ci.clone()),
            McapRecord::Statistics(s) => self.statistics = Some(s.clone()),
            _ => {}
        }
    }
}

/// Verifies the log at `path`. Problems are listed in the report; only
/// unreadable input (no file, not MCAP) is an error.
pub fn verify(path: impl AsRef<std::path::Path>) -> Result<VerifyReport, ReplayError> {
    let display = path.as_ref().display().to_string();
    let file_size = std::fs::metadata(path.as_ref())
        .map_err(ReplayError::io(&display))?
        .len();
    let mut c = Collect::default();
    let end = scan(&display, true, &mut c)?;
    let mut problems = pass_problems(&display, &end, &mut c);
    statistics_problems(&c, end.footer, &mut problems);
    let mut indexed = 0u64;
    if end.footer {
        indexed = index_problems(&c, &mut problems);
    }
    if end.footer && problems.is_empty() {
        slope_problems(path.as_ref(), &mut problems);
    }
    Ok(VerifyReport {
        path: display,
        file_size,
        chunks: c.chunks.len() as u64,
        messages: c.messages,
        topics: topic_counts(&c),
        log_time: c.bounds,
        indexed_messages: indexed,
        problems,
    })
}

/// What the linear pass met: where it stopped, the damaged chunks it
/// skipped, a missing footer, and the messages that do not decode.
fn pass_problems(display: &str, end: &ScanEnd, c: &mut Collect) -> Vec<String> {
    let mut problems = Vec::new();
    if let Some(stop) = &end.stop {
        let fix = match stop.kind {
            StopKind::Truncated => format!(
                "; run `slope-topo recover {display} FIXED.mcap` to save the complete chunks"
            ),
            _ => format!(
                "; `slope-topo recover {display} FIXED.mcap` keeps the chunks before the damage"
            ),
        };
        problems.push(format!("linear pass stopped: {}{fix}", stop.reason));
    }
    for d in &end.damaged {
        problems.push(format!(
            "skipped a damaged chunk: {}; `slope-topo recover {display} FIXED.mcap` keeps every intact chunk",
            d.reason
        ));
    }
    if end.stop.is_none() && !end.footer {
        problems.push("no footer: the file is unfinished (run `slope-topo recover IN OUT`)".into());
    }
    problems.append(&mut c.decode_problems);
    if c.decode_problem_count > MAX_LISTED {
        problems.push(format!(
            "... and {} more message problems",
            c.decode_problem_count - MAX_LISTED
        ));
    }
    problems
}

/// The Statistics record against the linear count.
fn statistics_problems(c: &Collect, footer: bool, problems: &mut Vec<String>) {
    match &c.statistics {
        None if footer => problems.push("the summary has no Statistics record".into()),
        None => {}
        Some(s) => {
            let (t0, t1) = c.bounds.unwrap_or((0, 0));
            for (name, stored, found) in [
                ("message_count", s.message_count, c.messages),
                ("chunk_count", s.chunk_count as u64, c.chunks.len() as u64),
                ("message_start_time", s.message_start_time, t0),
                ("message_end_time", s.message_end_time, t1),
            ] {
                if stored != found {
                    problems.push(format!(
                        "statistics.{name} = {stored}, but the file has {found}"
                    ));
                }
            }
            if s.channel_message_counts != c.counts {
                problems.push(format!(
                    "statistics.channel_message_counts = {:?}, but the file has {:?}",
                    s.channel_message_counts, c.counts
                ));
            }
        }
    }
}

/// Chunk indexes against the chunks, message indexes against the messages;
/// the message index entries checked. At most [`MAX_LISTED`] are listed.
fn index_problems(c: &Collect, problems: &mut Vec<String>) -> u64 {
    let mut indexed = 0u64;
    if c.chunk_indexes.len() != c.chunks.len() {
        problems.push(format!(
            "{} chunk indexes for {} chunks",
            c.chunk_indexes.len(),
            c.chunks.len()
        ));
    }
    let by_offset: HashMap<u64, &ChunkFound> = c.chunks.iter().map(|k| (k.offset, k)).collect();
    let mut listed = 0;
    let mut report = |p: String, problems: &mut Vec<String>| {
        listed += 1;
        if listed <= MAX_LISTED {
            problems.push(p);
        }
    };
    for ci in &c.chunk_indexes {
        let at = ci.chunk_start_offset;
        let Some(k) = by_offset.get(&at) else {
            report(
                format!("chunk index points at byte {at}, where no chunk starts"),
                problems,
            );
            continue;
        };
        let h = &k.header;
        if (h.message_start_time, h.message_end_time)
            != (ci.message_start_time, ci.message_end_time)
            || k.length != ci.chunk_length
            || k.compressed_len != ci.compressed_size
            || h.uncompressed_size != ci.uncompressed_size
            || h.compression != ci.compression
        {
            report(format!("chunk index for byte {at} disagrees with the chunk (times, sizes or compression)"), problems);
        }
        let mut found: Vec<(u16, u64, u64)> =
            c.chunk_messages.get(&at).cloned().unwrap_or_default();
        let mut from_index = Vec::new();
        for (&channel, &mi_at) in &ci.message_index_offsets {
            match c.message_indexes.get(&mi_at) {
                Some(mi) if mi.channel_id == channel => {
                    from_index.extend(mi.records.iter().map(|e| (channel, e.log_time, e.offset)));
                }
                _ => report(format!("chunk at byte {at}: message index for channel {channel} at byte {mi_at} is missing or for another channel"), problems),
            }
        }
        indexed += from_index.len() as u64;
        found.sort_unstable();
        from_index.sort_unstable();
        if found != from_index {
            let wrong = from_index
                .iter()
                .filter(|e| found.binary_search(e).is_err())
                .count();
            report(
                format!("chunk at byte {at}: message indexes list {} messages ({wrong} not at a message with that channel and log time), the chunk holds {}", from_index.len(), found.len()),
                problems,
            );
        }
    }
    if listed > MAX_LISTED {
        problems.push(format!(
            "... and {} more index problems",
            listed - MAX_LISTED
        ));
    }
    indexed
}

/// Slope-level checks (scene present, schema names, schema version), and
/// the record of damage in a log rebuilt from a damaged one.
fn slope_problems(path: &std::path::Path, problems: &mut Vec<String>) {
    match Log::open(path) {
        Err(e) => problems.push(format!("not readable as a slope log: {e}")),
        Ok(log) => {
            if let Some(d) = log.metadata().get(super::recover::DAMAGE_METADATA) {
                problems.push(format!(
                    "rebuilt from a damaged log ({}): {}",
                    d.get("source").map(String::as_str).unwrap_or("?"),
                    d.get("lost").map(String::as_str).unwrap_or("?")
                ));
            }
        }
    }
}

/// Messages per topic name (a channel without a channel record by its id).
fn topic_counts(c: &Collect) -> BTreeMap<String, u64> {
    c.counts
        .iter()
        .map(|(id, n)| {
            (
                c.channels
                    .get(id)
                    .map(|(t, _)| t.clone())
                    .unwrap_or_else(|| format!("channel {id}")),
                *n,
            )
        })
        .collect()
}

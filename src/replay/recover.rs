//! `recover`: rebuilds a truncated or unfinished log from its complete
//! chunks into a valid, finished MCAP with run status `recovered`.

use super::scan::{scan, Place, StopKind, Visitor};
use super::ReplayError;
use crate::record::{RunOutcome, RunStatus, RUN_METADATA};
use mcap::records::{MessageHeader, Metadata, Record as McapRecord};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::Path;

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
        match &self.stopped {
            Some(why) => write!(
                f,
                "used {} of {} bytes; stopped: {why}",
                self.bytes_used, self.input_size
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
    chunk_end: u64,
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
        *r.topics.entry(topic).or_default() += 1;
        let t = header.log_time;
        r.log_time = Some(r.log_time.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
        Ok(())
    }
}

impl<W: std::io::Write + std::io::Seek> Visitor for Copy<W> {
    fn chunk(&mut self, c: &super::scan::ChunkFound) {
        self.report.chunks += 1;
        self.chunk_end = c.offset + c.length;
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

/// Rebuilds the log at `input` into `output` from its complete chunks:
/// reads linearly with CRC checks, stops at the first damaged or partial
/// record, and writes a finished log with run status `recovered` (the
/// original status, if there was one, is kept as `original_status`).
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoverReport, ReplayError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let in_display = input.display().to_string();
    let out_display = output.display().to_string();
    let input_size = std::fs::metadata(input)
        .map_err(ReplayError::io(&in_display))?
        .len();
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(ReplayError::SameFile { path: in_display });
        }
    }
    let write_err = |source| ReplayError::Write {
        path: out_display.clone(),
        source,
    };
    let file = File::create(output).map_err(ReplayError::io(&out_display))?;
    let out = crate::record::copy_write_options()
        .create(BufWriter::new(file))
        .map_err(write_err)?;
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
        chunk_end: 0,
    };
    let end = scan(&in_display, true, &mut copy)?;
    if let Some(e) = copy.error.take() {
        return Err(write_err(e));
    }
    copy.report.bytes_used = match &end.stop {
        Some(s) => s.offset,
        None => input_size,
    };
    copy.report.stopped = match end.stop {
        Some(s) if s.kind == StopKind::Truncated => Some(format!(
            "{} (a partial record: the file was cut or the writer killed)",
            s.reason
        )),
        Some(s) => Some(s.reason),
        None if !end.footer => Some("the file has no footer".into()),
        None => None,
    };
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
    meta.insert("recovered_from".into(), in_display.clone());
    meta.insert(
        "recovered_messages".into(),
        copy.report.messages.to_string(),
    );
    if let Some(stop) = &copy.report.stopped {
        meta.insert("recovered_stop".into(), stop.clone());
    }
    let mut out = copy.out;
    for m in &copy.other_metadata {
        out.write_metadata(m).map_err(write_err)?;
    }
    out.write_metadata(&Metadata {
        name: RUN_METADATA.into(),
        metadata: meta,
    })
    .map_err(write_err)?;
    out.finish().map_err(write_err)?;
    let mut inner = out.into_inner();
    std::io::Write::flush(&mut inner).map_err(ReplayError::io(&out_display))?;
    Ok(copy.report)
}

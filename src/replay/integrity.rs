//! Whole-file integrity of a finished log, checked by [`super::Log::open`]
//! before any reader trusts a byte of it. The data-section CRC (in DataEnd)
//! and the summary CRC (in the footer) together cover every byte of the file;
//! when the data CRC fails, or the writer left none, every chunk is opened,
//! its CRC checked and its messages compared with its message indexes, to say
//! which parts are damaged (byte offset and log-time span).
//!
//! A damaged log is refused, unless the process allows damaged reads
//! ([`set_allow_damaged`], the `--allow-damaged` flag of the CLIs): then the
//! damaged chunks are left out of the index and reported on stderr.

use super::lengths;
use super::scan::open_chunk;
use super::ReplayError;
use mcap::records::{op, ChunkIndex, Record};
use mcap::Summary;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::sync::atomic::{AtomicBool, Ordering};

static ALLOW_DAMAGED: AtomicBool = AtomicBool::new(false);

/// Lets every later [`super::Log::open`] of this process read a damaged log:
/// its damaged chunks are skipped and reported on stderr (`--allow-damaged`).
/// Off by default: a damaged log is refused.
pub fn set_allow_damaged(allow: bool) {
    ALLOW_DAMAGED.store(allow, Ordering::SeqCst);
}

/// Whether damaged reads are allowed (see [`set_allow_damaged`]).
pub fn allow_damaged() -> bool {
    ALLOW_DAMAGED.load(Ordering::SeqCst)
}

/// A part of a log that failed its checks.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct DamagedPart {
    /// File offset of the damaged record (or of the first byte of the section).
    pub offset: u64,
    /// What the part is, e.g. `chunk`.
    pub what: String,
    /// What failed.
    pub detail: String,
    /// First and last log time of the messages it held, ns, when known.
    pub span_ns: Option<(u64, u64)>,
    /// Messages it held (by the intact summary), when known.
    pub messages: Option<u64>,
}

impl std::fmt::Display for DamagedPart {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} at byte {}", self.what, self.offset)?;
        if let Some((a, b)) = self.span_ns {
            write!(
                f,
                " (log time {:.6} s .. {:.6} s",
                crate::record::ns_to_time(a),
                crate::record::ns_to_time(b)
            )?;
            if let Some(n) = self.messages {
                write!(f, ", {n} messages")?;
            }
            write!(f, ")")?;
        }
        write!(f, ": {}", self.detail)
    }
}

/// What the section CRCs say.
pub(crate) struct Sections {
    /// The data section fails its CRC (the part names the whole section).
    pub data_fault: Option<DamagedPart>,
    /// The summary or footer fails its CRC or does not fit the file.
    pub summary_fault: Option<DamagedPart>,
    /// Whether the writer stored a data-section CRC (non-zero).
    pub data_crc_present: bool,
}

const FOOTER_LEN: u64 = 1 + 8 + 20;
const DATA_END_LEN: u64 = 1 + 8 + 4;

fn hash_range(file: &mut File, from: u64, to: u64) -> std::io::Result<u32> {
    let mut hasher = crc32fast::Hasher::new();
    file.seek(SeekFrom::Start(from))?;
    let mut left = to - from;
    let mut buf = vec![0u8; (4 << 20).min(left as usize)];
    while left > 0 {
        let n = (buf.len() as u64).min(left) as usize;
        file.read_exact(&mut buf[..n])?;
        hasher.update(&buf[..n]);
        left -= n as u64;
    }
    Ok(hasher.finalize())
}

/// Checks the data-section and summary CRCs of a file that starts and ends
/// with the MCAP magic and is at least as long as a footer.
pub(crate) fn check_sections(
    file: &mut File,
    display: &str,
    size: u64,
) -> Result<Sections, ReplayError> {
    let io = |e| ReplayError::read(display, e);
    let footer_at = size - 8 - FOOTER_LEN;
    let mut footer = [0u8; FOOTER_LEN as usize];
    file.seek(SeekFrom::Start(footer_at)).map_err(io)?;
    file.read_exact(&mut footer).map_err(io)?;
    let u64_at =
        |b: &[u8], i: usize| u64::from_le_bytes(b[i..i + 8].try_into().unwrap_or_default());
    let summary_part = |detail: String| DamagedPart {
        offset: footer_at,
        what: "footer".into(),
        detail,
        span_ns: None,
        messages: None,
    };
    let mut out = Sections {
        data_fault: None,
        summary_fault: None,
        data_crc_present: false,
    };
    if footer[0] != op::FOOTER || u64_at(&footer, 1) != 20 {
        out.summary_fault = Some(summary_part("the footer record is damaged".into()));
        return Ok(out);
    }
    let summary_start = u64_at(&footer, 9);
    let data_end = if summary_start == 0 {
        footer_at
    } else {
        summary_start
    }
    .checked_sub(DATA_END_LEN)
    .filter(|&at| at >= 8 && at + DATA_END_LEN <= footer_at);
    let mut record = [0u8; DATA_END_LEN as usize];
    let data_end = match data_end {
        Some(at) => {
            file.seek(SeekFrom::Start(at)).map_err(io)?;
            file.read_exact(&mut record).map_err(io)?;
            (record[0] == op::DATA_END && u64_at(&record, 1) == 4).then_some(at)
        }
        None => None,
    };
    let Some(data_end) = data_end else {
        out.summary_fault = Some(summary_part(format!(
            "the footer (summary start {summary_start}) points at no DataEnd record"
        )));
        return Ok(out);
    };
    let saved = u32::from_le_bytes(footer[25..29].try_into().unwrap_or_default());
    if saved != 0 {
        let computed = hash_range(file, data_end + DATA_END_LEN, footer_at + 25).map_err(io)?;
        if computed != saved {
            out.summary_fault = Some(DamagedPart {
                offset: data_end + DATA_END_LEN,
                what: "summary section".into(),
                detail: format!("CRC mismatch (stored {saved:08x}, computed {computed:08x})"),
                span_ns: None,
                messages: None,
            });
        }
    }
    let saved = u32::from_le_bytes(record[9..13].try_into().unwrap_or_default());
    out.data_crc_present = saved != 0;
    if saved != 0 {
        let computed = hash_range(file, 0, data_end).map_err(io)?;
        if computed != saved {
            out.data_fault = Some(DamagedPart {
                offset: 0,
                what: format!("data section (up to byte {data_end})"),
                detail: format!(
                    "CRC mismatch (stored {saved:08x}, computed {computed:08x}), though every chunk and message index checks out: the damage is in a record outside the chunks (header, metadata or the CRC itself)"
                ),
                span_ns: None,
                messages: None,
            });
        }
    }
    Ok(out)
}

/// Messages per channel of an intact chunk.
pub(crate) type ChunkCounts = BTreeMap<u16, u64>;

/// Opens the chunk of `ci`, checks its CRC, its header against the index and
/// its messages against its message indexes.
pub(crate) fn check_chunk(
    file: &mut File,
    size: u64,
    ci: &ChunkIndex,
    scratch: &mut Vec<u8>,
) -> std::io::Result<Result<ChunkCounts, DamagedPart>> {
    let at = ci.chunk_start_offset;
    let prefix = format!("chunk at byte {at}");
    let damaged = |detail: String| DamagedPart {
        offset: at,
        what: "chunk".into(),
        detail: detail
            .strip_prefix(&prefix)
            .map(|d| {
                d.trim_start_matches([':', ' '])
                    .trim_start_matches("is damaged: ")
                    .to_string()
            })
            .unwrap_or(detail.clone()),
        span_ns: Some((ci.message_start_time, ci.message_end_time)),
        messages: None,
    };
    let fits = |offset: u64, len: u64| offset.checked_add(len).is_some_and(|e| e <= size);
    if ci.chunk_length < 9 || !fits(at, ci.chunk_length) {
        return Ok(Err(damaged(format!(
            "the chunk index claims {} bytes, past the end of the file",
            ci.chunk_length
        ))));
    }
    let mut bytes = vec![0u8; ci.chunk_length as usize];
    file.seek(SeekFrom::Start(at))?;
    file.read_exact(&mut bytes)?;
    let len = u64::from_le_bytes(bytes[1..9].try_into().unwrap_or_default());
    if bytes[0] != op::CHUNK || len.checked_add(9) != Some(ci.chunk_length) {
        return Ok(Err(damaged(
            "the chunk record does not start where its index says".into(),
        )));
    }
    let (found, records) = match open_chunk(at, &bytes[9..], true, scratch) {
        Ok(c) => c,
        Err(stop) => return Ok(Err(damaged(stop.reason))),
    };
    let h = &found.header;
    if (h.message_start_time, h.message_end_time) != (ci.message_start_time, ci.message_end_time)
        || found.compressed_len != ci.compressed_size
        || h.uncompressed_size != ci.uncompressed_size
        || h.compression != ci.compression
    {
        return Ok(Err(damaged(
            "the chunk disagrees with its index (times, sizes or compression)".into(),
        )));
    }
    let mut held: Vec<(u16, u64, u64)> = records
        .iter()
        .filter_map(|(offset, r)| match r {
            Record::Message { header, .. } => Some((header.channel_id, header.log_time, *offset)),
            _ => None,
        })
        .collect();
    let mut listed = Vec::with_capacity(held.len());
    for (&channel, &mi_at) in &ci.message_index_offsets {
        let bad_index = |what: &str| {
            damaged(format!(
                "the message index of channel {channel} at byte {mi_at} {what}"
            ))
        };
        let mut head = [0u8; 9];
        if !fits(mi_at, 9) {
            return Ok(Err(bad_index("lies past the end of the file")));
        }
        file.seek(SeekFrom::Start(mi_at))?;
        file.read_exact(&mut head)?;
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or_default());
        if head[0] != op::MESSAGE_INDEX || !fits(mi_at + 9, len) {
            return Ok(Err(bad_index("is not a message index record")));
        }
        let mut body = vec![0u8; len as usize];
        file.read_exact(&mut body)?;
        if let Err(what) = lengths::check_record(op::MESSAGE_INDEX, &body) {
            return Ok(Err(bad_index(&format!("does not parse: {what}"))));
        }
        match mcap::parse_record(op::MESSAGE_INDEX, &body) {
            Ok(Record::MessageIndex(mi)) if mi.channel_id == channel => {
                listed.extend(mi.records.iter().map(|e| (channel, e.log_time, e.offset)))
            }
            _ => return Ok(Err(bad_index("does not parse as that channel's index"))),
        }
    }
    held.sort_unstable();
    listed.sort_unstable();
    if held != listed {
        return Ok(Err(damaged(format!(
            "its message indexes list {} messages that do not match the {} the chunk holds",
            listed.len(),
            held.len()
        ))));
    }
    let mut counts = ChunkCounts::new();
    for (channel, _, _) in &held {
        *counts.entry(*channel).or_default() += 1;
    }
    Ok(Ok(counts))
}

/// Checks every chunk of `summary`; returns the verdict of each, in order.
pub(crate) fn check_chunks(
    file: &mut File,
    display: &str,
    size: u64,
    summary: &Summary,
) -> Result<Vec<Result<ChunkCounts, DamagedPart>>, ReplayError> {
    let mut scratch = Vec::new();
    summary
        .chunk_indexes
        .iter()
        .map(|ci| check_chunk(file, size, ci, &mut scratch).map_err(ReplayError::io(display)))
        .collect()
}

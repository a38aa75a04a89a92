//! A linear pass over an MCAP file that opens every chunk itself (so it
//! knows each record's position), validating chunk, data-section and summary
//! CRCs. Problems stop the pass and are reported as a [`Stop`] rather than
//! an error: `verify` lists them and `recover` keeps what came before.

use super::ReplayError;
use mcap::records::{op, ChunkHeader, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::fs::File;
use std::io::Read;

/// Where a record was found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Place {
    /// In the data section, outside chunks, at this file offset.
    Data(u64),
    /// In the chunk that starts at `chunk` (file offset), at `offset` in its uncompressed records.
    Chunk { chunk: u64, offset: u64 },
    /// In the summary section (after DataEnd), at this file offset.
    Summary(u64),
}

/// A chunk as found in the file.
#[derive(Debug, Clone)]
pub(crate) struct ChunkFound {
    /// File offset of the chunk record.
    pub offset: u64,
    /// Whole record length (opcode and length included).
    pub length: u64,
    /// The chunk header.
    pub header: ChunkHeader,
    /// The compressed size found.
    pub compressed_len: u64,
}

/// Why the pass stopped early.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum StopKind {
    /// The file ends inside a record (truncated, or the writer was killed).
    Truncated,
    /// A CRC mismatch.
    Crc,
    /// The data-section CRC (in DataEnd) fails: some byte before it changed.
    DataCrc,
    /// Anything else that cannot be parsed.
    Corrupt,
}

/// Where and why the pass stopped.
#[derive(Debug, Clone)]
pub(crate) struct Stop {
    /// File offset of the record where it stopped.
    pub offset: u64,
    /// The kind of problem.
    pub kind: StopKind,
    /// The problem, in words.
    pub reason: String,
}

/// What the pass saw overall.
#[derive(Debug, Default)]
pub(crate) struct ScanEnd {
    /// Whether the DataEnd record (end of the data section) was reached.
    pub data_end: bool,
    /// Whether the footer was reached.
    pub footer: bool,
    /// Set when the pass stopped on a problem.
    pub stop: Option<Stop>,
    /// Chunks skipped because they failed their checks (their framing was
    /// sound, so the pass went on after them).
    pub damaged: Vec<Stop>,
}

/// Visits the records of a file in order.
pub(crate) trait Visitor {
    /// A chunk whose CRC is valid and whose records all parse, before its records.
    fn chunk(&mut self, _c: &ChunkFound) {}
    /// One record (chunks themselves excepted).
    fn record(&mut self, place: Place, rec: &Record<'_>);
}

/// Reads `path` linearly. Only a missing MCAP magic and I/O errors are errors.
pub(crate) fn scan(
    path: &str,
    validate_crcs: bool,
    v: &mut dyn Visitor,
) -> Result<ScanEnd, ReplayError> {
    let mut file = File::open(path).map_err(ReplayError::io(path))?;
    let size = file.metadata().map_err(ReplayError::io(path))?.len();
    let opts = LinearReaderOptions::default()
        // No record is longer than the file; the limit also keeps the reader's
        // arithmetic in range on the garbage length of a half-written chunk.
        .with_record_length_limit(usize::try_from(size).unwrap_or(usize::MAX))
        .with_emit_chunks(true)
        .with_validate_data_section_crc(validate_crcs)
        .with_validate_summary_section_crc(validate_crcs);
    let mut reader = LinearReader::new_with_options(opts);
    let mut end = ScanEnd::default();
    let mut offset = 8u64; // after the magic
    let mut in_summary = false;
    let mut scratch = Vec::new();
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(e) => e,
            Err(mcap::McapError::BadMagic) if offset == 8 => {
                return Err(ReplayError::NotMcap { path: path.into() })
            }
            Err(e) => {
                let kind = match e {
                    mcap::McapError::UnexpectedEof | mcap::McapError::RecordTooLarge { .. } => {
                        StopKind::Truncated
                    }
                    mcap::McapError::BadDataCrc { .. } => StopKind::DataCrc,
                    mcap::McapError::BadSummaryCrc { .. } => StopKind::Crc,
                    _ => StopKind::Corrupt,
                };
                let reason = match &e {
                    mcap::McapError::UnexpectedEof => {
                        format!("the file ends inside the record at byte {offset}")
                    }
                    mcap::McapError::RecordTooLarge { len, .. } => {
                        format!("the file ends inside the record at byte {offset} (it claims {len} bytes, beyond the end of the file)")
                    }
                    other => format!("at byte {offset}: {other}"),
                };
                end.stop = Some(Stop {
                    offset,
                    kind,
                    reason,
                });
                break;
            }
        };
        match event {
            LinearReadEvent::ReadRequest(n) => {
                let got = file.read(reader.insert(n)).map_err(ReplayError::io(path))?;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { data, opcode } => {
                let here = offset;
                offset += 9 + data.len() as u64;
                if opcode == op::CHUNK {
                    match open_chunk(here, data, validate_crcs, &mut scratch) {
                        Ok((found, records)) => {
                            v.chunk(&found);
                            for (offset, rec) in &records {
                                let place = Place::Chunk {
                                    chunk: here,
                                    offset: *offset,
                                };
                                v.record(place, rec);
                            }
                        }
                        // The record's length framed it, so the next record
                        // starts where it ends: skip it and go on.
                        Err(stop) => end.damaged.push(stop),
                    }
                    continue;
                }
                if let Err(what) = super::lengths::check_record(opcode, data) {
                    end.stop = Some(Stop {
                        offset: here,
                        kind: StopKind::Corrupt,
                        reason: format!("record at byte {here} does not parse: {what}"),
                    });
                    break;
                }
                let rec = match mcap::parse_record(opcode, data) {
                    Ok(r) => r,
                    Err(e) => {
                        end.stop = Some(Stop {
                            offset: here,
                            kind: StopKind::Corrupt,
                            reason: format!("record at byte {here} does not parse: {e}"),
                        });
                        break;
                    }
                };
                let place = if in_summary {
                    Place::Summary(here)
                } else {
                    Place::Data(here)
                };
                match opcode {
                    op::DATA_END => {
                        end.data_end = true;
                        in_summary = true;
                    }
                    op::FOOTER => end.footer = true,
                    _ => {}
                }
                v.record(place, &rec);
            }
        }
    }
    Ok(end)
}

/// A chunk and its records, each with its offset in the uncompressed records.
pub(crate) type OpenedChunk<'a> = (ChunkFound, Vec<(u64, Record<'a>)>);

/// Opens one chunk record (its body `data`, found at file offset `at`):
/// decompress, check its CRC, parse every record (all or nothing).
pub(crate) fn open_chunk<'a>(
    at: u64,
    data: &'a [u8],
    validate: bool,
    scratch: &'a mut Vec<u8>,
) -> Result<OpenedChunk<'a>, Stop> {
    let corrupt = |reason: String| Stop {
        offset: at,
        kind: StopKind::Corrupt,
        reason,
    };
    super::lengths::check_record(op::CHUNK, data)
        .map_err(|what| corrupt(format!("chunk at byte {at} does not parse: {what}")))?;
    let (header, compressed) = match mcap::parse_record(op::CHUNK, data) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return Err(corrupt(format!("chunk at byte {at} is not a chunk"))),
        Err(e) => return Err(corrupt(format!("chunk at byte {at} does not parse: {e}"))),
    };
    let compressed_len = compressed.len() as u64;
    let records: &'a [u8] = match (header.compression.as_str(), compressed) {
        ("", std::borrow::Cow::Borrowed(c)) => c,
        ("", std::borrow::Cow::Owned(c)) => {
            *scratch = c;
            &scratch[..]
        }
        ("zstd", compressed) => {
            let size = usize::try_from(header.uncompressed_size).unwrap_or(usize::MAX);
            match zstd::bulk::decompress(&compressed, size) {
                Ok(d) if d.len() as u64 == header.uncompressed_size => {
                    *scratch = d;
                    &scratch[..]
                }
                Ok(d) => {
                    return Err(corrupt(format!(
                        "chunk at byte {at} decompresses to {} bytes, its header says {}",
                        d.len(),
                        header.uncompressed_size
                    )))
                }
                Err(e) => {
                    return Err(Stop {
                        offset: at,
                        kind: StopKind::Crc,
                        reason: format!(
                        "chunk at byte {at} is damaged: its zstd data does not decompress ({e})"
                    ),
                    })
                }
            }
        }
        (other, _) => {
            return Err(corrupt(format!(
                "chunk at byte {at} uses compression `{other}`, which slope does not read"
            )))
        }
    };
    if validate && header.uncompressed_crc != 0 {
        let computed = crc32fast::hash(records);
        if computed != header.uncompressed_crc {
            return Err(Stop {
                offset: at,
                kind: StopKind::Crc,
                reason: format!(
                    "chunk at byte {at}: CRC mismatch (stored {:08x}, computed {computed:08x})",
                    header.uncompressed_crc
                ),
            });
        }
    }
    let mut parsed = Vec::new();
    let mut pos = 0usize;
    while pos < records.len() {
        let Some(head) = records.get(pos..pos + 9) else {
            return Err(corrupt(format!(
                "chunk at byte {at}: record at {pos} is cut"
            )));
        };
        let len = u64::from_le_bytes(head[1..9].try_into().unwrap_or_default()) as usize;
        let Some(body) = records.get(pos + 9..(pos + 9).saturating_add(len)) else {
            return Err(corrupt(format!(
                "chunk at byte {at}: record at {pos} is cut"
            )));
        };
        if let Err(what) = super::lengths::check_record(head[0], body) {
            return Err(corrupt(format!(
                "chunk at byte {at}: record at {pos} does not parse: {what}"
            )));
        }
        match mcap::parse_record(head[0], body) {
            Ok(r) => parsed.push((pos as u64, r)),
            Err(e) => {
                return Err(corrupt(format!(
                    "chunk at byte {at}: record at {pos} does not parse: {e}"
                )))
            }
        }
        pos += 9 + len;
    }
    let found = ChunkFound {
        offset: at,
        length: 9 + data.len() as u64,
        compressed_len,
        header,
    };
    Ok((found, parsed))
}

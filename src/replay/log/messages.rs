//! The messages of a time window, decoded in log-time order: chunks read
//! through the index (optionally CRC-checked), bond frames expanded from
//! their key frame and their omitted ratios filled in.

use super::{ChunkMeta, Log, Window};
use crate::record::{pb, Record, Topic};
use crate::replay::ReplayError;
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::Summary;
use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::sync::Arc;

impl Log {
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
        let io = |e| ReplayError::read(&self.path, e);
        self.file
            .seek(SeekFrom::Start(meta.start + 9 + 24))
            .map_err(io)?;
        self.file
            .read_exact(&mut crc)
            .map_err(|e| ReplayError::read(&self.path, e))?;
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
                        return Some(Err(ReplayError::read(&self.path, e)));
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

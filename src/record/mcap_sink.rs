//! `McapSink`: writes the log as an MCAP file (zstd chunks, protobuf schemas).
//!
//! Crash safety: the current chunk is ended (and the file flushed) every
//! `flush_every_frames` frames and every `flush_interval` of wall time, always
//! at a frame boundary, so a killed process leaves a file whose complete
//! chunks hold whole frames; `slope-topo recover` rebuilds it.

use super::bond_set::BondKeys;
use super::shuffle::fields;
use super::{
    finite, pb, shuffle, time_to_ns, Record, RecordError, RunOutcome, RunStatus, Sink, Topic,
    TopicSet,
};
use super::{CODE_VERSION, RUN_METADATA, SCHEMA_VERSION, SLOPE_FDS};
use crate::files::FileError;
use mcap::records::{MessageHeader, Metadata};
use mcap::{Compression, WriteOptions};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Writer options of a log made by copying messages (`slope-topo recover`,
/// `export-viz`): the recorder's zstd level and chunk size, one thread.
pub fn copy_write_options() -> WriteOptions {
    let o = McapOptions::default();
    WriteOptions::new()
        .compression(Some(Compression::Zstd))
        .compression_threads(0)
        .chunk_size(Some(o.chunk_size))
        .compression_level(o.compression_level)
        .profile("")
}

/// Options of [`McapSink`].
#[derive(Debug, Clone)]
pub struct McapOptions {
    /// The topics to record (others are skipped; [`Sink::wants`] reports them).
    pub topics: TopicSet,
    /// Target uncompressed chunk size in bytes (the time-seek granularity):
    /// the chunk is ended at the first frame boundary past it.
    pub chunk_size: u64,
    /// End the chunk after this many frames at most (0 = only by size).
    pub flush_every_frames: u64,
    /// End the chunk after this much wall time at most (bounds the loss on a crash).
    pub flush_interval: Duration,
    /// zstd level (0 = zstd default, 3; the default here is 6).
    pub compression_level: u32,
    /// Write `BondFrame.tensile_ratio`/`shear_ratio`. Off by default: they
    /// follow from the forces and `Scene.bonds` (see [`super::bond_ratios`]),
    /// cost ~20 kB/frame, and the replay derives them again.
    pub bond_ratios: bool,
    /// Write the f32 fields of particle, contact and bond frames as one
    /// byte-plane shuffled block (`shuffled_f32`, see [`super::shuffle`];
    /// `slope-sim record --compact`): lossless and smaller (docs/log-format.md
    /// has the sizes), but a generic protobuf reader then sees empty arrays.
    /// Off by default: plain `repeated float` fields, readable with nothing
    /// but the schema. Readers of this crate read both.
    pub shuffle_floats: bool,
    /// Also write `ParticleFrame.theta` and `ContactFrame.overlap`. Off by
    /// default: no reader of the log uses them, they are 12 kB of a 93 kB
    /// frame of the paper slope (the 80 kB/frame budget of issue 3), the
    /// overlap follows from the positions and radii up to the f32 rounding of
    /// the positions, and the checkpoint keeps theta (f64).
    pub full_frames: bool,
}

impl Default for McapOptions {
    fn default() -> Self {
        Self {
            topics: TopicSet::all(),
            // 4 MiB: ~35 frames of the paper slope. Values that repeat from
            // frame to frame (pairs, kinds, exponent bytes) cost once per chunk:
            // 1 MiB chunks made frames 1.7-3.4 kB bigger (docs/design.md, Chunks and compression).
            chunk_size: 4 << 20,
            flush_every_frames: 100,
            // 30 s: on a loaded machine (0.7 s per 1 kHz frame) 10 s cut the
            // chunks to 14 frames and cost 2 kB/frame; a crash loses at most
            // the frames of the last 30 s (slope-topo recover keeps the rest).
            flush_interval: Duration::from_secs(30),
            // 6 rather than zstd's default 3: 0.9 kB (1 %) smaller frames of
            // the paper slope for 0.4 ms more per frame (docs/design.md, Chunks and compression).
            compression_level: 6,
            bond_ratios: false,
            shuffle_floats: false,
            full_frames: false,
        }
    }
}

impl McapOptions {
    /// What a reader of this crate gets back for `r` written with these
    /// options: `r` itself, without `theta` and `overlap` unless
    /// `full_frames`. (Omitted bond ratios are derived again by the replay.)
    pub fn as_recorded(&self, r: &Record) -> Record {
        let mut r = r.clone();
        if !self.full_frames {
            match &mut r {
                Record::Particles(f) => f.theta.clear(),
                Record::Contacts(f) => f.overlap.clear(),
                _ => {}
            }
        }
        r
    }
}

/// A file that counts the bytes written (the end of the file, as the writer
/// seeks back to fill in chunk headers), readable while the writer owns it.
struct CountingFile {
    inner: BufWriter<File>,
    pos: u64,
    end: Arc<AtomicU64>,
}

impl Write for CountingFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.pos += n as u64;
        self.end.fetch_max(self.pos, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for CountingFile {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

/// The MCAP log writer. Create with [`McapSink::create`], write through
/// [`Sink`], end with [`Sink::finish`]. Dropped unfinished, it finishes the
/// file with status `interrupted`.
pub struct McapSink {
    writer: Option<mcap::Writer<CountingFile>>,
    path: PathBuf,
    options: McapOptions,
    /// Channel id per topic, added on the topic's first message (so no chunk
    /// holds only schema/channel records).
    channels: [Option<u16>; Topic::ALL.len()],
    sequences: [u32; Topic::ALL.len()],
    bytes: Arc<AtomicU64>,
    buf: Vec<u8>,
    last_frame_step: Option<u64>,
    frames_in_chunk: u64,
    /// Uncompressed bytes in the open chunk (message records).
    chunk_bytes: u64,
    last_flush: Instant,
    /// Channel id and next sequence of each foreign topic (see [`McapSink::write_foreign`]).
    foreign: BTreeMap<String, (u16, u32)>,
    /// The last bond key frame (see [`super::bond_set`]).
    bond_keys: BondKeys,
}

impl McapSink {
    /// Creates (truncates) the log at `path`.
    /// The scene is always recorded (a log without it cannot be replayed).
    pub fn create(path: impl AsRef<Path>, mut options: McapOptions) -> Result<Self, RecordError> {
        options.topics = options.topics.with(Topic::Scene);
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|e| FileError::new(&path, e))?;
        let bytes = Arc::new(AtomicU64::new(0));
        let out = CountingFile {
            inner: BufWriter::with_capacity(1 << 16, file),
            pos: 0,
            end: bytes.clone(),
        };
        let writer = WriteOptions::new()
            .compression(Some(Compression::Zstd))
            .compression_level(options.compression_level)
            // Multithreaded zstd competes with the simulation for the cores.
            .compression_threads(0)
            // Chunks are ended here, at frame boundaries (see `frame_boundary`);
            // the writer's own size limit is only a backstop for huge frames.
            .chunk_size(Some(options.chunk_size.saturating_mul(8).max(64 << 20)))
            .profile("")
            .library(format!("slope {CODE_VERSION} (mcap {})", mcap::VERSION))
            .create(out)
            .map_err(|source| RecordError::Mcap {
                topic: "header".into(),
                source,
            })?;
        Ok(Self {
            writer: Some(writer),
            path,
            options,
            channels: [None; Topic::ALL.len()],
            sequences: [0; Topic::ALL.len()],
            bytes,
            buf: Vec::with_capacity(1 << 17),
            last_frame_step: None,
            frames_in_chunk: 0,
            chunk_bytes: 0,
            last_flush: Instant::now(),
            foreign: BTreeMap::new(),
            bond_keys: BondKeys::default(),
        })
    }

    /// The path of the log.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Ends the current chunk and flushes the file: everything written so far
    /// survives a crash.
    pub fn flush(&mut self) -> Result<(), RecordError> {
        let w = self.writer.as_mut().ok_or_else(|| RecordError::Finished {
            topic: "flush".into(),
        })?;
        w.flush().map_err(|source| RecordError::Mcap {
            topic: "flush".into(),
            source,
        })?;
        self.frames_in_chunk = 0;
        self.chunk_bytes = 0;
        self.last_flush = Instant::now();
        Ok(())
    }

    /// Writes one message on a topic outside the slope contract (the viewer
    /// topics `/viz/*` of [`crate::viz`]), with the schema `(name, encoding,
    /// data)`, added with its channel on the topic's first message (message
    /// encoding: the schema's, `json` for a `jsonschema`). `data` is
    /// written as is: its producer checks its values. Foreign messages never
    /// end a chunk, so they stay next to the frame they were made from.
    pub fn write_foreign(
        &mut self,
        topic: &str,
        schema: (&str, &str, &[u8]),
        log_time: u64,
        data: &[u8],
    ) -> Result<(), RecordError> {
        let mcap_err = |source| RecordError::Mcap {
            topic: topic.into(),
            source,
        };
        let w = self.writer.as_mut().ok_or_else(|| RecordError::Finished {
            topic: topic.into(),
        })?;
        let (channel_id, sequence) = match self.foreign.get(topic) {
            Some(&c) => c,
            None => {
                let id = w
                    .add_schema(schema.0, schema.1, schema.2)
                    .map_err(mcap_err)?;
                // a JSON Schema describes messages encoded as JSON
                let encoding = if schema.1 == "jsonschema" {
                    "json"
                } else {
                    schema.1
                };
                let ch = w
                    .add_channel(id, topic, encoding, &BTreeMap::new())
                    .map_err(mcap_err)?;
                (ch, 0)
            }
        };
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time,
            publish_time: log_time,
        };
        w.write_to_known_channel(&header, data).map_err(mcap_err)?;
        self.foreign
            .insert(topic.to_string(), (channel_id, sequence.wrapping_add(1)));
        self.chunk_bytes += data.len() as u64 + 31;
        Ok(())
    }

    /// Before the first message of a new frame: end the chunk if it holds
    /// enough bytes or frames, or is old enough. Chunks thus hold whole
    /// frames, and a recovered log has no half frame.
    fn frame_boundary(&mut self, topic: Topic, step: u64) -> Result<(), RecordError> {
        if !topic.is_frame() || self.last_frame_step == Some(step) {
            return Ok(());
        }
        self.last_frame_step = Some(step);
        let by_count = self.options.flush_every_frames > 0
            && self.frames_in_chunk >= self.options.flush_every_frames;
        let by_size = self.chunk_bytes >= self.options.chunk_size;
        if by_count || by_size || self.last_flush.elapsed() >= self.options.flush_interval {
            self.flush()?;
        }
        self.frames_in_chunk += 1;
        Ok(())
    }

    fn write<M: prost::Message>(
        &mut self,
        topic: Topic,
        msg: &M,
        step: u64,
        time: f64,
    ) -> Result<(), RecordError> {
        if self.writer.is_none() {
            return Err(RecordError::Finished {
                topic: topic.name().into(),
            });
        }
        if !self.options.topics.contains(topic) {
            return Ok(());
        }
        let log_time = time_to_ns(time).ok_or(RecordError::BadTime { topic, step, time })?;
        self.frame_boundary(topic, step)?;
        let mcap_err = |source| RecordError::Mcap {
            topic: topic.name().into(),
            source,
        };
        let Some(w) = self.writer.as_mut() else {
            return Err(RecordError::Finished {
                topic: topic.name().into(),
            });
        };
        let k = topic as usize;
        let channel_id = match self.channels[k] {
            Some(id) => id,
            None => {
                let schema = w
                    .add_schema(topic.schema_name(), "protobuf", SLOPE_FDS)
                    .map_err(mcap_err)?;
                let id = w
                    .add_channel(schema, topic.name(), "protobuf", &BTreeMap::new())
                    .map_err(mcap_err)?;
                self.channels[k] = Some(id);
                id
            }
        };
        self.buf.clear();
        msg.encode_raw(&mut self.buf);
        let header = MessageHeader {
            channel_id,
            sequence: self.sequences[k],
            log_time,
            publish_time: log_time,
        };
        w.write_to_known_channel(&header, &self.buf)
            .map_err(mcap_err)?;
        self.sequences[k] = self.sequences[k].wrapping_add(1);
        self.chunk_bytes += self.buf.len() as u64 + 31; // + message record header
        Ok(())
    }
}

impl Sink for McapSink {
    fn wants(&self, topic: Topic) -> bool {
        self.options.topics.contains(topic)
    }

    /// Writes the scene (in a chunk of its own); fills in `schema_version`
    /// and `code_version` when unset.
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError> {
        finite::scene(s)?;
        if s.schema_version == 0 || s.code_version.is_empty() {
            let mut s = s.clone();
            if s.schema_version == 0 {
                s.schema_version = SCHEMA_VERSION;
            }
            if s.code_version.is_empty() {
                s.code_version = CODE_VERSION.into();
            }
            self.write(Topic::Scene, &s, s.start_step, s.start_time)?;
        } else {
            self.write(Topic::Scene, s, s.start_step, s.start_time)?;
        }
        // The scene gets a chunk of its own, so opening a log reads only a few kB.
        self.flush()
    }
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError> {
        finite::particles(f)?;
        if !self.wants(Topic::Particles) {
            return Ok(());
        }
        let keep: &[u32] = if self.options.full_frames {
            &fields::PARTICLES
        } else {
            &fields::PARTICLES_LEAN
        };
        if self.options.shuffle_floats {
            return self.write(
                Topic::Particles,
                &shuffle::pack_particles(f, keep),
                f.step,
                f.time,
            );
        }
        if !self.options.full_frames {
            let lean = pb::ParticleFrame {
                theta: Vec::new(),
                ..f.clone()
            };
            return self.write(Topic::Particles, &lean, f.step, f.time);
        }
        self.write(Topic::Particles, f, f.step, f.time)
    }
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError> {
        finite::contacts(f)?;
        if !self.wants(Topic::Contacts) {
            return Ok(());
        }
        let keep: &[u32] = if self.options.full_frames {
            &fields::CONTACTS
        } else {
            &fields::CONTACTS_LEAN
        };
        if self.options.shuffle_floats {
            return self.write(
                Topic::Contacts,
                &shuffle::pack_contacts(f, keep),
                f.step,
                f.time,
            );
        }
        if !self.options.full_frames {
            let lean = pb::ContactFrame {
                overlap: Vec::new(),
                ..f.clone()
            };
            return self.write(Topic::Contacts, &lean, f.step, f.time);
        }
        self.write(Topic::Contacts, f, f.step, f.time)
    }
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError> {
        finite::bonds(f)?;
        if !self.wants(Topic::Bonds) {
            return Ok(());
        }
        let mut f = self.bond_keys.encode(f);
        let ratios = self.options.bond_ratios && !f.tensile_ratio.is_empty();
        if self.options.shuffle_floats {
            return self.write(
                Topic::Bonds,
                &shuffle::pack_bonds(&f, ratios),
                f.step,
                f.time,
            );
        }
        if !ratios {
            f.tensile_ratio.clear();
            f.shear_ratio.clear();
        }
        self.write(Topic::Bonds, &f, f.step, f.time)
    }
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError> {
        finite::plate(f)?;
        self.write(Topic::Plate, f, f.step, f.time)
    }
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError> {
        finite::stats(f)?;
        self.write(Topic::Stats, f, f.step, f.time)
    }
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError> {
        finite::event(e)?;
        self.write(Topic::Events, e, e.step, e.time)
    }
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError> {
        finite::checkpoint(c)?;
        self.write(Topic::Checkpoint, c, c.step, c.time)?;
        // A checkpoint is what a resumed run needs: make it durable now.
        self.flush()
    }

    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError> {
        let mut w = self.writer.take().ok_or_else(|| RecordError::Finished {
            topic: "summary".into(),
        })?;
        // Metadata goes at the end: written earlier it would close a chunk early.
        let meta = Metadata {
            name: RUN_METADATA.into(),
            metadata: status.to_metadata(),
        };
        w.write_metadata(&meta)
            .map_err(|source| RecordError::Mcap {
                topic: "metadata".into(),
                source,
            })?;
        w.finish().map_err(|source| RecordError::Mcap {
            topic: "summary".into(),
            source,
        })?;
        let mut out = w.into_inner();
        out.flush()
            .and_then(|_| out.inner.get_ref().sync_data())
            .map_err(|e| RecordError::Mcap {
                topic: "summary".into(),
                source: e.into(),
            })
    }

    fn bytes_written(&self) -> u64 {
        self.bytes.load(Ordering::Relaxed)
    }
}

impl Drop for McapSink {
    fn drop(&mut self) {
        if self.writer.is_some() {
            if let Err(e) = self.finish(&RunStatus::new(RunOutcome::Interrupted)) {
                eprintln!(
                    "warning: could not finish the log {}: {e}",
                    self.path.display()
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unwanted_topics_are_skipped_and_nan_refused() {
        let dir = tempfile::tempdir().unwrap();
        let opts = McapOptions {
            topics: "particles".parse().unwrap(),
            ..Default::default()
        };
        let mut s = McapSink::create(dir.path().join("a.mcap"), opts).unwrap();
        assert!(s.wants(Topic::Scene) && s.wants(Topic::Particles) && !s.wants(Topic::Bonds));
        s.bonds(&pb::BondFrame::default()).unwrap();
        let bad = pb::ParticleFrame {
            time: -1.0,
            ..Default::default()
        };
        assert!(matches!(
            s.particles(&bad),
            Err(RecordError::BadTime { .. })
        ));
        let nan = pb::ParticleFrame {
            y: vec![f32::NAN],
            ..Default::default()
        };
        assert!(matches!(
            s.particles(&nan),
            Err(RecordError::NonFinite { field: "y", .. })
        ));
        s.finish(&RunStatus::complete(0, 0.0)).unwrap();
        assert!(s.bytes_written() > 0);
        assert!(matches!(
            s.finish(&RunStatus::complete(0, 0.0)),
            Err(RecordError::Finished { .. })
        ));
    }
}

//! `export_viz`: copies a log and adds the viewer topics, built from its
//! `/dem/*` frames through the replay module. The copy holds the messages of
//! the window on every topic (so a viewer's plots and 3D panel cover the same
//! time), the schemas, channels, metadata and attachments, and earlier viewer
//! topics are replaced. Copied whole, whatever the window: `/dem/scene`,
//! which every reader needs to read the frames, and under schema v2+ the last
//! bond key frame before the window, which holds the bond pairs of the
//! window's bond frames (`record::bond_set`). Viewer messages are written
//! right after the frame they are drawn from, so the copy stays in log-time
//! order.

use super::builder::{VizBuilder, VizMessage, VizOptions};
use super::error::VizError;
use super::layout::Material;
use super::topic::VizTopic;
use crate::analysis::places::{self, H1Filter, PlacedBar};
use crate::analysis::run::WindowSpec;
use crate::files::{FileError, OutFile};
use crate::record::{bond_set, finite, pb, Record, Topic, CODE_VERSION};
use crate::replay::{Frames, Log, Window};
use mcap::records::{op, MessageHeader, Metadata, Record as McapRecord};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::Attachment;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::{Path, PathBuf};

/// Name of the metadata record that says how the viewer topics were made.
pub const VIZ_METADATA: &str = "slope.viz";

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Draw every N-th recorded frame of the window (1 = all).
    pub every: u64,
    /// The frames to draw and the messages to copy (see the module doc).
    pub window: WindowSpec,
    /// What the viewer topics show.
    pub viz: VizOptions,
    /// Where to write the log's viewer layout ([`super::layout`]), if anywhere.
    pub layout_out: Option<PathBuf>,
    /// The located H1 bars to draw on `/viz/h1`, if any.
    pub h1: Option<H1Source>,
}

impl ExportOptions {
    /// A positive speed scale, a layout path that can be written, a valid
    /// bar filter and a frame step of at least 1; the error names the option.
    pub fn validate(&self) -> Result<(), VizError> {
        if let Some(v) = self.viz.speed_max.filter(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(VizError::Option(format!(
                "--speed-max {v}: must be a speed > 0 in m/s, e.g. 0.05"
            )));
        }
        if let Some(p) = &self.layout_out {
            super::layout::check_path(p).map_err(VizError::Option)?;
        }
        if let Some(h) = &self.h1 {
            h.filter
                .validate()
                .map_err(|e| VizError::Option(e.to_string()))?;
        }
        if self.every == 0 {
            return Err(VizError::Option("--every must be at least 1".into()));
        }
        Ok(())
    }
}

/// `/viz/h1`: the located bars of an `analyze` output, those `filter` keeps,
/// drawn at every frame the analysis read.
#[derive(Debug, Clone, PartialEq)]
pub struct H1Source {
    /// The analysis: its directory or its `barcodes.json`.
    pub analysis: PathBuf,
    /// Which bars are drawn.
    pub filter: H1Filter,
}

/// What `export_viz` wrote.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ExportReport {
    /// Messages copied from the input.
    pub copied: u64,
    /// Messages of the input outside the window, left out.
    pub outside_window: u64,
    /// Viewer messages of the input that were dropped (replaced).
    pub replaced: u64,
    /// Frames drawn.
    pub frames: u64,
    /// Viewer messages written.
    pub viz_messages: u64,
    /// Input size, bytes.
    pub input_bytes: u64,
    /// Output size, bytes.
    pub output_bytes: u64,
}

/// The frames of the window, every N-th, as viewer messages (lazily).
struct Drawn {
    frames: Frames,
    every: u64,
    seen: u64,
    builder: VizBuilder,
    events: VecDeque<(u64, pb::Event)>,
    queue: VecDeque<VizMessage>,
    frames_drawn: u64,
    /// The bars drawn on `/viz/h1`, by the log time of their frame.
    h1: HashMap<u64, Vec<PlacedBar>>,
    /// The material over the window's frames, for the layout's camera.
    material: Material,
    radius: Vec<f64>,
    plate: Option<pb::Plate>,
}

impl Drawn {
    /// Log time of the next viewer message (building the next frame's if needed).
    fn peek_time(&mut self) -> Result<Option<u64>, VizError> {
        while self.queue.is_empty() {
            let Some(frame) = self.frames.next() else {
                return Ok(None);
            };
            let frame = frame?;
            let k = self.seen;
            self.seen += 1;
            self.material.add_particles(&frame.particles, &self.radius);
            if let (Some(f), Some(g)) = (&frame.plate, &self.plate) {
                self.material.add_plate(g, f.x_center, f.y_bottom);
            }
            let t = crate::record::time_to_ns(frame.time).unwrap_or(u64::MAX);
            let bars: Option<Vec<&PlacedBar>> = self.h1.get(&t).map(|b| b.iter().collect());
            if !k.is_multiple_of(self.every) {
                // a frame the analysis read, not drawn: its bars only
                if let Some(bars) = &bars {
                    finite::particles(&frame.particles)?;
                    self.queue.push_back(self.builder.h1(&frame, bars)?);
                }
                continue;
            }
            finite::particles(&frame.particles)?;
            if let Some(c) = &frame.contacts {
                finite::contacts(c)?;
            }
            if let Some(p) = &frame.plate {
                finite::plate(p)?;
            }
            while self.events.front().is_some_and(|(et, _)| *et <= t) {
                if let Some((_, e)) = self.events.pop_front() {
                    finite::event(&e)?;
                    self.builder.note_event(&e);
                }
            }
            self.queue
                .extend(self.builder.build(&frame, bars.as_deref())?);
            self.frames_drawn += 1;
        }
        Ok(self.queue.front().map(|m| m.log_time))
    }
}

/// The log-time window of `spec` in `log`: from the first to the last frame
/// that `slope-topo analyze --window` selects (frame times jitter around
/// their grid by up to half a step, and a quarter frame of slack keeps
/// "..30ms" inclusive), every message of the input in between.
fn window(log: &Log, spec: WindowSpec) -> Result<Window, VizError> {
    let frames = crate::replay::window::select_frames(log, spec, 1).unwrap_or_default();
    Ok(match (frames.first(), frames.last()) {
        (Some(&a), Some(&b)) => Window {
            start_ns: a,
            end_ns: b.saturating_add(1),
        },
        _ => Window {
            start_ns: 0,
            end_ns: 0,
        },
    })
}

/// Which messages of the input the copy keeps: those of the window, and
/// `/dem/scene` and the bond key frame before the window whatever it is.
struct WindowCut {
    window: Window,
    /// Bond frames refer to key frames (schema v2+, `record::bond_set`).
    keyed_bonds: bool,
    /// The last bond key frame before the window, not written yet.
    held_key: Option<(MessageHeader, Vec<u8>)>,
}

impl WindowCut {
    /// Whether a message of `topic` is copied; a bond key frame before the
    /// window is held for [`WindowCut::due_key`] instead.
    fn keeps(&mut self, topic: Option<Topic>, header: &MessageHeader, data: &[u8]) -> bool {
        if topic == Some(Topic::Scene) || self.window.contains(header.log_time) {
            return true;
        }
        if self.keyed_bonds
            && topic == Some(Topic::Bonds)
            && header.log_time < self.window.start_ns
            && <pb::BondFrame as prost::Message>::decode(data).is_ok_and(|f| bond_set::is_key(&f))
        {
            self.held_key = Some((*header, data.to_vec()));
        }
        false
    }

    /// The held key frame, to write before the window's first message (which
    /// `topic` begins unless it is the scene), so the copy stays in time order.
    fn due_key(&mut self, topic: Option<Topic>) -> Option<(MessageHeader, Vec<u8>)> {
        if topic == Some(Topic::Scene) {
            return None;
        }
        self.held_key.take()
    }
}

/// The output file being written: channels and schemas mapped from the input.
struct Copy<'w> {
    out: mcap::Writer<&'w mut BufWriter<File>>,
    path: String,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    channels: HashMap<u16, mcap::records::Channel>,
    channel_map: HashMap<u16, u16>,
    viz_channels: BTreeMap<VizTopic, u16>,
    sequences: BTreeMap<VizTopic, u32>,
}

impl<'w> Copy<'w> {
    /// An MCAP writer on `file`, the output at `path`.
    fn create(file: &'w mut OutFile, path: &Path) -> Result<Copy<'w>, VizError> {
        let path = path.display().to_string();
        let out = crate::record::copy_write_options()
            .library(format!(
                "slope {CODE_VERSION} export-viz (mcap {})",
                mcap::VERSION
            ))
            .create(file.writer())
            .map_err(|source| VizError::Mcap {
                what: "writing",
                path: path.clone(),
                source,
            })?;
        Ok(Copy {
            out,
            path,
            schemas: HashMap::new(),
            channels: HashMap::new(),
            channel_map: HashMap::new(),
            viz_channels: BTreeMap::new(),
            sequences: BTreeMap::new(),
        })
    }

    fn err(&self) -> impl Fn(mcap::McapError) -> VizError + '_ {
        |source| VizError::Mcap {
            what: "writing",
            path: self.path.clone(),
            source,
        }
    }

    /// The output channel of input channel `id` (`None`: unknown or a viewer topic).
    fn channel(&mut self, id: u16) -> Result<Option<u16>, VizError> {
        if let Some(&c) = self.channel_map.get(&id) {
            return Ok(Some(c));
        }
        let Some(c) = self.channels.get(&id).cloned() else {
            return Ok(None);
        };
        let schema = match self.schemas.get(&c.schema_id).cloned() {
            Some((name, encoding, data)) => {
                self.out
                    .add_schema(&name, &encoding, &data)
                    .map_err(|source| VizError::Mcap {
                        what: "writing",
                        path: self.path.clone(),
                        source,
                    })?
            }
            None => 0,
        };
        let out = self
            .out
            .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
            .map_err(self.err())?;
        self.channel_map.insert(id, out);
        Ok(Some(out))
    }

    /// Copies a message of the input; `false` when its channel is unknown.
    fn message(&mut self, header: MessageHeader, data: &[u8]) -> Result<bool, VizError> {
        let Some(channel_id) = self.channel(header.channel_id)? else {
            return Ok(false);
        };
        self.out
            .write_to_known_channel(
                &MessageHeader {
                    channel_id,
                    ..header
                },
                data,
            )
            .map_err(self.err())?;
        Ok(true)
    }

    fn viz(&mut self, m: &VizMessage) -> Result<(), VizError> {
        let id = match self.viz_channels.get(&m.topic) {
            Some(&id) => id,
            None => {
                let s = m.topic.schema();
                let sid = self
                    .out
                    .add_schema(&s.name, &s.encoding, &s.data)
                    .map_err(self.err())?;
                let id = self
                    .out
                    .add_channel(
                        sid,
                        m.topic.name(),
                        m.topic.message_encoding(),
                        &BTreeMap::new(),
                    )
                    .map_err(self.err())?;
                self.viz_channels.insert(m.topic, id);
                id
            }
        };
        let seq = self.sequences.entry(m.topic).or_default();
        let header = MessageHeader {
            channel_id: id,
            sequence: *seq,
            log_time: m.log_time,
            publish_time: m.log_time,
        };
        *seq = seq.wrapping_add(1);
        self.out
            .write_to_known_channel(&header, &m.data)
            .map_err(|source| VizError::Mcap {
                what: "writing",
                path: self.path.clone(),
                source,
            })
    }

    /// Writes the viewer messages of `drawn` due before `before` (all of
    /// them: `None`).
    fn viz_until(
        &mut self,
        drawn: &mut Drawn,
        before: Option<u64>,
        report: &mut ExportReport,
    ) -> Result<(), VizError> {
        while drawn
            .peek_time()?
            .is_some_and(|t| before.is_none_or(|b| t < b))
        {
            if let Some(m) = drawn.queue.pop_front() {
                self.viz(&m)?;
                report.viz_messages += 1;
            }
        }
        Ok(())
    }

    /// The attachments and metadata of the input, then the viewer topics'
    /// metadata record; closes the MCAP.
    fn finish(mut self, kept: Kept, opts: &ExportOptions, frames: u64) -> Result<(), VizError> {
        let Kept {
            mut metadata,
            attachments,
        } = kept;
        // Metadata and attachments last: written earlier they would end a chunk.
        for a in &attachments {
            self.out.attach(a).map_err(self.err())?;
        }
        metadata.push(viz_metadata(opts, frames));
        for m in &metadata {
            self.out.write_metadata(m).map_err(self.err())?;
        }
        self.out.finish().map_err(self.err())?;
        Ok(())
    }
}

/// The input's metadata and attachments, written after the messages.
#[derive(Default)]
struct Kept {
    metadata: Vec<Metadata>,
    attachments: Vec<Attachment<'static>>,
}

/// The [`VIZ_METADATA`] record: how the viewer topics were made.
fn viz_metadata(opts: &ExportOptions, frames: u64) -> Metadata {
    let mut m = Metadata {
        name: VIZ_METADATA.into(),
        metadata: BTreeMap::from([
            (
                "made_by".into(),
                format!("slope-topo export-viz ({CODE_VERSION})"),
            ),
            ("every".into(), opts.every.to_string()),
            ("window".into(), opts.window.to_string()),
            ("frames".into(), frames.to_string()),
        ]),
    };
    if let Some(src) = &opts.h1 {
        m.metadata.extend([
            ("h1_analysis".into(), src.analysis.display().to_string()),
            ("h1_drawn".into(), src.filter.describe()),
            (
                "h1_beyond".into(),
                src.filter.beyond.map_or("none".into(), |b| b.to_string()),
            ),
            (
                "h1_min_persistence".into(),
                src.filter.min_persistence.to_string(),
            ),
        ]);
    }
    m
}

/// Copies `input` to `output` with the viewer topics of the frames `opts` selects.
pub fn export_viz(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
    opts: &ExportOptions,
) -> Result<ExportReport, VizError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    opts.validate()?;
    let log = Log::open(input)?;
    let win = checked_window(&log, input, output, opts)?;
    let mut drawn = Drawn::new(&log, win, opts)?;
    let mut file = OutFile::create(output)?;
    let mut copy = Copy::create(&mut file, output)?;
    let mut report = ExportReport {
        input_bytes: log.file_size(),
        ..Default::default()
    };
    let cut = WindowCut {
        window: win,
        keyed_bonds: log.scene().schema_version >= 2,
        held_key: None,
    };
    let kept = copy_records(input, cut, &mut copy, &mut drawn, &mut report)?;
    copy.viz_until(&mut drawn, None, &mut report)?;
    report.frames = drawn.frames_drawn;
    copy.finish(kept, opts, report.frames)?;
    file.finish()?;
    report.output_bytes = std::fs::metadata(output)
        .map_err(|e| FileError::new(output, e))?
        .len();
    if let Some(path) = &opts.layout_out {
        let extent = drawn.material.extent();
        let text = super::layout::layout_text(log.scene(), &extent, opts.h1.is_some());
        let mut f = OutFile::create(path)?;
        f.put(text.as_bytes())?;
        f.finish()?;
    }
    Ok(report)
}

/// The window of `opts`, refused when it holds no frame or the output is
/// the input.
fn checked_window(
    log: &Log,
    input: &Path,
    output: &Path,
    opts: &ExportOptions,
) -> Result<Window, VizError> {
    let in_path = input.display().to_string();
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(VizError::SameFile { path: in_path });
        }
    }
    let win = window(log, opts.window)?;
    let frames_in_window = log
        .frame_times(Topic::Particles)?
        .into_iter()
        .filter(|t| win.contains(*t))
        .count();
    if frames_in_window == 0 {
        let (start, end) = log.time_range_s();
        return Err(VizError::NoFrames {
            path: in_path,
            window: opts.window.to_string(),
            start,
            end,
        });
    }
    Ok(win)
}

impl Drawn {
    /// The window's frames of `log` to draw, with the log's bond-break
    /// events and the bars of `opts.h1`.
    fn new(log: &Log, win: Window, opts: &ExportOptions) -> Result<Drawn, VizError> {
        let mut events = VecDeque::new();
        if log.message_count(Topic::Events) > 0 {
            let mut it = log.messages(Window::ALL, &[Topic::Events])?;
            while let Some(m) = it.next_stamped() {
                if let (t, Record::Event(e)) = m? {
                    if e.kind == pb::EventKind::BondBroken as i32 {
                        events.push_back((t, e));
                    }
                }
            }
        }
        let mut builder = VizBuilder::new(log.scene(), opts.viz);
        // The readings topics read the log's first frame, as `kinematics` does.
        if let Some(first) = log.frames(Window::ALL)?.next().transpose()? {
            builder.start(log.scene(), &first);
        }
        let h1 = match &opts.h1 {
            Some(src) => h1_bars(log, src)?,
            None => HashMap::new(),
        };
        Ok(Drawn {
            frames: log.frames(win)?,
            every: opts.every,
            seen: 0,
            builder,
            events,
            queue: VecDeque::new(),
            frames_drawn: 0,
            h1,
            material: Material::default(),
            radius: log.scene().radius.clone(),
            plate: log.scene().plate,
        })
    }
}

/// Reads the input's records in file order and copies those `cut` keeps,
/// each after the viewer messages of the frames before it; viewer topics
/// of the input are dropped. Returns the metadata and attachments, which
/// are written last.
fn copy_records(
    input: &Path,
    mut cut: WindowCut,
    copy: &mut Copy,
    drawn: &mut Drawn,
    report: &mut ExportReport,
) -> Result<Kept, VizError> {
    let in_path = input.display().to_string();
    let read_err = |source| VizError::Mcap {
        what: "reading",
        path: in_path.clone(),
        source,
    };
    let io_err = |source| VizError::Io {
        what: "reading",
        path: in_path.clone(),
        source,
    };
    let mut file = File::open(input).map_err(io_err)?;
    let mut kept = Kept::default();
    let mut reader = LinearReader::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(read_err)? {
            LinearReadEvent::ReadRequest(n) => {
                let got = file.read(reader.insert(n)).map_err(io_err)?;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { opcode, data } => {
                if opcode == op::DATA_END {
                    break; // the summary is rebuilt by the writer
                }
                match mcap::parse_record(opcode, data).map_err(read_err)? {
                    McapRecord::Schema { header, data } => {
                        copy.schemas
                            .insert(header.id, (header.name, header.encoding, data.into_owned()));
                    }
                    McapRecord::Channel(c) => {
                        copy.channels.insert(c.id, c);
                    }
                    McapRecord::Message { header, data } => {
                        copy_message(header, &data, &mut cut, copy, drawn, report)?;
                    }
                    McapRecord::Metadata(m) if m.name != VIZ_METADATA => kept.metadata.push(m),
                    McapRecord::Attachment { header, data, .. } => {
                        kept.attachments.push(Attachment {
                            log_time: header.log_time,
                            create_time: header.create_time,
                            name: header.name,
                            media_type: header.media_type,
                            data: std::borrow::Cow::Owned(data.into_owned()),
                        })
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(kept)
}

/// One message of the input: dropped (a viewer topic), left out (outside
/// the window), or copied after the held bond key frame and the viewer
/// messages due before it.
fn copy_message(
    header: MessageHeader,
    data: &[u8],
    cut: &mut WindowCut,
    copy: &mut Copy,
    drawn: &mut Drawn,
    report: &mut ExportReport,
) -> Result<(), VizError> {
    let channel = copy.channels.get(&header.channel_id);
    if channel.is_some_and(|c| VizTopic::from_mcap_name(&c.topic).is_some()) {
        report.replaced += 1;
        return Ok(());
    }
    let topic = channel.and_then(|c| Topic::from_mcap_name(&c.topic));
    if !cut.keeps(topic, &header, data) {
        report.outside_window += 1;
        return Ok(());
    }
    if let Some((key_header, key)) = cut.due_key(topic) {
        if copy.message(key_header, &key)? {
            report.outside_window -= 1;
            report.copied += 1;
        }
    }
    // Viewer messages of frames before this message go first.
    copy.viz_until(drawn, Some(header.log_time), report)?;
    if copy.message(header, data)? {
        report.copied += 1;
    }
    Ok(())
}

/// The bars of `src` that its filter keeps, by the log time of their frame;
/// refused when the analysis is not of `log` (a frame it read is not one of
/// the log's, or a particle id past the log's particles).
fn h1_bars(log: &Log, src: &H1Source) -> Result<HashMap<u64, Vec<PlacedBar>>, VizError> {
    let a =
        places::read(&src.analysis).map_err(|e| VizError::Option(format!("--analysis: {e}")))?;
    let frames: std::collections::HashSet<u64> =
        log.frame_times(Topic::Particles)?.into_iter().collect();
    let n = log.scene().radius.len() as u32;
    let not_of_log = |why: String| {
        VizError::Option(format!(
            "--analysis {}: {why}; analyse this log (slope-topo analyze {} --out DIR) and give DIR",
            src.analysis.display(),
            log.path().display()
        ))
    };
    let mut out = HashMap::new();
    for f in a.frames {
        let t = crate::record::time_to_ns(f.time).unwrap_or(u64::MAX);
        if !frames.contains(&t) {
            return Err(not_of_log(format!(
                "its frame at {} s is no frame of the log",
                f.time
            )));
        }
        let bars: Vec<PlacedBar> = f
            .h1_bars
            .unwrap_or_default()
            .into_iter()
            .filter(|b| src.filter.keeps(&b.bar))
            .collect();
        if let Some(b) = bars
            .iter()
            .find(|b| b.bar.cycle.iter().chain(&b.bar.birth_edge).any(|&k| k >= n))
        {
            return Err(not_of_log(format!(
                "a bar at {} s names particle {:?}, but the log has {n} particles",
                f.time, b.bar.birth_edge
            )));
        }
        out.insert(t, bars);
    }
    Ok(out)
}

//! `export_viz`: copies a log and adds the viewer topics, built from its
//! `/dem/*` frames through the replay module. Everything of the input is kept
//! (messages, schemas, channels, metadata, attachments) except earlier viewer
//! topics, which are replaced. Viewer messages are written right after the
//! frame they are drawn from, so the copy stays in log-time order.

use super::builder::{VizBuilder, VizMessage, VizOptions};
use super::error::VizError;
use super::topic::VizTopic;
use crate::analysis::run::WindowSpec;
use crate::record::{finite, pb, Record, Topic, CODE_VERSION};
use crate::replay::{Frames, Log, Window};
use mcap::records::{op, Metadata, Record as McapRecord};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::Attachment;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::fs::File;
use std::io::{BufWriter, Read};
use std::path::Path;

/// Name of the metadata record that says how the viewer topics were made.
pub const VIZ_METADATA: &str = "slope.viz";

/// What to export.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// Draw every N-th recorded frame of the window (1 = all).
    pub every: u64,
    /// The frames to draw (the whole log is copied either way).
    pub window: WindowSpec,
    /// What the viewer topics show.
    pub viz: VizOptions,
}

/// What `export_viz` wrote.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct ExportReport {
    /// Messages copied from the input.
    pub copied: u64,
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
            if !k.is_multiple_of(self.every) {
                continue;
            }
            finite::particles(&frame.particles)?;
            if let Some(c) = &frame.contacts {
                finite::contacts(c)?;
            }
            if let Some(p) = &frame.plate {
                finite::plate(p)?;
            }
            let t = crate::record::time_to_ns(frame.time).unwrap_or(u64::MAX);
            while self.events.front().is_some_and(|(et, _)| *et <= t) {
                if let Some((_, e)) = self.events.pop_front() {
                    finite::event(&e)?;
                    self.builder.note_event(&e);
                }
            }
            self.queue.extend(self.builder.build(&frame)?);
            self.frames_drawn += 1;
        }
        Ok(self.queue.front().map(|m| m.log_time))
    }
}

/// The log-time window of `spec` in `log`.
fn window(log: &Log, spec: WindowSpec) -> Result<Window, VizError> {
    match spec {
        WindowSpec::Range(a, b) => {
            let w = Window::seconds(a, b);
            Ok(Window {
                end_ns: w.end_ns.saturating_add(1),
                ..w
            })
        }
        WindowSpec::At(t) => {
            let times = log.frame_times(Topic::Particles)?;
            let want = crate::record::time_to_ns(t.max(0.0)).unwrap_or(u64::MAX);
            let best = times.iter().copied().min_by_key(|&x| x.abs_diff(want));
            Ok(best.map_or(
                Window {
                    start_ns: 0,
                    end_ns: 0,
                },
                |x| Window {
                    start_ns: x,
                    end_ns: x + 1,
                },
            ))
        }
    }
}

/// The output file being written: channels and schemas mapped from the input.
struct Copy {
    out: mcap::Writer<BufWriter<File>>,
    path: String,
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    channels: HashMap<u16, mcap::records::Channel>,
    channel_map: HashMap<u16, u16>,
    viz_channels: BTreeMap<VizTopic, u16>,
    sequences: BTreeMap<VizTopic, u32>,
}

impl Copy {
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
                    .add_channel(sid, m.topic.name(), &s.encoding, &BTreeMap::new())
                    .map_err(self.err())?;
                self.viz_channels.insert(m.topic, id);
                id
            }
        };
        let seq = self.sequences.entry(m.topic).or_default();
        let header = mcap::records::MessageHeader {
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
}

/// Copies `input` to `output` with the viewer topics of the frames `opts` selects.
pub fn export_viz(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
    opts: &ExportOptions,
) -> Result<ExportReport, VizError> {
    let (input, output) = (input.as_ref(), output.as_ref());
    let (in_path, out_path) = (input.display().to_string(), output.display().to_string());
    if opts.every == 0 {
        return Err(VizError::Option("--every must be at least 1".into()));
    }
    let log = Log::open(input)?;
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize()) {
        if a == b {
            return Err(VizError::SameFile { path: in_path });
        }
    }
    let win = window(&log, opts.window)?;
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
    let mut drawn = Drawn {
        frames: log.frames(win)?,
        every: opts.every,
        seen: 0,
        builder: VizBuilder::new(log.scene(), opts.viz),
        events,
        queue: VecDeque::new(),
        frames_drawn: 0,
    };
    let io_out = |source| VizError::Io {
        what: "writing",
        path: out_path.clone(),
        source,
    };
    let file = File::create(output).map_err(io_out)?;
    let out = crate::record::copy_write_options()
        .library(format!(
            "slope {CODE_VERSION} export-viz (mcap {})",
            mcap::VERSION
        ))
        .create(BufWriter::new(file))
        .map_err(|source| VizError::Mcap {
            what: "writing",
            path: out_path.clone(),
            source,
        })?;
    let mut copy = Copy {
        out,
        path: out_path.clone(),
        schemas: HashMap::new(),
        channels: HashMap::new(),
        channel_map: HashMap::new(),
        viz_channels: BTreeMap::new(),
        sequences: BTreeMap::new(),
    };
    let mut report = ExportReport {
        input_bytes: log.file_size(),
        ..Default::default()
    };
    let mut metadata: Vec<Metadata> = Vec::new();
    let mut attachments: Vec<Attachment<'static>> = Vec::new();
    let read_err = |source| VizError::Mcap {
        what: "reading",
        path: in_path.clone(),
        source,
    };
    let mut file = File::open(input).map_err(|source| VizError::Io {
        what: "reading",
        path: in_path.clone(),
        source,
    })?;
    let mut reader = LinearReader::new();
    while let Some(event) = reader.next_event() {
        match event.map_err(read_err)? {
            LinearReadEvent::ReadRequest(n) => {
                let got = file.read(reader.insert(n)).map_err(|source| VizError::Io {
                    what: "reading",
                    path: in_path.clone(),
                    source,
                })?;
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
                        let is_viz = copy
                            .channels
                            .get(&header.channel_id)
                            .is_some_and(|c| VizTopic::from_mcap_name(&c.topic).is_some());
                        if is_viz {
                            report.replaced += 1;
                            continue;
                        }
                        // Viewer messages of frames before this message go first.
                        while drawn.peek_time()?.is_some_and(|t| t < header.log_time) {
                            if let Some(m) = drawn.queue.pop_front() {
                                copy.viz(&m)?;
                                report.viz_messages += 1;
                            }
                        }
                        if let Some(channel_id) = copy.channel(header.channel_id)? {
                            copy.out
                                .write_to_known_channel(
                                    &mcap::records::MessageHeader {
                                        channel_id,
                                        ..header
                                    },
                                    &data,
                                )
                                .map_err(copy.err())?;
                            report.copied += 1;
                        }
                    }
                    McapRecord::Metadata(m) if m.name != VIZ_METADATA => metadata.push(m),
                    McapRecord::Attachment { header, data, .. } => attachments.push(Attachment {
                        log_time: header.log_time,
                        create_time: header.create_time,
                        name: header.name,
                        media_type: header.media_type,
                        data: std::borrow::Cow::Owned(data.into_owned()),
                    }),
                    _ => {}
                }
            }
        }
    }
    while drawn.peek_time()?.is_some() {
        if let Some(m) = drawn.queue.pop_front() {
            copy.viz(&m)?;
            report.viz_messages += 1;
        }
    }
    report.frames = drawn.frames_drawn;
    // Metadata and attachments last: written earlier they would end a chunk.
    for a in &attachments {
        copy.out.attach(a).map_err(copy.err())?;
    }
    metadata.push(Metadata {
        name: VIZ_METADATA.into(),
        metadata: BTreeMap::from([
            (
                "made_by".into(),
                format!("slope-topo export-viz ({CODE_VERSION})"),
            ),
            ("every".into(), opts.every.to_string()),
            ("window".into(), opts.window.to_string()),
            ("frames".into(), report.frames.to_string()),
        ]),
    });
    for m in &metadata {
        copy.out.write_metadata(m).map_err(copy.err())?;
    }
    copy.out.finish().map_err(copy.err())?;
    let mut w = copy.out.into_inner();
    std::io::Write::flush(&mut w).map_err(io_out)?;
    report.output_bytes = std::fs::metadata(output).map_err(io_out)?.len();
    Ok(report)
}

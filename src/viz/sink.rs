//! `VizSink`: wraps the log's sink and adds the viewer topics while the
//! simulation records: every N-th frame into the file, and to a live viewer;
//! and writes the run's viewer layout once its first frame is known.

use super::builder::{VizBuilder, VizMessage, VizOptions};
use super::layout::SceneExtent;
use super::live::LiveView;
use crate::files::FileError;
use crate::record::{pb, McapSink, RecordError, RunStatus, Sink, Topic};
use crate::replay::Frame;
use prost::Message as _;
use std::path::PathBuf;

/// Where viewer messages go besides the live view: the log file.
pub trait VizOut {
    /// Writes one viewer message.
    fn write_viz(&mut self, m: &VizMessage) -> Result<(), RecordError>;
}

impl VizOut for McapSink {
    fn write_viz(&mut self, m: &VizMessage) -> Result<(), RecordError> {
        let s = m.topic.schema();
        self.write_foreign(
            m.topic.name(),
            (&s.name, &s.encoding, &s.data),
            m.log_time,
            &m.data,
        )
    }
}

impl<T: VizOut + ?Sized> VizOut for &mut T {
    fn write_viz(&mut self, m: &VizMessage) -> Result<(), RecordError> {
        (**self).write_viz(m)
    }
}

/// A sink that passes everything to `inner` and adds the viewer topics of
/// every `every`-th frame (counting from the first) to it, and of every
/// frame to a live viewer while one is subscribed. With neither, it only
/// passes through. Frames are copied only when they will be drawn.
pub struct VizSink<S> {
    inner: S,
    opts: VizOptions,
    every: u64,
    live: Option<LiveView>,
    builder: Option<VizBuilder>,
    scene: Option<pb::Scene>,
    /// The first frame, until the readings topics have read it.
    first: Option<Frame>,
    pending: Option<Frame>,
    frames: u64,
    viz_frames: u64,
    layout: Option<LayoutOut>,
}

/// The layout file to write, and what it is fitted to: the scene and the
/// first frame (as [`super::export`] reads them back from the log).
struct LayoutOut {
    path: PathBuf,
    scene: Option<pb::Scene>,
    particles: Option<pb::ParticleFrame>,
    plate: Option<pb::PlateFrame>,
}

impl<S: Sink + VizOut> VizSink<S> {
    /// Wraps `inner`: viewer topics every `every` frames into it (0: none),
    /// and to `live` when given.
    pub fn new(inner: S, every: u64, live: Option<LiveView>, opts: VizOptions) -> Self {
        Self {
            inner,
            opts,
            every,
            live,
            builder: None,
            scene: None,
            first: None,
            pending: None,
            frames: 0,
            viz_frames: 0,
            layout: None,
        }
    }

    /// Also writes the viewer layout of the run to `path` ([`super::layout`])
    /// at the end of its first frame.
    pub fn with_layout(mut self, path: PathBuf) -> Self {
        self.layout = Some(LayoutOut {
            path,
            scene: None,
            particles: None,
            plate: None,
        });
        self
    }

    /// Frames whose viewer topics went into the file.
    pub fn viz_frames(&self) -> u64 {
        self.viz_frames
    }

    /// The port of the live view, when there is one.
    pub fn live_port(&self) -> Option<u16> {
        self.live.as_ref().map(LiveView::port)
    }

    fn active(&self) -> bool {
        self.every > 0 || self.live.is_some() || self.layout.is_some()
    }

    /// The layout's part of the first frame, if a layout is still to be written.
    fn first_frame_layout(&mut self) -> Option<&mut LayoutOut> {
        let first = self.frames == 0;
        self.layout.as_mut().filter(|_| first)
    }

    fn file_due(&self) -> bool {
        self.every > 0 && self.frames.is_multiple_of(self.every)
    }

    fn live_due(&self) -> bool {
        self.live.as_ref().is_some_and(LiveView::has_viewer)
    }
}

/// A frame of `f`'s particles, the rest to be filled in as it arrives.
fn particles_only(f: &pb::ParticleFrame) -> Frame {
    Frame {
        step: f.step,
        time: f.time,
        particles: f.clone(),
        contacts: None,
        bonds: None,
        plate: None,
        stats: None,
    }
}

impl<S: Sink + VizOut> Sink for VizSink<S> {
    fn wants(&self, topic: Topic) -> bool {
        self.inner.wants(topic)
            || (self.active()
                && matches!(
                    topic,
                    Topic::Particles | Topic::Contacts | Topic::Plate | Topic::Events
                ))
            || (topic == Topic::Stats && self.live.is_some())
    }
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError> {
        self.inner.scene(s)?;
        if self.active() {
            self.builder = Some(VizBuilder::new(s, self.opts));
            self.scene = Some(s.clone());
        }
        if let Some(l) = self.layout.as_mut() {
            l.scene = Some(s.clone());
        }
        Ok(())
    }
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError> {
        // The inner sink runs the finite guards first: only checked frames are drawn.
        self.inner.particles(f)?;
        if let Some(l) = self.first_frame_layout() {
            l.particles = Some(f.clone());
        }
        if self.builder.is_some() && self.frames == 0 {
            self.first = Some(particles_only(f));
        }
        if self.builder.is_some() && (self.file_due() || self.live_due()) {
            crate::record::finite::particles(f)?;
            self.pending = Some(particles_only(f));
        }
        Ok(())
    }
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError> {
        self.inner.contacts(f)?;
        if let Some(p) = self.pending.as_mut().filter(|p| p.step == f.step) {
            crate::record::finite::contacts(f)?;
            p.contacts = Some(f.clone());
        }
        Ok(())
    }
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError> {
        self.inner.bonds(f)
    }
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError> {
        self.inner.plate(f)?;
        if let Some(l) = self.first_frame_layout() {
            l.plate = Some(*f);
        }
        if let Some(p) = self.first.as_mut().filter(|p| p.step == f.step) {
            p.plate = Some(*f);
        }
        if let Some(p) = self.pending.as_mut().filter(|p| p.step == f.step) {
            crate::record::finite::plate(f)?;
            p.plate = Some(*f);
        }
        Ok(())
    }
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError> {
        self.inner.stats(f)?;
        if let Some(live) = self.live.as_ref().filter(|l| l.has_stats_viewer()) {
            crate::record::finite::stats(f)?;
            if let Some(t) = crate::record::time_to_ns(f.time) {
                live.log_stats(t, &f.encode_to_vec());
            }
        }
        Ok(())
    }
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError> {
        // The inner sink checks the event, and skips it if it records no events.
        self.inner.event(e)?;
        if let Some(b) = self.builder.as_mut() {
            b.note_event(e);
        }
        Ok(())
    }
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError> {
        self.inner.checkpoint(c)
    }
    fn end_frame(&mut self) -> Result<(), RecordError> {
        self.inner.end_frame()?;
        if let Some(l) = self.first_frame_layout() {
            if let (Some(scene), Some(particles)) = (&l.scene, &l.particles) {
                let extent = SceneExtent::at_start(scene, particles, l.plate.as_ref());
                let text = super::layout::layout_text(scene, &extent, false);
                std::fs::write(&l.path, text).map_err(|e| FileError::new(&l.path, e))?;
            }
            self.layout = None;
        }
        if let (Some(first), Some(scene), Some(b)) =
            (self.first.take(), &self.scene, self.builder.as_mut())
        {
            b.start(scene, &first);
        }
        let (file, live) = (self.file_due(), self.live_due());
        self.frames += 1;
        let (Some(frame), Some(b)) = (self.pending.take(), self.builder.as_ref()) else {
            return Ok(());
        };
        let msgs = b.build(&frame, None)?;
        if file {
            for m in &msgs {
                self.inner.write_viz(m)?;
            }
            self.viz_frames += 1;
        }
        if let Some(l) = self.live.as_ref().filter(|_| live) {
            msgs.iter().for_each(|m| l.log(m));
        }
        Ok(())
    }
    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError> {
        let r = self.inner.finish(status);
        if let Some(mut l) = self.live.take() {
            l.stop();
        }
        r
    }
    fn bytes_written(&self) -> u64 {
        self.inner.bytes_written()
    }
}

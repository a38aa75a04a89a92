//! Frames: the per-frame messages of one step joined into a [`Frame`], and
//! the log times of a topic's messages read from the message indexes alone.

use super::open::read_record;
use super::{Log, Messages, Window};
use crate::record::{pb, Record, Topic};
use crate::replay::ReplayError;
use mcap::records::{op, MessageIndex};
use std::fs::File;

/// One recorded frame: the per-frame messages of one step, joined.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// The simulation step.
    pub step: u64,
    /// The simulated time, s.
    pub time: f64,
    /// The particle states.
    pub particles: pb::ParticleFrame,
    /// The contacts, when recorded.
    pub contacts: Option<pb::ContactFrame>,
    /// The intact bonds, when recorded.
    pub bonds: Option<pb::BondFrame>,
    /// The plate, when recorded.
    pub plate: Option<pb::PlateFrame>,
    /// The statistics, when recorded.
    pub stats: Option<pb::FrameStats>,
}

impl Log {
    /// The joined frames (particles with the contacts, bonds, plate and
    /// stats of the same step) in `window`. Steps without a particle frame
    /// (e.g. cut by the window edge in a recovered log) are skipped.
    pub fn frames(&self, window: Window) -> Result<Frames, ReplayError> {
        if self.message_count(Topic::Particles) == 0 {
            return Err(self.missing(Topic::Particles));
        }
        let topics = [
            Topic::Particles,
            Topic::Contacts,
            Topic::Bonds,
            Topic::Plate,
            Topic::Stats,
        ];
        Ok(Frames {
            inner: self.messages(window, &topics)?,
            pending: None,
        })
    }

    /// The log times (ns, ascending) of every message on `topic`, from the
    /// message indexes: no chunk is decompressed.
    pub fn frame_times(&self, topic: Topic) -> Result<Vec<u64>, ReplayError> {
        let ids: Vec<u16> = self
            .channel_topics
            .iter()
            .filter(|(_, t)| **t == topic)
            .map(|(id, _)| *id)
            .collect();
        let mut file = File::open(&self.path).map_err(ReplayError::io(&self.display))?;
        let mut times = Vec::new();
        for chunk in &self.summary.chunk_indexes {
            for id in &ids {
                let Some(&offset) = chunk.message_index_offsets.get(id) else {
                    continue;
                };
                let (_, body) = read_record(&mut file, &self.display, offset, None)?;
                crate::replay::lengths::check_record(op::MESSAGE_INDEX, &body).map_err(|what| {
                    ReplayError::Damaged {
                        path: self.display.clone(),
                        what,
                    }
                })?;
                match mcap::parse_record(op::MESSAGE_INDEX, &body) {
                    Ok(mcap::records::Record::MessageIndex(MessageIndex { records, .. })) => {
                        times.extend(records.iter().map(|e| e.log_time))
                    }
                    Ok(_) => {}
                    Err(e) => return Err(ReplayError::mcap(&self.display, "message index")(e)),
                }
            }
        }
        times.sort_unstable();
        let counted = self.message_count(topic);
        if times.len() as u64 != counted {
            return Err(ReplayError::Damaged {
                path: self.display.clone(),
                what: format!(
                    "the message indexes list {} {} messages, the statistics {counted}",
                    times.len(),
                    topic.name()
                ),
            });
        }
        Ok(times)
    }

    /// The message on `topic` whose log time is nearest to `time_s` (the
    /// earlier one on a tie); `None` if the topic has no messages.
    pub fn nearest_frame(&self, topic: Topic, time_s: f64) -> Result<Option<Record>, ReplayError> {
        let times = self.frame_times(topic)?;
        let t = crate::record::time_to_ns(time_s.max(0.0)).unwrap_or(u64::MAX);
        let i = times.partition_point(|&x| x < t);
        let best = match (i.checked_sub(1).map(|j| times[j]), times.get(i).copied()) {
            (Some(a), Some(b)) => Some(if t - a <= b - t { a } else { b }),
            (a, b) => a.or(b),
        };
        let Some(at) = best else { return Ok(None) };
        let mut it = self.messages(
            Window {
                start_ns: at,
                end_ns: at + 1,
            },
            &[topic],
        )?;
        it.next().transpose()
    }
}

/// Joined frames of a window (see [`Log::frames`]).
pub struct Frames {
    inner: Messages,
    pending: Option<Record>,
}

impl Frames {
    /// Bytes read from the file so far.
    pub fn bytes_read(&self) -> u64 {
        self.inner.bytes_read()
    }
}

impl Iterator for Frames {
    type Item = Result<Frame, ReplayError>;
    fn next(&mut self) -> Option<Self::Item> {
        loop {
            let first = match self.pending.take() {
                Some(r) => r,
                None => match self.inner.next()? {
                    Ok(r) => r,
                    Err(e) => return Some(Err(e)),
                },
            };
            let (step, time) = (first.step(), first.time());
            let mut parts = vec![first];
            loop {
                match self.inner.next() {
                    None => break,
                    Some(Err(e)) => return Some(Err(e)),
                    Some(Ok(r)) if r.step() == step => parts.push(r),
                    Some(Ok(r)) => {
                        self.pending = Some(r);
                        break;
                    }
                }
            }
            let (mut particles, mut contacts, mut bonds, mut plate, mut stats) =
                (None, None, None, None, None);
            for p in parts {
                match p {
                    Record::Particles(m) => particles = Some(m),
                    Record::Contacts(m) => contacts = Some(m),
                    Record::Bonds(m) => bonds = Some(m),
                    Record::Plate(m) => plate = Some(m),
                    Record::Stats(m) => stats = Some(m),
                    _ => {}
                }
            }
            if let Some(particles) = particles {
                return Some(Ok(Frame {
                    step,
                    time,
                    particles,
                    contacts,
                    bonds,
                    plate,
                    stats,
                }));
            }
        }
    }
}

//! `MemorySink`: keeps every message in memory, for tests of the simulation.

use super::{pb, Record, RecordError, RunStatus, Sink, Topic, TopicSet};

/// A [`Sink`] that keeps the messages it is given, in call order. It applies
/// the same checks as the MCAP sink (finite values, no write after finish).
#[derive(Debug, Clone, Default)]
pub struct MemorySink {
    /// The topics this sink wants.
    pub topics: TopicSet,
    /// Every message written, in call order.
    pub records: Vec<Record>,
    /// The status given to `finish`, once finished.
    pub status: Option<RunStatus>,
    bytes: u64,
}

impl MemorySink {
    /// A sink that wants `topics`.
    pub fn new(topics: TopicSet) -> Self {
        Self {
            topics,
            ..Default::default()
        }
    }

    /// The messages of one topic, in call order.
    pub fn of(&self, topic: Topic) -> impl Iterator<Item = &Record> {
        self.records.iter().filter(move |r| r.topic() == topic)
    }

    /// The particle frames, in call order.
    pub fn particle_frames(&self) -> impl Iterator<Item = &pb::ParticleFrame> {
        self.records.iter().filter_map(|r| match r {
            Record::Particles(f) => Some(f),
            _ => None,
        })
    }

    /// The events, in call order.
    pub fn events(&self) -> impl Iterator<Item = &pb::Event> {
        self.records.iter().filter_map(|r| match r {
            Record::Event(e) => Some(e),
            _ => None,
        })
    }

    fn push(&mut self, r: Record) -> Result<(), RecordError> {
        if self.status.is_some() {
            return Err(RecordError::Finished {
                topic: r.topic().name().into(),
            });
        }
        if !self.topics.contains(r.topic()) {
            return Ok(());
        }
        r.check_finite()?;
        self.bytes += r.encoded_len() as u64;
        self.records.push(r);
        Ok(())
    }
}

impl Sink for MemorySink {
    fn wants(&self, topic: Topic) -> bool {
        self.topics.contains(topic)
    }
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError> {
        self.push(Record::Scene(s.clone()))
    }
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError> {
        self.push(Record::Particles(f.clone()))
    }
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError> {
        self.push(Record::Contacts(f.clone()))
    }
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError> {
        self.push(Record::Bonds(f.clone()))
    }
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError> {
        self.push(Record::Plate(*f))
    }
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError> {
        self.push(Record::Stats(f.clone()))
    }
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError> {
        self.push(Record::Event(*e))
    }
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError> {
        self.push(Record::Checkpoint(c.clone()))
    }
    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError> {
        if self.status.is_some() {
            return Err(RecordError::Finished {
                topic: "run status".into(),
            });
        }
        self.status = Some(status.clone());
        Ok(())
    }
    fn bytes_written(&self) -> u64 {
        self.bytes
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_wanted_topics_and_refuses_nan_and_late_writes() {
        let mut s = MemorySink::new("particles,events".parse().unwrap());
        assert!(s.wants(Topic::Particles) && !s.wants(Topic::Contacts));
        s.particles(&pb::ParticleFrame {
            step: 1,
            x: vec![1.0],
            ..Default::default()
        })
        .unwrap();
        s.contacts(&pb::ContactFrame::default()).unwrap();
        assert_eq!(s.records.len(), 1, "unwanted topic is dropped");
        let bad = pb::ParticleFrame {
            step: 2,
            x: vec![f32::INFINITY],
            ..Default::default()
        };
        assert!(matches!(
            s.particles(&bad),
            Err(RecordError::NonFinite { .. })
        ));
        s.finish(&RunStatus::complete(2, 0.1)).unwrap();
        assert!(matches!(
            s.event(&pb::Event::default()),
            Err(RecordError::Finished { .. })
        ));
        assert!(s.bytes_written() > 0);
    }
}

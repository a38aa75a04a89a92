//! `Record`: one decoded message of any slope topic.

use super::{finite, pb, shuffle, RecordError, Topic};
use prost::Message as _;

/// A message that does not decode.
#[derive(Debug, thiserror::Error)]
pub enum DecodeError {
    /// Not valid protobuf for the schema.
    #[error(transparent)]
    Protobuf(#[from] prost::DecodeError),
    /// A `shuffled_f32` block of the wrong length.
    #[error(transparent)]
    Shuffle(#[from] shuffle::ShuffleError),
}

/// One decoded message of a slope log, tagged by its topic.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // boxed decoding would cost an allocation per frame
pub enum Record {
    /// `/dem/scene`
    Scene(pb::Scene),
    /// `/dem/particles`
    Particles(pb::ParticleFrame),
    /// `/dem/contacts`
    Contacts(pb::ContactFrame),
    /// `/dem/bonds`
    Bonds(pb::BondFrame),
    /// `/dem/plate`
    Plate(pb::PlateFrame),
    /// `/dem/stats`
    Stats(pb::FrameStats),
    /// `/dem/events`
    Event(pb::Event),
    /// `/dem/checkpoint`
    Checkpoint(pb::Checkpoint),
}

impl Record {
    /// The topic of the message.
    pub fn topic(&self) -> Topic {
        match self {
            Record::Scene(_) => Topic::Scene,
            Record::Particles(_) => Topic::Particles,
            Record::Contacts(_) => Topic::Contacts,
            Record::Bonds(_) => Topic::Bonds,
            Record::Plate(_) => Topic::Plate,
            Record::Stats(_) => Topic::Stats,
            Record::Event(_) => Topic::Events,
            Record::Checkpoint(_) => Topic::Checkpoint,
        }
    }

    /// The simulation step of the message (`start_step` for the scene).
    pub fn step(&self) -> u64 {
        match self {
            Record::Scene(m) => m.start_step,
            Record::Particles(m) => m.step,
            Record::Contacts(m) => m.step,
            Record::Bonds(m) => m.step,
            Record::Plate(m) => m.step,
            Record::Stats(m) => m.step,
            Record::Event(m) => m.step,
            Record::Checkpoint(m) => m.step,
        }
    }

    /// The simulated time of the message in s (`start_time` for the scene); its log time.
    pub fn time(&self) -> f64 {
        match self {
            Record::Scene(m) => m.start_time,
            Record::Particles(m) => m.time,
            Record::Contacts(m) => m.time,
            Record::Bonds(m) => m.time,
            Record::Plate(m) => m.time,
            Record::Stats(m) => m.time,
            Record::Event(m) => m.time,
            Record::Checkpoint(m) => m.time,
        }
    }

    /// The protobuf encoding of the message, appended to `buf`.
    pub fn encode(&self, buf: &mut Vec<u8>) {
        // Encoding into a Vec cannot fail (it grows as needed).
        match self {
            Record::Scene(m) => m.encode_raw(buf),
            Record::Particles(m) => m.encode_raw(buf),
            Record::Contacts(m) => m.encode_raw(buf),
            Record::Bonds(m) => m.encode_raw(buf),
            Record::Plate(m) => m.encode_raw(buf),
            Record::Stats(m) => m.encode_raw(buf),
            Record::Event(m) => m.encode_raw(buf),
            Record::Checkpoint(m) => m.encode_raw(buf),
        }
    }

    /// The encoded size in bytes.
    pub fn encoded_len(&self) -> usize {
        match self {
            Record::Scene(m) => m.encoded_len(),
            Record::Particles(m) => m.encoded_len(),
            Record::Contacts(m) => m.encoded_len(),
            Record::Bonds(m) => m.encoded_len(),
            Record::Plate(m) => m.encoded_len(),
            Record::Stats(m) => m.encoded_len(),
            Record::Event(m) => m.encoded_len(),
            Record::Checkpoint(m) => m.encoded_len(),
        }
    }

    /// Decodes a message of `topic` from its protobuf bytes, restoring
    /// shuffled float fields (see [`shuffle`]).
    pub fn decode(topic: Topic, data: &[u8]) -> Result<Record, DecodeError> {
        Ok(match topic {
            Topic::Scene => Record::Scene(pb::Scene::decode(data)?),
            Topic::Particles => {
                let mut f = pb::ParticleFrame::decode(data)?;
                shuffle::unpack_particles(&mut f)?;
                Record::Particles(f)
            }
            Topic::Contacts => {
                let mut f = pb::ContactFrame::decode(data)?;
                shuffle::unpack_contacts(&mut f)?;
                Record::Contacts(f)
            }
            Topic::Bonds => {
                let mut f = pb::BondFrame::decode(data)?;
                shuffle::unpack_bonds(&mut f)?;
                Record::Bonds(f)
            }
            Topic::Plate => Record::Plate(pb::PlateFrame::decode(data)?),
            Topic::Stats => Record::Stats(pb::FrameStats::decode(data)?),
            Topic::Events => Record::Event(pb::Event::decode(data)?),
            Topic::Checkpoint => Record::Checkpoint(pb::Checkpoint::decode(data)?),
        })
    }

    /// Checks that no float field is NaN or infinite (NaN only, for the scene).
    pub fn check_finite(&self) -> Result<(), RecordError> {
        match self {
            Record::Scene(m) => finite::scene(m),
            Record::Particles(m) => finite::particles(m),
            Record::Contacts(m) => finite::contacts(m),
            Record::Bonds(m) => finite::bonds(m),
            Record::Plate(m) => finite::plate(m),
            Record::Stats(m) => finite::stats(m),
            Record::Event(m) => finite::event(m),
            Record::Checkpoint(m) => finite::checkpoint(m),
        }
    }
}

//! The topics of a slope log, their message types, and topic selections.

use std::fmt;
use std::str::FromStr;

/// One topic of a slope log (docs/log-format.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Topic {
    /// `/dem/scene`: [`pb::Scene`](super::pb::Scene), once at the start.
    Scene,
    /// `/dem/particles`: [`pb::ParticleFrame`](super::pb::ParticleFrame) per frame.
    Particles,
    /// `/dem/contacts`: [`pb::ContactFrame`](super::pb::ContactFrame) per frame.
    Contacts,
    /// `/dem/bonds`: [`pb::BondFrame`](super::pb::BondFrame) per frame.
    Bonds,
    /// `/dem/plate`: [`pb::PlateFrame`](super::pb::PlateFrame) per frame.
    Plate,
    /// `/dem/stats`: [`pb::FrameStats`](super::pb::FrameStats) per frame.
    Stats,
    /// `/dem/events`: one [`pb::Event`](super::pb::Event) per event, at its exact step.
    Events,
    /// `/dem/checkpoint`: [`pb::Checkpoint`](super::pb::Checkpoint), restartable state.
    Checkpoint,
}

impl Topic {
    /// Every topic, in the order of the enum.
    pub const ALL: [Topic; 8] = [
        Topic::Scene,
        Topic::Particles,
        Topic::Contacts,
        Topic::Bonds,
        Topic::Plate,
        Topic::Stats,
        Topic::Events,
        Topic::Checkpoint,
    ];

    /// The MCAP topic name, e.g. `/dem/particles`.
    pub fn name(self) -> &'static str {
        match self {
            Topic::Scene => "/dem/scene",
            Topic::Particles => "/dem/particles",
            Topic::Contacts => "/dem/contacts",
            Topic::Bonds => "/dem/bonds",
            Topic::Plate => "/dem/plate",
            Topic::Stats => "/dem/stats",
            Topic::Events => "/dem/events",
            Topic::Checkpoint => "/dem/checkpoint",
        }
    }

    /// The short name used on the command line, e.g. `particles`.
    pub fn short_name(self) -> &'static str {
        &self.name()[5..]
    }

    /// The schema name: the full protobuf message name, e.g. `slope.v1.ParticleFrame`.
    pub fn schema_name(self) -> &'static str {
        match self {
            Topic::Scene => "slope.v1.Scene",
            Topic::Particles => "slope.v1.ParticleFrame",
            Topic::Contacts => "slope.v1.ContactFrame",
            Topic::Bonds => "slope.v1.BondFrame",
            Topic::Plate => "slope.v1.PlateFrame",
            Topic::Stats => "slope.v1.FrameStats",
            Topic::Events => "slope.v1.Event",
            Topic::Checkpoint => "slope.v1.Checkpoint",
        }
    }

    /// The topic with this MCAP topic name (`/dem/particles`), if it is one of ours.
    pub fn from_mcap_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// Topics written once per recorded frame (joined by step in the replay).
    pub fn is_frame(self) -> bool {
        matches!(
            self,
            Topic::Particles | Topic::Contacts | Topic::Bonds | Topic::Plate | Topic::Stats
        )
    }

    fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

impl fmt::Display for Topic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}

/// A topic name on the command line that is not a slope topic.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown topic `{0}`: expected one of scene, particles, contacts, bonds, plate, stats, events, checkpoint (or `all`)")]
pub struct TopicParseError(pub String);

impl FromStr for Topic {
    type Err = TopicParseError;
    /// Accepts the short name (`particles`) or the MCAP name (`/dem/particles`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let s = s.trim();
        Topic::ALL
            .into_iter()
            .find(|t| t.short_name() == s || t.name() == s)
            .ok_or_else(|| TopicParseError(s.to_string()))
    }
}

/// A set of topics, e.g. from `--topics particles,contacts,events`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicSet(u8);

impl TopicSet {
    /// Every topic.
    pub fn all() -> Self {
        Self(Topic::ALL.iter().fold(0, |m, t| m | t.bit()))
    }

    /// No topic.
    pub fn empty() -> Self {
        Self(0)
    }

    /// Whether `topic` is in the set.
    pub fn contains(self, topic: Topic) -> bool {
        self.0 & topic.bit() != 0
    }

    /// The set with `topic` added.
    pub fn with(self, topic: Topic) -> Self {
        Self(self.0 | topic.bit())
    }

    /// The set without `topic`.
    pub fn without(self, topic: Topic) -> Self {
        Self(self.0 & !topic.bit())
    }

    /// The topics in the set, in enum order.
    pub fn iter(self) -> impl Iterator<Item = Topic> {
        Topic::ALL.into_iter().filter(move |t| self.contains(*t))
    }
}

impl Default for TopicSet {
    fn default() -> Self {
        Self::all()
    }
}

impl FromIterator<Topic> for TopicSet {
    fn from_iter<I: IntoIterator<Item = Topic>>(iter: I) -> Self {
        iter.into_iter().fold(Self::empty(), Self::with)
    }
}

impl FromStr for TopicSet {
    type Err = TopicParseError;
    /// A comma-separated list of topics, or `all`. The scene is always
    /// included: a log without it cannot be replayed.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.trim() == "all" {
            return Ok(Self::all());
        }
        s.split(',')
            .filter(|p| !p.trim().is_empty())
            .map(Topic::from_str)
            .collect::<Result<TopicSet, _>>()
            .map(|set| set.with(Topic::Scene))
    }
}

impl fmt::Display for TopicSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let names: Vec<_> = self.iter().map(Topic::short_name).collect();
        f.write_str(&names.join(","))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in Topic::ALL {
            assert_eq!(t.to_string().parse::<Topic>().unwrap(), t);
            assert_eq!(t.name().parse::<Topic>().unwrap(), t);
            assert_eq!(Topic::from_mcap_name(t.name()), Some(t));
        }
        assert!("particle".parse::<Topic>().is_err());
    }

    #[test]
    fn topic_sets_parse() {
        let s: TopicSet = "particles, contacts,events".parse().unwrap();
        assert!(s.contains(Topic::Particles) && s.contains(Topic::Events));
        assert!(s.contains(Topic::Scene), "scene is always recorded");
        assert!(!s.contains(Topic::Bonds));
        assert_eq!(s.to_string(), "scene,particles,contacts,events");
        assert_eq!("all".parse::<TopicSet>().unwrap(), TopicSet::all());
        let e = "particles,foo".parse::<TopicSet>().unwrap_err();
        assert!(e.to_string().contains("`foo`"), "{e}");
    }
}

//! The viewer topics, their Foxglove schemas and the frame they are drawn in.

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::Encode;

/// The frame every viewer primitive is drawn in (`/tf` defines it).
pub const FRAME_ID: &str = "world";

/// The child frame `/tf` attaches to `world` (identity), so the viewer has a transform tree.
pub const CHILD_FRAME_ID: &str = "slope";

/// One viewer topic. The scene topics are Foxglove's own schemas, written as
/// protobuf; the plotted monitor reading is JSON with a JSON Schema.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum VizTopic {
    /// `/viz/particles`: `foxglove.SceneUpdate`, one sphere per particle, coloured by speed.
    Particles,
    /// `/viz/force_chains`: `foxglove.SceneUpdate`, LINE_LISTs above the spheres, by force class.
    ForceChains,
    /// `/viz/broken_bonds`: `foxglove.SceneUpdate`, a marker per bond broken so far.
    BrokenBonds,
    /// `/viz/monitor`: `foxglove.SceneUpdate`, the monitor's tagged grains and its disc.
    Monitor,
    /// `/viz/monitor_tagged`: JSON `slope.TaggedMonitor`, the tagged grains' mean, for plots.
    MonitorTagged,
    /// `/viz/slip`: `foxglove.SceneUpdate`, the traced slip surface, its exit and its reading.
    Slip,
    /// `/viz/h1`: `foxglove.SceneUpdate`, the located H1 bars of an analysis.
    H1,
    /// `/viz/plate`: `foxglove.SceneUpdate`, the loading plate as a box.
    Plate,
    /// `/tf`: `foxglove.FrameTransforms`, `world` → `slope` (identity).
    Tf,
}

/// The JSON Schema of `/viz/monitor_tagged`.
const TAGGED_SCHEMA: &str = r#"{"title":"slope.TaggedMonitor","description":"The monitoring point's tagged grains at one frame (src/kinematics/tagged.rs): their mean y-velocity over those still in the slope, absent when none is","type":"object","properties":{"monitor":{"type":"string"},"vy_m_s":{"type":"number"},"in_slope":{"type":"integer"},"left":{"type":"integer"},"grains":{"type":"integer"}},"required":["monitor","in_slope","left","grains"]}"#;

impl VizTopic {
    /// Every viewer topic, in the order they are written for a frame.
    pub const ALL: [VizTopic; 9] = [
        VizTopic::Tf,
        VizTopic::Particles,
        VizTopic::ForceChains,
        VizTopic::BrokenBonds,
        VizTopic::Monitor,
        VizTopic::MonitorTagged,
        VizTopic::Slip,
        VizTopic::H1,
        VizTopic::Plate,
    ];

    /// The MCAP topic name.
    pub fn name(self) -> &'static str {
        match self {
            VizTopic::Particles => "/viz/particles",
            VizTopic::ForceChains => "/viz/force_chains",
            VizTopic::BrokenBonds => "/viz/broken_bonds",
            VizTopic::Monitor => "/viz/monitor",
            VizTopic::MonitorTagged => "/viz/monitor_tagged",
            VizTopic::Slip => "/viz/slip",
            VizTopic::H1 => "/viz/h1",
            VizTopic::Plate => "/viz/plate",
            VizTopic::Tf => "/tf",
        }
    }

    /// The topic with this MCAP name, if it is a viewer topic.
    pub fn from_mcap_name(name: &str) -> Option<VizTopic> {
        VizTopic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The schema: name (`foxglove.SceneUpdate`), encoding (`protobuf`, or
    /// `jsonschema` for the JSON topic) and data (the FileDescriptorSet
    /// shipped with the `foxglove` crate, or the JSON Schema).
    pub fn schema(self) -> foxglove::Schema {
        let schema = match self {
            VizTopic::Tf => FrameTransforms::get_schema(),
            VizTopic::MonitorTagged => {
                return foxglove::Schema::new(
                    "slope.TaggedMonitor",
                    "jsonschema",
                    TAGGED_SCHEMA.as_bytes().to_vec(),
                )
            }
            _ => SceneUpdate::get_schema(),
        };
        // The crate's built-in types always carry a schema.
        schema.unwrap_or_else(|| foxglove::Schema::new("", "protobuf", Vec::new()))
    }

    /// The channel's message encoding: `protobuf`, or `json` for the JSON topic.
    pub fn message_encoding(self) -> &'static str {
        match self {
            VizTopic::MonitorTagged => "json",
            _ => "protobuf",
        }
    }

    /// The entity id of the topic's scene entity (stable across frames, so
    /// each frame replaces the previous one). Empty for `/tf` and the JSON topic.
    pub fn entity_id(self) -> &'static str {
        match self {
            VizTopic::Particles => "particles",
            VizTopic::ForceChains => "force_chains",
            VizTopic::BrokenBonds => "broken_bonds",
            VizTopic::Monitor => "monitor",
            VizTopic::Slip => "slip",
            VizTopic::H1 => "h1",
            VizTopic::Plate => "plate",
            VizTopic::Tf | VizTopic::MonitorTagged => "",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_foxglove_protobuf_or_a_json_schema() {
        for t in VizTopic::ALL {
            let s = t.schema();
            assert_eq!(VizTopic::from_mcap_name(t.name()), Some(t));
            if t == VizTopic::MonitorTagged {
                assert_eq!(
                    (s.encoding.as_str(), t.message_encoding()),
                    ("jsonschema", "json")
                );
                let j: serde_json::Value = serde_json::from_slice(&s.data).unwrap();
                assert_eq!(j["properties"]["vy_m_s"]["type"], "number");
                continue;
            }
            assert_eq!(
                (s.encoding.as_str(), t.message_encoding()),
                ("protobuf", "protobuf")
            );
            let want = if t == VizTopic::Tf {
                "foxglove.FrameTransforms"
            } else {
                "foxglove.SceneUpdate"
            };
            assert_eq!(s.name, want);
            assert!(s.data.len() > 500, "{} has a descriptor set", t.name());
        }
    }
}

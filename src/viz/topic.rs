//! The viewer topics, their Foxglove schemas and the frame they are drawn in.

use foxglove::messages::{FrameTransforms, SceneUpdate};
use foxglove::Encode;

/// The frame every viewer primitive is drawn in (`/tf` defines it).
pub const FRAME_ID: &str = "world";

/// The child frame `/tf` attaches to `world` (identity), so the viewer has a transform tree.
pub const CHILD_FRAME_ID: &str = "slope";

/// One viewer topic. All are Foxglove's own schemas, written as protobuf.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum VizTopic {
    /// `/viz/particles`: `foxglove.SceneUpdate`, one sphere per particle, coloured by speed.
    Particles,
    /// `/viz/force_chains`: `foxglove.SceneUpdate`, LINE_LISTs above the spheres, by force class.
    ForceChains,
    /// `/viz/broken_bonds`: `foxglove.SceneUpdate`, a marker per bond broken so far.
    BrokenBonds,
    /// `/viz/plate`: `foxglove.SceneUpdate`, the loading plate as a box.
    Plate,
    /// `/tf`: `foxglove.FrameTransforms`, `world` → `slope` (identity).
    Tf,
}

impl VizTopic {
    /// Every viewer topic, in the order they are written for a frame.
    pub const ALL: [VizTopic; 5] = [
        VizTopic::Tf,
        VizTopic::Particles,
        VizTopic::ForceChains,
        VizTopic::BrokenBonds,
        VizTopic::Plate,
    ];

    /// The MCAP topic name.
    pub fn name(self) -> &'static str {
        match self {
            VizTopic::Particles => "/viz/particles",
            VizTopic::ForceChains => "/viz/force_chains",
            VizTopic::BrokenBonds => "/viz/broken_bonds",
            VizTopic::Plate => "/viz/plate",
            VizTopic::Tf => "/tf",
        }
    }

    /// The topic with this MCAP name, if it is a viewer topic.
    pub fn from_mcap_name(name: &str) -> Option<VizTopic> {
        VizTopic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The Foxglove schema: name (`foxglove.SceneUpdate`), encoding (`protobuf`)
    /// and the FileDescriptorSet shipped with the `foxglove` crate.
    pub fn schema(self) -> foxglove::Schema {
        let schema = match self {
            VizTopic::Tf => FrameTransforms::get_schema(),
            _ => SceneUpdate::get_schema(),
        };
        // The crate's built-in types always carry a schema.
        schema.unwrap_or_else(|| foxglove::Schema::new("", "protobuf", Vec::new()))
    }

    /// The entity id of the topic's scene entity (stable across frames, so
    /// each frame replaces the previous one). Empty for `/tf`.
    pub fn entity_id(self) -> &'static str {
        match self {
            VizTopic::Particles => "particles",
            VizTopic::ForceChains => "force_chains",
            VizTopic::BrokenBonds => "broken_bonds",
            VizTopic::Plate => "plate",
            VizTopic::Tf => "",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_foxglove_protobuf() {
        for t in VizTopic::ALL {
            let s = t.schema();
            assert_eq!(s.encoding, "protobuf");
            let want = if t == VizTopic::Tf {
                "foxglove.FrameTransforms"
            } else {
                "foxglove.SceneUpdate"
            };
            assert_eq!(s.name, want);
            assert!(s.data.len() > 500, "{} has a descriptor set", t.name());
            assert_eq!(VizTopic::from_mcap_name(t.name()), Some(t));
        }
    }
}

//! `VizBuilder`: the viewer messages of one recorded frame, encoded and
//! checked. It holds what the frames do not repeat: the radii and plate
//! geometry of the scene, and the bonds broken so far.

use super::entities::{self, BrokenBond};
use super::primitives::{timestamp, Heights};
use super::readings;
use super::topic::{VizTopic, CHILD_FRAME_ID, FRAME_ID};
use crate::analysis::network::{self, ForceThreshold, Links, NetworkOptions, NodeRule};
use crate::analysis::places::PlacedBar;
use crate::analysis::region::Region;
use crate::kinematics::mechanism::{detect, MechanismOptions};
use crate::kinematics::pipeline::{default_monitor, plate_window};
use crate::kinematics::plate::PlateSample;
use crate::kinematics::reference::Reference;
use crate::kinematics::tagged::Tag;
use crate::record::{pb, time_to_ns, RecordError};
use crate::replay::Frame;
use foxglove::messages::{
    FrameTransform, FrameTransforms, Quaternion, SceneEntity, SceneUpdate, Vector3,
};
use prost::Message as _;

/// Speed at the top of the colour map when the scene has no moving plate, m/s.
pub const DEFAULT_SPEED_MAX: f64 = 0.1;

/// What the viewer topics show.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VizOptions {
    /// Which contacts are drawn as force chains: `Mean` (default) keeps the
    /// strong network, links with force ≥ the frame's mean.
    pub threshold: ForceThreshold,
    /// Speed at the top of the colour map, m/s; `None`: the plate's speed,
    /// or [`DEFAULT_SPEED_MAX`] without a moving plate.
    pub speed_max: Option<f64>,
}

impl Default for VizOptions {
    fn default() -> Self {
        Self {
            threshold: ForceThreshold::Mean,
            speed_max: None,
        }
    }
}

/// One encoded viewer message.
#[derive(Debug, Clone, PartialEq)]
pub struct VizMessage {
    /// Its topic.
    pub topic: VizTopic,
    /// Log time, ns (the frame's time; equal to every entity timestamp).
    pub log_time: u64,
    /// The protobuf bytes.
    pub data: Vec<u8>,
}

/// Builds the viewer messages of frames of one scene.
#[derive(Debug, Clone)]
pub struct VizBuilder {
    radius: Vec<f64>,
    plate: Option<pb::Plate>,
    r_max: f64,
    speed_max: f64,
    threshold: ForceThreshold,
    breaks: Vec<BrokenBond>,
    readings: Option<Readings>,
}

/// What the readings topics need of the log's first frame ([`VizBuilder::start`]).
#[derive(Debug, Clone)]
struct Readings {
    /// The scene (for the plate's footprint).
    scene: pb::Scene,
    /// The monitor's tagged grains, when the scene has a monitor.
    tag: Option<Tag>,
    /// The mechanism's reference and the plate at the first frame, when the
    /// scene has a plate.
    mechanism: Option<(Reference, PlateSample)>,
}

impl VizBuilder {
    /// A builder for the frames of `scene`.
    pub fn new(scene: &pb::Scene, opts: VizOptions) -> Self {
        let r_max = scene.radius.iter().copied().fold(0.0, f64::max);
        let plate_speed = scene
            .plate
            .as_ref()
            .map(|p| p.velocity_x.hypot(p.velocity_y))
            .filter(|v| v.is_finite() && *v > 0.0);
        Self {
            radius: scene.radius.clone(),
            plate: scene.plate,
            r_max: if r_max > 0.0 { r_max } else { 1e-3 },
            speed_max: opts.speed_max.or(plate_speed).unwrap_or(DEFAULT_SPEED_MAX),
            threshold: opts.threshold,
            breaks: Vec::new(),
            readings: None,
        }
    }

    /// Reads the log's first frame for the readings topics: E's tagged
    /// grains (the monitor `kinematics` reads) and the slip reading's
    /// reference, as `slope-topo kinematics` takes them. Without it, frames
    /// get no `/viz/monitor`, `/viz/monitor_tagged` or `/viz/slip`.
    pub fn start(&mut self, scene: &pb::Scene, first: &Frame) {
        let tag = default_monitor(&scene.monitors).map(|m| Tag::new(&first.particles, m));
        let p = &first.particles;
        let pos: Vec<[f64; 2]> =
            p.x.iter()
                .zip(&p.y)
                .map(|(&x, &y)| [x as f64, y as f64])
                .collect();
        let mechanism = match (&scene.plate, &first.plate) {
            (Some(_), Some(f)) => {
                Reference::new(&pos, &scene.radius).map(|r| (r, PlateSample::from(f)))
            }
            _ => None,
        };
        self.readings = Some(Readings {
            scene: scene.clone(),
            tag,
            mechanism,
        });
    }

    /// Notes an event: a broken bond gets a marker from now on.
    pub fn note_event(&mut self, e: &pb::Event) {
        if e.kind == pb::EventKind::BondBroken as i32 && e.x.is_finite() && e.y.is_finite() {
            self.breaks.push(BrokenBond {
                x: e.x,
                y: e.y,
                mode: e.mode,
            });
        }
    }

    /// Bonds broken so far.
    pub fn broken_bonds(&self) -> usize {
        self.breaks.len()
    }

    /// `/viz/h1` of `frame`: the located bars `bars` of an analysis of it.
    pub fn h1(&self, frame: &Frame, bars: &[&PlacedBar]) -> Result<VizMessage, RecordError> {
        let bad_time = || RecordError::Viewer {
            topic: VizTopic::H1.name().into(),
            reason: format!(
                "frame at step {} has time {} s, not a log time",
                frame.step, frame.time
            ),
        };
        let log_time = time_to_ns(frame.time).ok_or_else(bad_time)?;
        let ts = timestamp(log_time).ok_or_else(bad_time)?;
        let h = Heights::new(self.r_max);
        let e = readings::h1(bars, &frame.particles, 2.0 * self.r_max, &h, ts);
        scene_message(VizTopic::H1, log_time, e)
    }

    /// The viewer messages of `frame`, in [`VizTopic::ALL`] order, log time =
    /// the frame's time: `/viz/monitor` and `/viz/monitor_tagged` with a
    /// monitor, `/viz/slip` and `/viz/plate` with a plate (the first three
    /// after [`VizBuilder::start`]), `/viz/h1` when given its bars. The
    /// inputs must have passed [`crate::record::finite`]; the outputs are
    /// checked again.
    pub fn build(
        &self,
        frame: &Frame,
        h1: Option<&[&PlacedBar]>,
    ) -> Result<Vec<VizMessage>, RecordError> {
        let bad_time = |topic: VizTopic| RecordError::Viewer {
            topic: topic.name().into(),
            reason: format!(
                "frame at step {} has time {} s, not a log time",
                frame.step, frame.time
            ),
        };
        let log_time = time_to_ns(frame.time).ok_or_else(|| bad_time(VizTopic::Particles))?;
        let ts = timestamp(log_time).ok_or_else(|| bad_time(VizTopic::Particles))?;
        let mut out = Vec::with_capacity(VizTopic::ALL.len());
        let tf = FrameTransforms {
            transforms: vec![FrameTransform {
                timestamp: Some(ts),
                parent_frame_id: FRAME_ID.into(),
                child_frame_id: CHILD_FRAME_ID.into(),
                translation: Some(Vector3::default()),
                rotation: Some(Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                }),
            }],
        };
        out.push(VizMessage {
            topic: VizTopic::Tf,
            log_time,
            data: tf.encode_to_vec(),
        });
        let scene = |out: &mut Vec<VizMessage>, topic, entity| -> Result<(), RecordError> {
            out.push(scene_message(topic, log_time, entity)?);
            Ok(())
        };
        scene(
            &mut out,
            VizTopic::Particles,
            entities::particles(&frame.particles, &self.radius, self.speed_max, ts),
        )?;
        let net = network::build(
            frame,
            &self.radius,
            &NetworkOptions {
                region: Region::everything(),
                links: Links::Contacts,
                threshold: self.threshold,
                nodes: NodeRule::Loaded,
                members: None,
            },
        );
        // Classes are relative to the cut (the mean for the strong network),
        // or to the mean of the drawn links when there is no cut.
        let reference = if net.cut > 0.0 {
            net.cut
        } else {
            net.mean_force()
        };
        let d = 2.0 * self.r_max;
        let h = Heights::new(self.r_max);
        scene(
            &mut out,
            VizTopic::ForceChains,
            entities::force_chains(&net, reference, h.chains(), ts),
        )?;
        scene(
            &mut out,
            VizTopic::BrokenBonds,
            entities::broken_bonds(&self.breaks, 0.6 * d, h.broken_bonds(), ts),
        )?;
        if let Some(r) = &self.readings {
            if let Some(tag) = &r.tag {
                let mut s = tag.sample(&frame.particles, &self.radius);
                s.time = frame.time;
                let e = readings::monitor(tag, &s, &frame.particles, &self.radius, &h, ts);
                scene(&mut out, VizTopic::Monitor, e)?;
                out.push(VizMessage {
                    topic: VizTopic::MonitorTagged,
                    log_time,
                    data: readings::tagged_json(tag, &s),
                });
            }
            if let (None, Some(f)) = (&r.mechanism, &frame.plate) {
                // a plate but no reading: say so where the plate is
                let e = readings::no_slip([f.x_center, f.y_bottom], &h, ts);
                scene(&mut out, VizTopic::Slip, e)?;
            }
            if let Some((reference, first)) = &r.mechanism {
                let pos: Vec<[f64; 2]> = frame
                    .particles
                    .x
                    .iter()
                    .zip(&frame.particles.y)
                    .map(|(&x, &y)| [x as f64, y as f64])
                    .collect();
                let now = frame.plate.as_ref().map_or(*first, PlateSample::from);
                let window = plate_window(&r.scene, &[*first, now], frame.time);
                if let Some(w) = window {
                    let m = detect(reference, &pos, w, &MechanismOptions::default());
                    scene(&mut out, VizTopic::Slip, readings::slip(&m, d, &h, ts))?;
                }
            }
        }
        if let Some(bars) = h1 {
            out.push(self.h1(frame, bars)?);
        }
        if let (Some(f), Some(g)) = (&frame.plate, &self.plate) {
            let plate = entities::plate(f, g, d, h.plate_bottom(), ts);
            scene(&mut out, VizTopic::Plate, plate)?;
        }
        Ok(out)
    }
}

/// The checked, encoded `SceneUpdate` of one entity on `topic`.
pub(super) fn scene_message(
    topic: VizTopic,
    log_time: u64,
    entity: SceneEntity,
) -> Result<VizMessage, RecordError> {
    let u = SceneUpdate {
        deletions: Vec::new(),
        entities: vec![entity],
    };
    super::finite::scene_update(topic.name(), log_time, &u)?;
    Ok(VizMessage {
        topic,
        log_time,
        data: u.encode_to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(x: f32) -> Frame {
        Frame {
            step: 3,
            time: 0.002,
            particles: pb::ParticleFrame {
                step: 3,
                time: 0.002,
                x: vec![x, 0.003],
                y: vec![0.0, 0.0],
                vx: vec![0.01, 0.0],
                vy: vec![0.0, 0.0],
                ..Default::default()
            },
            contacts: None,
            bonds: None,
            plate: None,
            stats: None,
        }
    }

    #[test]
    fn a_frame_gives_tf_and_scene_updates_at_its_log_time() {
        let scene = pb::Scene {
            radius: vec![0.0015; 2],
            ..Default::default()
        };
        let mut b = VizBuilder::new(&scene, VizOptions::default());
        b.note_event(&pb::Event {
            kind: pb::EventKind::BondBroken as i32,
            x: 0.001,
            ..Default::default()
        });
        b.note_event(&pb::Event {
            kind: pb::EventKind::ContactMade as i32,
            ..Default::default()
        });
        assert_eq!(b.broken_bonds(), 1, "only bond breaks get markers");
        let msgs = b.build(&frame(0.0), None).unwrap();
        let topics: Vec<_> = msgs.iter().map(|m| m.topic).collect();
        assert_eq!(
            topics,
            [
                VizTopic::Tf,
                VizTopic::Particles,
                VizTopic::ForceChains,
                VizTopic::BrokenBonds
            ],
            "no plate in the scene, no /viz/plate"
        );
        assert!(msgs.iter().all(|m| m.log_time == 2_000_000));
        let u = SceneUpdate::decode(msgs[1].data.as_slice()).unwrap();
        assert_eq!(u.entities[0].timestamp.unwrap().total_nanos(), 2_000_000);
        assert_eq!(u.entities[0].spheres.len(), 2);
    }

    #[test]
    fn a_value_that_would_not_be_finite_is_refused_not_written() {
        // An infinite radius passes the scene guard (which allows inf, for rigid walls)
        // but cannot be drawn: the output guard names it.
        let scene = pb::Scene {
            radius: vec![f64::INFINITY, 0.0015],
            ..Default::default()
        };
        let b = VizBuilder::new(&scene, VizOptions::default());
        let e = b.build(&frame(0.0), None).unwrap_err().to_string();
        assert!(
            e.contains("/viz/particles") && e.contains("spheres[0]"),
            "{e}"
        );
        let late = Frame {
            time: -1.0,
            ..frame(0.0)
        };
        assert!(
            b.build(&late, None).is_err(),
            "negative time is no log time"
        );
    }
}

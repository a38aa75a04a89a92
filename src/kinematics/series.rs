//! One pass over a log: everything the kinematics stage needs, collected
//! frame by frame (the particle frames are decoded once).

use super::bonds::BrokenBond;
use super::plate::PlateSample;
use super::tagged::{Tag, TaggedSample};
use super::velocity::{monitor_mean, Field, MonitorSample};
use super::KinematicsError;
use crate::record::{pb, Record, Topic};
use crate::replay::{Log, Window};

/// The collected series of a log.
#[derive(Debug, Clone, Default)]
pub struct Series {
    /// Times of the particle frames, s.
    pub times: Vec<f64>,
    /// Particle centres of every frame, m (index: frame, then particle).
    pub positions: Vec<Vec<[f64; 2]>>,
    /// The monitor's fixed disc at every frame (empty without a monitor).
    pub monitor: Vec<MonitorSample>,
    /// The monitor's tagged grains: those in its disc in the first frame.
    pub tag: Option<Tag>,
    /// The tagged grains' mean at every frame (empty without a monitor).
    pub tagged: Vec<TaggedSample>,
    /// The plate at every frame that recorded it.
    pub plate: Vec<PlateSample>,
    /// Full fields of the requested frames, in the order requested.
    pub snapshots: Vec<Field>,
    /// The last frame's field.
    pub last: Option<Field>,
    /// Broken bonds, by time.
    pub bonds: Vec<BrokenBond>,
}

/// Reads the frames of `log`, computing `monitor` from the particles, and
/// keeping the fields of frames `snapshot` (indexes into the particle
/// frames). `progress` is called with (frames done, frames total).
pub fn collect(
    log: &Log,
    monitor: Option<&pb::MonitorPoint>,
    snapshot: &[usize],
    mut progress: impl FnMut(u64, u64),
) -> Result<Series, KinematicsError> {
    let scene = log.scene();
    let total = log.message_count(Topic::Particles);
    let mut s = Series::default();
    let mut snaps: Vec<Option<Field>> = vec![None; snapshot.len()];
    let path = log.path().display().to_string();
    let mut last_pf: Option<pb::ParticleFrame> = None;
    for (k, frame) in log.frames(Window::ALL)?.enumerate() {
        let f = frame?;
        let n = f.particles.x.len();
        if !scene.radius.is_empty() && n != scene.radius.len() {
            return Err(KinematicsError::ParticleCount {
                path,
                time: f.time,
                found: n,
                expected: scene.radius.len(),
            });
        }
        s.times.push(f.time);
        let p = &f.particles;
        s.positions.push(
            p.x.iter()
                .zip(&p.y)
                .map(|(&x, &y)| [x as f64, y as f64])
                .collect(),
        );
        if let Some(m) = monitor {
            let tag = s.tag.get_or_insert_with(|| Tag::new(p, m));
            let mut t = tag.sample(p, &scene.radius);
            t.time = f.time;
            s.tagged.push(t);
            let mut sample = monitor_mean(p, m);
            sample.time = f.time;
            let idx = scene.monitors.iter().position(|q| q.name == m.name);
            sample.stats_vy = f
                .stats
                .as_ref()
                .and_then(|st| idx.and_then(|i| crate::record::monitor::reading(st, i)))
                .and_then(|r| r.vy);
            s.monitor.push(sample);
        }
        if let Some(pl) = &f.plate {
            s.plate.push(PlateSample::from(pl));
        }
        for (slot, &want) in snaps.iter_mut().zip(snapshot) {
            if want == k {
                *slot = Some(Field::from_frame(p, &scene.radius));
            }
        }
        progress(k as u64 + 1, total);
        last_pf = Some(f.particles);
    }
    s.last = last_pf.map(|p| Field::from_frame(&p, &scene.radius));
    s.snapshots = snaps.into_iter().flatten().collect();
    if log.message_count(Topic::Events) > 0 {
        for m in log.messages(Window::ALL, &[Topic::Events])? {
            if let Record::Event(e) = m? {
                s.bonds.extend(BrokenBond::from_event(&e));
            }
        }
    }
    s.bonds.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(s)
}

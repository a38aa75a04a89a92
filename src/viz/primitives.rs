//! Small constructors shared by the entity builders: poses, colours,
//! timestamps, and the scene entity every topic publishes.

use super::topic::{VizTopic, FRAME_ID};
use foxglove::messages::{Color, Point3, Pose, Quaternion, SceneEntity, Timestamp, Vector3};

/// An MCAP log time (ns) as a Foxglove timestamp; `None` past the year 2106
/// (the timestamp's seconds are a u32).
pub fn timestamp(log_time: u64) -> Option<Timestamp> {
    let sec = u32::try_from(log_time / 1_000_000_000).ok()?;
    Some(Timestamp::new(sec, (log_time % 1_000_000_000) as u32))
}

/// The pose at `(x, y, z)` with no rotation.
pub fn pose_at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Some(Vector3 { x, y, z }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

/// A point.
pub fn point(x: f64, y: f64, z: f64) -> Point3 {
    Point3 { x, y, z }
}

/// An opaque colour from 8-bit channels.
pub fn rgb(c: crate::plot::Color) -> Color {
    Color {
        r: c.0 as f64 / 255.0,
        g: c.1 as f64 / 255.0,
        b: c.2 as f64 / 255.0,
        a: 1.0,
    }
}

/// Viridis of `value / max`, quantized to `levels` steps so the colours of a
/// frame repeat (zstd then stores them almost for free). NaN and values
/// below 0 give the first colour, values above `max` the last.
pub fn quantized_viridis(value: f64, max: f64, levels: u32) -> Color {
    let t = if max > 0.0 { value / max } else { 0.0 };
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    let steps = levels.max(2) - 1;
    let q = (t * steps as f64).round() / steps as f64;
    rgb(crate::plot::viridis(q))
}

/// The heights (z, m) of what is drawn, bottom to top, in units of the
/// largest particle radius `r`: a top-down view stacks them in this order,
/// and the plate, last, lies above every marker.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Heights {
    r: f64,
}

impl Heights {
    /// The stack for particles of largest radius `r_max`, m.
    pub fn new(r_max: f64) -> Heights {
        Heights { r: r_max }
    }
    /// The force chains (the spheres reach `r`).
    pub fn chains(&self) -> f64 {
        1.2 * self.r
    }
    /// The centres of the broken-bond markers (1.2 `r` across: their tops at 2 `r`).
    pub fn broken_bonds(&self) -> f64 {
        1.4 * self.r
    }
    /// The monitor's rings.
    pub fn monitor(&self) -> f64 {
        2.2 * self.r
    }
    /// The located H1 bars.
    pub fn h1(&self) -> f64 {
        2.4 * self.r
    }
    /// The slip surface, its chord and exit (markers up to 2.8 `r`).
    pub fn slip(&self) -> f64 {
        2.6 * self.r
    }
    /// Text labels.
    pub fn labels(&self) -> f64 {
        2.9 * self.r
    }
    /// The plate's bottom face: above everything else.
    pub fn plate_bottom(&self) -> f64 {
        3.2 * self.r
    }
}

/// The scene entity of `topic` at `log_time`: frame `world`, the topic's
/// stable id, no lifetime (it lasts until the next frame replaces it).
pub fn entity(topic: VizTopic, ts: Timestamp) -> SceneEntity {
    SceneEntity {
        timestamp: Some(ts),
        frame_id: FRAME_ID.into(),
        id: topic.entity_id().into(),
        lifetime: None,
        frame_locked: false,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_split_nanoseconds() {
        let t = timestamp(12_345_678_901).unwrap();
        assert_eq!((t.sec(), t.nsec()), (12, 345_678_901));
        assert_eq!(t.total_nanos(), 12_345_678_901);
        assert!(timestamp(u64::MAX).is_none());
    }

    #[test]
    fn colours_are_quantized_and_total() {
        let a = quantized_viridis(0.50, 1.0, 5);
        let b = quantized_viridis(0.55, 1.0, 5);
        assert_eq!(a, b, "same level");
        assert_ne!(a, quantized_viridis(0.8, 1.0, 5));
        for v in [f64::NAN, -1.0, f64::INFINITY, 1e300] {
            let c = quantized_viridis(v, 1.0, 32);
            assert!([c.r, c.g, c.b, c.a].iter().all(|x| x.is_finite()), "{v}");
        }
        assert_eq!(
            quantized_viridis(1.0, 0.0, 32),
            quantized_viridis(0.0, 1.0, 32)
        );
    }
}

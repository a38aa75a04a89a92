//! The plate's force against its displacement.

use crate::record::pb;
use serde::Serialize;

/// The plate at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PlateSample {
    /// Simulated time, s.
    pub time: f64,
    /// Distance travelled since t = 0, m.
    pub displacement: f64,
    /// Centre of the bottom face, m.
    pub x_center: f64,
    /// Bottom face, m.
    pub y_bottom: f64,
    /// Force of the particles on the plate, x, N.
    pub force_x: f64,
    /// Force of the particles on the plate, y, N (the soil's resistance is > 0).
    pub force_y: f64,
}

impl From<&pb::PlateFrame> for PlateSample {
    fn from(p: &pb::PlateFrame) -> Self {
        PlateSample {
            time: p.time,
            displacement: p.displacement,
            x_center: p.x_center,
            y_bottom: p.y_bottom,
            force_x: p.force_x,
            force_y: p.force_y,
        }
    }
}

/// The peak resisting force (largest `force_y`) and where it occurred.
pub fn peak_force(samples: &[PlateSample]) -> Option<PlateSample> {
    samples
        .iter()
        .filter(|s| s.force_y.is_finite())
        .fold(None, |best: Option<PlateSample>, s| match best {
            Some(b) if b.force_y >= s.force_y => Some(b),
            _ => Some(*s),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peak_force_is_the_largest_upward_force() {
        let s = |t: f64, f: f64| PlateSample {
            time: t,
            displacement: t * 0.05,
            x_center: 0.0,
            y_bottom: 0.0,
            force_x: 0.0,
            force_y: f,
        };
        let p = peak_force(&[s(0.0, 0.0), s(0.1, 3.0), s(0.2, 1.0)]).unwrap();
        assert_eq!(p.time, 0.1);
        assert!(peak_force(&[]).is_none());
    }
}

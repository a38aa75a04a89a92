//! Monitoring point E on tagged grains: the grains whose centres lie in E's
//! disc at the start of loading (the first frame; at least [`MIN_TAGGED`], the
//! nearest to its centre when the disc holds fewer), followed wherever they
//! go. A disc fixed in space empties as soon as its grains move (at A it is
//! empty in most frames), and one grain crossing it later becomes "E"; the
//! tagged grains are the same soil from the first frame to the last.
//!
//! Each frame reports the mean y-velocity of the tagged grains still in the
//! slope. A tagged grain has *left the slope* when no other grain's centre is
//! within 1.1 (rᵢ + rⱼ) of its own (it flies, or lies alone on the floor);
//! such grains are counted, never averaged in.

use crate::record::pb;
use serde::Serialize;

/// Fewest grains the tag must hold for its mean to be a monitor, not one grain.
pub const MIN_TAGGED: usize = 5;

/// The tagged grains of a monitor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Tag {
    /// The monitor's name.
    pub name: String,
    /// Particle ids inside the disc in the first frame, ascending.
    pub ids: Vec<u32>,
    /// The disc, m: centre and radius (as the scene gives it).
    pub disc: [f64; 3],
}

/// One frame of a tagged monitor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaggedSample {
    /// Simulated time, s.
    pub time: f64,
    /// Mean y-velocity of the tagged grains still in the slope, m/s.
    pub vy: Option<f64>,
    /// Tagged grains in the slope.
    pub in_slope: u32,
    /// Tagged grains that have left the slope.
    pub left: u32,
}

impl Tag {
    /// The grains of the first frame `p` inside `m`'s disc (boundary
    /// included) or, when the disc holds fewer than [`MIN_TAGGED`] (a disc at
    /// the crest corner lies half outside the slope), the [`MIN_TAGGED`]
    /// grains nearest its centre.
    pub fn new(p: &pb::ParticleFrame, m: &pb::MonitorPoint) -> Tag {
        let d2 = |k: usize| {
            let (dx, dy) = (p.x[k] as f64 - m.x, p.y[k] as f64 - m.y);
            dx * dx + dy * dy
        };
        let mut by_distance: Vec<usize> = (0..p.x.len().min(p.y.len())).collect();
        by_distance.sort_by(|&a, &b| d2(a).total_cmp(&d2(b)).then(a.cmp(&b)));
        let inside = by_distance
            .iter()
            .filter(|&&k| d2(k) <= m.radius * m.radius)
            .count();
        let mut ids: Vec<u32> = by_distance[..inside.max(MIN_TAGGED).min(by_distance.len())]
            .iter()
            .map(|&k| k as u32)
            .collect();
        ids.sort_unstable();
        Tag {
            name: m.name.clone(),
            ids,
            disc: [m.x, m.y, m.radius],
        }
    }

    /// The tagged mean of frame `p`; `radius` from the scene.
    pub fn sample(&self, p: &pb::ParticleFrame, radius: &[f64]) -> TaggedSample {
        let n = p.x.len().min(p.y.len()).min(p.vy.len()).min(radius.len());
        let (mut sum, mut in_slope, mut left) = (0.0, 0u32, 0u32);
        for &id in &self.ids {
            let k = id as usize;
            if k >= n {
                continue;
            }
            let (x, y, r) = (p.x[k] as f64, p.y[k] as f64, radius[k]);
            let touches = (0..n).any(|j| {
                j != k && {
                    let (dx, dy) = (p.x[j] as f64 - x, p.y[j] as f64 - y);
                    let c = 1.1 * (r + radius[j]);
                    dx * dx + dy * dy <= c * c
                }
            });
            if touches {
                sum += p.vy[k] as f64;
                in_slope += 1;
            } else {
                left += 1;
            }
        }
        TaggedSample {
            time: p.time,
            vy: (in_slope > 0).then(|| sum / in_slope as f64),
            in_slope,
            left,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(xy: &[(f32, f32)], vy: &[f32]) -> pb::ParticleFrame {
        pb::ParticleFrame {
            x: xy.iter().map(|p| p.0).collect(),
            y: xy.iter().map(|p| p.1).collect(),
            vx: vec![0.0; xy.len()],
            vy: vy.to_vec(),
            ..Default::default()
        }
    }

    #[test]
    fn follows_its_grains_and_counts_those_that_left() {
        let m = pb::MonitorPoint {
            name: "E".into(),
            x: 0.0,
            y: 0.0,
            radius: 0.0025,
        };
        // three touching grains at the disc, one outside
        let start = frame(
            &[(0.0, 0.0), (0.003, 0.0), (-0.003, 0.0), (0.02, 0.0)],
            &[0.0; 4],
        );
        // one grain in the disc: topped up to the nearest MIN_TAGGED (all four here)
        let tag = Tag::new(&start, &m);
        assert_eq!(tag.ids, vec![0, 1, 2, 3]);
        let r = [0.0015; 4];
        // the three touching grains, followed
        let tag = Tag {
            name: "E".into(),
            ids: vec![0, 1, 2],
            disc: [0.0, 0.0, 0.0031],
        };
        // all three moved 1 cm down together: still in the slope, mean of their vy
        let moved = frame(
            &[(0.0, -0.01), (0.003, -0.01), (-0.003, -0.01), (0.02, 0.0)],
            &[-1.0, -2.0, -3.0, 5.0],
        );
        let s = tag.sample(&moved, &r);
        assert_eq!((s.in_slope, s.left), (3, 0));
        assert!((s.vy.unwrap() + 2.0).abs() < 1e-12);
        // grain 2 flies off alone: counted, not averaged
        let fly = frame(
            &[(0.0, -0.01), (0.003, -0.01), (-0.05, 0.04), (0.02, 0.0)],
            &[-1.0, -2.0, 9.0, 5.0],
        );
        let s = tag.sample(&fly, &r);
        assert_eq!((s.in_slope, s.left), (2, 1));
        assert!((s.vy.unwrap() + 1.5).abs() < 1e-12);
        // every tagged grain gone: no value, not a zero
        let gone = frame(
            &[(1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (0.02, 0.0)],
            &[0.0; 4],
        );
        let s = tag.sample(&gone, &r);
        assert_eq!((s.vy, s.in_slope, s.left), (None, 0, 3));
    }

    #[test]
    fn a_disc_short_of_grains_is_topped_up_by_distance() {
        let xy: Vec<(f32, f32)> = (0..10).map(|k| (0.003 * k as f32, 0.0)).collect();
        let start = frame(&xy, &[0.0; 10]);
        let disc = |radius| pb::MonitorPoint {
            name: "E".into(),
            x: 0.0,
            y: 0.0,
            radius,
        };
        // three grains in the disc: the five nearest
        assert_eq!(Tag::new(&start, &disc(0.0061)).ids, vec![0, 1, 2, 3, 4]);
        // eight in the disc: all eight
        assert_eq!(Tag::new(&start, &disc(0.0211)).ids.len(), 8);
    }
}

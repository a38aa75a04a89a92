//! Velocity fields of frames and the y-velocity of a monitoring point.
//!
//! The monitor's velocity is recomputed from the particle frames (the mean
//! over particles whose centres lie within the monitor's radius of its
//! point), so it is available at every recorded frame and does not depend on
//! how the simulator filled `/dem/stats`.

use crate::record::pb;
use serde::Serialize;

/// The particles of one frame: positions, velocities and radii, in m and m/s.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// Simulated time, s.
    pub time: f64,
    /// Centres x, m.
    pub x: Vec<f64>,
    /// Centres y, m.
    pub y: Vec<f64>,
    /// Velocities x, m/s.
    pub vx: Vec<f64>,
    /// Velocities y, m/s.
    pub vy: Vec<f64>,
    /// Radii, m (from the scene).
    pub r: Vec<f64>,
}

impl Field {
    /// The field of a decoded particle frame; radii from the scene (missing
    /// radii count as 0).
    pub fn from_frame(p: &pb::ParticleFrame, radius: &[f64]) -> Field {
        let n = p.x.len().min(p.y.len()).min(p.vx.len()).min(p.vy.len());
        let f = |v: &[f32]| v[..n].iter().map(|&a| a as f64).collect::<Vec<_>>();
        Field {
            time: p.time,
            x: f(&p.x),
            y: f(&p.y),
            vx: f(&p.vx),
            vy: f(&p.vy),
            r: (0..n)
                .map(|k| radius.get(k).copied().unwrap_or(0.0))
                .collect(),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// Whether the field has no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Speed of particle `k`, m/s.
    pub fn speed(&self, k: usize) -> f64 {
        self.vx[k].hypot(self.vy[k])
    }

    /// The largest speed, m/s (0 when empty).
    pub fn max_speed(&self) -> f64 {
        (0..self.len()).map(|k| self.speed(k)).fold(0.0, f64::max)
    }
}

/// The monitor's mean velocity at one frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MonitorSample {
    /// Simulated time, s.
    pub time: f64,
    /// Mean vx of the particles inside, m/s (`None` when none are inside).
    pub vx: Option<f64>,
    /// Mean vy of the particles inside, m/s (`None` when none are inside).
    pub vy: Option<f64>,
    /// Particles inside the monitor's circle.
    pub count: u32,
    /// The simulator's own value from `/dem/stats`, when recorded.
    pub stats_vy: Option<f64>,
}

/// The mean velocity of the particles whose centres lie within `m.radius`
/// of `(m.x, m.y)` (boundary included).
pub fn monitor_mean(p: &pb::ParticleFrame, m: &pb::MonitorPoint) -> MonitorSample {
    let n = p.x.len().min(p.y.len()).min(p.vx.len()).min(p.vy.len());
    let (mut sx, mut sy, mut count) = (0.0, 0.0, 0u32);
    let r2 = m.radius * m.radius;
    for k in 0..n {
        let (dx, dy) = (p.x[k] as f64 - m.x, p.y[k] as f64 - m.y);
        if dx * dx + dy * dy <= r2 {
            sx += p.vx[k] as f64;
            sy += p.vy[k] as f64;
            count += 1;
        }
    }
    let mean = |s: f64| (count > 0).then(|| s / count as f64);
    MonitorSample {
        time: p.time,
        vx: mean(sx),
        vy: mean(sy),
        count,
        stats_vy: None,
    }
}

/// An extreme of a time series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// When, s.
    pub time_s: f64,
    /// The value.
    pub value: f64,
}

/// The upward (maximum) and downward (minimum) peaks of a y-velocity series.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peaks {
    /// The maximum (the first one on ties); `None` for an empty series.
    pub upward: Option<Peak>,
    /// The minimum (the first one on ties); `None` for an empty series.
    pub downward: Option<Peak>,
}

/// The peaks of `(time, value)` samples; non-finite values are ignored.
pub fn peaks(samples: impl IntoIterator<Item = (f64, f64)>) -> Peaks {
    let (mut up, mut down): (Option<Peak>, Option<Peak>) = (None, None);
    for (t, v) in samples {
        if !v.is_finite() {
            continue;
        }
        let p = Peak {
            time_s: t,
            value: v,
        };
        if up.is_none_or(|u| v > u.value) {
            up = Some(p);
        }
        if down.is_none_or(|d| v < d.value) {
            down = Some(p);
        }
    }
    Peaks {
        upward: up,
        downward: down,
    }
}

/// A centred moving average of `(time, value)` samples (sorted by time)
/// over a window of `width` s; non-finite values are left out of the means.
pub fn smooth(samples: &[(f64, f64)], width: f64) -> Vec<(f64, f64)> {
    let h = 0.5 * width.max(0.0);
    let (mut lo, mut hi) = (0, 0);
    let (mut sum, mut n) = (0.0, 0usize);
    let mut out = Vec::with_capacity(samples.len());
    for &(t, _) in samples {
        while hi < samples.len() && samples[hi].0 <= t + h {
            if samples[hi].1.is_finite() {
                sum += samples[hi].1;
                n += 1;
            }
            hi += 1;
        }
        while samples[lo].0 < t - h {
            if samples[lo].1.is_finite() {
                sum -= samples[lo].1;
                n -= 1;
            }
            lo += 1;
        }
        out.push((t, if n > 0 { sum / n as f64 } else { f64::NAN }));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(pts: &[(f32, f32, f32)]) -> pb::ParticleFrame {
        pb::ParticleFrame {
            time: 0.5,
            x: pts.iter().map(|p| p.0).collect(),
            y: pts.iter().map(|p| p.1).collect(),
            vx: vec![0.0; pts.len()],
            vy: pts.iter().map(|p| p.2).collect(),
            ..Default::default()
        }
    }

    #[test]
    fn monitor_averages_the_particles_inside_its_circle() {
        let m = pb::MonitorPoint {
            name: "E".into(),
            x: 0.0,
            y: 0.0,
            radius: 1.0,
        };
        // inside: 1, 3 and the boundary point (vy 5); outside: 100
        let f = frame(&[
            (0.0, 0.0, 1.0),
            (0.5, 0.5, 3.0),
            (1.0, 0.0, 5.0),
            (2.0, 0.0, 100.0),
        ]);
        let s = monitor_mean(&f, &m);
        assert_eq!(s.count, 3);
        assert!((s.vy.unwrap() - 3.0).abs() < 1e-12);
        let empty = monitor_mean(&frame(&[(5.0, 5.0, 1.0)]), &m);
        assert_eq!((empty.count, empty.vy), (0, None));
    }

    #[test]
    fn peaks_are_the_first_extremes() {
        let s = [
            (0.0, 0.0),
            (0.1, 2.0),
            (0.2, f64::NAN),
            (0.3, 2.0),
            (0.4, -1.5),
            (0.5, 0.3),
        ];
        let p = peaks(s);
        assert_eq!(
            p.upward,
            Some(Peak {
                time_s: 0.1,
                value: 2.0
            })
        );
        assert_eq!(
            p.downward,
            Some(Peak {
                time_s: 0.4,
                value: -1.5
            })
        );
        assert_eq!(peaks([]).upward, None);
    }

    #[test]
    fn smoothing_is_a_centred_moving_average() {
        let s = [
            (0.0, 0.0),
            (1.0, 3.0),
            (2.0, 0.0),
            (3.0, f64::NAN),
            (4.0, 6.0),
        ];
        let m = smooth(&s, 2.0);
        assert_eq!(m[0], (0.0, 1.5));
        assert_eq!(m[1], (1.0, 1.0));
        assert_eq!(m[3], (3.0, 3.0));
        assert_eq!(smooth(&s, 0.0)[1], (1.0, 3.0));
    }
}

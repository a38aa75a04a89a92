//! When the slope starts to fail: the end of the early warning's baseline
//! (docs/paper-study.md, Readings). A warning can only lead the slip when its
//! baseline holds nothing that has already failed, so the baseline is the
//! frames before the first of
//!
//! - the first bond break farther than [`BaselineRule::away_d`] (2 d) from
//!   the plate's bottom face at that time (breaks under the plate are its own
//!   indentation, not the slope failing), and
//! - the plate's resisting force first reaching
//!   [`BaselineRule::force_fraction`] (half) of its peak over the log.
//!
//! Fewer than [`MIN_BASELINE`](super::warning::MIN_BASELINE) frames before it
//! is "no baseline", never a lead time.

use super::AnalysisError;
use crate::record::{pb, Record, Topic};
use crate::replay::{Log, ReplayError, Window};
use serde::Serialize;

/// The rule's thresholds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BaselineRule {
    /// A break counts as the slope failing beyond this distance from the
    /// plate's bottom face, mean diameters.
    pub away_d: f64,
    /// The plate force that ends the baseline, as a fraction of its peak.
    pub force_fraction: f64,
}

impl BaselineRule {
    /// A distance ≥ 0 and a fraction in (0, 1].
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if !(self.away_d.is_finite() && self.away_d >= 0.0) {
            return Err(AnalysisError::BadOption {
                option: "--warn-break-away",
                text: self.away_d.to_string(),
                reason: "must be a distance ≥ 0 in mean diameters, e.g. 2".into(),
            });
        }
        if !(0.0 < self.force_fraction && self.force_fraction <= 1.0) {
            return Err(AnalysisError::BadOption {
                option: "--warn-force-fraction",
                text: self.force_fraction.to_string(),
                reason: "must lie in (0, 1], e.g. 0.5".into(),
            });
        }
        Ok(())
    }
}

impl Default for BaselineRule {
    fn default() -> Self {
        BaselineRule {
            away_d: 2.0,
            force_fraction: 0.5,
        }
    }
}

/// When failure starts, and why.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailureOnset {
    /// The earlier of the two times, s (`None`: neither happens in the log).
    pub time_s: Option<f64>,
    /// The first bond break away from the plate, s.
    pub first_break_away_s: Option<f64>,
    /// The plate force first reaching the fraction of its peak, s.
    pub plate_force_s: Option<f64>,
    /// Which one ends the baseline, in words.
    pub cause: String,
}

impl FailureOnset {
    /// An onset at `t` (s), given rather than read from a log.
    pub fn at(t: f64) -> FailureOnset {
        FailureOnset {
            time_s: Some(t),
            first_break_away_s: None,
            plate_force_s: None,
            cause: format!("given: {t} s"),
        }
    }
}

/// A bond break: time (s) and position (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Break {
    /// Time, s.
    pub time: f64,
    /// Position, m.
    pub at: [f64; 2],
}

/// The plate at a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateAt {
    /// Time, s.
    pub time: f64,
    /// Centre of the bottom face, m.
    pub x_center: f64,
    /// Bottom face, m.
    pub y_bottom: f64,
    /// The soil's resisting force, N.
    pub force_y: f64,
}

/// The onset from the breaks and plate frames (both in time order); `width`
/// is the plate's, `d` the mean particle diameter, m.
pub fn onset(
    breaks: &[Break],
    plate: &[PlateAt],
    width: f64,
    d: f64,
    rule: &BaselineRule,
) -> FailureOnset {
    let plate_near = |t: f64| {
        plate
            .iter()
            .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
            .copied()
    };
    let away = breaks.iter().find(|b| match plate_near(b.time) {
        Some(p) => {
            let dx = (p.x_center - width / 2.0 - b.at[0])
                .max(0.0)
                .max(b.at[0] - p.x_center - width / 2.0);
            dx.hypot(b.at[1] - p.y_bottom) > rule.away_d * d
        }
        None => true,
    });
    let peak = plate
        .iter()
        .map(|p| p.force_y)
        .filter(|f| f.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    let force = (peak > 0.0)
        .then(|| {
            plate
                .iter()
                .find(|p| p.force_y >= rule.force_fraction * peak)
                .map(|p| p.time)
        })
        .flatten();
    let first_break_away_s = away.map(|b| b.time);
    let (time_s, cause) = match (first_break_away_s, force) {
        (Some(b), Some(f)) if b <= f => (
            Some(b),
            format!(
                "the first bond break more than {} d from the plate",
                rule.away_d
            ),
        ),
        (_, Some(f)) => (
            Some(f),
            format!(
                "the plate force reaching {} of its peak ({peak:.4} N)",
                rule.force_fraction
            ),
        ),
        (Some(b), None) => (
            Some(b),
            format!(
                "the first bond break more than {} d from the plate",
                rule.away_d
            ),
        ),
        (None, None) => (
            None,
            "nothing fails in the log (no break away from the plate, no plate force)".into(),
        ),
    };
    FailureOnset {
        time_s,
        first_break_away_s,
        plate_force_s: force,
        cause,
    }
}

/// The onset of a log (its bond-break events and plate frames).
pub fn onset_of(log: &Log, rule: &BaselineRule) -> Result<FailureOnset, ReplayError> {
    let scene = log.scene();
    let d = if scene.radius.is_empty() {
        0.0
    } else {
        2.0 * scene.radius.iter().sum::<f64>() / scene.radius.len() as f64
    };
    let mut breaks = Vec::new();
    if log.message_count(Topic::Events) > 0 {
        for m in log.messages(Window::ALL, &[Topic::Events])? {
            if let Record::Event(e) = m? {
                if e.kind == pb::EventKind::BondBroken as i32 {
                    breaks.push(Break {
                        time: e.time,
                        at: [e.x, e.y],
                    });
                }
            }
        }
    }
    breaks.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut plate = Vec::new();
    if log.message_count(Topic::Plate) > 0 {
        for m in log.messages(Window::ALL, &[Topic::Plate])? {
            if let Record::Plate(p) = m? {
                plate.push(PlateAt {
                    time: p.time,
                    x_center: p.x_center,
                    y_bottom: p.y_bottom,
                    force_y: p.force_y,
                });
            }
        }
    }
    let width = scene.plate.as_ref().map_or(0.0, |p| p.width);
    Ok(onset(&breaks, &plate, width, d, rule))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate(force: &[f64]) -> Vec<PlateAt> {
        force
            .iter()
            .enumerate()
            .map(|(k, &f)| PlateAt {
                time: k as f64 * 1e-3,
                x_center: 0.0,
                y_bottom: 0.1 - k as f64 * 1e-5,
                force_y: f,
            })
            .collect()
    }

    #[test]
    fn the_earlier_of_a_break_away_from_the_plate_and_half_the_peak_force() {
        let d = 3e-3;
        let rule = BaselineRule::default();
        let p = plate(&[0.0, 1.0, 2.0, 4.0, 10.0, 6.0, 3.0]);
        // breaks right under the plate do not count; the one 5 d away at 2 ms does
        let under = Break {
            time: 0.5e-3,
            at: [0.001, 0.0995],
        };
        let away = Break {
            time: 2e-3,
            at: [0.02, 0.09],
        };
        let o = onset(&[under, away], &p, 0.01, d, &rule);
        assert_eq!(o.first_break_away_s, Some(2e-3));
        assert_eq!(
            o.plate_force_s,
            Some(4e-3),
            "10 N peak: 5 N first reached at 4 ms"
        );
        assert_eq!(o.time_s, Some(2e-3));
        assert!(o.cause.contains("bond break"), "{}", o.cause);
        // without the far break, the force ends it
        let o = onset(&[under], &p, 0.01, d, &rule);
        assert_eq!((o.first_break_away_s, o.time_s), (None, Some(4e-3)));
        assert!(o.cause.contains("plate force"), "{}", o.cause);
        // nothing at all
        let o = onset(&[], &[], 0.01, d, &rule);
        assert_eq!(o.time_s, None);
    }
}

//! Broken bonds: the `BOND_BROKEN` events of `/dem/events`, over time and by mode.

use crate::record::pb;
use serde::Serialize;

/// How a bond broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Tension and bending exceeded the normal strength.
    Tension,
    /// Shear exceeded the shear strength.
    Shear,
    /// The log did not say.
    Unknown,
}

impl Mode {
    /// Lower-case name, as in the CSV.
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Tension => "tension",
            Mode::Shear => "shear",
            Mode::Unknown => "unknown",
        }
    }
}

/// One broken bond.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrokenBond {
    /// Simulated time of the break, s.
    pub time: f64,
    /// Step of the break.
    pub step: u64,
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Bond midpoint at the break, m.
    pub x: f64,
    /// Bond midpoint at the break, m.
    pub y: f64,
    /// The failure mode.
    pub mode: Mode,
    /// Tensile stress at the break, Pa.
    pub tensile_stress: f64,
    /// Shear stress at the break, Pa.
    pub shear_stress: f64,
}

impl BrokenBond {
    /// The broken bond of a `BOND_BROKEN` event; `None` for other events.
    pub fn from_event(e: &pb::Event) -> Option<BrokenBond> {
        if e.kind != pb::EventKind::BondBroken as i32 {
            return None;
        }
        let mode = match pb::BondBreakMode::try_from(e.mode) {
            Ok(pb::BondBreakMode::Tension) => Mode::Tension,
            Ok(pb::BondBreakMode::Shear) => Mode::Shear,
            _ => Mode::Unknown,
        };
        Some(BrokenBond {
            time: e.time,
            step: e.step,
            i: e.i,
            j: e.j,
            x: e.x,
            y: e.y,
            mode,
            tensile_stress: e.tensile_stress,
            shear_stress: e.shear_stress,
        })
    }
}

/// Cumulative counts of broken bonds at one time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Counts {
    /// All modes.
    pub total: usize,
    /// Tension.
    pub tension: usize,
    /// Shear.
    pub shear: usize,
}

/// The cumulative counts after each break, as `(time, counts)` steps, for
/// bonds sorted by time.
pub fn cumulative(bonds: &[BrokenBond]) -> Vec<(f64, Counts)> {
    let mut c = Counts {
        total: 0,
        tension: 0,
        shear: 0,
    };
    bonds
        .iter()
        .map(|b| {
            c.total += 1;
            match b.mode {
                Mode::Tension => c.tension += 1,
                Mode::Shear => c.shear += 1,
                Mode::Unknown => {}
            }
            (b.time, c)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_to_bonds_and_counts() {
        let ev = |kind: pb::EventKind, mode: pb::BondBreakMode, t: f64| pb::Event {
            kind: kind as i32,
            mode: mode as i32,
            time: t,
            ..Default::default()
        };
        let evs = [
            ev(pb::EventKind::BondBroken, pb::BondBreakMode::Tension, 0.1),
            ev(
                pb::EventKind::ContactMade,
                pb::BondBreakMode::BreakModeUnspecified,
                0.15,
            ),
            ev(pb::EventKind::BondBroken, pb::BondBreakMode::Shear, 0.2),
            ev(pb::EventKind::BondBroken, pb::BondBreakMode::Tension, 0.3),
        ];
        let b: Vec<_> = evs.iter().filter_map(BrokenBond::from_event).collect();
        assert_eq!(b.len(), 3);
        let c = cumulative(&b);
        assert_eq!(
            c[2].1,
            Counts {
                total: 3,
                tension: 2,
                shear: 1
            }
        );
        assert_eq!(c[1].0, 0.2);
    }
}

//! The knobs the accuracy study turns, one at a time from the default.

use crate::config::raw::{RawNormal, RawScene};

/// One run of the study: the default settings with one knob changed.
#[derive(Debug, Clone, PartialEq)]
pub enum Variant {
    /// dt as a fraction of the critical step.
    DtFraction(f64),
    /// Hooke normal law with this stiffness, N/m: the secant stiffness F/δ of
    /// a Hertz contact carrying the reference run's force-weighted mean contact
    /// force, so both laws give the same overlap at the load the force chains
    /// carry.
    Hooke(f64),
    /// Verlet skin as a fraction of the largest diameter.
    Skin(f64),
    /// Time between recorded frames, s.
    FrameInterval(f64),
    /// Threads of the force loops.
    Threads(usize),
}

/// The settings every variant starts from (the recorder's defaults for the
/// paper slope).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defaults {
    /// dt fraction.
    pub dt_fraction: f64,
    /// Skin fraction.
    pub skin: f64,
    /// Frame interval, s.
    pub frame_interval: f64,
    /// Threads.
    pub threads: usize,
}

impl Default for Defaults {
    fn default() -> Self {
        Defaults {
            dt_fraction: crate::presets::paper::LOADING_DT_FRACTION,
            skin: 0.1,
            frame_interval: 1e-3,
            threads: 1,
        }
    }
}

impl Variant {
    /// Short stable name (file names, table rows).
    pub fn name(&self) -> String {
        match self {
            Variant::DtFraction(f) => format!("dt-{f}"),
            Variant::Hooke(_) => "hooke".into(),
            Variant::Skin(f) => format!("skin-{f}"),
            Variant::FrameInterval(t) => format!("frames-{}ms", t * 1e3),
            Variant::Threads(n) => format!("threads-{n}"),
        }
    }

    /// The knob, for the table.
    pub fn knob(&self) -> &'static str {
        match self {
            Variant::DtFraction(_) => "dt fraction",
            Variant::Hooke(_) => "normal law",
            Variant::Skin(_) => "skin",
            Variant::FrameInterval(_) => "frame interval",
            Variant::Threads(_) => "threads",
        }
    }

    /// The knob's value, for the table.
    pub fn value(&self) -> String {
        match self {
            Variant::DtFraction(f) => format!("{f}"),
            Variant::Hooke(k) => format!("Hooke {k:.3e} N/m"),
            Variant::Skin(f) => format!("{f} d"),
            Variant::FrameInterval(t) => format!("{} ms", t * 1e3),
            Variant::Threads(n) => format!("{n}"),
        }
    }

    /// dt fraction of this run.
    pub fn dt_fraction(&self, d: &Defaults) -> f64 {
        match self {
            Variant::DtFraction(f) => *f,
            _ => d.dt_fraction,
        }
    }

    /// Frame interval of this run, s.
    pub fn frame_interval(&self, d: &Defaults) -> f64 {
        match self {
            Variant::FrameInterval(t) => *t,
            _ => d.frame_interval,
        }
    }

    /// Threads of this run.
    pub fn threads(&self, d: &Defaults) -> usize {
        match self {
            Variant::Threads(n) => *n,
            _ => d.threads,
        }
    }

    /// Apply the scene-level part (skin, normal law) to a resumed scene.
    pub fn edit_scene(&self, raw: &mut RawScene, d: &Defaults) {
        raw.run.skin_fraction = d.skin;
        match self {
            Variant::Skin(f) => raw.run.skin_fraction = *f,
            Variant::Hooke(k) => raw.contact.normal = RawNormal::Hooke { stiffness: *k },
            _ => {}
        }
    }
}

/// The default plan: dt fractions from `finest` to the stability limit,
/// Hooke, three skins, two frame intervals and two threads.
pub fn default_plan(finest: f64) -> Vec<Variant> {
    let mut v: Vec<Variant> = [finest, 0.1, 0.2, 0.4, 0.6, 0.7, 0.8, 1.0]
        .iter()
        .copied()
        .filter(|f| *f >= finest)
        .collect::<Vec<_>>()
        .into_iter()
        .map(Variant::DtFraction)
        .collect();
    v.dedup();
    v.push(Variant::Hooke(0.0)); // stiffness filled in from the reference run
    v.extend([0.05, 0.2, 0.4].map(Variant::Skin));
    v.extend([2.5e-4, 5e-3].map(Variant::FrameInterval));
    v.push(Variant::Threads(2));
    v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_starts_at_the_finest_step_and_ends_at_the_limit() {
        let p = default_plan(0.05);
        assert_eq!(p[0], Variant::DtFraction(0.05));
        assert!(p.contains(&Variant::DtFraction(1.0)));
        assert!(p.contains(&Variant::Threads(2)));
    }
}

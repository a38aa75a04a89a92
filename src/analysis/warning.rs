//! The early-warning rule (the paper's reading, seed §4): "H0 bars lengthen
//! and spread" and "H1 bars with ε beyond 1.5 suddenly appear".
//!
//! Rule, fixed in advance (not tuned to a desired answer):
//! 1. Baseline: the first `baseline` fraction of the analysed frames (at
//!    least [`MIN_BASELINE`] frames). For each watched indicator, its median
//!    `m` and robust standard deviation `s = 1.4826·MAD` over the baseline.
//!    `s` is floored so a flat baseline does not fire on noise: at 1 for bar
//!    counts (one bar), at `1e-3·|m|` (and 1e-12) for continuous values.
//! 2. An indicator *fires* at the first frame after the baseline from which
//!    it stays above `m + k·s` for `persist` consecutive analysed frames.
//! 3. The warning is the earliest firing among the watched indicators:
//!    - `h0_max_death`: the largest finite H0 death (H0 bars lengthen),
//!    - `h0_sd_death`: the spread of the H0 deaths (H0 bars spread),
//!    - `h0_tp`: the H0 total persistence,
//!    - `h1_death_gt_1.5`: the count of H1 bars with death > 1.5,
//!    - `h1_len_gt_1.5`: the count of H1 bars with length > 1.5.
//!
//! Frames with fewer than 2 nodes are left out. Defaults: `k = 3`,
//! `persist = 3`, `baseline = 0.2`.

use super::indicators::Indicators;
use serde::Serialize;

/// Fewest baseline frames.
pub const MIN_BASELINE: usize = 5;

/// Parameters of the rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WarningRule {
    /// Robust standard deviations above the baseline median.
    pub k: f64,
    /// Consecutive frames above the level.
    pub persist: usize,
    /// Fraction of the analysed frames used as baseline.
    pub baseline: f64,
}

impl Default for WarningRule {
    fn default() -> Self {
        WarningRule {
            k: 3.0,
            persist: 3,
            baseline: 0.2,
        }
    }
}

/// One watched indicator's outcome.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Watch {
    /// Indicator name (the `indicators.csv` column).
    pub indicator: String,
    /// Baseline median.
    pub median: f64,
    /// Baseline robust standard deviation (after the floor).
    pub sd: f64,
    /// Firing level `median + k·sd`.
    pub level: f64,
    /// Time it fired, s.
    pub fired_at: Option<f64>,
    /// Value at that frame.
    pub value: Option<f64>,
}

/// The rule's result over a window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Warning {
    /// The parameters.
    pub rule: WarningRule,
    /// Baseline frames used.
    pub baseline_frames: usize,
    /// End of the baseline, s.
    pub baseline_end: Option<f64>,
    /// Earliest trigger time, s (`None`: no trigger).
    pub trigger_time: Option<f64>,
    /// The indicator(s) that fired first.
    pub fired: Vec<String>,
    /// Every watched indicator.
    pub watches: Vec<Watch>,
    /// Why no evaluation happened, when it did not.
    pub note: Option<String>,
}

type Getter = fn(&Indicators) -> f64;

fn watched() -> Vec<(&'static str, bool, Getter)> {
    fn dim(i: &Indicators, k: usize) -> Option<&super::indicators::DimStats> {
        i.dims.get(k)
    }
    vec![
        ("h0_max_death", false, |i| {
            dim(i, 0).map_or(0.0, |d| d.max_death)
        }),
        ("h0_sd_death", false, |i| {
            dim(i, 0).map_or(0.0, |d| d.sd_death)
        }),
        ("h0_tp", false, |i| {
            dim(i, 0).map_or(0.0, |d| d.total_persistence)
        }),
        ("h1_death_gt_1.5", true, |i| {
            dim(i, 1).map_or(0.0, |d| d.death_gt_cut as f64)
        }),
        ("h1_len_gt_1.5", true, |i| {
            dim(i, 1).map_or(0.0, |d| d.length_gt_cut as f64)
        }),
    ]
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        0.0
    } else if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Applies `rule` to the indicator series (in time order). Frames with fewer
/// than 2 nodes (e.g. the first frame of a run, before contacts are detected)
/// carry no topology and are left out.
pub fn evaluate(series: &[Indicators], rule: &WarningRule) -> Warning {
    let series: Vec<Indicators> = series.iter().filter(|s| s.nodes >= 2).cloned().collect();
    let series = &series[..];
    let nb = ((series.len() as f64 * rule.baseline).ceil() as usize).max(MIN_BASELINE);
    let mut out = Warning {
        rule: *rule,
        baseline_frames: nb.min(series.len()),
        baseline_end: None,
        trigger_time: None,
        fired: vec![],
        watches: vec![],
        note: None,
    };
    if series.len() < nb + rule.persist.max(1) {
        out.note = Some(format!(
            "{} frames analysed; the rule needs at least {} ({} baseline + {} to persist): analyse a longer window",
            series.len(),
            nb + rule.persist.max(1),
            nb,
            rule.persist.max(1)
        ));
        return out;
    }
    out.baseline_end = Some(series[nb - 1].time);
    for (name, count, get) in watched() {
        let vals: Vec<f64> = series.iter().map(get).collect();
        let mut base = vals[..nb].to_vec();
        let m = median(&mut base);
        let mut dev: Vec<f64> = base.iter().map(|v| (v - m).abs()).collect();
        let floor = if count {
            1.0
        } else {
            (1e-3 * m.abs()).max(1e-12)
        };
        let s = (1.4826 * median(&mut dev)).max(floor);
        let level = m + rule.k * s;
        let p = rule.persist.max(1);
        let hit = (nb..=vals.len() - p).find(|&t| vals[t..t + p].iter().all(|&v| v > level));
        out.watches.push(Watch {
            indicator: name.into(),
            median: m,
            sd: s,
            level,
            fired_at: hit.map(|t| series[t].time),
            value: hit.map(|t| vals[t]),
        });
    }
    let first = out
        .watches
        .iter()
        .filter_map(|w| w.fired_at)
        .fold(f64::INFINITY, f64::min);
    if first.is_finite() {
        out.trigger_time = Some(first);
        out.fired = out
            .watches
            .iter()
            .filter(|w| w.fired_at == Some(first))
            .map(|w| w.indicator.clone())
            .collect();
    }
    out
}

impl Warning {
    /// One line for stdout.
    pub fn line(&self) -> String {
        match (self.trigger_time, &self.note) {
            (Some(t), _) => format!(
                "early warning: trigger at {t:.4} s by {} (k = {}, persist = {}, baseline to {:.4} s)",
                self.fired.join(" and "),
                self.rule.k,
                self.rule.persist,
                self.baseline_end.unwrap_or(0.0)
            ),
            (None, Some(n)) => format!("early warning: not evaluated: {n}"),
            (None, None) => format!(
                "early warning: no trigger (k = {}, persist = {}, baseline to {:.4} s)",
                self.rule.k,
                self.rule.persist,
                self.baseline_end.unwrap_or(0.0)
            ),
        }
    }
}

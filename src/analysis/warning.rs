//! The early-warning rule (the paper's reading, seed §4 and §5): "if the
//! 0-dimensional Betti bars begin to lengthen significantly and become
//! different in length, … the rock mass is about to be destroyed", and "if
//! the ε of the 1-D bars exceeds 1.5 and suddenly becomes longer, … a slip
//! surface has formed".
//!
//! Rule, fixed in advance (not tuned to a desired answer):
//! 1. Baseline: the analysed frames before the slope starts to fail (the
//!    first bond break away from the plate, or the plate force at half its
//!    peak, whichever comes first: [`super::baseline`]). Fewer than
//!    [`MIN_BASELINE`] such frames is "no baseline": no warning, no lead
//!    time. For each watched indicator, its median
//!    `m` over the baseline, and its frame-to-frame noise
//!    `s = 1.4826·MAD(Δx)/√2` (the robust standard deviation of the
//!    first differences; unlike the MAD of the values themselves it is not
//!    inflated when the baseline already drifts under the load).
//! 2. `s` is floored ([`COUNT_FLOOR`], [`EPS_FLOOR`]) so a quiet baseline
//!    does not fire on a change without physical meaning.
//! 3. An indicator *fires* at the first frame after the baseline from which
//!    it stays above `m + k·s` for `persist` consecutive analysed frames.
//! 4. The warning is the earliest firing among the watched indicators, all
//!    independent of how many nodes the region holds (particles that lose
//!    every load-bearing contact leave the network, so sums over bars would
//!    fall as the slope loosens):
//!    - `h0_mean_death`: the mean finite H0 death (H0 bars lengthen),
//!    - `h0_sd_death`: the standard deviation of the H0 deaths (they spread),
//!    - `h1_death_gt_1.5`: the count of H1 bars with death > 1.5 (pores
//!      bounded by ≥ 5 grains or sheared 4-rings: they suddenly appear),
//!    - `h1_len_gt_1.5`: the count of H1 bars longer than 1.5 (they
//!      suddenly become longer).
//!
//! Frames with fewer than 2 nodes are left out. Defaults: `k = 3`,
//! `persist = 3`. The 1.5 cut and the floors are in the
//! units of the Rips filtration (mean particle diameters); with `--filtration
//! force` the rule still runs on the same columns, but the paper's reading
//! does not apply to them.

use super::baseline::{BaselineRule, FailureOnset};
use super::indicators::Indicators;
use serde::Serialize;

/// Fewest baseline frames.
pub const MIN_BASELINE: usize = 5;

/// Noise floor of a bar count: one bar. With `k = 3` a count fires when it
/// stays at least 4 above its baseline median (e.g. 0 → 4 large pores).
pub const COUNT_FLOOR: f64 = 1.0;

/// Noise floor of an ε-valued indicator, in mean particle diameters. Elastic
/// overlaps of stiff grains are a fraction of a percent of a diameter, so a
/// mean gap that moves by less than 0.01 d is compression, not loosening;
/// with `k = 3` the H0 deaths must lengthen (or spread) by 0.03 d.
pub const EPS_FLOOR: f64 = 0.01;

/// Parameters of the rule.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WarningRule {
    /// Robust standard deviations above the baseline median.
    pub k: f64,
    /// Consecutive frames above the level.
    pub persist: usize,
    /// Where the baseline ends.
    pub baseline: BaselineRule,
}

impl Default for WarningRule {
    fn default() -> Self {
        WarningRule {
            k: 3.0,
            persist: 3,
            baseline: BaselineRule::default(),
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
    /// Baseline frame-to-frame noise, a robust standard deviation (after the floor).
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
    /// End of the baseline, s (the last baseline frame).
    pub baseline_end: Option<f64>,
    /// When the slope starts to fail, and why: what ends the baseline.
    pub onset: FailureOnset,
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
        ("h0_mean_death", false, |i| {
            dim(i, 0).map_or(0.0, |d| d.mean_death)
        }),
        ("h0_sd_death", false, |i| {
            dim(i, 0).map_or(0.0, |d| d.sd_death)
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

/// Applies `rule` to the indicator series (in time order), with the
/// baseline ending at `onset`. Frames with fewer than 2 nodes (e.g. the first
/// frame of a run, before contacts are detected) carry no topology and are
/// left out.
pub fn evaluate(series: &[Indicators], rule: &WarningRule, onset: &FailureOnset) -> Warning {
    let series: Vec<Indicators> = series.iter().filter(|s| s.nodes >= 2).cloned().collect();
    let series = &series[..];
    let nb = match onset.time_s {
        Some(t) => series.iter().take_while(|s| s.time < t).count(),
        None => series.len(),
    };
    let mut out = Warning {
        rule: *rule,
        baseline_frames: nb,
        baseline_end: None,
        onset: onset.clone(),
        trigger_time: None,
        fired: vec![],
        watches: vec![],
        note: None,
    };
    if onset.time_s.is_none() {
        out.note = Some(format!(
            "no baseline end: {}; there is no failure to warn of",
            onset.cause
        ));
        return out;
    }
    if nb < MIN_BASELINE {
        out.note = Some(format!(
            "no baseline: {nb} analysed frame(s) before the slope starts to fail at {:.4} s ({}); {MIN_BASELINE} are needed: record frames more densely at the start",
            onset.time_s.unwrap_or(0.0),
            onset.cause
        ));
        return out;
    }
    if series.len() < nb + rule.persist.max(1) {
        out.note = Some(format!(
            "{} frames analysed, {nb} of them before the failure starts; the rule needs {} more to persist: analyse a longer window",
            series.len(),
            rule.persist.max(1)
        ));
        return out;
    }
    out.baseline_end = Some(series[nb - 1].time);
    for (name, count, get) in watched() {
        let vals: Vec<f64> = series.iter().map(get).collect();
        let m = median(&mut vals[..nb].to_vec());
        let mut steps: Vec<f64> = vals[..nb].windows(2).map(|w| w[1] - w[0]).collect();
        let step_median = median(&mut steps.clone());
        for x in &mut steps {
            *x = (*x - step_median).abs();
        }
        let floor = if count { COUNT_FLOOR } else { EPS_FLOOR };
        let s = (1.4826 * median(&mut steps) / std::f64::consts::SQRT_2).max(floor);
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
                "early warning: trigger at {t:.4} s by {} (k = {}, persist = {}, baseline to {:.4} s, before the failure starts)",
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

//! The statistics of a study's rows, per condition, and the table of the
//! paper's claims with a verdict each. The verdict rules are stated in
//! docs/paper-study.md ("Claims table v1") and here, once, in [`claims`].

use super::row::{paper_angle, RunRow};
use super::stats;
use serde::Serialize;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Fewest values a statistic needs before a verdict is drawn from it.
pub const MIN_N: usize = 5;

/// A mean over packings with its spread.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeanStat {
    /// Values.
    pub n: usize,
    /// Mean.
    pub mean: Option<f64>,
    /// Standard deviation.
    pub sd: Option<f64>,
    /// Standard error.
    pub se: Option<f64>,
    /// Bootstrap 95 % interval of the mean.
    pub ci: Option<(f64, f64)>,
}

impl MeanStat {
    /// The statistic of `v`, bootstrapped with `seed`.
    pub fn of(v: &[f64], seed: u64) -> MeanStat {
        MeanStat {
            n: v.len(),
            mean: stats::mean(v),
            sd: stats::sd(v),
            se: stats::se(v),
            ci: stats::bootstrap_mean_ci(v, seed),
        }
    }

    fn text(&self, unit: &str) -> String {
        match (self.mean, self.ci) {
            (Some(m), Some((lo, hi))) => {
                format!("{m:.1}{unit} [{lo:.1}, {hi:.1}] (n = {})", self.n)
            }
            (Some(m), None) => format!("{m:.1}{unit} (n = {})", self.n),
            _ => format!("n/a (n = {})", self.n),
        }
    }
}

/// A rate with its Wilson interval.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub k: usize,
    /// Trials.
    pub n: usize,
    /// Wilson 95 % interval.
    pub ci: Option<(f64, f64)>,
}

impl Rate {
    /// `k` of `n`.
    pub fn of(k: usize, n: usize) -> Rate {
        Rate {
            k,
            n,
            ci: stats::wilson(k, n),
        }
    }

    fn text(&self) -> String {
        match self.ci {
            Some((lo, hi)) => format!("{}/{} [{lo:.2}, {hi:.2}]", self.k, self.n),
            None => format!("{}/{}", self.k, self.n),
        }
    }
}

/// One position of one condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositionStats {
    /// `A`–`D`.
    pub position: String,
    /// Runs.
    pub runs: usize,
    /// Runs by mechanism class at the last frame.
    pub classes: BTreeMap<String, usize>,
    /// Face slips among the runs.
    pub face_slip: Rate,
    /// The slip angle at formation over the packings with a face slip.
    pub angle: MeanStat,
    /// The paper's angle.
    pub paper_deg: Option<f64>,
}

/// An order of E's peaks over A, B, C in the packings that have all three.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OrderTest {
    /// Packings with the paper's strict order.
    pub ordered: Rate,
    /// One-sided exact binomial p of that many or more against chance (1/6).
    pub p: f64,
    /// Packings with the reverse strict order.
    pub reversed: Rate,
    /// Its p against chance.
    pub p_reversed: f64,
}

/// The statistics of one condition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// `literal` or `soil`.
    pub condition: String,
    /// Runs.
    pub runs: usize,
    /// Runs that did not record to the end or whose stages failed, with why.
    pub failed: Vec<String>,
    /// Packings.
    pub packings: usize,
    /// Per position.
    pub positions: Vec<PositionStats>,
    /// Paired per-packing angle differences A − B, B − C, A − C (packings with face slips at both).
    pub differences: Vec<(String, MeanStat)>,
    /// Mean within-packing Spearman ρ of setback against angle, its
    /// permutation p, and the packings used.
    pub spearman: Option<(f64, f64, usize)>,
    /// E's upward peak later from A to C.
    pub e_up_later: Option<OrderTest>,
    /// E's downward peak weaker from A to C.
    pub e_down_weaker: Option<OrderTest>,
    /// Runs at A–C with three H0 levels at 0.2 s (nodes `all`).
    pub h0_three_levels: Rate,
    /// The same with nodes `loaded`.
    pub h0_three_levels_loaded: Rate,
    /// Change in H1 bars dying beyond 1.5 from the pre-load frame to the slip's formation.
    pub h1_change: MeanStat,
    /// Face-slip runs with an evaluated warning whose lead is positive.
    pub warning_first: Rate,
    /// The leads of those runs, s.
    pub lead_s: MeanStat,
    /// Face-slip runs whose warning had no baseline (the failure started within 5 frames).
    pub no_baseline: usize,
    /// Kolmogorov–Smirnov statistic and p of the pooled angles against uniform on 0–90°.
    pub ks_uniform: Option<(f64, f64)>,
    /// The paper's claims.
    pub claims: Vec<Claim>,
}

/// A verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The measured interval supports the claim.
    #[serde(rename = "reproduced")]
    Reproduced,
    /// The measured interval rules it out.
    #[serde(rename = "contradicted")]
    Contradicted,
    /// The data cannot tell.
    #[serde(rename = "not resolved")]
    NotResolved,
}

impl Verdict {
    /// Its name in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Contradicted => "contradicted",
            Verdict::NotResolved => "not resolved",
        }
    }
}

/// One claim of the paper with what was measured.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// The claim.
    pub claim: String,
    /// The measured value with its interval.
    pub measured: String,
    /// The verdict.
    pub verdict: Verdict,
}

const ORDER: [&str; 4] = ["A", "B", "C", "D"];

/// Setback of a position's plate edge from the crest corner, m (A 2.5 mm, 10 mm apart).
fn setback_m(position: &str) -> Option<f64> {
    ORDER
        .iter()
        .position(|p| *p == position)
        .map(|k| 0.0025 + 0.010 * k as f64)
}

fn seed_key(r: &RunRow) -> u64 {
    r.seed.unwrap_or(u64::MAX)
}

/// Per packing, the angle at each position with a face slip.
fn angles_by_packing(rows: &[&RunRow]) -> BTreeMap<u64, BTreeMap<String, f64>> {
    let mut m: BTreeMap<u64, BTreeMap<String, f64>> = BTreeMap::new();
    for r in rows {
        if let (true, Some(a)) = (r.face_slip(), r.angle_deg) {
            m.entry(seed_key(r))
                .or_default()
                .insert(r.position.clone(), a);
        }
    }
    m
}

fn order_test(
    rows: &[&RunRow],
    value: impl Fn(&RunRow) -> Option<f64>,
    increasing: bool,
) -> Option<OrderTest> {
    let mut by: BTreeMap<u64, BTreeMap<String, f64>> = BTreeMap::new();
    for r in rows {
        if let Some(v) = value(r) {
            by.entry(seed_key(r))
                .or_default()
                .insert(r.position.clone(), v);
        }
    }
    let triples: Vec<[f64; 3]> = by
        .values()
        .filter_map(|m| Some([*m.get("A")?, *m.get("B")?, *m.get("C")?]))
        .collect();
    if triples.is_empty() {
        return None;
    }
    let strict = |t: &[f64; 3], up: bool| {
        if up {
            t[0] < t[1] && t[1] < t[2]
        } else {
            t[0] > t[1] && t[1] > t[2]
        }
    };
    let n = triples.len();
    let k = triples.iter().filter(|t| strict(t, increasing)).count();
    let kr = triples.iter().filter(|t| strict(t, !increasing)).count();
    Some(OrderTest {
        ordered: Rate::of(k, n),
        p: stats::binomial_upper_tail(k, n, 1.0 / 6.0),
        reversed: Rate::of(kr, n),
        p_reversed: stats::binomial_upper_tail(kr, n, 1.0 / 6.0),
    })
}

/// The statistics of `rows` (one condition's).
pub fn summarize(condition: &str, rows: &[&RunRow]) -> ConditionSummary {
    let by = angles_by_packing(rows);
    let ac: Vec<&RunRow> = rows
        .iter()
        .copied()
        .filter(|r| ["A", "B", "C"].contains(&r.position.as_str()))
        .collect();
    let slips = SlipReadings::of(rows);
    let pooled: Vec<f64> = rows
        .iter()
        .filter(|r| r.face_slip())
        .filter_map(|r| r.angle_deg)
        .collect();
    let mut s = ConditionSummary {
        condition: condition.into(),
        runs: rows.len(),
        failed: failed_runs(rows),
        packings: rows
            .iter()
            .map(|r| seed_key(r))
            .collect::<std::collections::BTreeSet<_>>()
            .len(),
        positions: position_stats(rows),
        differences: angle_differences(&by),
        spearman: setback_spearman(&by),
        e_up_later: order_test(&ac, |r| r.e_up_s, true),
        e_down_weaker: order_test(&ac, |r| r.e_down_m_s.map(f64::abs), false),
        h0_three_levels: three_levels(&ac, |r| r.h0_levels_all),
        h0_three_levels_loaded: three_levels(&ac, |r| r.h0_levels_loaded),
        h1_change: slips.h1_change,
        warning_first: slips.warning_first,
        lead_s: slips.lead_s,
        no_baseline: slips.no_baseline,
        ks_uniform: stats::ks_uniform(&pooled, 0.0, 90.0),
        claims: vec![],
    };
    s.claims = claims(&s);
    s
}

/// The runs that did not run through, each in words.
fn failed_runs(rows: &[&RunRow]) -> Vec<String> {
    rows.iter()
        .filter(|r| !r.ok())
        .map(|r| {
            format!(
                "{} {}{}: {}{}",
                r.condition,
                r.seed.map_or(String::new(), |s| format!("seed {s} ")),
                r.position,
                r.run_status,
                if r.problems.is_empty() {
                    String::new()
                } else {
                    format!("; {}", r.problems.join("; "))
                }
            )
        })
        .collect()
}

/// Each position's classes, face-slip rate and angle, in the paper's order.
fn position_stats(rows: &[&RunRow]) -> Vec<PositionStats> {
    let mut positions = Vec::new();
    for (k, p) in ORDER.iter().enumerate() {
        let at: Vec<&&RunRow> = rows.iter().filter(|r| r.position == *p).collect();
        if at.is_empty() {
            continue;
        }
        let mut classes = BTreeMap::new();
        for r in &at {
            *classes
                .entry(r.class.clone().unwrap_or_else(|| "n/a".into()))
                .or_insert(0) += 1;
        }
        let angles: Vec<f64> = at
            .iter()
            .filter(|r| r.face_slip())
            .filter_map(|r| r.angle_deg)
            .collect();
        positions.push(PositionStats {
            position: p.to_string(),
            runs: at.len(),
            classes,
            face_slip: Rate::of(at.iter().filter(|r| r.face_slip()).count(), at.len()),
            angle: MeanStat::of(&angles, 100 + k as u64),
            paper_deg: paper_angle(p),
        });
    }
    positions
}

/// The paired angle differences A − B, B − C and A − C over the packings.
fn angle_differences(by: &BTreeMap<u64, BTreeMap<String, f64>>) -> Vec<(String, MeanStat)> {
    [("A", "B"), ("B", "C"), ("A", "C")]
        .iter()
        .enumerate()
        .map(|(k, (a, b))| {
            let d: Vec<f64> = by
                .values()
                .filter_map(|m| Some(m.get(*a)? - m.get(*b)?))
                .collect();
            (format!("{a} − {b}"), MeanStat::of(&d, 200 + k as u64))
        })
        .collect()
}

/// The within-packing Spearman ρ of setback against angle.
fn setback_spearman(by: &BTreeMap<u64, BTreeMap<String, f64>>) -> Option<(f64, f64, usize)> {
    let groups: Vec<Vec<(f64, f64)>> = by
        .values()
        .map(|m| {
            m.iter()
                .filter_map(|(p, a)| Some((setback_m(p)?, *a)))
                .collect()
        })
        .collect();
    stats::within_group_spearman(&groups, 300)
}

/// The rate of runs whose H0 reading shows three levels.
fn three_levels(runs: &[&RunRow], levels: impl Fn(&RunRow) -> Option<usize>) -> Rate {
    let v: Vec<usize> = runs.iter().filter_map(|r| levels(r)).collect();
    Rate::of(v.iter().filter(|&&l| l == 3).count(), v.len())
}

/// What the face slips with a formation time give claims 7 and 8.
struct SlipReadings {
    h1_change: MeanStat,
    warning_first: Rate,
    lead_s: MeanStat,
    no_baseline: usize,
}

impl SlipReadings {
    fn of(rows: &[&RunRow]) -> SlipReadings {
        let slips: Vec<&&RunRow> = rows
            .iter()
            .filter(|r| r.face_slip() && r.formed_s.is_some())
            .collect();
        let changes: Vec<f64> = slips
            .iter()
            .filter_map(|r| Some(r.h1_beyond_at_formation? as f64 - r.h1_beyond_preload? as f64))
            .collect();
        let evaluated: Vec<f64> = slips.iter().filter_map(|r| r.lead_s).collect();
        let no_baseline = slips
            .iter()
            .filter(|r| {
                r.warning_note
                    .as_deref()
                    .is_some_and(|n| n.starts_with("no baseline"))
            })
            .count();
        let warned = slips.iter().filter(|r| r.warning_note.is_none()).count();
        SlipReadings {
            h1_change: MeanStat::of(&changes, 400),
            warning_first: Rate::of(evaluated.iter().filter(|&&l| l > 0.0).count(), warned),
            lead_s: MeanStat::of(&evaluated, 500),
            no_baseline,
        }
    }
}

fn rate_verdict(r: &Rate) -> Verdict {
    match r.ci {
        Some((lo, _)) if r.n >= MIN_N && lo > 0.5 => Verdict::Reproduced,
        Some((_, hi)) if r.n >= MIN_N && hi < 0.5 => Verdict::Contradicted,
        _ => Verdict::NotResolved,
    }
}

/// The paper's claims, each with its verdict rule (docs/paper-study.md, Claims table v1).
pub fn claims(s: &ConditionSummary) -> Vec<Claim> {
    let mut out = angle_claims(s);
    out.extend(d_claim(s));
    out.extend(fall_claim(s));
    out.extend(e_claims(s));
    out.extend(topology_claims(s));
    out
}

/// Claim 1, the angle at A, B, C: the paper's value inside the interval of the
/// mean angle, the interval at most 20° wide; contradicted when outside
/// the interval, or when the slope mostly does not slip along the face.
fn angle_claims(s: &ConditionSummary) -> Vec<Claim> {
    let mut out = Vec::new();
    for p in &s.positions {
        let Some(paper) = p.paper_deg else { continue };
        let mostly_not = p.face_slip.n >= MIN_N && p.face_slip.ci.is_some_and(|(_, hi)| hi < 0.5);
        let verdict = match p.angle.ci {
            _ if mostly_not => Verdict::Contradicted,
            Some((lo, hi)) if p.angle.n >= MIN_N && (paper < lo || paper > hi) => {
                Verdict::Contradicted
            }
            Some((lo, hi)) if p.angle.n >= MIN_N && hi - lo <= 20.0 => Verdict::Reproduced,
            _ => Verdict::NotResolved,
        };
        out.push(Claim {
            claim: format!("slip angle {paper:.0}° at {}", p.position),
            measured: format!("{}; face slips {}", p.angle.text("°"), p.face_slip.text()),
            verdict,
        });
    }
    out
}

/// Claim 2, no slip surface at D: D's face-slip rate below one half.
fn d_claim(s: &ConditionSummary) -> Option<Claim> {
    let d = s.positions.iter().find(|p| p.position == "D")?;
    let v = match rate_verdict(&d.face_slip) {
        Verdict::Reproduced => Verdict::Contradicted,
        Verdict::Contradicted => Verdict::Reproduced,
        v => v,
    };
    Some(Claim {
        claim: "no slip surface at D".into(),
        measured: format!("face slips at D {}", d.face_slip.text()),
        verdict: v,
    })
}

/// Claim 3, the angle falls from A to C: the paired A − C interval above 0;
/// contradicted below 0, or containing 0 while ruling out the paper's +32°.
fn fall_claim(s: &ConditionSummary) -> Option<Claim> {
    let (_, d) = s.differences.iter().find(|(k, _)| k == "A − C")?;
    let verdict = match d.ci {
        Some((lo, _)) if d.n >= MIN_N && lo > 0.0 => Verdict::Reproduced,
        Some((_, hi)) if d.n >= MIN_N && (hi < 0.0 || hi < 32.0) => Verdict::Contradicted,
        _ => Verdict::NotResolved,
    };
    let rho = s.spearman.map_or(String::new(), |(r, p, n)| {
        format!("; within-packing ρ(setback, angle) = {r:.2}, p = {p:.3} ({n} packings)")
    });
    Some(Claim {
        claim: "the angle falls from A to C (A − C = +32°)".into(),
        measured: format!("A − C {}{rho}", d.text("°")),
        verdict,
    })
}

/// Claims 4 and 5, E's peaks in order from A to C more often than chance (1/6).
fn e_claims(s: &ConditionSummary) -> Vec<Claim> {
    let mut out = Vec::new();
    for (claim, t) in [
        ("E's upward peak comes later from A to C", &s.e_up_later),
        ("E's downward peak is weaker from A to C", &s.e_down_weaker),
    ] {
        let (measured, verdict) = match t {
            Some(t) => (
                format!(
                    "in order {} (p = {:.3} against 1/6); reversed {} (p = {:.3})",
                    t.ordered.text(),
                    t.p,
                    t.reversed.text(),
                    t.p_reversed
                ),
                if t.ordered.n < MIN_N {
                    Verdict::NotResolved
                } else if t.p < 0.05 {
                    Verdict::Reproduced
                } else if t.p_reversed < 0.05 {
                    Verdict::Contradicted
                } else {
                    Verdict::NotResolved
                },
            ),
            None => (
                "no packing has E's peaks at A, B and C".into(),
                Verdict::NotResolved,
            ),
        };
        out.push(Claim {
            claim: claim.into(),
            measured,
            verdict,
        });
    }
    out
}

/// Claim 6, three H0 levels at 0.2 s (nodes `all`) in most runs at A–C; 7. more
/// H1 bars dying beyond 1.5 at the slip's formation than before loading;
/// 8. the warning before the slip in most face-slip runs with a baseline.
fn topology_claims(s: &ConditionSummary) -> Vec<Claim> {
    let mut out = Vec::new();
    out.push(Claim {
        claim: "H0 shows three levels at 0.2 s".into(),
        measured: format!(
            "runs with 3 levels {} (nodes all); {} (nodes loaded)",
            s.h0_three_levels.text(),
            s.h0_three_levels_loaded.text()
        ),
        verdict: rate_verdict(&s.h0_three_levels),
    });
    out.push(Claim {
        claim: "H1 bars beyond ε = 1.5 mark the slip surface".into(),
        measured: format!(
            "change from the pre-load frame to formation {}",
            s.h1_change.text(" bars")
        ),
        verdict: match s.h1_change.ci {
            Some((lo, _)) if s.h1_change.n >= MIN_N && lo > 0.0 => Verdict::Reproduced,
            Some((_, hi)) if s.h1_change.n >= MIN_N && hi < 0.0 => Verdict::Contradicted,
            _ => Verdict::NotResolved,
        },
    });
    out.push(Claim {
        claim: "the topology warns before the slip".into(),
        measured: format!(
            "warning first in {} of the face slips with a baseline; lead {}; {} face slip(s) without a baseline",
            s.warning_first.text(),
            s.lead_s.text(" s"),
            s.no_baseline
        ),
        verdict: rate_verdict(&s.warning_first),
    });
    out
}

/// The study's summary as Markdown: the claims table across conditions,
/// then each condition's statistics.
pub fn markdown(summaries: &[ConditionSummary]) -> String {
    let mut s = String::new();
    if summaries.is_empty() {
        return "No rows.\n".into();
    }
    for c in summaries {
        let _ = writeln!(
            s,
            "\n### `{}`: {} runs, {} packings\n",
            c.condition, c.runs, c.packings
        );
        let _ = writeln!(
            s,
            "| position | runs | mechanisms | angle at formation, mean [95 % CI] | paper |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for p in &c.positions {
            let classes: Vec<String> = p.classes.iter().map(|(k, v)| format!("{k} {v}")).collect();
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} |",
                p.position,
                p.runs,
                classes.join(", "),
                p.angle.text("°"),
                p.paper_deg.map_or("no slip".into(), |a| format!("{a:.0}°"))
            );
        }
        s.push('\n');
        for (k, d) in &c.differences {
            let _ = writeln!(s, "- {k}: {}", d.text("°"));
        }
        if let Some((d, p)) = c.ks_uniform {
            let _ = writeln!(
                s,
                "- pooled angles against uniform on 0–90°: KS D = {d:.3}, p = {p:.3}"
            );
        }
        if !c.failed.is_empty() {
            let _ = writeln!(
                s,
                "- runs that did not run through: {}",
                c.failed.join(" | ")
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: u64, pos: &str, angle: Option<f64>) -> RunRow {
        let mut r = RunRow::test_run(seed, pos, 0.3, angle);
        r.formed_s = angle.map(|_| 0.1);
        r
    }

    #[test]
    fn a_known_trend_is_reproduced_and_a_flat_one_is_not() {
        // every packing: A 63, B 40, C 31 (+ a per-packing offset), D punches
        let mut rows = Vec::new();
        for seed in 1..=8u64 {
            let o = seed as f64 - 4.5;
            rows.push(row(seed, "A", Some(63.0 + o)));
            rows.push(row(seed, "B", Some(40.0 + o)));
            rows.push(row(seed, "C", Some(31.0 + o)));
            rows.push(row(seed, "D", None));
        }
        let refs: Vec<&RunRow> = rows.iter().collect();
        let s = summarize("soil", &refs);
        let ac = &s.differences.iter().find(|(k, _)| k == "A − C").unwrap().1;
        assert_eq!(
            (ac.n, ac.ci),
            (8, Some((32.0, 32.0))),
            "the offset cancels in the paired difference"
        );
        let v: Vec<(&str, Verdict)> = s
            .claims
            .iter()
            .map(|c| (c.claim.as_str(), c.verdict))
            .collect();
        assert_eq!(v[0].1, Verdict::Reproduced, "{v:?}"); // 63 at A
        assert_eq!(v[3], ("no slip surface at D", Verdict::Reproduced));
        assert_eq!(v[4].1, Verdict::Reproduced, "A - C");
        let (rho, p, n) = s.spearman.unwrap();
        assert_eq!((rho, n), (-1.0, 8));
        assert!(p < 0.01, "{p}");
        // no trend at all: every position at 45
        let flat: Vec<RunRow> = (1..=8u64)
            .flat_map(|s| ["A", "B", "C"].map(|p| row(s, p, Some(45.0))))
            .collect();
        let refs: Vec<&RunRow> = flat.iter().collect();
        let s = summarize("soil", &refs);
        let trend = s
            .claims
            .iter()
            .find(|c| c.claim.starts_with("the angle falls"))
            .unwrap();
        assert_eq!(trend.verdict, Verdict::Contradicted, "{}", trend.measured);
        assert_eq!(
            s.claims[0].verdict,
            Verdict::Contradicted,
            "45 is far from 63"
        );
    }

    #[test]
    fn e_orders_are_tested_against_chance() {
        let mut rows = Vec::new();
        for seed in 1..=10u64 {
            for (k, p) in ["A", "B", "C"].iter().enumerate() {
                let mut r = row(seed, p, Some(40.0));
                // upward peaks strictly later from A to C in every packing
                r.e_up_s = Some(0.05 + 0.01 * k as f64);
                // downward peaks in an arbitrary order
                r.e_down_m_s = Some(-(((seed as usize + k) % 3) as f64) - 1.0);
                rows.push(r);
            }
        }
        let refs: Vec<&RunRow> = rows.iter().collect();
        let s = summarize("literal", &refs);
        let up = s.e_up_later.as_ref().unwrap();
        assert_eq!((up.ordered.k, up.ordered.n), (10, 10));
        assert!((up.p - (1.0f64 / 6.0).powi(10)).abs() < 1e-15);
        assert_eq!(
            s.claims
                .iter()
                .find(|c| c.claim.contains("upward"))
                .unwrap()
                .verdict,
            Verdict::Reproduced
        );
    }
}

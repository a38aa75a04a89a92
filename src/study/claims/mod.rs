//! The v2 claims table (docs/paper-study.md, "Claims table v2"): every
//! claim of the paper judged against a declared null or control, with its
//! raw and Holm-adjusted p-values. The rules are written once, here, in
//! `Rule::decide` and the functions that build each claim.

use super::hypothesis::{fisher_greater, holm, sign_flip_p, spearman_p, two_sample_p, Tail};
use super::nulls::{chord_deg, exit_held_difference, uniform_exit_null, ExitKind, SlipGeometry};
use super::row::{paper_angle, RunRow};
use super::stats::{bootstrap_mean_ci, mean, wilson, BOOTSTRAP_RESAMPLES};
use super::summary::{ConditionSummary, MIN_N};
use crate::geom::rng::SplitMix64;
use serde::Serialize;
use std::collections::BTreeMap;

mod warning;
use warning::warning_claim;
pub use warning::{fit_clock, AlarmCase};

/// The equivalence margin on the paper's angles, degrees.
pub const MARGIN_DEG: f64 = 5.0;
/// The paper's fall of the angle from A to C, degrees.
pub const PAPER_FALL_DEG: f64 = 32.0;
/// The significance level of every test, after Holm's adjustment.
pub const ALPHA: f64 = 0.05;
/// The seed of the nulls' draws.
pub const NULL_SEED: u64 = 20261224;
/// The grid of the H1 count series, s.
pub const H1_GRID_S: f64 = 5e-3;

/// What one run contributes to the v2 table.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunFacts {
    /// Rain seed of the packing.
    pub seed: u64,
    /// `A`–`D`.
    pub position: String,
    /// Recorded to its end with every stage.
    pub complete: bool,
    /// A face slip at the last frame.
    pub face_slip: bool,
    /// The chord angle at formation, degrees.
    pub angle_deg: Option<f64>,
    /// The slip's geometry at formation, mm.
    pub geometry: Option<SlipGeometry>,
    /// The exit's depth below the crest at formation, d.
    pub exit_depth_d: Option<f64>,
    /// When the slip formed, s.
    pub formed_s: Option<f64>,
    /// The warning's trigger, s (`None`: no baseline, or it did not fire).
    pub warning_s: Option<f64>,
    /// H1 bars dying beyond ε = 1.5 every [`H1_GRID_S`] from the first frame.
    pub h1_grid: Vec<usize>,
    /// Mean distance of those bars' birth edges to the traced boundary at
    /// formation, and of as many random network edges, d.
    pub h1_place_d: Option<(f64, f64)>,
}

impl RunFacts {
    fn kind(&self) -> Option<ExitKind> {
        self.geometry.map(|g| g.kind)
    }

    /// What a study row gives the table.
    pub fn of(r: &RunRow) -> RunFacts {
        let point = |x: Option<f64>, y: Option<f64>| Some([x?, y?]);
        let geometry = (|| {
            Some(SlipGeometry {
                edge: point(r.plate_edge_x_mm, r.plate_edge_y_mm)?,
                exit: point(r.exit_x_mm, r.exit_y_mm)?,
                kind: ExitKind::parse(r.exit_kind.as_deref()?)?,
                crest: point(r.crest_x_mm, r.crest_y_mm)?,
                toe: point(r.toe_x_mm, r.toe_y_mm)?,
            })
        })();
        RunFacts {
            seed: r.seed.unwrap_or(0),
            position: r.position.clone(),
            complete: r.ok(),
            face_slip: r.face_slip(),
            angle_deg: r.angle_deg,
            geometry,
            exit_depth_d: r.exit_depth_d,
            formed_s: r.formed_s,
            warning_s: r.warning_s,
            h1_grid: r.h1_beyond_5ms.clone(),
            h1_place_d: r.h1_place_mean_d.zip(r.h1_place_random_mean_d),
        }
    }
}

/// A verdict of the v2 table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The claim holds and beats its null or control.
    #[serde(rename = "reproduced")]
    Reproduced,
    /// The data rule it out.
    #[serde(rename = "contradicted")]
    Contradicted,
    /// The data match the paper but cannot be told from the geometric null.
    #[serde(rename = "set by geometry")]
    SetByGeometry,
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
            Verdict::SetByGeometry => "set by geometry",
            Verdict::NotResolved => "not resolved",
        }
    }
}

/// One test of a claim.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestP {
    /// What it tests.
    pub name: String,
    /// Raw p (`None`: too few values to test).
    pub p: Option<f64>,
    /// Holm-adjusted over the whole table's tests.
    pub p_holm: Option<f64>,
}

impl ClaimV2 {
    /// Its tests as the table prints them: `name: p (Holm p)`, `; `-joined.
    pub fn tests_text(&self) -> String {
        let ps: Vec<String> = self
            .tests
            .iter()
            .map(|t| match (t.p, t.p_holm) {
                (Some(p), Some(h)) => format!("{}: {p:.3} ({h:.3})", t.name),
                _ => format!("{}: n/a", t.name),
            })
            .collect();
        ps.join("; ")
    }
}

/// One row of the v2 table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ClaimV2 {
    /// `literal` or `soil`.
    pub condition: String,
    /// Short id (`1-A-face`, `3a`, `8`, ...).
    pub id: String,
    /// The claim.
    pub claim: String,
    /// Its null or control.
    pub null: String,
    /// What was measured.
    pub measured: String,
    /// The interval the rule judges (a mean's or difference's bootstrap
    /// interval, a rate's Wilson interval), when it has one.
    pub interval: Option<(f64, f64)>,
    /// Its tests.
    pub tests: Vec<TestP>,
    /// The verdict.
    pub verdict: Verdict,
}

/// How a claim's verdict follows from its facts and adjusted p-values.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Rule {
    /// Rules 1 and 3a: test 0 is the null's.
    Equivalence {
        enough: bool,
        matched: bool,
        contradicted: bool,
    },
    /// Rule 2: test 0 is Fisher's against A–C.
    NoSlip { below_half: bool, above_half: bool },
    /// Rules 3b, 6, 7a, 7b: test 0 in the claim's direction.
    Directed {
        enough: bool,
        ci_supports: bool,
        ci_against: bool,
    },
    /// Rules 4, 5: test 0 the order, test 1 the reverse order.
    Order { enough: bool },
    /// Rule 8: tests 0–2 the three controls, test 3 the clock's reverse.
    Warning { enough: bool },
}

impl Rule {
    fn decide(&self, adj: &[Option<f64>]) -> Verdict {
        let sig = |k: usize| adj.get(k).copied().flatten().is_some_and(|p| p < ALPHA);
        match *self {
            Rule::Equivalence { enough: false, .. }
            | Rule::Directed { enough: false, .. }
            | Rule::Order { enough: false }
            | Rule::Warning { enough: false } => Verdict::NotResolved,
            Rule::Equivalence {
                contradicted: true, ..
            } => Verdict::Contradicted,
            Rule::Equivalence { matched: true, .. } if sig(0) => Verdict::Reproduced,
            Rule::Equivalence { matched: true, .. } => Verdict::SetByGeometry,
            Rule::Equivalence { .. } => Verdict::NotResolved,
            Rule::NoSlip {
                above_half: true, ..
            } => Verdict::Contradicted,
            Rule::NoSlip {
                below_half: true, ..
            } if sig(0) => Verdict::Reproduced,
            Rule::NoSlip { .. } => Verdict::NotResolved,
            Rule::Directed {
                ci_supports: true, ..
            } if sig(0) => Verdict::Reproduced,
            Rule::Directed {
                ci_against: true, ..
            } => Verdict::Contradicted,
            Rule::Directed { .. } => Verdict::NotResolved,
            Rule::Order { .. } if sig(0) => Verdict::Reproduced,
            Rule::Order { .. } if sig(1) => Verdict::Contradicted,
            Rule::Order { .. } => Verdict::NotResolved,
            Rule::Warning { .. } if sig(0) && sig(1) && sig(2) => Verdict::Reproduced,
            Rule::Warning { .. } if sig(3) => Verdict::Contradicted,
            Rule::Warning { .. } => Verdict::NotResolved,
        }
    }
}

struct Pending {
    claim: ClaimV2,
    rule: Rule,
}

/// What a claim reads: its measured text and judged interval.
struct Reading {
    measured: String,
    interval: Option<(f64, f64)>,
}

fn pending(
    condition: &str,
    id: &str,
    claim: &str,
    null: &str,
    reading: Reading,
    tests: Vec<(&str, Option<f64>)>,
    rule: Rule,
) -> Pending {
    Pending {
        claim: ClaimV2 {
            condition: condition.into(),
            id: id.into(),
            claim: claim.into(),
            null: null.into(),
            measured: reading.measured,
            interval: reading.interval,
            tests: tests
                .into_iter()
                .map(|(n, p)| TestP {
                    name: n.into(),
                    p,
                    p_holm: None,
                })
                .collect(),
            verdict: Verdict::NotResolved,
        },
        rule,
    }
}

/// A stable seed per claim, so a table is the same bytes every time.
fn seed_of(condition: &str, id: &str) -> u64 {
    condition.bytes().chain(id.bytes()).fold(NULL_SEED, |h, b| {
        h.wrapping_mul(1_000_003).wrapping_add(b as u64)
    })
}

fn interval_text(v: &[f64], ci: Option<(f64, f64)>, unit: &str) -> String {
    match (mean(v), ci) {
        (Some(m), Some((lo, hi))) => format!("{m:.1}{unit} [{lo:.1}, {hi:.1}] (n = {})", v.len()),
        (Some(m), None) => format!("{m:.1}{unit} (n = {})", v.len()),
        _ => format!("n/a (n = {})", v.len()),
    }
}

/// Whether an interval matches `target` ± `margin`, and whether it excludes it.
fn equivalence(ci: Option<(f64, f64)>, target: f64, margin: f64) -> (bool, bool) {
    match ci {
        Some((lo, hi)) => (
            target - margin <= lo && hi <= target + margin,
            hi < target - margin || lo > target + margin,
        ),
        None => (false, false),
    }
}

/// Rule 1 at one position and exit kind.
fn angle_claim(c: &str, runs: &[&RunFacts], position: &str, kind: ExitKind) -> Option<Pending> {
    let paper = paper_angle(position)?;
    let at: Vec<&&RunFacts> = runs.iter().filter(|r| r.position == position).collect();
    let slips: Vec<&&RunFacts> = at.iter().copied().filter(|r| r.face_slip).collect();
    let of_kind: Vec<&&RunFacts> = slips
        .iter()
        .copied()
        .filter(|r| r.kind() == Some(kind) && r.angle_deg.is_some())
        .collect();
    if of_kind.is_empty() {
        return None;
    }
    let id = format!("1-{position}-{}", kind.as_str());
    let seed = seed_of(c, &id);
    let v: Vec<f64> = of_kind.iter().filter_map(|r| r.angle_deg).collect();
    let ci = bootstrap_mean_ci(&v, seed);
    let (matched, excluded) = equivalence(ci, paper, MARGIN_DEG);
    let rate_below_half = wilson(slips.len(), at.len()).is_some_and(|(_, hi)| hi < 0.5);
    let enough = v.len() >= MIN_N;
    let geo: Vec<SlipGeometry> = of_kind.iter().filter_map(|r| r.geometry).collect();
    let null = if enough {
        mean(&v).and_then(|m| uniform_exit_null(&geo, m, seed))
    } else {
        None
    };
    let measured = format!(
        "{} exits: {}; N2 mean {}; face slips {}/{}",
        kind.as_str(),
        interval_text(&v, ci, "°"),
        null.map_or("n/a".into(), |(m, _)| format!("{m:.1}°")),
        slips.len(),
        at.len()
    );
    Some(pending(
        c,
        &id,
        &format!(
            "slip angle {paper}° at {position} ({} exits)",
            kind.as_str()
        ),
        "N2: exit uniform on its support",
        Reading {
            measured,
            interval: ci,
        },
        vec![("mean against N2", null.map(|(_, p)| p))],
        Rule::Equivalence {
            enough,
            matched,
            contradicted: enough && excluded || rate_below_half,
        },
    ))
}

/// Rule 2.
fn no_slip_claim(c: &str, runs: &[&RunFacts]) -> Pending {
    let count = |f: &dyn Fn(&RunFacts) -> bool| {
        let at: Vec<&&RunFacts> = runs.iter().filter(|r| f(r)).collect();
        (at.iter().filter(|r| r.face_slip).count(), at.len())
    };
    let (kd, nd) = count(&|r| r.position == "D");
    let (kac, nac) = count(&|r| ["A", "B", "C"].contains(&r.position.as_str()));
    let w = wilson(kd, nd);
    // D lower than A–C: Fisher on (no slip, slip) in D against A–C.
    let p = fisher_greater(nd - kd, kd, nac - kac, kac);
    let measured = format!(
        "face slips at D {kd}/{nd}{}; at A–C {kac}/{nac}",
        w.map_or(String::new(), |(lo, hi)| format!(" [{lo:.2}, {hi:.2}]"))
    );
    pending(
        c,
        "2",
        "no slip surface at D",
        "control: the face-slip rate at A–C",
        Reading {
            measured,
            interval: w,
        },
        vec![("D below A–C (Fisher)", p)],
        Rule::NoSlip {
            below_half: w.is_some_and(|(_, hi)| hi < 0.5),
            above_half: w.is_some_and(|(lo, _)| lo > 0.5),
        },
    )
}

/// The pairs (A, C) of one packing with exits of one kind at both; and how
/// many pairs of mixed kinds were left out.
fn fall_pairs<'a>(runs: &[&'a RunFacts]) -> (Vec<(&'a RunFacts, &'a RunFacts)>, usize) {
    let mut by_seed: BTreeMap<u64, (Option<&RunFacts>, Option<&RunFacts>)> = BTreeMap::new();
    for r in runs
        .iter()
        .filter(|r| r.face_slip && r.angle_deg.is_some() && r.geometry.is_some())
    {
        let e = by_seed.entry(r.seed).or_default();
        match r.position.as_str() {
            "A" => e.0 = Some(r),
            "C" => e.1 = Some(r),
            _ => {}
        }
    }
    let mut mixed = 0;
    let pairs = by_seed
        .into_values()
        .filter_map(|p| match p {
            (Some(a), Some(c)) if a.kind() == c.kind() => Some((a, c)),
            (Some(_), Some(_)) => {
                mixed += 1;
                None
            }
            _ => None,
        })
        .collect();
    (pairs, mixed)
}

/// Rules 3a and 3b.
fn fall_claims(c: &str, runs: &[&RunFacts]) -> [Pending; 2] {
    let (pairs, mixed) = fall_pairs(runs);
    let enough = pairs.len() >= MIN_N;
    let diff: Vec<f64> = pairs
        .iter()
        .filter_map(|(a, cc)| Some(a.angle_deg? - cc.angle_deg?))
        .collect();
    let mech: Vec<f64> = pairs
        .iter()
        .zip(&diff)
        .filter_map(|((a, cc), d)| Some(d - exit_held_difference(&a.geometry?, &cc.geometry?)))
        .collect();
    let s3a = seed_of(c, "3a");
    let ci = bootstrap_mean_ci(&diff, s3a);
    let (matched, excluded) = equivalence(ci, PAPER_FALL_DEG, MARGIN_DEG);
    let p_mech = enough
        .then(|| sign_flip_p(&mech, Tail::Both, s3a))
        .flatten();
    let a = pending(
        c,
        "3a",
        "the chord falls from A to C by 32°",
        "N1: exit held, plate moved",
        Reading {
            measured: format!(
                "A − C {}; mechanical part {}; {mixed} pair(s) of mixed exit kinds left out",
                interval_text(&diff, ci, "°"),
                interval_text(&mech, bootstrap_mean_ci(&mech, s3a ^ 1), "°")
            ),
            interval: ci,
        },
        vec![("mechanical part ≠ 0", p_mech)],
        Rule::Equivalence {
            enough,
            matched,
            contradicted: enough && excluded,
        },
    );
    let depth: Vec<f64> = pairs
        .iter()
        .filter_map(|(a, cc)| Some(cc.exit_depth_d? - a.exit_depth_d?))
        .collect();
    let s3b = seed_of(c, "3b");
    let enough_b = depth.len() >= MIN_N;
    let ci_b = bootstrap_mean_ci(&depth, s3b);
    let b = pending(
        c,
        "3b",
        "the slip leaves deeper as the plate moves back (C − A exit depth > 0)",
        "N1: the exit depth does not follow the plate",
        Reading {
            measured: format!("C − A {}", interval_text(&depth, ci_b, " d")),
            interval: ci_b,
        },
        vec![(
            "C − A > 0",
            enough_b
                .then(|| sign_flip_p(&depth, Tail::Greater, s3b))
                .flatten(),
        )],
        Rule::Directed {
            enough: enough_b,
            ci_supports: ci_b.is_some_and(|(lo, _)| lo > 0.0),
            ci_against: ci_b.is_some_and(|(_, hi)| hi < 0.0),
        },
    );
    [a, b]
}

/// The median formation time of the face-slip runs at each position.
fn matched_times(runs: &[&RunFacts]) -> BTreeMap<String, f64> {
    let mut by: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in runs.iter().filter(|r| r.face_slip) {
        if let Some(t) = r.formed_s {
            by.entry(r.position.clone()).or_default().push(t);
        }
    }
    by.into_iter()
        .map(|(k, mut v)| {
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let m = if n % 2 == 1 {
                v[n / 2]
            } else {
                0.5 * (v[n / 2 - 1] + v[n / 2])
            };
            (k, m)
        })
        .collect()
}

fn grid_index(t: f64) -> usize {
    (t / H1_GRID_S).round().max(0.0) as usize
}

/// The change of a run's H1 count from the first frame to the grid time nearest `t`.
fn h1_change(r: &RunFacts, t: f64) -> Option<f64> {
    let first = *r.h1_grid.first()?;
    let at = *r.h1_grid.get(grid_index(t))?;
    Some(at as f64 - first as f64)
}

/// A bootstrap interval of mean(x) − mean(y), each resampled on its own.
fn bootstrap_difference_ci(x: &[f64], y: &[f64], seed: u64) -> Option<(f64, f64)> {
    if x.len() < 2 || y.len() < 2 {
        return None;
    }
    let mut rng = SplitMix64::new(seed);
    let mut resample = |v: &[f64]| {
        (0..v.len())
            .map(|_| v[(rng.next_u64() % v.len() as u64) as usize])
            .sum::<f64>()
            / v.len() as f64
    };
    let mut d: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| resample(x) - resample(y))
        .collect();
    d.sort_by(f64::total_cmp);
    let q = |f: f64| {
        let pos = f * (d.len() - 1) as f64;
        let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
        d[lo] + (pos - lo as f64) * (d[hi] - d[lo])
    };
    Some((q(0.025), q(0.975)))
}

/// Rules 7a and 7b.
fn h1_claims(c: &str, runs: &[&RunFacts]) -> [Pending; 2] {
    let matched = matched_times(runs);
    let slip: Vec<f64> = runs
        .iter()
        .filter(|r| r.face_slip)
        .filter_map(|r| h1_change(r, r.formed_s?))
        .collect();
    let control: Vec<f64> = runs
        .iter()
        .filter(|r| r.complete && !r.face_slip)
        .filter_map(|r| h1_change(r, *matched.get(&r.position)?))
        .collect();
    let s7a = seed_of(c, "7a");
    let enough = slip.len() >= MIN_N && control.len() >= MIN_N;
    let ci = bootstrap_difference_ci(&slip, &control, s7a);
    let a = pending(
        c,
        "7a",
        "H1 bars beyond ε = 1.5 rise as the slip forms",
        "control: runs without a face slip at the matched time",
        Reading {
            measured: format!(
                "change in slip runs {}; in controls {}; difference {}",
                interval_text(&slip, bootstrap_mean_ci(&slip, s7a ^ 1), ""),
                interval_text(&control, bootstrap_mean_ci(&control, s7a ^ 2), ""),
                ci.map_or("n/a".into(), |(lo, hi)| format!("[{lo:.1}, {hi:.1}]"))
            ),
            interval: ci,
        },
        vec![(
            "slip runs above controls",
            enough
                .then(|| two_sample_p(&slip, &control, Tail::Greater, s7a))
                .flatten(),
        )],
        Rule::Directed {
            enough,
            ci_supports: ci.is_some_and(|(lo, _)| lo > 0.0),
            ci_against: ci.is_some_and(|(_, hi)| hi < 0.0),
        },
    );
    let place: Vec<f64> = runs
        .iter()
        .filter(|r| r.face_slip)
        .filter_map(|r| r.h1_place_d.map(|(m, rand)| m - rand))
        .collect();
    let s7b = seed_of(c, "7b");
    let enough_b = place.len() >= MIN_N;
    let ci_b = bootstrap_mean_ci(&place, s7b);
    let b = pending(
        c,
        "7b",
        "H1 bars beyond ε = 1.5 lie on the slip surface",
        "null: as many edges drawn at random from the network",
        Reading {
            measured: format!(
                "bars' distance minus random {}",
                interval_text(&place, ci_b, " d")
            ),
            interval: ci_b,
        },
        vec![(
            "nearer than random",
            enough_b
                .then(|| sign_flip_p(&place, Tail::Less, s7b))
                .flatten(),
        )],
        Rule::Directed {
            enough: enough_b,
            ci_supports: ci_b.is_some_and(|(_, hi)| hi < 0.0),
            ci_against: ci_b.is_some_and(|(lo, _)| lo > 0.0),
        },
    );
    [a, b]
}

/// Rules 4–6 from the v1 statistics of the condition.
fn order_and_level_claims(s: &ConditionSummary) -> Vec<Pending> {
    let c = s.condition.as_str();
    let mut out = Vec::new();
    for (id, claim, t) in [
        (
            "4",
            "E's upward peak comes later from A to C",
            &s.e_up_later,
        ),
        (
            "5",
            "E's downward peak is weaker from A to C",
            &s.e_down_weaker,
        ),
    ] {
        let enough = t.as_ref().is_some_and(|t| t.ordered.n >= MIN_N);
        out.push(pending(
            c,
            id,
            claim,
            "chance order (1/6)",
            Reading {
                measured: t.as_ref().map_or("n/a".into(), |t| {
                    format!(
                        "in order {}/{}, reversed {}/{}",
                        t.ordered.k, t.ordered.n, t.reversed.k, t.reversed.n
                    )
                }),
                interval: None,
            },
            vec![
                (
                    "order against 1/6",
                    t.as_ref().filter(|_| enough).map(|t| t.p),
                ),
                (
                    "reverse order against 1/6",
                    t.as_ref().filter(|_| enough).map(|t| t.p_reversed),
                ),
            ],
            Rule::Order { enough },
        ));
    }
    let h = &s.h0_three_levels;
    let enough = h.n >= MIN_N;
    out.push(pending(
        c,
        "6",
        "H0 shows three levels at 0.2 s",
        "a rate of 1/2",
        Reading {
            measured: format!("{}/{} runs at A–C (nodes all)", h.k, h.n),
            interval: h.ci,
        },
        vec![(
            "rate above 1/2",
            enough.then(|| super::stats::binomial_upper_tail(h.k, h.n, 0.5)),
        )],
        Rule::Directed {
            enough,
            ci_supports: h.ci.is_some_and(|(lo, _)| lo > 0.5),
            ci_against: h.ci.is_some_and(|(_, hi)| hi < 0.5),
        },
    ));
    out
}

/// The v2 table of every condition: each condition's claims from its runs
/// and its v1 statistics, with the p-values of the whole table
/// Holm-adjusted together and each verdict drawn from the adjusted ones.
pub fn table(conditions: &[(&ConditionSummary, Vec<RunFacts>)]) -> Vec<ClaimV2> {
    let mut all: Vec<Pending> = Vec::new();
    for (summary, runs) in conditions {
        let c = summary.condition.as_str();
        let runs: Vec<&RunFacts> = runs.iter().collect();
        for position in ["A", "B", "C"] {
            for kind in ExitKind::ALL {
                all.extend(angle_claim(c, &runs, position, kind));
            }
        }
        all.push(no_slip_claim(c, &runs));
        all.extend(fall_claims(c, &runs));
        all.extend(order_and_level_claims(summary));
        all.extend(h1_claims(c, &runs));
        all.push(warning_claim(c, &runs));
    }
    let raw: Vec<f64> = all
        .iter()
        .flat_map(|p| p.claim.tests.iter().filter_map(|t| t.p))
        .collect();
    let mut adjusted = holm(&raw).into_iter();
    all.into_iter()
        .map(|mut p| {
            for t in p.claim.tests.iter_mut() {
                t.p_holm = t.p.and_then(|_| adjusted.next());
            }
            let adj: Vec<Option<f64>> = p.claim.tests.iter().map(|t| t.p_holm).collect();
            p.claim.verdict = p.rule.decide(&adj);
            p.claim
        })
        .collect()
}

/// The v2 table as Markdown: one line per claim and condition, with its
/// null or control, what was measured, and each test's raw and adjusted p.
pub fn markdown(table: &[ClaimV2]) -> String {
    let mut s = String::from(
        "## Claims table v2 (docs/paper-study.md, Claims table v2)\n\n| condition | claim | null or control | measured | p (Holm) | verdict |\n|---|---|---|---|---|---|\n",
    );
    for c in table {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | **{}** |\n",
            c.condition,
            c.claim,
            c.null,
            c.measured,
            c.tests_text(),
            c.verdict.as_str()
        ));
    }
    s.push('\n');
    s
}

/// The chord of a run recomputed from its geometry, degrees (a row's
/// `angle_deg` must agree with it).
pub fn chord_of(g: &SlipGeometry) -> f64 {
    chord_deg(g.edge, g.exit, g.side())
}

#[cfg(test)]
mod tests;

//! A sweep's statistics per level: each statistic a user reports (the angle
//! per position, A − C, the face-slip rates, the formation time, E's peak,
//! H1 at formation) over the packings, with its interval, and its change
//! against the base paired by packing; the pooled angle sd; for an accuracy
//! sweep, whether each level passes the recommendation rule. Reported
//! beside them and never part of a rule: the exit depth, angles by exit
//! kind, class counts and ψ6 (docs/paper-study.md, Sensitivity). Apart from
//! them, the machine's part ([`Walls`]): each level's wall time and the
//! rule's pick, the fastest level that passes. Also the hexatic order ψ6
//! of each packing.

use super::row::RunRow;
use super::stats::{bootstrap_mean_ci, mean, sd, wilson};
use super::sweep::{RuleSpec, Sweep, SweepRow};
use serde::{Deserialize, Serialize};

/// Seed of every bootstrap here (a table is the same bytes every time).
const BOOT_SEED: u64 = 0x5eed_2026;

/// What a statistic measures (its unit, and its width in the rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Kind {
    /// Degrees.
    Angle,
    /// A rate, 0–1.
    Rate,
    /// Seconds.
    Time,
    /// m/s.
    Velocity,
    /// A count.
    Count,
    /// A depth in grain diameters d (reported only, never in a rule).
    Depth,
}

/// One statistic at one level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StatRow {
    /// E.g. `angle A`, `A - C`, `face slip D`.
    pub statistic: String,
    /// Its kind.
    pub kind: Kind,
    /// Packings with a value.
    pub n: usize,
    /// Mean over them (a rate: k / n).
    pub mean: Option<f64>,
    /// Bootstrap 95 % interval of the mean (a rate: Wilson's).
    pub ci: Option<(f64, f64)>,
    /// Between-packing sd.
    pub sd: Option<f64>,
    /// Packings with a value at this level and at the base.
    pub paired_n: usize,
    /// Mean change against the base over them.
    pub change: Option<f64>,
    /// Bootstrap 95 % interval of the change.
    pub change_ci: Option<(f64, f64)>,
}

/// One level's statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelSummary {
    /// Level name.
    pub level: String,
    /// Its factor.
    pub factor: String,
    /// The model parts it ran, in words.
    pub model: String,
    /// Runs with a result.
    pub runs: usize,
    /// Runs planned.
    pub planned: usize,
    /// Runs that did not run through.
    pub failed: usize,
    /// sqrt of the mean over positions of the between-packing angle variance.
    pub pooled_angle_sd: Option<f64>,
    /// Every statistic.
    pub stats: Vec<StatRow>,
    /// Reported beside the statistics, in no rule: exit depths, C − A exit
    /// depth, angles by exit kind.
    #[serde(default)]
    pub reported: Vec<StatRow>,
    /// Runs of each class (face slips by exit kind) at each position.
    #[serde(default)]
    pub classes: Vec<ClassCount>,
    /// Mean over the level's packings of their mean |ψ6|.
    #[serde(default)]
    pub psi6_mean: Option<f64>,
    /// With a rule: whether every statistic passes it, and the first that does not.
    pub rule: Option<(bool, String)>,
}

/// How many runs of one level read one class at one position.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct ClassCount {
    /// `A`–`D`.
    pub position: String,
    /// The class at the last frame; a face slip with its exit kind at
    /// formation (`face slip, toe`); `did not run through` for a failed run.
    pub class: String,
    /// Runs.
    pub runs: usize,
}

/// Every level's statistics.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelTable {
    /// In the spec's order, the base first.
    pub levels: Vec<LevelSummary>,
    /// The rule, in words.
    pub rule: Option<String>,
}

/// One level's wall time.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelWall {
    /// Level name.
    pub level: String,
    /// Wall time of its runs on one core each, s (`None` if any is unknown).
    pub wall_s: Option<f64>,
}

/// The machine's part of a sweep: each level's wall time, and with a rule
/// its pick.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Walls {
    /// In the spec's order, the base first.
    pub levels: Vec<LevelWall>,
    /// The fastest level that passes the rule (`None`: no rule, or none passes).
    pub pick: Option<String>,
}

/// A reading of one run's row.
type RowReading = fn(&RunRow) -> Option<f64>;

/// A statistic's reading of one packing's rows at one level.
type Reading = Box<dyn Fn(&[&RunRow]) -> Option<f64>>;

fn at<'a>(rows: &[&'a RunRow], p: &str) -> Option<&'a RunRow> {
    rows.iter().copied().find(|r| r.position == p && r.ok())
}

fn angle(rows: &[&RunRow], p: &str) -> Option<f64> {
    at(rows, p).filter(|r| r.face_slip())?.angle_deg
}

/// The statistics of positions `ps`: name, kind, reading of one packing's rows.
pub(super) fn statistics(ps: &[String]) -> Vec<(String, Kind, Reading)> {
    let mut v: Vec<(String, Kind, Reading)> = Vec::new();
    for p in ps {
        let p1 = p.clone();
        v.push((
            format!("angle {p}"),
            Kind::Angle,
            Box::new(move |r| angle(r, &p1)),
        ));
    }
    if ps.iter().any(|p| p == "A") && ps.iter().any(|p| p == "C") {
        v.push((
            "A - C".into(),
            Kind::Angle,
            Box::new(|r| Some(angle(r, "A")? - angle(r, "C")?)),
        ));
    }
    let per_position: [(&str, Kind, RowReading); 5] = [
        ("face slip", Kind::Rate, |r| {
            Some(if r.face_slip() { 1.0 } else { 0.0 })
        }),
        ("formed", Kind::Time, |r| r.formed_s),
        ("E up time", Kind::Time, |r| r.e_up_s),
        ("E up", Kind::Velocity, |r| r.e_up_m_s),
        ("H1 at formation", Kind::Count, |r| {
            r.h1_beyond_at_formation.map(|n| n as f64)
        }),
    ];
    for (name, kind, f) in per_position {
        for p in ps {
            let p1 = p.clone();
            v.push((
                format!("{name} {p}"),
                kind,
                Box::new(move |r| at(r, &p1).and_then(f)),
            ));
        }
    }
    v
}

fn face_slip_at<'a>(rows: &[&'a RunRow], p: &str) -> Option<&'a RunRow> {
    at(rows, p).filter(|r| r.face_slip())
}

/// Exit kinds a face slip's exit is read as (`ExitKind`'s names).
const EXIT_KINDS: [&str; 3] = ["face", "toe", "floor"];

/// The statistics reported beside [`statistics`] and in no rule
/// (docs/paper-study.md, Sensitivity): the exit depth at each position,
/// C − A exit depth paired within a packing over face slips of one exit kind
/// at both (as claim 3b pairs them), and the angle by exit kind.
fn reported_statistics(ps: &[String]) -> Vec<(String, Kind, Reading)> {
    let mut v: Vec<(String, Kind, Reading)> = Vec::new();
    for p in ps {
        let p1 = p.clone();
        v.push((
            format!("exit depth {p}"),
            Kind::Depth,
            Box::new(move |r| face_slip_at(r, &p1)?.exit_depth_d),
        ));
    }
    if ps.iter().any(|p| p == "A") && ps.iter().any(|p| p == "C") {
        v.push((
            "C - A exit depth".into(),
            Kind::Depth,
            Box::new(|r| {
                let (a, c) = (face_slip_at(r, "A")?, face_slip_at(r, "C")?);
                if a.exit_kind.is_none() || a.exit_kind != c.exit_kind {
                    return None;
                }
                Some(c.exit_depth_d? - a.exit_depth_d?)
            }),
        ));
    }
    for kind in EXIT_KINDS {
        for p in ps {
            let p1 = p.clone();
            v.push((
                format!("angle {p} by {kind}"),
                Kind::Angle,
                Box::new(move |r| {
                    face_slip_at(r, &p1)
                        .filter(|x| x.exit_kind.as_deref() == Some(kind))?
                        .angle_deg
                }),
            ));
        }
    }
    v
}

/// The class of one run as counted (face slips by exit kind).
fn class_of(r: &RunRow) -> String {
    if !r.ok() {
        return "did not run through".into();
    }
    match (r.class.as_deref(), r.exit_kind.as_deref()) {
        (Some("face slip"), Some(k)) => format!("face slip, {k}"),
        (Some(c), _) => c.to_string(),
        (None, _) => "unread".into(),
    }
}

/// Runs of each class at each position of one level, positions in the
/// level's order and classes by name.
fn class_counts(rows: &[&SweepRow], ps: &[String]) -> Vec<ClassCount> {
    let mut out = Vec::new();
    for p in ps {
        let mut by: std::collections::BTreeMap<String, usize> = Default::default();
        for r in rows.iter().filter(|r| &r.row.position == p) {
            *by.entry(class_of(&r.row)).or_default() += 1;
        }
        out.extend(by.into_iter().map(|(class, runs)| ClassCount {
            position: p.clone(),
            class,
            runs,
        }));
    }
    out
}

/// The mean over a level's packings of their mean |ψ6| (one value per seed).
fn level_psi6(rows: &[&SweepRow]) -> Option<f64> {
    let mut by_seed: std::collections::BTreeMap<u64, f64> = Default::default();
    for r in rows {
        if let (Some(seed), Some(v)) = (r.row.seed, r.psi6_mean) {
            by_seed.entry(seed).or_insert(v);
        }
    }
    mean(&by_seed.into_values().collect::<Vec<_>>())
}

/// One statistic of one level: its values over the sweep's packings, and
/// its change against the base paired by packing.
fn stat_row(
    s: &Sweep,
    rows: &[SweepRow],
    level: &str,
    (statistic, kind, read): (String, Kind, Reading),
) -> StatRow {
    let base = &s.spec.base.name;
    let vals: Vec<(u64, f64)> = s
        .seeds
        .iter()
        .filter_map(|&seed| Some((seed, read(&packing_rows(rows, level, seed))?)))
        .collect();
    let xs: Vec<f64> = vals.iter().map(|v| v.1).collect();
    let pairs: Vec<f64> = vals
        .iter()
        .filter_map(|(seed, x)| Some(x - read(&packing_rows(rows, base, *seed))?))
        .collect();
    let ci = match kind {
        Kind::Rate => wilson(xs.iter().filter(|x| **x > 0.5).count(), xs.len()),
        _ => bootstrap_mean_ci(&xs, BOOT_SEED),
    };
    StatRow {
        statistic,
        kind,
        n: xs.len(),
        mean: mean(&xs),
        ci,
        sd: sd(&xs),
        paired_n: pairs.len(),
        change: mean(&pairs),
        change_ci: bootstrap_mean_ci(&pairs, BOOT_SEED),
    }
}

/// The rows of one level and seed.
pub(super) fn packing_rows<'a>(rows: &'a [SweepRow], level: &str, seed: u64) -> Vec<&'a RunRow> {
    rows.iter()
        .filter(|r| r.level == level && r.row.seed == Some(seed))
        .map(|r| &r.row)
        .collect()
}

/// Every level's statistics.
pub fn level_table(s: &Sweep, rows: &[SweepRow]) -> LevelTable {
    let base = &s.spec.base;
    let mut levels = Vec::new();
    for l in s.levels() {
        let ps = s.positions_of(l);
        let stats: Vec<StatRow> = statistics(ps)
            .into_iter()
            .map(|st| stat_row(s, rows, &l.name, st))
            .collect();
        let reported: Vec<StatRow> = reported_statistics(ps)
            .into_iter()
            .map(|st| stat_row(s, rows, &l.name, st))
            .collect();
        let angle_vars: Vec<f64> = stats
            .iter()
            .filter(|r| r.statistic.starts_with("angle "))
            .filter_map(|r| r.sd.map(|x| x * x))
            .collect();
        let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.level == l.name).collect();
        levels.push(LevelSummary {
            level: l.name.clone(),
            factor: l.factor.clone(),
            model: l.variant.model_parts(s.condition),
            runs: mine.len(),
            planned: s.seeds.len() * ps.len(),
            failed: mine.iter().filter(|r| !r.row.ok()).count(),
            pooled_angle_sd: mean(&angle_vars).map(f64::sqrt),
            stats,
            reported,
            classes: class_counts(&mine, ps),
            psi6_mean: level_psi6(&mine),
            rule: None,
        });
    }
    let rule = s.spec.rule.as_ref().map(|r| {
        for l in &mut levels {
            l.rule = Some(passes(r, l, l.level == base.name));
        }
        rule_text(r)
    });
    LevelTable { levels, rule }
}

/// Each level's wall time (the sum over its runs; `walls` holds each run's
/// in the rows' order), and the rule's pick: the fastest level that passes.
pub fn walls(t: &LevelTable, rows: &[SweepRow], walls: &[Option<f64>]) -> Walls {
    let levels: Vec<LevelWall> = t
        .levels
        .iter()
        .map(|l| LevelWall {
            level: l.level.clone(),
            wall_s: rows
                .iter()
                .zip(walls)
                .filter(|(r, _)| r.level == l.level)
                .map(|(_, w)| *w)
                .sum::<Option<f64>>(),
        })
        .collect();
    let pick = t
        .levels
        .iter()
        .zip(&levels)
        .filter(|(l, _)| l.rule.as_ref().is_some_and(|x| x.0))
        .filter_map(|(l, w)| Some((w.wall_s?, l.level.clone())))
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|x| x.1);
    Walls { levels, pick }
}

/// The width the v1 rule allows a statistic of kind `k`.
pub(super) fn width_of(r: &RuleSpec, k: Kind) -> f64 {
    match k {
        Kind::Angle => r.angle_width_deg,
        Kind::Rate => r.rate_width,
        Kind::Time => r.time_width_s,
        Kind::Velocity => r.velocity_width_m_s,
        Kind::Count => r.count_width,
        // Reported statistics are in no rule; a depth never reaches here.
        Kind::Depth => f64::INFINITY,
    }
}

/// The rule's words, from its numbers.
pub fn rule_text(r: &RuleSpec) -> String {
    format!(
        "the fastest level whose every statistic's paired 95 % interval against the reference contains 0 and is narrower than {} deg (angles), {} (rates), {} s (times), {} m/s (E's peak), {} (counts); a statistic the reference has on two or more packings and the level on fewer fails",
        r.angle_width_deg, r.rate_width, r.time_width_s, r.velocity_width_m_s, r.count_width
    )
}

fn passes(r: &RuleSpec, l: &LevelSummary, is_reference: bool) -> (bool, String) {
    if is_reference {
        return (true, "the reference".into());
    }
    if l.failed > 0 {
        return (false, format!("{} run(s) did not run through", l.failed));
    }
    for st in &l.stats {
        let Some((lo, hi)) = st.change_ci else {
            if st.n >= 2 || st.paired_n > 0 {
                return (
                    false,
                    format!("{}: {} pair(s), no interval", st.statistic, st.paired_n),
                );
            }
            continue;
        };
        if lo > 0.0 || hi < 0.0 {
            return (
                false,
                format!("{}: change {:.4}..{:.4} excludes 0", st.statistic, lo, hi),
            );
        }
        if hi - lo >= width_of(r, st.kind) {
            return (
                false,
                format!(
                    "{}: interval {:.4} wide, not under {}",
                    st.statistic,
                    hi - lo,
                    width_of(r, st.kind)
                ),
            );
        }
    }
    (true, "every statistic passes".into())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(level: &str, seed: u64, p: &str, angle: Option<f64>) -> SweepRow {
        let r = RunRow::test_run(seed, p, 0.5, angle);
        SweepRow {
            level: level.into(),
            factor: level.into(),
            psi6_mean: None,
            psi6_above_0_9: None,
            row: r,
        }
    }

    fn sweep(rule: bool) -> Sweep {
        let mut text = String::from(
            r#"
title = "t"
condition = "soil"
seeds = "1..3"
positions = ["A", "C"]
duration = "5ms"
[base]
name = "base"
factor = "base"
[[levels]]
name = "wide"
factor = "plate width"
variant = { plate_width_m = 0.02 }
"#,
        );
        if rule {
            text += "[rule]\nangle_width_deg = 1.0\nrate_width = 0.5\ntime_width_s = 1.0\nvelocity_width_m_s = 1.0\ncount_width = 1.0\n";
        }
        Sweep::new(toml::from_str(&text).unwrap(), "out".into()).unwrap()
    }

    #[test]
    fn the_change_is_paired_by_packing() {
        // A differs by packing (60, 62, 64) but the level adds 5 to each, so
        // the paired change is exactly 5 with no width; C is the same.
        let mut rows = Vec::new();
        for (k, seed) in [1u64, 2, 3].into_iter().enumerate() {
            let a = 60.0 + 2.0 * k as f64;
            rows.push(row("base", seed, "A", Some(a)));
            rows.push(row("base", seed, "C", Some(40.0)));
            rows.push(row("wide", seed, "A", Some(a + 5.0)));
            rows.push(row(
                "wide",
                seed,
                "C",
                if seed == 3 { None } else { Some(40.0) },
            ));
        }
        let walls_s = vec![Some(1.0); rows.len()];
        let t = level_table(&sweep(false), &rows);
        let wide = &t.levels[1];
        let ac = wide.stats.iter().find(|s| s.statistic == "A - C").unwrap();
        assert_eq!(ac.n, 2);
        assert_eq!(ac.paired_n, 2);
        assert_eq!(ac.change, Some(5.0));
        assert_eq!(ac.change_ci, Some((5.0, 5.0)));
        let a = wide
            .stats
            .iter()
            .find(|s| s.statistic == "angle A")
            .unwrap();
        assert_eq!(a.mean, Some(67.0));
        assert_eq!(a.sd, Some(2.0));
        assert_eq!(a.change, Some(5.0));
        let fs = wide
            .stats
            .iter()
            .find(|s| s.statistic == "face slip C")
            .unwrap();
        assert_eq!((fs.n, fs.mean), (3, Some(2.0 / 3.0)));
        assert_eq!((wide.runs, wide.planned), (6, 6));
        assert_eq!(walls(&t, &rows, &walls_s).levels[1].wall_s, Some(6.0));
        // the base against itself changes nothing
        let b = t.levels[0]
            .stats
            .iter()
            .find(|s| s.statistic == "A - C")
            .unwrap();
        assert_eq!(b.change, Some(0.0));
    }

    #[test]
    fn the_rule_refuses_a_shift_and_picks_the_fastest_that_passes() {
        let mut rows = Vec::new();
        for seed in [1u64, 2, 3] {
            rows.push(row("base", seed, "A", Some(60.0)));
            rows.push(row("base", seed, "C", Some(40.0)));
            rows.push(row("wide", seed, "A", Some(63.0)));
            rows.push(row("wide", seed, "C", Some(40.0)));
        }
        let mut walls_s = vec![Some(10.0); rows.len()];
        for (k, r) in rows.iter().enumerate() {
            if r.level == "wide" {
                walls_s[k] = Some(1.0);
            }
        }
        let t = level_table(&sweep(true), &rows);
        let (ok, why) = t.levels[1].rule.clone().unwrap();
        assert!(!ok);
        assert!(why.contains("excludes 0"), "{why}");
        // the slower reference is all that passes
        assert_eq!(walls(&t, &rows, &walls_s).pick.as_deref(), Some("base"));
        // the same level without the shift passes and, faster, is the pick
        for r in rows
            .iter_mut()
            .filter(|r| r.level == "wide" && r.row.position == "A")
        {
            r.row.angle_deg = Some(60.0);
        }
        let t = level_table(&sweep(true), &rows);
        assert_eq!(walls(&t, &rows, &walls_s).pick.as_deref(), Some("wide"));
        // a level whose wall time is unknown is not picked
        walls_s[rows.len() - 1] = None;
        assert_eq!(walls(&t, &rows, &walls_s).pick.as_deref(), Some("base"));
    }

    /// A face slip at `p` leaving by `kind` at `depth` d.
    fn slip(level: &str, seed: u64, p: &str, angle: f64, kind: &str, depth: f64) -> SweepRow {
        let mut r = row(level, seed, p, Some(angle));
        r.row.exit_kind = Some(kind.into());
        r.row.exit_depth_d = Some(depth);
        r.psi6_mean = Some(0.5 + 0.1 * seed as f64);
        r
    }

    #[test]
    fn the_exit_depth_is_reported_paired_by_kind_and_stays_out_of_the_rule() {
        // The level moves every exit 3 d deeper at C and leaves the angles
        // alone: the rule still passes, and C − A exit depth changes by 3.
        let mut rows = Vec::new();
        for seed in [1u64, 2, 3] {
            let d = seed as f64;
            rows.push(slip("base", seed, "A", 60.0, "face", 5.0 + d));
            rows.push(slip("wide", seed, "A", 60.0, "face", 5.0 + d));
            // seed 3 at C leaves by the floor: a mixed pair, left out of C − A
            let kind = if seed == 3 { "floor" } else { "face" };
            rows.push(slip("base", seed, "C", 40.0, kind, 9.0 + d));
            rows.push(slip("wide", seed, "C", 40.0, kind, 12.0 + d));
        }
        let t = level_table(&sweep(true), &rows);
        let wide = &t.levels[1];
        assert_eq!(
            wide.rule.as_ref().map(|r| r.0),
            Some(true),
            "{:?}",
            wide.rule
        );
        let find = |name: &str| wide.reported.iter().find(|s| s.statistic == name).unwrap();
        let ca = find("C - A exit depth");
        assert_eq!((ca.n, ca.mean, ca.paired_n), (2, Some(7.0), 2));
        assert_eq!((ca.change, ca.change_ci), (Some(3.0), Some((3.0, 3.0))));
        assert_eq!(find("exit depth C").mean, Some(12.0 + 2.0));
        let face = find("angle C by face");
        let floor = find("angle C by floor");
        assert_eq!((face.n, floor.n, floor.mean), (2, 1, Some(40.0)));
        assert_eq!(find("angle A by toe").n, 0);
        assert!(wide.stats.iter().all(|s| s.kind != Kind::Depth));
        let classes: Vec<(&str, &str, usize)> = wide
            .classes
            .iter()
            .map(|c| (c.position.as_str(), c.class.as_str(), c.runs))
            .collect();
        assert_eq!(
            classes,
            [
                ("A", "face slip, face", 3),
                ("C", "face slip, face", 2),
                ("C", "face slip, floor", 1)
            ]
        );
        assert!((wide.psi6_mean.unwrap() - 0.7).abs() < 1e-12);
    }
}

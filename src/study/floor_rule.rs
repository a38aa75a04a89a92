//! Accuracy rule v2 (docs/accuracy.md): a level is judged against the noise
//! floor, a level that differs from the reference only by rounding, rather
//! than against fixed widths. Past the first bond break a run's failure
//! sequence is chaotic in the step, so a packing's run at two steps is two
//! draws; the floor measures how far two such draws lie apart. A level's
//! excess is its mean squared paired change against the reference over the
//! floor's, summed over the statistics, each in units of its kind's width
//! in the v1 rule (near 1 for chaos alone; a bias or an added scatter
//! raises it). It passes when the one-sided 95 % upper bound of that
//! excess, bootstrapped over whole packings, is below the spec's margin.
//! The cost is a run's steps; a second rounding level is the rule's own
//! null.

use super::row::RunRow;
use super::stats::quantile;
use super::sweep::{FloorRuleSpec, RuleSpec, Sweep, SweepRow};
use super::sweep_stats::{packing_rows, statistics, width_of};
use crate::geom::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Seed of the excess's bootstrap (a table is the same bytes every time).
const BOOT_SEED: u64 = 0xf100_2026;

/// One level judged by the rule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorVerdict {
    /// Level name.
    pub level: String,
    /// Steps of all its runs (`None` if a row lacks its step).
    pub steps: Option<u64>,
    /// Statistics that entered the excess.
    pub statistics: usize,
    /// The excess (`None`: no statistic entered).
    pub excess: Option<f64>,
    /// Its one-sided 95 % upper bound.
    pub excess_upper: Option<f64>,
    /// Whether it passes.
    pub passes: bool,
    /// Why, in words.
    pub why: String,
}

/// The rule's reading of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FloorTable {
    /// The rule in words.
    pub rule: String,
    /// Every level but the base and the floor, in the spec's order.
    pub levels: Vec<FloorVerdict>,
    /// Whether the null level passes.
    pub null_passes: bool,
    /// The pick (`None`: the null failed, or nothing can be picked).
    pub pick: Option<String>,
}

/// The rule's pick in words: a level, `none`, or `none (the null fails)`.
pub fn pick_text(t: &FloorTable) -> &str {
    t.pick.as_deref().unwrap_or(if t.null_passes {
        "none"
    } else {
        "none (the null fails)"
    })
}

/// A run's steps: its loading time over its step.
fn steps_of(r: &RunRow) -> Option<u64> {
    let dt = r.dt_s.filter(|dt| *dt > 0.0)?;
    Some((r.duration_s / dt).round() as u64)
}

/// One statistic's paired changes against the base by seed index (`None`
/// where a packing lacks the value at either), with its kind's width.
struct Changes {
    width: f64,
    by_seed: Vec<Option<f64>>,
}

/// Per statistic, one level's paired changes against the base.
fn changes(s: &Sweep, widths: &RuleSpec, rows: &[SweepRow], level: &str) -> Vec<Changes> {
    let base = &s.spec.base.name;
    let ps = s.positions_of(&s.spec.base);
    statistics(ps)
        .into_iter()
        .map(|(_, kind, read)| Changes {
            width: width_of(widths, kind),
            by_seed: s
                .seeds
                .iter()
                .map(|&seed| {
                    let x = read(&packing_rows(rows, level, seed))?;
                    Some(x - read(&packing_rows(rows, base, seed))?)
                })
                .collect(),
        })
        .collect()
}

/// The mean square of the values drawn (seed indices `draw`), and how many were present.
fn mean_square(v: &[Option<f64>], draw: &[usize]) -> (f64, usize) {
    let xs: Vec<f64> = draw.iter().filter_map(|&k| v[k]).collect();
    let n = xs.len();
    let ms = if n == 0 {
        0.0
    } else {
        xs.iter().map(|x| x * x).sum::<f64>() / n as f64
    };
    (ms, n)
}

/// The excess over the statistics `used`, on the packings `draw`: the
/// level's summed mean squares in width units over the floor's (`None` if
/// the floor's are all 0 in this draw).
fn excess(level: &[Changes], floor: &[Changes], used: &[usize], draw: &[usize]) -> Option<f64> {
    let (mut num, mut den) = (0.0, 0.0);
    for &s in used {
        let w2 = level[s].width * level[s].width;
        num += mean_square(&level[s].by_seed, draw).0 / w2;
        den += mean_square(&floor[s].by_seed, draw).0 / w2;
    }
    (den > 0.0).then(|| num / den)
}

/// One level's verdict against the floor's changes.
fn judge_level(
    spec: &FloorRuleSpec,
    name: &str,
    level: &[Changes],
    floor: &[Changes],
    failed: usize,
    steps: Option<u64>,
) -> FloorVerdict {
    let n = level.first().map_or(0, |c| c.by_seed.len());
    let all: Vec<usize> = (0..n).collect();
    let used: Vec<usize> = (0..level.len())
        .filter(|&s| {
            mean_square(&level[s].by_seed, &all).1 >= spec.min_pairs
                && mean_square(&floor[s].by_seed, &all).1 >= spec.min_pairs
        })
        .collect();
    let point = excess(level, floor, &used, &all);
    let upper = point.and_then(|_| {
        let mut rng = SplitMix64::new(BOOT_SEED);
        let mut draws: Vec<f64> = (0..spec.resamples)
            .filter_map(|_| {
                let draw: Vec<usize> = (0..n)
                    .map(|_| (rng.next_u64() % n as u64) as usize)
                    .collect();
                excess(level, floor, &used, &draw)
            })
            .collect();
        draws.sort_by(f64::total_cmp);
        (!draws.is_empty()).then(|| quantile(&draws, 0.95))
    });
    let (passes, why) = match (failed, upper) {
        (f, _) if f > 0 => (false, format!("{f} run(s) did not run through")),
        (_, None) if used.is_empty() => (
            false,
            "no statistic has enough pairs at the level and the floor".into(),
        ),
        (_, None) => (
            false,
            "the floor's changes are all 0: it cannot measure chaos".into(),
        ),
        (_, Some(u)) if u < spec.excess_max => (
            true,
            format!("upper bound {u:.2} below {}", spec.excess_max),
        ),
        (_, Some(u)) => (
            false,
            format!("upper bound {u:.2}, not below {}", spec.excess_max),
        ),
    };
    FloorVerdict {
        level: name.to_string(),
        steps,
        statistics: used.len(),
        excess: point,
        excess_upper: upper,
        passes,
        why,
    }
}

/// The rule's reading of a sweep's rows; `widths` are the v1 rule's.
pub fn judge(s: &Sweep, spec: &FloorRuleSpec, widths: &RuleSpec, rows: &[SweepRow]) -> FloorTable {
    let floor = changes(s, widths, rows, &spec.floor);
    let base = &s.spec.base.name;
    let mut levels = Vec::new();
    for l in s
        .levels()
        .filter(|l| &l.name != base && l.name != spec.floor)
    {
        let mine: Vec<&SweepRow> = rows.iter().filter(|r| r.level == l.name).collect();
        let failed = mine.iter().filter(|r| !r.row.ok()).count();
        let steps = mine.iter().map(|r| steps_of(&r.row)).sum::<Option<u64>>();
        levels.push(judge_level(
            spec,
            &l.name,
            &changes(s, widths, rows, &l.name),
            &floor,
            failed,
            steps,
        ));
    }
    let null_passes = levels.iter().any(|v| v.level == spec.null && v.passes);
    let base_steps = rows
        .iter()
        .filter(|r| &r.level == base)
        .map(|r| steps_of(&r.row))
        .sum::<Option<u64>>();
    let pick = null_passes.then(|| {
        levels
            .iter()
            .filter(|v| v.passes && v.level != spec.null)
            .filter_map(|v| Some((v.steps?, v.level.clone())))
            .chain(base_steps.map(|b| (b, base.clone())))
            .min_by_key(|x| x.0)
            .map(|x| x.1)
    });
    FloorTable {
        rule: spec.text(),
        levels,
        null_passes,
        pick: pick.flatten(),
    }
}

/// `floor.md`: the rule, each level's excess and verdict, the pick.
pub fn floor_md(t: &FloorTable) -> String {
    let mut md = format!(
        "## Accuracy rule v2: against the noise floor\n\nRule (declared in the spec): {}.\n\n| level | steps of its runs | statistics | excess | upper bound (95 %) | passes | why |\n|---|---|---|---|---|---|---|\n",
        t.rule
    );
    let f = |v: Option<f64>| v.map_or("–".into(), |x| format!("{x:.2}"));
    for v in &t.levels {
        md += &format!(
            "| `{}` | {} | {} | {} | {} | {} | {} |\n",
            v.level,
            v.steps.map_or("–".into(), |s| s.to_string()),
            v.statistics,
            f(v.excess),
            f(v.excess_upper),
            if v.passes { "yes" } else { "no" },
            v.why
        );
    }
    md += &format!(
        "\nThe rule's own null passes: **{}**. Pick: **{}**.\n",
        if t.null_passes { "yes" } else { "no" },
        pick_text(t)
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> FloorRuleSpec {
        FloorRuleSpec {
            floor: "floor".into(),
            null: "null".into(),
            excess_max: 2.0,
            min_pairs: 4,
            resamples: 2000,
        }
    }

    /// Changes of one statistic over `n` packings: ±`scale` alternating,
    /// growing by a tenth a packing, plus `shift`; width 1.
    fn column(n: usize, scale: f64, shift: f64) -> Changes {
        Changes {
            width: 1.0,
            by_seed: (0..n)
                .map(|k| {
                    let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
                    Some(shift + sign * scale * (1.0 + 0.1 * k as f64))
                })
                .collect(),
        }
    }

    fn floor(n: usize) -> Vec<Changes> {
        vec![column(n, 1.0, 0.0), column(n, 1.0, 0.0)]
    }

    #[test]
    fn chaos_alone_passes_and_a_bias_or_added_scatter_fails() {
        let n = 8;
        // The same spread as the floor: excess 1 in every resample.
        let same = judge_level(&spec(), "same", &floor(n), &floor(n), 0, Some(10));
        assert!((same.excess.unwrap() - 1.0).abs() < 1e-12);
        assert_eq!(same.excess_upper, same.excess);
        assert!(same.passes, "{}", same.why);
        // A bias of 3 floor-scales on one statistic: its mean square
        // 1.875 -> 10.575, an excess of 12.45 / 3.75 = 3.32.
        let biased = vec![column(n, 1.0, 3.0), column(n, 1.0, 0.0)];
        let b = judge_level(&spec(), "biased", &biased, &floor(n), 0, Some(10));
        assert!((b.excess.unwrap() - 3.32).abs() < 1e-9, "{b:?}");
        assert!(!b.passes, "{b:?}");
        // Twice the scatter: four times the mean square.
        let wide = vec![column(n, 2.0, 0.0), column(n, 2.0, 0.0)];
        let w = judge_level(&spec(), "wide", &wide, &floor(n), 0, Some(10));
        assert!((w.excess.unwrap() - 4.0).abs() < 1e-9 && !w.passes, "{w:?}");
        // A failed run fails whatever the numbers.
        let f = judge_level(&spec(), "same", &floor(n), &floor(n), 1, Some(10));
        assert!(!f.passes && f.why.contains("did not run through"));
    }

    #[test]
    fn a_statistic_the_floor_leaves_at_zero_still_counts_and_one_with_few_pairs_stays_out() {
        let n = 8;
        // The floor never changes the second statistic; the level does.
        let flat = vec![column(n, 1.0, 0.0), column(n, 0.0, 0.0)];
        let level = vec![column(n, 1.0, 0.0), column(n, 1.0, 0.0)];
        let v = judge_level(&spec(), "l", &level, &flat, 0, None);
        assert_eq!(v.statistics, 2);
        assert!((v.excess.unwrap() - 2.0).abs() < 1e-12, "{v:?}");
        // Three pairs of a wild statistic: left out, the excess stays 1.
        let mut sparse = column(n, 100.0, 0.0);
        for x in sparse.by_seed.iter_mut().skip(3) {
            *x = None;
        }
        let level = vec![column(n, 1.0, 0.0), sparse];
        let v = judge_level(&spec(), "l", &level, &floor(n), 0, None);
        assert_eq!(v.statistics, 1);
        assert!((v.excess.unwrap() - 1.0).abs() < 1e-12);
        // A floor that never changes cannot measure chaos.
        let zero = vec![column(n, 0.0, 0.0), column(n, 0.0, 0.0)];
        let v = judge_level(&spec(), "l", &level, &zero, 0, None);
        assert!(!v.passes && v.why.contains("all 0"), "{v:?}");
    }

    #[test]
    fn a_bad_rule_is_named() {
        let levels = ["base", "floor", "null", "dt-0.7"];
        assert!(spec().check(&levels, "base").is_ok());
        let mut s = spec();
        s.null = "nope".into();
        assert!(s.check(&levels, "base").unwrap_err().contains("`nope`"));
        let mut s = spec();
        s.excess_max = 0.5;
        assert!(s.check(&levels, "base").unwrap_err().contains("above 1"));
        let mut s = spec();
        s.null = "floor".into();
        assert!(s.check(&levels, "base").is_err());
    }
}

//! A sweep: one-at-a-time levels around a base condition, every level run on
//! the same packings, so that each level's change against the base is
//! paired by packing (`slope-sim study sensitivity|accuracy --spec FILE`).
//! The spec is a committed TOML file; the plan is jobs like the paper
//! study's (the same manifest, the same runner, resumable).
//!
//! Layout of DIR (`--out`, the cache): `packings/<geometry>/seed-N.mcap`,
//! `runs/<level>/seed-N/<P>/`, `jobs.json`, `jobs.txt`, and the summary:
//! `rows.csv`, `packings.csv`, `levels.md`, `levels.json`, `effects.svg`,
//! `scatter.svg`, `walls.md`, `walls.json` (and `pareto.svg` with a rule).
//! The records dir (`--records`, default DIR) holds `rows/<level>/seed-N-P.json`
//! ([`super::records`]) and the summary.

use super::job::{Job, RunJob};
use super::options::{parse_positions, parse_seeds};
use super::records::RecordsOptions;
use super::row::RunRow;
use super::variant::{PackingSpec, Variant};
use super::StudyError;
use crate::presets::paper::Condition;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One level of a sweep (the base is a level too).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LevelSpec {
    /// Short name: file names and table rows (letters, digits, `-`, `.`).
    pub name: String,
    /// The factor it belongs to, e.g. `plate width` (`base` for the base).
    pub factor: String,
    /// Model and loading changes.
    #[serde(default)]
    pub variant: Variant,
    /// Packing geometry changes (a level with any prepares its own packings).
    #[serde(default)]
    pub packing: PackingSpec,
    /// Positions of this level (default: the spec's).
    #[serde(default)]
    pub positions: Option<Vec<String>>,
    /// Simulated loading time of this level (default: the spec's), e.g. `1.5s`.
    #[serde(default)]
    pub duration: Option<String>,
    /// Time between frames of this level (default: the spec's).
    #[serde(default)]
    pub frame_interval: Option<String>,
}

/// The recommendation rule of an accuracy sweep, stated in the spec before
/// it runs: the fastest level whose every statistic's paired interval
/// against the base contains 0 and is narrower than the width given for its
/// kind.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RuleSpec {
    /// Largest interval width of an angle statistic, degrees.
    pub angle_width_deg: f64,
    /// Largest interval width of a rate statistic (0–1).
    pub rate_width: f64,
    /// Largest interval width of a time statistic, s.
    pub time_width_s: f64,
    /// Largest interval width of E's peak velocity, m/s.
    pub velocity_width_m_s: f64,
    /// Largest interval width of a count statistic.
    pub count_width: f64,
}

/// A sweep spec file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// What the sweep is, for the report's title.
    pub title: String,
    /// `literal` or `soil`.
    pub condition: String,
    /// Rain seeds of the packings, e.g. `1..8`.
    pub seeds: String,
    /// Load positions of every level unless it names its own.
    pub positions: Vec<String>,
    /// Simulated loading time per run, e.g. `0.3s`.
    pub duration: String,
    /// Time between frames.
    #[serde(default = "default_frame_interval")]
    pub frame_interval: String,
    /// Moving average of E's peaks.
    #[serde(default = "default_smooth")]
    pub smooth: String,
    /// The level every other level is compared with.
    pub base: LevelSpec,
    /// The other levels.
    #[serde(default)]
    pub levels: Vec<LevelSpec>,
    /// The recommendation rule (accuracy sweeps).
    #[serde(default)]
    pub rule: Option<RuleSpec>,
    /// Accuracy rule v2, against a noise floor (`floor.md`).
    #[serde(default)]
    pub floor_rule: Option<FloorRuleSpec>,
}

/// Accuracy rule v2 as a spec states it, before its runs ([`super::floor_rule`] judges it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorRuleSpec {
    /// The level that differs from the reference by rounding only.
    pub floor: String,
    /// A second such level: the rule must pass it, or there is no pick.
    pub null: String,
    /// A level passes when the upper bound of its excess is below this.
    pub excess_max: f64,
    /// Pairs a statistic needs, at the level and at the floor, to enter.
    pub min_pairs: usize,
    /// Bootstrap resamples of the excess.
    pub resamples: usize,
}

impl FloorRuleSpec {
    /// Checks the rule against the sweep's level names.
    pub fn check(&self, levels: &[&str], base: &str) -> Result<(), String> {
        for (what, name) in [("floor", &self.floor), ("null", &self.null)] {
            if !levels.contains(&name.as_str()) || name == base {
                return Err(format!(
                    "floor_rule.{what} = `{name}` is not one of the sweep's levels (other than the base)"
                ));
            }
        }
        if self.floor == self.null {
            return Err("floor_rule.floor and floor_rule.null must be two different levels".into());
        }
        if !(self.excess_max > 1.0 && self.excess_max.is_finite()) {
            return Err(format!(
                "floor_rule.excess_max = {} must be a number above 1 (1 is chaos alone)",
                self.excess_max
            ));
        }
        if self.min_pairs < 2 || self.resamples < 100 {
            return Err("floor_rule needs min_pairs >= 2 and resamples >= 100".into());
        }
        Ok(())
    }

    /// The rule in words, from its numbers.
    pub fn text(&self) -> String {
        format!(
            "a level's excess is its mean squared paired change against the reference over `{}`'s, each summed over the statistics in units of its kind's width in the v1 rule; a statistic enters where both have {} or more pairs. A level passes when the one-sided 95 % bootstrap upper bound of its excess ({} resamples of whole packings) is below {}, and every run ran through. The pick is the passing level with the fewest steps (the reference passes as the reference; the rounding levels are not candidates); if `{}`, chaos alone, fails, there is no pick",
            self.floor, self.min_pairs, self.resamples, self.excess_max, self.null
        )
    }
}

fn default_frame_interval() -> String {
    "1ms".into()
}

fn default_smooth() -> String {
    "5ms".into()
}

/// A checked spec with its numbers parsed.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The spec as written.
    pub spec: SweepSpec,
    /// Its condition.
    pub condition: Condition,
    /// Its seeds.
    pub seeds: Vec<u64>,
    /// The output directory.
    pub out: PathBuf,
    /// Where the packings go (`<geometry>/seed-N.mcap`); default `out/packings`.
    /// Sweeps of the same seeds can share them.
    pub packings: PathBuf,
    /// Where the records go, the deadline, and how stale records are met.
    pub records: RecordsOptions,
}

fn bad(what: &str, reason: String) -> StudyError {
    StudyError::BadOption {
        option: "--spec",
        text: what.to_string(),
        reason,
    }
}

fn seconds(what: &str, text: &str) -> Result<f64, StudyError> {
    let t = crate::units::parse_time(text).map_err(|e| bad(what, e))?;
    if !(t.is_finite() && t > 0.0) {
        return Err(bad(what, format!("`{text}` must be a time > 0")));
    }
    Ok(t)
}

impl Sweep {
    /// Reads and checks a spec file.
    pub fn load(path: &Path, out: PathBuf) -> Result<Sweep, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| {
            bad(
                &path.display().to_string(),
                format!("cannot read the spec: {e}"),
            )
        })?;
        let spec: SweepSpec = toml::from_str(&text).map_err(|e| {
            bad(
                &path.display().to_string(),
                format!("not a sweep spec: {e}"),
            )
        })?;
        Sweep::new(spec, out)
    }

    /// Checks a spec.
    pub fn new(spec: SweepSpec, out: PathBuf) -> Result<Sweep, StudyError> {
        let condition = Condition::parse(&spec.condition).map_err(|e| bad("condition", e))?;
        let seeds = parse_seeds(&spec.seeds).map_err(|e| bad("seeds", e))?;
        let mut names: Vec<&str> = Vec::new();
        for l in std::iter::once(&spec.base).chain(&spec.levels) {
            let what = format!("level `{}`", l.name);
            if l.name.is_empty()
                || !l
                    .name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "-.".contains(c))
            {
                return Err(bad(
                    &what,
                    "a level name is letters, digits, `-` and `.` (it names a directory)".into(),
                ));
            }
            if names.contains(&l.name.as_str()) {
                return Err(bad(&what, "two levels share this name".into()));
            }
            names.push(&l.name);
            l.variant.check().map_err(|e| bad(&what, e))?;
            l.packing
                .geometry()
                .check()
                .map_err(|e| bad(&what, e.to_string()))?;
            parse_positions(&l.positions.as_ref().unwrap_or(&spec.positions).join(","))?;
            seconds(&what, l.duration.as_deref().unwrap_or(&spec.duration))?;
            seconds(
                &what,
                l.frame_interval.as_deref().unwrap_or(&spec.frame_interval),
            )?;
        }
        seconds("smooth", &spec.smooth)?;
        if let Some(r) = &spec.floor_rule {
            r.check(&names, &spec.base.name)
                .map_err(|e| bad("floor_rule", e))?;
            if spec.rule.is_none() {
                return Err(bad(
                    "floor_rule",
                    "it measures changes in the widths of [rule]: add the [rule] table".into(),
                ));
            }
        }
        Ok(Sweep {
            spec,
            condition,
            seeds,
            packings: out.join("packings"),
            out,
            records: RecordsOptions::default(),
        })
    }

    /// The committed directory: the records and the summary.
    pub fn records_dir(&self) -> &Path {
        self.records.dir_or(&self.out)
    }

    /// A copy of the spec in the output directory, beside its results.
    pub fn write_spec(&self) -> Result<(), StudyError> {
        let path = self.out.join("spec.toml");
        Ok(crate::files::write_text(
            &path,
            &toml::to_string(&self.spec).unwrap_or_default(),
        )?)
    }

    /// Every level, the base first.
    pub fn levels(&self) -> impl Iterator<Item = &LevelSpec> {
        std::iter::once(&self.spec.base).chain(&self.spec.levels)
    }

    /// Positions of a level.
    pub fn positions_of<'a>(&'a self, l: &'a LevelSpec) -> &'a [String] {
        l.positions.as_deref().unwrap_or(&self.spec.positions)
    }

    /// The packing directory of a geometry: `paper` for the paper scene's,
    /// else the first level that asks for it.
    fn packing_dir(&self, p: &PackingSpec) -> PathBuf {
        let name = if p.is_default() {
            "paper".to_string()
        } else {
            self.levels()
                .find(|l| l.packing == *p)
                .map_or("other".into(), |l| l.name.clone())
        };
        self.packings.join(name)
    }

    /// The run job of one level, seed and position.
    pub fn run_job(&self, l: &LevelSpec, seed: u64, position: &str) -> RunJob {
        // Checked in `new`, so the parses hold.
        let t = |v: Option<&String>, d: &str| {
            crate::units::parse_time(v.map_or(d, |s| s.as_str())).unwrap_or(0.0)
        };
        RunJob {
            condition: self.condition.name().into(),
            seed: Some(seed),
            position: position.to_ascii_uppercase(),
            packing: self
                .packing_dir(&l.packing)
                .join(format!("seed-{seed}.mcap")),
            duration_s: t(l.duration.as_ref(), &self.spec.duration),
            frame_interval_s: t(l.frame_interval.as_ref(), &self.spec.frame_interval),
            smooth_s: t(None, &self.spec.smooth),
            dir: self
                .out
                .join("runs")
                .join(&l.name)
                .join(format!("seed-{seed}"))
                .join(position.to_ascii_uppercase()),
            variant: l.variant.clone(),
            geometry: l.packing.clone(),
            record: Some(self.records_dir().join("rows").join(&l.name).join(format!(
                "seed-{seed}-{}.json",
                position.to_ascii_uppercase()
            ))),
            e_curve: false,
        }
    }

    /// The jobs: each geometry's packings, then every level's runs.
    pub fn plan(&self) -> Vec<Job> {
        let mut jobs = Vec::new();
        let mut geometries: Vec<&PackingSpec> = Vec::new();
        for l in self.levels() {
            if !geometries.contains(&&l.packing) {
                geometries.push(&l.packing);
            }
        }
        for g in geometries {
            for &seed in &self.seeds {
                jobs.push(Job::Prepare {
                    seed,
                    out: self.packing_dir(g).join(format!("seed-{seed}.mcap")),
                    packing: g.clone(),
                });
            }
        }
        for l in self.levels() {
            for &seed in &self.seeds {
                for p in self.positions_of(l) {
                    jobs.push(Job::Run(self.run_job(l, seed, p)));
                }
            }
        }
        jobs
    }
}

/// One run of a sweep: its level and its row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The level's name.
    pub level: String,
    /// The level's factor.
    pub factor: String,
    /// Mean |ψ6| of the run's packing.
    pub psi6_mean: Option<f64>,
    /// Fraction of the packing's grains with |ψ6| > 0.9.
    pub psi6_above_0_9: Option<f64>,
    /// The run's readings.
    #[serde(flatten)]
    pub row: RunRow,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> SweepSpec {
        toml::from_str(
            r#"
title = "t"
condition = "soil"
seeds = "1..2"
positions = ["A", "C"]
duration = "5ms"
[base]
name = "base"
factor = "base"
[[levels]]
name = "plate-20mm"
factor = "plate width"
variant = { plate_width_m = 0.02 }
[[levels]]
name = "face-45"
factor = "face angle"
packing = { face_angle_deg = 45.0 }
positions = ["D"]
"#,
        )
        .unwrap()
    }

    #[test]
    fn the_plan_pairs_every_level_with_the_same_packings() {
        let s = Sweep::new(spec(), "out".into()).unwrap();
        let jobs = s.plan();
        let prepares: Vec<_> = jobs
            .iter()
            .filter_map(|j| match j {
                Job::Prepare { out, .. } => Some(out.clone()),
                _ => None,
            })
            .collect();
        // two geometries x two seeds
        assert_eq!(prepares.len(), 4);
        let runs: Vec<&RunJob> = jobs
            .iter()
            .filter_map(|j| match j {
                Job::Run(r) => Some(r),
                _ => None,
            })
            .collect();
        assert_eq!(runs.len(), 2 * 2 + 2 * 2 + 2);
        let base_a1 = &runs[0];
        let wide_a1 = &runs[4];
        assert_eq!(base_a1.packing, wide_a1.packing);
        assert_eq!(wide_a1.variant.plate_width_m, Some(0.02));
        assert!(runs[8].packing.starts_with("out/packings/face-45"));
        assert_eq!(runs[8].position, "D");
        // the commands parse back: a level's variant travels as JSON
        let line = Job::Run((*wide_a1).clone()).command_line("slope-sim");
        assert!(
            line.contains(r#"--variant '{"plate_width_m":0.02}'"#),
            "{line}"
        );
    }

    #[test]
    fn a_bad_spec_is_named() {
        let mut sp = spec();
        sp.levels[0].name = "plate 20".into();
        let e = Sweep::new(sp, "out".into()).unwrap_err().to_string();
        assert!(e.contains("level `plate 20`"), "{e}");
        let mut sp = spec();
        sp.levels[1].name = "base".into();
        let e = Sweep::new(sp, "out".into()).unwrap_err().to_string();
        assert!(e.contains("two levels share"), "{e}");
        let mut sp = spec();
        sp.levels[0].variant.dt_fraction = Some(2.0);
        assert!(Sweep::new(sp, "out".into()).is_err());
    }
}

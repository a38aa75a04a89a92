//! What a paper study runs ([`StudyOptions`], which is also what an emitted
//! study's `study.json` holds), and how the texts of its seeds and load
//! positions parse (the command line's and a sweep spec's).

use super::records::RecordsOptions;
use super::StudyError;
use crate::presets::paper::{self, Condition};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::path::PathBuf;

/// Parses `--seeds`: a range `a..b` (inclusive) or a comma list, e.g.
/// `101..105` or `1,3,7`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let t = text.trim();
    let num = |v: &str| {
        v.trim().parse::<u64>().map_err(|_| {
            format!("`{v}` is not a seed (a whole number ≥ 0); write e.g. 1..15 or 1,2,5")
        })
    };
    let seeds: Vec<u64> = match t.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (num(a)?, num(b)?);
            if b < a {
                return Err(format!(
                    "`{t}`: the range ends before it starts; write e.g. 1..15"
                ));
            }
            (a..=b).collect()
        }
        None => t.split(',').map(num).collect::<Result<_, _>>()?,
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != seeds.len() {
        return Err(format!("`{t}` names a seed twice"));
    }
    if seeds.len() > 10_000 {
        return Err(format!("`{t}` is {} seeds; at most 10000", seeds.len()));
    }
    Ok(seeds)
}

/// A load position of the paper.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// Letter, `A`–`D`.
    pub letter: String,
    /// Plate centre, m.
    pub x_m: f64,
}

fn valid_positions() -> String {
    paper::LOAD_POSITIONS
        .iter()
        .map(|(l, x)| format!("{l} (x = {:.1} mm)", x * 1e3))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses `--positions`: comma-separated letters, case-insensitive, each at
/// most once, in the order given.
pub fn parse_positions(text: &str) -> Result<Vec<Position>, StudyError> {
    let mut out: Vec<Position> = Vec::new();
    for item in text.split(',').map(str::trim) {
        let Some((l, x)) = paper::LOAD_POSITIONS
            .iter()
            .find(|(l, _)| l.eq_ignore_ascii_case(item))
        else {
            return Err(StudyError::UnknownPosition {
                text: item.to_string(),
                valid: valid_positions(),
            });
        };
        if out.iter().any(|p| p.letter == *l) {
            return Err(StudyError::DuplicatePosition {
                letter: l.to_string(),
            });
        }
        out.push(Position {
            letter: l.to_string(),
            x_m: *x,
        });
    }
    Ok(out)
}

/// What a study runs. Its inputs are what `study.json` holds beside an
/// emitted study's jobs (`study collect` rebuilds the study from them); how
/// it runs here (jobs, progress, the deadline) is not written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyOptions {
    /// The conditions, in order.
    #[serde(with = "condition_names")]
    pub conditions: Vec<Condition>,
    /// Rain seeds of the packings; `None`: one packing (`from`, or seed 1 prepared).
    pub seeds: Option<Vec<u64>>,
    /// With `seeds` `None`: the packed log every run starts from.
    pub from: Option<PathBuf>,
    /// The positions, in order.
    #[serde(with = "position_letters")]
    pub positions: Vec<Position>,
    /// Simulated loading time per run, s.
    #[serde(rename = "duration_s")]
    pub duration: f64,
    /// Time between recorded frames, s.
    #[serde(rename = "frame_interval_s")]
    pub frame_interval: f64,
    /// Moving average of E's peaks, s.
    #[serde(rename = "smooth_s")]
    pub smooth: f64,
    /// Output directory.
    pub out: PathBuf,
    /// Jobs at once, one thread each.
    #[serde(skip, default = "one_job")]
    pub jobs: usize,
    /// Progress bar and one line per finished job on stderr.
    #[serde(skip)]
    pub progress: bool,
    /// The command line, shown on the page.
    pub command: String,
    /// Where the records go, the deadline, and how stale records are met
    /// (`study.json` holds only the directory).
    #[serde(default, with = "records_dir", skip_serializing_if = "no_records_dir")]
    pub records: RecordsOptions,
}

fn one_job() -> usize {
    1
}

fn no_records_dir(r: &RecordsOptions) -> bool {
    r.dir.is_none()
}

/// Conditions by name in `study.json`.
mod condition_names {
    use super::*;
    pub fn serialize<S: Serializer>(v: &[Condition], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|c| c.name()))
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Condition>, D::Error> {
        Vec::<String>::deserialize(d)?
            .iter()
            .map(|c| Condition::parse(c).map_err(serde::de::Error::custom))
            .collect()
    }
}

/// Load positions by letter in `study.json`.
mod position_letters {
    use super::*;
    pub fn serialize<S: Serializer>(v: &[Position], s: S) -> Result<S::Ok, S::Error> {
        s.collect_seq(v.iter().map(|p| &p.letter))
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Position>, D::Error> {
        parse_positions(&Vec::<String>::deserialize(d)?.join(",")).map_err(serde::de::Error::custom)
    }
}

/// The records' directory alone in `study.json`.
mod records_dir {
    use super::*;
    pub fn serialize<S: Serializer>(r: &RecordsOptions, s: S) -> Result<S::Ok, S::Error> {
        r.dir.serialize(s)
    }
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<RecordsOptions, D::Error> {
        Ok(RecordsOptions {
            dir: Option::<PathBuf>::deserialize(d)?,
            ..RecordsOptions::default()
        })
    }
}

impl StudyOptions {
    /// Checks the numbers before anything runs.
    pub fn validate(&self) -> Result<(), StudyError> {
        let bad = |option, v: f64, reason: &str| StudyError::BadOption {
            option,
            text: format!("{v} s"),
            reason: reason.into(),
        };
        if self.positions.is_empty() {
            return Err(StudyError::BadOption {
                option: "--positions",
                text: String::new(),
                reason: format!("give at least one of {}", valid_positions()),
            });
        }
        if self.conditions.is_empty() {
            return Err(StudyError::BadOption {
                option: "--condition",
                text: String::new(),
                reason: "give literal, soil or both".into(),
            });
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(bad(
                "--duration",
                self.duration,
                "must be a positive time, e.g. 0.3s or 20ms",
            ));
        }
        if !(self.frame_interval.is_finite()
            && self.frame_interval > 0.0
            && self.frame_interval <= self.duration)
        {
            return Err(bad(
                "--frame-interval",
                self.frame_interval,
                "must be positive and at most the duration, e.g. 1ms",
            ));
        }
        if !(self.smooth.is_finite() && self.smooth >= 0.0) {
            return Err(bad("--smooth", self.smooth, "must be a time ≥ 0, e.g. 5ms"));
        }
        if self.seeds.as_ref().is_some_and(|s| s.is_empty()) {
            return Err(StudyError::BadOption {
                option: "--seeds",
                text: String::new(),
                reason: "give at least one seed, e.g. 1..15".into(),
            });
        }
        Ok(())
    }

    /// The packing of `seed` (`None`: the one packing).
    pub fn packing(&self, seed: Option<u64>) -> PathBuf {
        match (seed, &self.from) {
            (Some(s), _) => self.out.join("packings").join(format!("seed-{s}.mcap")),
            (None, Some(p)) => p.clone(),
            (None, None) => self.out.join("packed.mcap"),
        }
    }

    /// Whether the study is an ensemble (two or more packings); else one
    /// draw, whose report draws E's velocity at every position.
    pub fn ensemble(&self) -> bool {
        self.seeds.as_ref().is_some_and(|s| s.len() > 1)
    }

    /// The committed directory: the records and the summary.
    pub fn records_dir(&self) -> &std::path::Path {
        self.records.dir_or(&self.out)
    }

    /// The record of one run: `rows/<condition>/seed-N-P.json` (one packing: `P.json`).
    pub fn record_path(&self, c: Condition, seed: Option<u64>, position: &str) -> PathBuf {
        let name = match seed {
            Some(s) => format!("seed-{s}-{position}.json"),
            None => format!("{position}.json"),
        };
        self.records_dir().join("rows").join(c.name()).join(name)
    }

    /// The directory of one run.
    pub fn run_dir(&self, c: Condition, seed: Option<u64>, position: &str) -> PathBuf {
        let base = self.out.join("runs").join(c.name());
        match seed {
            Some(s) => base.join(format!("seed-{s}")).join(position),
            None => base.join(position),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> StudyOptions {
        StudyOptions {
            conditions: vec![Condition::Soil, Condition::Literal],
            seeds: Some(vec![1, 2]),
            from: None,
            positions: parse_positions("C,A").unwrap(),
            duration: 0.5,
            frame_interval: 1e-3,
            smooth: 5e-3,
            out: "out".into(),
            jobs: 1,
            progress: false,
            command: "slope-sim study paper".into(),
            records: RecordsOptions {
                dir: Some("recordings/x".into()),
                ..RecordsOptions::default()
            },
        }
    }

    #[test]
    fn study_json_holds_the_inputs_by_name_and_reads_back_the_same() {
        let mut o = options();
        let text = serde_json::to_string(&o).unwrap();
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let mut keys: Vec<(usize, &str)> = v
            .as_object()
            .unwrap()
            .keys()
            .map(|k| (text.find(&format!("\"{k}\":")).unwrap(), k.as_str()))
            .collect();
        keys.sort();
        let keys: Vec<&str> = keys.into_iter().map(|k| k.1).collect();
        assert_eq!(
            keys,
            [
                "conditions",
                "seeds",
                "from",
                "positions",
                "duration_s",
                "frame_interval_s",
                "smooth_s",
                "out",
                "command",
                "records"
            ]
        );
        assert_eq!(v["conditions"], serde_json::json!(["soil", "literal"]));
        assert_eq!(v["positions"], serde_json::json!(["C", "A"]));
        let back: StudyOptions = serde_json::from_value(v).unwrap();
        assert_eq!(back, o);
        // how it runs here is not the study's: it reads back as one quiet job
        o.jobs = 2;
        o.progress = true;
        o.records.dir = None;
        let v = serde_json::to_value(&o).unwrap();
        assert!(v.get("records").is_none());
        let back: StudyOptions = serde_json::from_value(v).unwrap();
        assert_eq!(
            (back.jobs, back.progress, back.records.dir),
            (1, false, None)
        );
    }

    #[test]
    fn a_bad_name_in_study_json_is_named() {
        let mut v = serde_json::to_value(options()).unwrap();
        v["positions"] = serde_json::json!(["E"]);
        let e = serde_json::from_value::<StudyOptions>(v).unwrap_err();
        assert!(e.to_string().contains("`E`"), "{e}");
        let mut v = serde_json::to_value(options()).unwrap();
        v["conditions"] = serde_json::json!(["clay"]);
        let e = serde_json::from_value::<StudyOptions>(v).unwrap_err();
        assert!(e.to_string().contains("clay"), "{e}");
    }
}

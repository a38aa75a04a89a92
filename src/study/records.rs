//! A study's results in the repository, run by run: every finished job
//! writes a compact record into the study's committed directory (`--records
//! DIR`, by default the output directory), and a study resumes from those
//! records; the run directory is only a cache.
//!
//! Layout of DIR: `rows/<level>/seed-N-P.json` (a study of one packing:
//! `rows/<level>/P.json`; the soil rule: `rows/scale-S/seed-N.json`), each
//! with its wall time beside it in `….wall.json`. A level is a condition of
//! the paper study, a level of a sweep, a factor of the soil rule. The
//! summary the records rebuild is written into DIR too.
//!
//! A record holds the job's parameters (its key), the engine fingerprint
//! ([`super::fingerprint`]) and the commit of the binary that ran it, and
//! what the summary and its figures read: the whole row (serialized as it
//! is, so fields added to [`RunRow`] flow in), the packing's digest and
//! hexatic order (a sweep's ψ6), and for a run of a study of one packing,
//! E's velocity curve (that study's `E_velocity_*.svg`).
//! The same run writes the same bytes: the wall time, the one reading of
//! the machine, is in its own file. A job whose record is there with the
//! same key is not run again; a record another engine made is stale, and
//! a summary holds stale records only with `--accept-mixed`, saying so.

use super::figures::read_monitor_csv;
use super::fingerprint::Digest;
use super::job::RunJob;
use super::order::psi6;
use super::row::RunRow;
use super::variant::{PackingSpec, Variant};
use super::StudyError;
use crate::files::{create_dir, write_text, FileError};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The record format; a record of another format is run again.
pub const FORMAT: u32 = 1;

/// How a study keeps its records and resumes from them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordsOptions {
    /// The committed directory of the records and the summary (`None`: the output directory).
    pub dir: Option<PathBuf>,
    /// Start no job once this much wall time has passed since the study started.
    pub deadline: Option<Duration>,
    /// Summarize records of other engines too, and say so.
    pub accept_mixed: bool,
    /// Run again the jobs whose records another engine made.
    pub rerun_stale: bool,
}

impl RecordsOptions {
    /// The records' directory of a study whose output directory is `out`.
    pub fn dir_or<'a>(&'a self, out: &'a Path) -> &'a Path {
        self.dir.as_deref().unwrap_or(out)
    }
}

/// One job's record: its key, who made it, and what it found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record<K, B> {
    /// [`FORMAT`].
    pub format: u32,
    /// The job's parameters: a job with this key is this record's.
    pub key: K,
    /// The engine fingerprint of the binary that ran it.
    pub engine: String,
    /// The commit that binary was built from.
    pub commit: String,
    /// What the job found.
    #[serde(flatten)]
    pub body: B,
}

impl<K, B> Record<K, B> {
    /// A record made now by this binary, whose engine is `engine`.
    pub fn new(key: K, engine: &str, body: B) -> Record<K, B> {
        Record {
            format: FORMAT,
            key,
            engine: engine.to_string(),
            commit: crate::build_info::GIT_COMMIT.to_string(),
            body,
        }
    }
}

/// What a job's record says for a study that wants the job's result.
#[derive(Debug, Clone, PartialEq)]
pub enum Found<R> {
    /// Present, the job's, made by this engine: not run again.
    Fresh(R),
    /// Present, the job's, made by another engine.
    Stale(R),
    /// To run: why (no record, another key, does not read).
    Absent(String),
}

/// The wall-time file beside a record: `seed-1-A.json` → `seed-1-A.wall.json`.
pub fn wall_path(record: &Path) -> PathBuf {
    let stem = record
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    record.with_file_name(format!("{stem}.wall.json"))
}

/// The wall time noted beside a record, s.
pub fn wall_of(record: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(wall_path(record)).ok()?;
    serde_json::from_str::<serde_json::Value>(&text)
        .ok()?
        .get("wall_s")?
        .as_f64()
}

/// The record at `path`, if it is the job of `key`; fresh when `engine` made it.
pub fn look_up<K, B>(path: &Path, key: &K, engine: &str) -> Found<Record<K, B>>
where
    K: DeserializeOwned + PartialEq,
    B: DeserializeOwned,
{
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Found::Absent("no record".into())
        }
        Err(e) => return Found::Absent(format!("its record does not read ({e})")),
    };
    let rec: Record<K, B> = match serde_json::from_str(&text) {
        Ok(r) => r,
        Err(e) => return Found::Absent(format!("its record does not parse ({e})")),
    };
    if rec.format != FORMAT {
        return Found::Absent(format!("its record is of format {}", rec.format));
    }
    if rec.key != *key {
        return Found::Absent("its record is of other parameters".into());
    }
    if rec.engine == engine {
        Found::Fresh(rec)
    } else {
        Found::Stale(rec)
    }
}

fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    if let Some(dir) = path.parent() {
        create_dir(dir)?;
    }
    // A stop mid-write leaves the old file or none, never half a record.
    let tmp = path.with_extension("json.partial");
    write_text(&tmp, text)?;
    std::fs::rename(&tmp, path).map_err(|e| FileError::new(path, e).into())
}

/// Pretty JSON in which an array inside an array is written on one line
/// (a curve's points), as `serde_json`'s pretty printer writes the rest.
#[derive(Default)]
struct RecordFormatter {
    /// The open containers: (an array, written on one line).
    open: Vec<(bool, bool)>,
    has_value: bool,
}

impl RecordFormatter {
    fn inline(&self) -> bool {
        self.open.last().is_some_and(|o| o.1)
    }

    fn push(&mut self, array: bool) {
        let inline = self.open.last().is_some_and(|(a, i)| *a || *i);
        self.open.push((array, inline));
        self.has_value = false;
    }

    fn close<W: ?Sized + std::io::Write>(&mut self, w: &mut W, end: &[u8]) -> std::io::Result<()> {
        let (_, inline) = self.open.pop().unwrap_or_default();
        if !inline && self.has_value {
            self.newline(w)?;
        }
        w.write_all(end)
    }

    fn newline<W: ?Sized + std::io::Write>(&self, w: &mut W) -> std::io::Result<()> {
        w.write_all(b"\n")?;
        for _ in self.open.iter().filter(|o| !o.1) {
            w.write_all(b"  ")?;
        }
        Ok(())
    }

    fn item<W: ?Sized + std::io::Write>(&self, w: &mut W, first: bool) -> std::io::Result<()> {
        if !first {
            w.write_all(b",")?;
        }
        match (self.inline(), first) {
            (true, true) => Ok(()),
            (true, false) => w.write_all(b" "),
            (false, _) => self.newline(w),
        }
    }
}

impl serde_json::ser::Formatter for RecordFormatter {
    fn begin_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.push(true);
        w.write_all(b"[")
    }
    fn end_array<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"]")
    }
    fn begin_array_value<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn end_array_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
    fn begin_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.push(false);
        w.write_all(b"{")
    }
    fn end_object<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        self.close(w, b"}")
    }
    fn begin_object_key<W: ?Sized + std::io::Write>(
        &mut self,
        w: &mut W,
        first: bool,
    ) -> std::io::Result<()> {
        self.item(w, first)
    }
    fn begin_object_value<W: ?Sized + std::io::Write>(&mut self, w: &mut W) -> std::io::Result<()> {
        w.write_all(b": ")
    }
    fn end_object_value<W: ?Sized + std::io::Write>(&mut self, _: &mut W) -> std::io::Result<()> {
        self.has_value = true;
        Ok(())
    }
}

/// A record's text: pretty JSON, a curve's points one per line, and a newline.
pub fn to_json<T: Serialize>(value: &T) -> String {
    let mut out = Vec::new();
    let mut ser = serde_json::Serializer::with_formatter(&mut out, RecordFormatter::default());
    // Serializing plain data into a Vec cannot fail.
    let _ = value.serialize(&mut ser);
    String::from_utf8(out).unwrap_or_default() + "\n"
}

/// Writes a record and, beside it, its wall time.
pub fn write<K: Serialize, B: Serialize>(
    path: &Path,
    rec: &Record<K, B>,
    wall_s: f64,
) -> Result<(), StudyError> {
    write_atomic(
        &wall_path(path),
        &(serde_json::json!({ "wall_s": wall_s }).to_string() + "\n"),
    )?;
    write_atomic(path, &to_json(rec))
}

/// The parameters of a study run: what makes two runs the same job
/// (paths are not: the cache and the records may move).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunKey {
    /// `literal` or `soil`.
    pub condition: String,
    /// Rain seed of the packing (`None`: a given packing, see `given_packing`).
    pub seed: Option<u64>,
    /// Load position.
    pub position: String,
    /// Simulated loading time, s.
    pub duration_s: f64,
    /// Time between frames, s.
    pub frame_interval_s: f64,
    /// Moving average of E's peaks, s.
    pub smooth_s: f64,
    /// Changes to the condition (a sweep's level).
    #[serde(default, skip_serializing_if = "Variant::is_default")]
    pub variant: Variant,
    /// The geometry of the seed's packing.
    #[serde(default, skip_serializing_if = "PackingSpec::is_default")]
    pub geometry: PackingSpec,
    /// Without a seed: the digest of the given packing's state.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub given_packing: Option<String>,
}

impl RunKey {
    /// The key of a run job (a run without a seed reads its packing's digest).
    pub fn of(j: &RunJob) -> anyhow::Result<RunKey> {
        let given_packing = match j.seed {
            Some(_) => None,
            None => Some(PackingReading::of(&j.packing)?.digest),
        };
        Ok(RunKey {
            condition: j.condition.clone(),
            seed: j.seed,
            position: j.position.clone(),
            duration_s: j.duration_s,
            frame_interval_s: j.frame_interval_s,
            smooth_s: j.smooth_s,
            variant: j.variant.clone(),
            geometry: j.geometry.clone(),
            given_packing,
        })
    }
}

/// The packing a run started from: its digest and hexatic order.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PackingReading {
    /// FNV-1a 128 of its checkpoint (the state every run starts from).
    pub digest: String,
    /// Mean |ψ6| ([`psi6`]).
    pub psi6_mean: Option<f64>,
    /// Fraction of the grains with |ψ6| > 0.9.
    pub psi6_above_0_9: Option<f64>,
}

impl PackingReading {
    /// The reading of a packed log.
    pub fn of(path: &Path) -> anyhow::Result<PackingReading> {
        use prost::Message as _;
        let ck = crate::runs::start::read_checkpoint(path, None)?;
        let mut d = Digest::default();
        d.update(&ck.encode_to_vec());
        let raw: crate::config::RawScene =
            crate::config::parse_toml(&ck.scene_toml, &path.display().to_string())?;
        let r = crate::runs::start::list_radii(&raw, ck.x.len());
        let v: Vec<f64> = if r.is_empty() {
            vec![]
        } else {
            psi6(&ck.x, &ck.y, &r).into_iter().flatten().collect()
        };
        Ok(PackingReading {
            digest: d.hex(),
            psi6_mean: super::stats::mean(&v),
            psi6_above_0_9: (!v.is_empty())
                .then(|| v.iter().filter(|p| **p > 0.9).count() as f64 / v.len() as f64),
        })
    }
}

/// What a study run found: its row, its packing, and E's curve where the
/// study draws it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// The row, whole.
    pub row: RunRow,
    /// Its packing.
    pub packing: PackingReading,
    /// A run of a study of one packing: E's tagged mean y-velocity (moving
    /// average where filled), (time s, m/s; none: no grain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub e_curve: Option<Vec<(f64, Option<f64>)>>,
}

/// A study run's record.
pub type RunRecord = Record<RunKey, RunResult>;

/// A study run's result as a summary reads it: its record and wall time.
#[derive(Debug, Clone, PartialEq)]
pub struct Done {
    /// The record.
    pub record: RunRecord,
    /// Its wall time, s (`None`: not noted).
    pub wall_s: Option<f64>,
}

impl Done {
    /// The row.
    pub fn row(&self) -> &RunRow {
        &self.record.body.row
    }
}

/// The record of a run that has just finished with `row`.
pub fn run_record(j: &RunJob, key: RunKey, engine: &str, row: RunRow) -> RunRecord {
    let packing = PackingReading::of(&j.packing).unwrap_or_else(|e| PackingReading {
        digest: format!("unreadable: {e}"),
        psi6_mean: None,
        psi6_above_0_9: None,
    });
    let e_curve = j.e_curve.then(|| {
        std::fs::read_to_string(j.dir.join("kinematics").join("monitor_E.csv"))
            .map(|t| {
                read_monitor_csv(&t)
                    .into_iter()
                    .map(|(t, v)| (t, v.is_finite().then_some(v)))
                    .collect()
            })
            .unwrap_or_default()
    });
    Record::new(
        key,
        engine,
        RunResult {
            row,
            packing,
            e_curve,
        },
    )
}

/// Whether a row is a result to record: the run recorded to its end or
/// failed on its own (a run that Ctrl-C cut is not).
pub fn is_result(row: &RunRow) -> bool {
    !(row.run_status.starts_with("interrupted") || row.run_status == "not run")
}

/// A record another engine made, with the command that runs its job again.
#[derive(Debug, Clone, PartialEq)]
pub struct Stale {
    /// The record's file.
    pub path: PathBuf,
    /// Its engine.
    pub engine: String,
    /// The command that reruns its job into it.
    pub command: String,
}

/// The stale records as a list for the terminal.
pub fn describe_stale(stale: &[Stale], engine: &str) -> String {
    let mut s = format!(
        "{} record(s) were made by another engine than this binary's ({engine}); a summary does not mix engines:\n",
        stale.len()
    );
    for x in stale {
        s += &format!(
            "stale: {} (engine {})\n  rerun: {}\n",
            x.path.display(),
            x.engine,
            x.command
        );
    }
    s
}

/// What a summary says of the records it holds.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Provenance {
    /// Runs planned.
    pub planned: usize,
    /// Runs with a record in the summary.
    pub done: usize,
    /// The engines of those records, with how many each.
    pub engines: BTreeMap<String, usize>,
    /// The engine of this binary.
    pub engine: String,
    /// Records of other engines are in (`--accept-mixed`).
    pub mixed: bool,
}

impl Provenance {
    /// The provenance of `engines` (one per record in the summary).
    pub fn of<'a>(planned: usize, engines: impl Iterator<Item = &'a str>, engine: &str) -> Self {
        let mut p = Provenance {
            planned,
            engine: engine.to_string(),
            ..Default::default()
        };
        for e in engines {
            p.done += 1;
            *p.engines.entry(e.to_string()).or_insert(0) += 1;
        }
        p.mixed = p.engines.keys().any(|e| e != engine);
        p
    }

    /// The lines a summary starts with: "k of N runs" when partial, the
    /// engines when mixed (empty for a complete study of one engine).
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        if self.done < self.planned {
            s += &format!(
                "Partial: {} of {} runs (the others have no record yet; the same command goes on).\n\n",
                self.done, self.planned
            );
        }
        if self.mixed {
            let list: Vec<String> = self
                .engines
                .iter()
                .map(|(e, n)| {
                    let own = if *e == self.engine {
                        " (this binary's)"
                    } else {
                        ""
                    };
                    format!("{n} of engine {e}{own}")
                })
                .collect();
            s += &format!("Mixed engines (--accept-mixed): {}.\n\n", list.join(", "));
        }
        s
    }

    /// The page's line: how many runs, which engine(s).
    pub fn page_line(&self) -> String {
        let engines: Vec<String> = self
            .engines
            .iter()
            .map(|(e, n)| format!("{n} of engine {e}"))
            .collect();
        format!(
            "{} of {} runs{}{}",
            self.done,
            self.planned,
            if engines.is_empty() {
                String::new()
            } else {
                format!(" ({})", engines.join(", "))
            },
            if self.mixed {
                "; MIXED ENGINES, accepted with --accept-mixed"
            } else {
                ""
            }
        )
    }

    /// The same for `summary.json` / `levels.json`.
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "runs_done": self.done,
            "runs_planned": self.planned,
            "engines": self.engines,
            "mixed_engines_accepted": self.mixed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(seed: u64) -> RunKey {
        RunKey {
            condition: "soil".into(),
            seed: Some(seed),
            position: "B".into(),
            duration_s: 0.5,
            frame_interval_s: 1e-3,
            smooth_s: 5e-3,
            variant: Variant::default(),
            geometry: PackingSpec::default(),
            given_packing: None,
        }
    }

    fn result() -> RunResult {
        RunResult {
            row: RunRow::test_run(1, "B", 0.5, Some(41.25)),
            packing: PackingReading {
                digest: "d".into(),
                psi6_mean: Some(0.5),
                psi6_above_0_9: None,
            },
            e_curve: Some(vec![(0.0, Some(1e-3)), (1e-3, None)]),
        }
    }

    #[test]
    fn a_record_reads_back_fresh_stale_or_absent() {
        let tmp = tempfile::tempdir().unwrap();
        let path = tmp.path().join("rows/base/seed-1-B.json");
        let rec = Record::new(key(1), "e1", result());
        write(&path, &rec, 12.5).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        // the same record writes the same bytes; the wall time is beside it
        write(&path, &rec, 99.0).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), bytes);
        // (read as numbers: the record's commit hash may hold the digits "99")
        fn numbers(v: &serde_json::Value, out: &mut Vec<f64>) {
            match v {
                serde_json::Value::Number(n) => out.extend(n.as_f64()),
                serde_json::Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
                serde_json::Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
                _ => {}
            }
        }
        let mut found = vec![];
        numbers(&serde_json::from_slice(&bytes).unwrap(), &mut found);
        assert!(found.contains(&41.25), "the reader sees the row's angle");
        assert!(
            !found.contains(&99.0) && !found.contains(&12.5),
            "a wall time in the record"
        );
        assert_eq!(wall_of(&path), Some(99.0));
        assert_eq!(
            wall_path(&path),
            tmp.path().join("rows/base/seed-1-B.wall.json")
        );
        match look_up::<RunKey, RunResult>(&path, &key(1), "e1") {
            Found::Fresh(r) => assert_eq!(r, rec),
            f => panic!("{f:?}"),
        }
        assert!(matches!(
            look_up::<RunKey, RunResult>(&path, &key(1), "e2"),
            Found::Stale(_)
        ));
        let Found::Absent(why) = look_up::<RunKey, RunResult>(&path, &key(2), "e1") else {
            panic!()
        };
        assert!(why.contains("other parameters"), "{why}");
        let Found::Absent(why) =
            look_up::<RunKey, RunResult>(&tmp.path().join("none.json"), &key(1), "e1")
        else {
            panic!()
        };
        assert_eq!(why, "no record");
        std::fs::write(&path, "{").unwrap();
        let Found::Absent(why) = look_up::<RunKey, RunResult>(&path, &key(1), "e1") else {
            panic!()
        };
        assert!(why.contains("does not parse"), "{why}");
    }

    #[test]
    fn a_records_curve_is_one_point_per_line() {
        let rec = Record::new(key(1), "e1", result());
        let text = to_json(&rec);
        assert!(
            text.contains("  \"e_curve\": [\n    [0.0, 0.001],\n    [0.001, null]\n  ]\n}\n"),
            "{text}"
        );
        assert!(text.starts_with("{\n  \"format\": 1,\n  \"key\": {\n    \"condition\": \"soil\","));
        assert!(text.contains("\"warning_indicators\": [],"), "{text}");
        // the rest as serde_json's pretty printer writes it
        let back: RunRecord = serde_json::from_str(&text).unwrap();
        assert_eq!(back, rec);
        let pretty = serde_json::to_string_pretty(&rec).unwrap();
        let cut = |t: &str| t[..t.find("\"e_curve\"").unwrap()].to_string();
        assert_eq!(cut(&text), cut(&pretty));
    }

    #[test]
    fn provenance_says_partial_and_mixed() {
        let p = Provenance::of(4, ["a", "a", "a"].into_iter(), "a");
        assert_eq!((p.done, p.mixed), (3, false));
        assert!(p.markdown().starts_with("Partial: 3 of 4 runs"));
        let p = Provenance::of(2, ["a", "b"].into_iter(), "a");
        assert!(p.mixed);
        let md = p.markdown();
        assert!(!md.contains("Partial"), "{md}");
        assert!(
            md.contains("1 of engine a (this binary's), 1 of engine b"),
            "{md}"
        );
        assert_eq!(
            Provenance::of(2, ["a", "a"].into_iter(), "a").markdown(),
            ""
        );
    }
}

//! `slope-sim study collect DIR`: a study whose jobs ran elsewhere (a
//! scheduler, or by hand) gathered into the same rows, summary, claims table
//! and page as a local run. It runs no job (only the short canonical run of
//! the engine fingerprint). Each job is checked: its record reads and is
//! this job's (its key: condition, packing, position, times, variant), its
//! line in `jobs.txt` still gives its arguments, and its task log says how
//! it ended. A job that is missing or failed is listed with the exact
//! command that reruns it; the summary names the runs it lacks and no
//! statistic holds them. Records of another engine than this binary's are
//! refused, unless mixed engines are accepted.

use super::cluster::{ordered, Array, EmittedStudy, TaskLog, STUDY_FILE};
use super::fingerprint::fingerprint_in;
use super::job::{Job, RunJob};
use super::options::StudyOptions;
use super::records::{
    self, describe_stale, Done, Found, Provenance, RunKey, RunRecord, RunResult, Stale,
};
use super::report;
use super::row::RunRow;
use super::spec::StudySpec;
use super::sweep::Sweep;
use super::StudyError;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A job that did not give a result.
#[derive(Debug, Clone, PartialEq)]
pub struct Lacking {
    /// The job's label, e.g. `soil seed 2 D`.
    pub label: String,
    /// Why: what its files say, and its task log.
    pub reason: String,
    /// The exact command that reruns it.
    pub command: String,
    /// Its array and task index (`sbatch --array=INDEX` reruns it there).
    pub array: Array,
    /// Its task index.
    pub index: usize,
}

/// What `collect` found.
#[derive(Debug, Clone, PartialEq)]
pub struct Collected {
    /// The rows of the runs that gave one, in plan order.
    pub rows: Vec<RunRow>,
    /// Packings and runs without a result.
    pub missing: Vec<Lacking>,
    /// Runs whose row is a failure (they are rows, as in a local run).
    pub failed: Vec<Lacking>,
    /// Records of another engine (in the summary with `accept_mixed`).
    pub stale: Vec<Stale>,
    /// The study's directory.
    pub dir: PathBuf,
}

fn read_text(path: &Path, dir: &Path) -> Result<String, StudyError> {
    std::fs::read_to_string(path).map_err(|e| StudyError::NotEmitted {
        dir: dir.display().to_string(),
        reason: format!("{} does not read ({e})", path.display()),
    })
}

fn parse_json<T: serde::de::DeserializeOwned>(path: &Path, dir: &Path) -> Result<T, StudyError> {
    serde_json::from_str(&read_text(path, dir)?).map_err(|e| StudyError::NotEmitted {
        dir: dir.display().to_string(),
        reason: format!("{} does not parse ({e})", path.display()),
    })
}

/// Checks every job of the study in `dir` and writes its report (rows.csv,
/// summary.json, summary.md, angles.svg, index.html) from the jobs'
/// records. Runs no job; the same records give the same bytes.
/// `accept_mixed`: summarize records of another engine too, saying so.
pub fn collect(dir: &Path, accept_mixed: bool) -> Result<Collected, StudyError> {
    let study = read_emitted(dir)?;
    let engine = fingerprint_in(&study.dir, false)?;
    let mut out = Collected {
        rows: Vec::new(),
        missing: Vec::new(),
        failed: Vec::new(),
        stale: Vec::new(),
        dir: study.dir.clone(),
    };
    let mut lacking_runs = Vec::new();
    // Each run's result by its directory, for the plan's order.
    let mut by_dir: HashMap<PathBuf, Done> = HashMap::new();
    for (k, (array, index, job)) in ordered(&study.jobs).into_iter().enumerate() {
        let command = job.command_line(&study.emitted.program);
        let line_note = line_note(&study.lines, k, &command);
        let task = TaskLog::read(&study.dir, array, index);
        let lack = |why: String| Lacking {
            label: job.label(),
            reason: match &line_note {
                Some(n) => format!("{why}; {n}; {}", task.describe()),
                None => format!("{why}; {}", task.describe()),
            },
            command: command.clone(),
            array,
            index,
        };
        match job {
            Job::Prepare { out: path, .. } => {
                if let Err(e) = crate::runs::start::read_checkpoint(path, None) {
                    out.missing.push(lack(format!(
                        "the packing does not read: {}",
                        crate::error_chain::describe(&e)
                    )));
                }
            }
            Job::Run(r) => match check_run(r, &line_note, &engine) {
                Ok((record, stale)) => {
                    let path = r.record.clone().unwrap_or_default();
                    if stale {
                        out.stale.push(Stale {
                            path: path.clone(),
                            engine: record.engine.clone(),
                            command: command.clone(),
                        });
                        if !accept_mixed {
                            continue;
                        }
                    }
                    let row = record.body.row.clone();
                    if !row.ok() {
                        out.failed.push(lack(did_not_run_through(&row)));
                    }
                    let wall_s = records::wall_of(&path);
                    by_dir.insert(r.dir.clone(), Done { record, wall_s });
                    out.rows.push(row);
                }
                Err(why) => {
                    lacking_runs.push(format!("{}: {why}", job.label()));
                    out.missing.push(lack(why));
                }
            },
        }
    }
    if !out.stale.is_empty() && !accept_mixed {
        return Err(StudyError::StaleRecords {
            list: describe_stale(&out.stale, &engine),
            hint: "each command above, on the cluster in its array's task; then collect again"
                .into(),
        });
    }
    write_report(&study, &by_dir, &lacking_runs, &engine)?;
    Ok(out)
}

/// An emitted study's files, read and checked against the directory.
struct Emitted {
    dir: PathBuf,
    emitted: EmittedStudy,
    paper: Option<StudyOptions>,
    sweep: Option<Sweep>,
    jobs: Vec<Job>,
    /// `jobs.txt`, one command a line.
    lines: Vec<String>,
}

/// Reads the study emitted into `dir`, refusing one emitted elsewhere (its
/// jobs write there).
fn read_emitted(dir: &Path) -> Result<Emitted, StudyError> {
    let dir = std::fs::canonicalize(dir).map_err(|e| StudyError::NotEmitted {
        dir: dir.display().to_string(),
        reason: format!("it does not open ({e})"),
    })?;
    let emitted: EmittedStudy = parse_json(&dir.join(STUDY_FILE), &dir)?;
    let (paper, sweep) = match &emitted.study {
        StudySpec::Paper(o) => {
            o.validate()?;
            (Some((**o).clone()), None)
        }
        StudySpec::Sweep(e) => (None, Some(e.sweep()?)),
    };
    let emitted_out = paper
        .as_ref()
        .map(|o| o.out.clone())
        .or(sweep.as_ref().map(|s| s.out.clone()))
        .unwrap_or_default();
    if emitted_out != dir {
        return Err(StudyError::NotEmitted {
            dir: dir.display().to_string(),
            reason: format!(
                "it was emitted as {} and its jobs write there; collect that directory, or emit the study again here",
                emitted_out.display()
            ),
        });
    }
    let jobs: Vec<Job> = parse_json(&dir.join("jobs.json"), &dir)?;
    let lines: Vec<String> = read_text(&dir.join("jobs.txt"), &dir)?
        .lines()
        .map(String::from)
        .collect();
    Ok(Emitted {
        dir,
        emitted,
        paper,
        sweep,
        jobs,
        lines,
    })
}

/// Why line `k` of `jobs.txt` is not `command`; `None` when it is. The
/// program may differ (a moved binary); the arguments must not.
fn line_note(lines: &[String], k: usize, command: &str) -> Option<String> {
    let args = |l: &str| l.split_once(' ').map(|(_, a)| a.to_string());
    match lines.get(k) {
        Some(l) if args(l) == args(command) => None,
        Some(_) => Some(format!(
            "jobs.txt line {} is not this job's command (edited?)",
            k + 1
        )),
        None => Some(format!("jobs.txt has no line {}", k + 1)),
    }
}

/// A run job's record, and whether another engine made it; `Err`: why
/// there is none to use.
fn check_run(
    r: &RunJob,
    line_note: &Option<String>,
    engine: &str,
) -> Result<(RunRecord, bool), String> {
    match (&r.record, line_note) {
        // Its output may not be this job's.
        (_, Some(n)) => Err(n.clone()),
        (None, None) => {
            Err("the job writes no record (emitted by an older slope-sim; emit again)".into())
        }
        (Some(path), None) => match RunKey::of(r) {
            Err(e) => Err(format!("its packing does not read: {e:#}")),
            Ok(key) => match records::look_up::<RunKey, RunResult>(path, &key, engine) {
                Found::Fresh(rec) => Ok((rec, false)),
                Found::Stale(rec) => Ok((rec, true)),
                Found::Absent(why) => Err(why),
            },
        },
    }
}

fn did_not_run_through(row: &RunRow) -> String {
    format!(
        "the run did not run through: {}{}",
        row.run_status,
        if row.problems.is_empty() {
            String::new()
        } else {
            format!("; {}", row.problems.join("; "))
        }
    )
}

/// The study's report from the results found, as a local run writes it.
fn write_report(
    study: &Emitted,
    by_dir: &HashMap<PathBuf, Done>,
    lacking_runs: &[String],
    engine: &str,
) -> Result<(), StudyError> {
    let runs: Vec<&RunJob> = study.jobs.iter().filter_map(Job::as_run).collect();
    let results: Vec<Option<Done>> = runs.iter().map(|r| by_dir.get(&r.dir).cloned()).collect();
    let prov = Provenance::of(
        runs.len(),
        results.iter().flatten().map(|d| d.record.engine.as_str()),
        engine,
    );
    match (&study.paper, &study.sweep) {
        (Some(o), _) => {
            let done: Vec<Done> = results.into_iter().flatten().collect();
            report::write(o, &done, lacking_runs, &prov, false)?;
        }
        (None, Some(s)) => {
            // The sweep's plan order is the manifest's.
            let order: Vec<Option<Done>> = s
                .plan()
                .iter()
                .filter_map(Job::as_run)
                .map(|r| by_dir.get(&r.dir).cloned())
                .collect();
            super::sweep_run::write_report(s, order, &prov)?;
        }
        (None, None) => {}
    }
    Ok(())
}

impl Collected {
    /// The report for the terminal: each lacking job with its rerun
    /// commands, then the `sbatch --array` lines that rerun them all.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        for x in &self.stale {
            s.push_str(&format!(
                "stale (another engine, accepted): {} (engine {})\n  rerun: {}\n",
                x.path.display(),
                x.engine,
                x.command
            ));
        }
        for (what, list) in [("missing", &self.missing), ("failed", &self.failed)] {
            for l in list.iter() {
                s.push_str(&format!(
                    "{what}: {}: {}\n  rerun: {}\n",
                    l.label, l.reason, l.command
                ));
            }
        }
        for a in [Array::Prepare, Array::Runs] {
            let idx: Vec<String> = self
                .missing
                .iter()
                .chain(&self.failed)
                .filter(|l| l.array == a)
                .map(|l| l.index.to_string())
                .collect();
            if !idx.is_empty() {
                s.push_str(&format!(
                    "rerun on the cluster: sbatch --array={} {}\n",
                    idx.join(","),
                    a.script(&self.dir).display()
                ));
            }
        }
        s
    }
}

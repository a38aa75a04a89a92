//! A study: conditions × packings × load positions, each run an independent
//! one-thread job, `jobs` at a time. The plan is written as a manifest
//! (`jobs.json`, and `jobs.txt` with one exact `slope-sim` command per job);
//! the local runner executes the same jobs, so a local and a scheduled study
//! cannot drift apart. Every finished job writes its record
//! ([`super::records`]); a job whose record is there is not run again, and
//! its packing is not prepared. Then every record is gathered into one
//! summary, the claims table and `index.html`.
//!
//! Layout of DIR (`--out`, the cache): `packings/seed-N.mcap`,
//! `runs/<condition>/seed-N/<P>/` (or `runs/<condition>/<P>/` for the one
//! packing of `--from`), `jobs.txt`, `jobs.json`, `index.html`, and the
//! summary (`rows.csv`, `summary.json`, `summary.md`, `angles.svg`); the
//! records dir (`--records`, default DIR) holds `rows/` and the summary.

use super::fingerprint::fingerprint_in;
use super::job::{run_job, run_prepare, Job, RunJob};
use super::options::StudyOptions;
use super::pool::{pool, Gate};
use super::records::{
    self, describe_stale, Done, Found, Provenance, RecordsOptions, RunKey, RunRecord, RunResult,
    Stale,
};
use super::report;
use super::row::RunRow;
use super::variant::{PackingSpec, Variant};
use super::StudyError;
use indicatif::ProgressBar;
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The study's jobs: the packings to prepare, then every run.
pub fn plan(o: &StudyOptions) -> Vec<Job> {
    let seeds: Vec<Option<u64>> = match &o.seeds {
        Some(s) => s.iter().copied().map(Some).collect(),
        None => vec![None],
    };
    let mut jobs = Vec::new();
    for s in &seeds {
        match (s, &o.from) {
            (Some(seed), _) => jobs.push(Job::Prepare {
                seed: *seed,
                out: o.packing(*s),
                packing: PackingSpec::default(),
            }),
            (None, None) => jobs.push(Job::Prepare {
                seed: 1,
                out: o.packing(None),
                packing: PackingSpec::default(),
            }),
            (None, Some(_)) => {}
        }
    }
    for &c in &o.conditions {
        for s in &seeds {
            for p in &o.positions {
                jobs.push(Job::Run(RunJob {
                    condition: c.name().into(),
                    seed: *s,
                    position: p.letter.clone(),
                    packing: o.packing(*s),
                    duration_s: o.duration,
                    frame_interval_s: o.frame_interval,
                    smooth_s: o.smooth,
                    dir: o.run_dir(c, *s, &p.letter),
                    variant: Variant::default(),
                    geometry: PackingSpec::default(),
                    record: Some(o.record_path(c, *s, &p.letter)),
                    e_curve: !o.ensemble(),
                }));
            }
        }
    }
    jobs
}

/// Writes the manifest: `jobs.json` and `jobs.txt` (one command per line).
pub fn write_manifest(dir: &Path, jobs: &[Job], program: &str) -> Result<(), StudyError> {
    let w = |name: &str, text: String| crate::files::write_text(dir.join(name), &text);
    w(
        "jobs.json",
        serde_json::to_string_pretty(jobs).unwrap_or_default() + "\n",
    )?;
    w(
        "jobs.txt",
        jobs.iter()
            .map(|j| j.command_line(program) + "\n")
            .collect(),
    )?;
    Ok(())
}

/// What a study did.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// Every run's row that has a record, in plan order.
    pub rows: Vec<RunRow>,
    /// Runs planned.
    pub planned: usize,
    /// Runs that ran now (the others had records).
    pub ran: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
    /// Whether the deadline left runs unstarted.
    pub deadline_reached: bool,
}

impl StudyReport {
    /// Rows that did not record to their end or whose stages failed.
    pub fn failures(&self) -> Vec<&RunRow> {
        self.rows.iter().filter(|r| !r.ok()).collect()
    }
}

fn bar(progress: bool, total: u64) -> ProgressBar {
    let b = crate::progress::bar(
        progress,
        total,
        "{spinner} study [{elapsed_precise}] {bar:30} {pos}/{len} runs {msg} ETA {eta}",
    );
    if progress {
        b.enable_steady_tick(Duration::from_millis(500));
    }
    b
}

/// Plans, runs what has no record, and writes the summary and report.
pub fn run_study(o: &StudyOptions, stop: &AtomicBool) -> Result<StudyReport, StudyError> {
    o.validate()?;
    let started = Instant::now();
    crate::files::create_dir(&o.out).map_err(StudyError::OutputDir)?;
    if let Some(p) = &o.from {
        crate::runs::start::read_checkpoint(p, None).map_err(|e| StudyError::Source {
            path: p.display().to_string(),
            source: e.into(),
        })?;
    }
    let engine = fingerprint_in(&o.out, o.progress)?;
    let jobs = plan(o);
    write_manifest(&o.out, &jobs, "slope-sim")?;
    let gate = Gate {
        stop,
        deadline: o.records.deadline.map(|d| started + d),
    };
    let ex = execute(
        &jobs,
        &Execution {
            n_jobs: o.jobs,
            progress: o.progress,
            gate: &gate,
            engine: &engine,
            records: &o.records,
        },
    )?;
    ex.refuse_stale(&engine, &o.records, &o.command)?;
    let interrupted = stop.load(Ordering::SeqCst);
    let prov = ex.provenance(&engine);
    report::write(o, &ex.done(), &ex.missing, &prov, interrupted)?;
    Ok(StudyReport {
        rows: ex.done().iter().map(|d| d.row().clone()).collect(),
        planned: ex.results.len(),
        ran: ex.ran,
        wall_s: started.elapsed().as_secs_f64(),
        interrupted,
        deadline_reached: ex.deadline_reached,
    })
}

/// How [`execute`] runs the jobs.
pub struct Execution<'a> {
    /// Jobs at once.
    pub n_jobs: usize,
    /// Progress bar and a line per job.
    pub progress: bool,
    /// Ctrl-C and the deadline.
    pub gate: &'a Gate<'a>,
    /// This binary's engine fingerprint.
    pub engine: &'a str,
    /// The records' options.
    pub records: &'a RecordsOptions,
}

/// What [`execute`] found and ran.
pub struct Executed {
    /// Each planned run's result in the jobs' order: `None` for a run
    /// without one, and for a stale record unless mixed engines are accepted.
    pub results: Vec<Option<Done>>,
    /// Runs that ran now (the others had records).
    pub ran: usize,
    /// The runs without a result, by label, with why.
    pub missing: Vec<String>,
    /// Records another engine made (in `results` only with `--accept-mixed`).
    pub stale: Vec<Stale>,
    /// Whether the deadline left runs unstarted.
    pub deadline_reached: bool,
}

impl Executed {
    /// The results there are, in plan order.
    pub fn done(&self) -> Vec<Done> {
        self.results.iter().flatten().cloned().collect()
    }

    /// The summary's provenance.
    pub fn provenance(&self, engine: &str) -> Provenance {
        Provenance::of(
            self.results.len(),
            self.results
                .iter()
                .flatten()
                .map(|d| d.record.engine.as_str()),
            engine,
        )
    }

    /// Refuses a summary that would mix engines, unless mixed engines are
    /// accepted: lists every stale record with the command that reruns it,
    /// and `command --rerun-stale`, which reruns them all.
    pub fn refuse_stale(
        &self,
        engine: &str,
        o: &RecordsOptions,
        command: &str,
    ) -> Result<(), StudyError> {
        if self.stale.is_empty() || o.accept_mixed {
            return Ok(());
        }
        Err(StudyError::StaleRecords {
            list: describe_stale(&self.stale, engine),
            hint: format!("each command above, or them all with `{command} --rerun-stale`"),
        })
    }
}

/// A run's state before the jobs run.
enum State {
    /// Its result is in (a fresh record, or a stale one that is kept).
    Have(Done),
    /// Its record is stale and not run again.
    Stale(Done),
    /// To run, with its key.
    Run(RunKey),
    /// Cannot run: why.
    Cannot(String),
}

fn done_of(path: &Path, record: RunRecord) -> Done {
    Done {
        record,
        wall_s: records::wall_of(path),
    }
}

/// Runs the jobs, `n_jobs` at a time: the packings of runs without a seed
/// first (their keys read them), then every run's record is looked up, then
/// the packings the runs to run need, then those runs. Each finished run
/// writes its record and wall time; a run Ctrl-C cut or that did not start
/// writes none.
pub fn execute(jobs: &[Job], x: &Execution) -> Result<Executed, StudyError> {
    let runs: Vec<&RunJob> = jobs.iter().filter_map(Job::as_run).collect();
    let pb = bar(x.progress, runs.len() as u64);
    // A line above the bar; on stderr when the bar is not drawn (no
    // terminal, e.g. a log file or a scheduler), nothing without progress.
    let say = |line: String| {
        if !x.progress {
        } else if pb.is_hidden() {
            eprintln!("{line}");
        } else {
            pb.println(line);
        }
    };
    let given: HashSet<&PathBuf> = runs
        .iter()
        .filter(|r| r.seed.is_none())
        .map(|r| &r.packing)
        .collect();
    prepare(jobs, &given, x, &pb, &say)?;
    let states: Vec<State> = runs.iter().map(|j| state_of(j, x, &say)).collect();
    let needed: HashSet<&PathBuf> = runs
        .iter()
        .zip(&states)
        .filter(|(_, s)| matches!(s, State::Run(_)))
        .map(|(r, _)| &r.packing)
        .collect();
    prepare(jobs, &needed, x, &pb, &say)?;
    let (outcome, ran) = run_pending(&runs, &states, x, &pb, &say)?;
    Ok(gather(&runs, states, outcome, ran, x))
}

/// A run's state from its record: fresh, stale (kept or run again), absent
/// or unreadable (run again), or without a key (its packing does not read).
fn state_of(j: &RunJob, x: &Execution, say: &(dyn Fn(String) + Sync)) -> State {
    let key = match RunKey::of(j) {
        Ok(k) => k,
        Err(e) => return State::Cannot(format!("its packing does not read: {e:#}")),
    };
    let Some(path) = &j.record else {
        return State::Run(key);
    };
    match records::look_up::<RunKey, RunResult>(path, &key, x.engine) {
        Found::Fresh(r) => State::Have(done_of(path, r)),
        Found::Stale(r) if x.records.rerun_stale => {
            say(format!(
                "{}: its record is of engine {}; running again",
                Job::Run(j.clone()).label(),
                r.engine
            ));
            State::Run(key)
        }
        Found::Stale(r) => State::Stale(done_of(path, r)),
        Found::Absent(why) => {
            if why != "no record" {
                say(format!(
                    "{}: {why}; running again",
                    Job::Run(j.clone()).label()
                ));
            }
            State::Run(key)
        }
    }
}

/// Each run's outcome slot: `None` until it ran (and still `None` for a run
/// the gate left unstarted).
type Outcomes = Vec<Mutex<Option<Result<Done, String>>>>;

/// Runs the runs in state [`State::Run`], each writing its record as it
/// ends; their outcomes by run index, and how many gave a result.
fn run_pending(
    runs: &[&RunJob],
    states: &[State],
    x: &Execution,
    pb: &ProgressBar,
    say: &(dyn Fn(String) + Sync),
) -> Result<(Outcomes, usize), StudyError> {
    let to_run: Vec<usize> = (0..runs.len())
        .filter(|&k| matches!(states[k], State::Run(_)))
        .collect();
    pb.inc((runs.len() - to_run.len()) as u64);
    let outcome: Outcomes = runs.iter().map(|_| Mutex::new(None)).collect();
    let ran = AtomicUsize::new(0);
    let write_errors: Mutex<Vec<StudyError>> = Mutex::new(Vec::new());
    pool(to_run.len(), x.n_jobs, x.gate, &|i| {
        let k = to_run[i];
        let j = runs[k];
        let State::Run(key) = &states[k] else { return };
        let label = Job::Run(j.clone()).label();
        pb.set_message(label.clone());
        let t = Instant::now();
        let result = match run_job(j, x.gate.stop) {
            Ok(r) if records::is_result(&r) => {
                ran.fetch_add(1, Ordering::SeqCst);
                let rec = records::run_record(j, key.clone(), x.engine, r);
                let wall_s = t.elapsed().as_secs_f64();
                if let Some(path) = &j.record {
                    if let Err(e) = records::write(path, &rec, wall_s) {
                        write_errors
                            .lock()
                            .unwrap_or_else(|e| e.into_inner())
                            .push(e);
                    }
                }
                say(line(&label, &rec.body.row, wall_s));
                Ok(Done {
                    record: rec,
                    wall_s: Some(wall_s),
                })
            }
            Ok(r) => Err(format!("not run ({})", r.run_status)),
            Err(e) => {
                say(format!("{label}: did not start: {e:#}"));
                Err(format!("did not start: {e:#}"))
            }
        };
        if let Ok(mut slot) = outcome[k].lock() {
            *slot = Some(result);
        }
        pb.inc(1);
    });
    pb.finish_and_clear();
    if let Some(e) = write_errors
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .into_iter()
        .next()
    {
        return Err(e);
    }
    Ok((outcome, ran.into_inner()))
}

/// Each run's result from its state and outcome, with the runs lacking one
/// (and why) and the stale records.
fn gather(
    runs: &[&RunJob],
    states: Vec<State>,
    outcome: Outcomes,
    ran: usize,
    x: &Execution,
) -> Executed {
    let left = x.gate.reason();
    let mut ex = Executed {
        results: Vec::with_capacity(runs.len()),
        ran,
        missing: Vec::new(),
        stale: Vec::new(),
        deadline_reached: false,
    };
    for ((j, state), slot) in runs.iter().zip(states).zip(outcome) {
        let label = Job::Run((*j).clone()).label();
        let result = match state {
            State::Have(d) => Some(d),
            State::Stale(d) => {
                ex.stale.push(Stale {
                    path: j.record.clone().unwrap_or_default(),
                    engine: d.record.engine.clone(),
                    command: Job::Run((*j).clone()).command_line("slope-sim"),
                });
                x.records.accept_mixed.then_some(d)
            }
            State::Cannot(why) => {
                ex.missing.push(format!("{label}: {why}"));
                None
            }
            State::Run(_) => match slot.into_inner().ok().flatten() {
                Some(Ok(d)) => Some(d),
                Some(Err(why)) => {
                    ex.missing.push(format!("{label}: {why}"));
                    None
                }
                None => {
                    ex.deadline_reached |= left == "deadline";
                    ex.missing.push(format!("{label}: not run ({left})"));
                    None
                }
            },
        };
        ex.results.push(result);
    }
    ex
}

/// A finished run's line above the progress bar.
fn line(label: &str, r: &RunRow, wall_s: f64) -> String {
    format!(
        "{label}: {} | {} | {}{} | {wall_s:.0} s",
        r.run_status,
        r.class.as_deref().unwrap_or("n/a"),
        r.angle_deg.map_or("no face slip".into(), |a| format!(
            "{a:.1}° at {:.3} s",
            r.formed_s.unwrap_or(0.0)
        )),
        if r.problems.is_empty() {
            String::new()
        } else {
            format!(" | {}", r.problems.join("; "))
        },
    )
}

/// Prepares the packings of `jobs` whose output is in `which`, unless one
/// is there (every run of a seed needs its packing).
fn prepare(
    jobs: &[Job],
    which: &HashSet<&PathBuf>,
    x: &Execution,
    pb: &ProgressBar,
    say: &(dyn Fn(String) + Sync),
) -> Result<(), StudyError> {
    let prepares: Vec<(u64, &PathBuf, &PackingSpec)> = jobs
        .iter()
        .filter_map(|j| match j {
            Job::Prepare { seed, out, packing } if which.contains(out) => {
                Some((*seed, out, packing))
            }
            _ => None,
        })
        .collect();
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    pool(prepares.len(), x.n_jobs, x.gate, &|k| {
        let (seed, out, packing) = prepares[k];
        let t = Instant::now();
        match run_prepare(seed, out, packing) {
            Ok(()) => say(format!(
                "packing of seed {seed} ready ({:.0} s)",
                t.elapsed().as_secs_f64()
            )),
            Err(e) => errors
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(format!("seed {seed}: {e:#}")),
        }
    });
    match errors
        .into_inner()
        .unwrap_or_else(|e| e.into_inner())
        .first()
    {
        Some(e) => {
            pb.finish_and_clear();
            Err(StudyError::Prepare {
                source: e.clone().into(),
            })
        }
        None => Ok(()),
    }
}

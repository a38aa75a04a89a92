//! A study: conditions × packings × load positions, each run an independent
//! one-thread job, `jobs` at a time. The plan is written as a manifest
//! (`jobs.json`, and `jobs.txt` with one exact `slope-sim` command per job);
//! the local runner executes the same jobs, so a local and a scheduled study
//! cannot drift apart. A job whose row is written and whose log opens is not
//! run again. Then every row is collected into one summary, the claims
//! table and `index.html`.
//!
//! Layout of DIR: `packings/seed-N.mcap`, `runs/<condition>/seed-N/<P>/`
//! (or `runs/<condition>/<P>/` for the one packing of `--from`),
//! `rows.csv`, `summary.json`, `summary.md`, `angles.svg`, `index.html`.

use super::job::{note_wall_s, run_job, run_prepare, Job, RunJob};
use super::options::StudyOptions;
use super::report;
use super::row::RunRow;
use super::variant::{PackingSpec, Variant};
use super::StudyError;
use indicatif::{ProgressBar, ProgressStyle};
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
                }));
            }
        }
    }
    jobs
}

/// Writes the manifest: `jobs.json` and `jobs.txt` (one command per line).
pub fn write_manifest(dir: &Path, jobs: &[Job], program: &str) -> Result<(), StudyError> {
    let w = |name: &str, text: String| {
        let path = dir.join(name);
        std::fs::write(&path, text).map_err(|source| StudyError::Write {
            path: path.display().to_string(),
            source,
        })
    };
    w(
        "jobs.json",
        serde_json::to_string_pretty(jobs).unwrap_or_default() + "\n",
    )?;
    w(
        "jobs.txt",
        jobs.iter()
            .map(|j| j.command_line(program) + "\n")
            .collect(),
    )
}

/// What a study did.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// Every run's row, in plan order.
    pub rows: Vec<RunRow>,
    /// Runs that ran now (the others were finished before).
    pub ran: usize,
    /// Wall time, s.
    pub wall_s: f64,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
}

impl StudyReport {
    /// Rows that did not record to their end or whose stages failed.
    pub fn failures(&self) -> Vec<&RunRow> {
        self.rows.iter().filter(|r| !r.ok()).collect()
    }
}

fn bar(progress: bool, total: u64) -> ProgressBar {
    if !progress {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} study [{elapsed_precise}] {bar:30} {pos}/{len} jobs {msg} ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.enable_steady_tick(Duration::from_millis(500));
    b
}

/// Runs `f` on items `0..n`, `jobs` at a time, until `stop`.
fn pool(n: usize, jobs: usize, stop: &AtomicBool, f: &(dyn Fn(usize) + Sync)) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(n) {
            s.spawn(|| loop {
                if stop.load(Ordering::SeqCst) {
                    break;
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= n {
                    break;
                }
                f(k);
            });
        }
    });
}

/// Plans, runs what is not finished, and writes the summary and report.
pub fn run_study(o: &StudyOptions, stop: &AtomicBool) -> Result<StudyReport, StudyError> {
    o.validate()?;
    let started = Instant::now();
    std::fs::create_dir_all(&o.out).map_err(|source| StudyError::OutputDir {
        path: o.out.display().to_string(),
        source,
    })?;
    if let Some(p) = &o.from {
        crate::runs::start::read_checkpoint(p, None).map_err(|e| StudyError::Source {
            path: p.display().to_string(),
            source: e.into(),
        })?;
    }
    let jobs = plan(o);
    write_manifest(&o.out, &jobs, "slope-sim")?;
    let Executed { rows, ran, missing } = execute(&jobs, o.jobs, o.progress, stop)?;
    let interrupted = stop.load(Ordering::SeqCst);
    let wall_s = started.elapsed().as_secs_f64();
    report::write(o, &rows, &missing, interrupted)?;
    Ok(StudyReport {
        rows,
        ran,
        wall_s,
        interrupted,
    })
}

/// What [`execute`] ran.
pub struct Executed {
    /// Every run's row, in the jobs' order.
    pub rows: Vec<RunRow>,
    /// Runs that ran now (the others were finished before).
    pub ran: usize,
    /// The runs without a row (interrupted), by label.
    pub missing: Vec<String>,
}

/// Runs the jobs, `n_jobs` at a time: the packings first (every run of a
/// seed needs its packing), then every run that is not finished.
pub fn execute(
    jobs: &[Job],
    n_jobs: usize,
    progress: bool,
    stop: &AtomicBool,
) -> Result<Executed, StudyError> {
    let pb = bar(progress, jobs.len() as u64);
    // A line above the bar; on stderr when the bar is not drawn (no
    // terminal, e.g. a log file or a scheduler), nothing without progress.
    let say = |line: String| {
        if !progress {
        } else if pb.is_hidden() {
            eprintln!("{line}");
        } else {
            pb.println(line);
        }
    };
    // Packings first: every run of a seed needs its packing.
    let prepares: Vec<(u64, PathBuf, PackingSpec)> = jobs
        .iter()
        .filter_map(|j| match j {
            Job::Prepare { seed, out, packing } => Some((*seed, out.clone(), packing.clone())),
            Job::Run(_) => None,
        })
        .collect();
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    pool(prepares.len(), n_jobs, stop, &|k| {
        let (seed, out, packing) = &prepares[k];
        let t = Instant::now();
        match run_prepare(*seed, out, packing) {
            Ok(()) => say(format!(
                "packing of seed {seed} ready ({:.0} s)",
                t.elapsed().as_secs_f64()
            )),
            Err(e) => errors
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(format!("seed {seed}: {e:#}")),
        }
        pb.inc(1);
    });
    if let Some(e) = errors.lock().unwrap_or_else(|e| e.into_inner()).first() {
        pb.finish_and_clear();
        return Err(StudyError::Prepare {
            source: e.clone().into(),
        });
    }
    let runs: Vec<&RunJob> = jobs.iter().filter_map(Job::as_run).collect();
    let rows: Vec<Mutex<Option<RunRow>>> = runs.iter().map(|_| Mutex::new(None)).collect();
    let ran = AtomicUsize::new(0);
    pool(runs.len(), n_jobs, stop, &|k| {
        let j = runs[k];
        let label = Job::Run(j.clone()).label();
        let row = match j.finished_row() {
            Some(r) => Some(r),
            None => {
                pb.set_message(label.clone());
                let t = Instant::now();
                match run_job(j, stop) {
                    Ok(r) => {
                        ran.fetch_add(1, Ordering::SeqCst);
                        note_wall_s(j, t.elapsed().as_secs_f64());
                        say(format!(
                            "{label}: {} | {} | {}{} | {:.0} s",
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
                            t.elapsed().as_secs_f64()
                        ));
                        Some(r)
                    }
                    Err(e) => {
                        say(format!("{label}: did not start: {e:#}"));
                        let mut r =
                            RunRow::new(&j.condition, j.seed, &j.position, 0.0, j.duration_s);
                        r.run_status = format!("failed: {e:#}");
                        Some(r)
                    }
                }
            }
        };
        if let Ok(mut slot) = rows[k].lock() {
            *slot = row;
        }
        pb.inc(1);
    });
    pb.finish_and_clear();
    let mut missing = Vec::new();
    let rows: Vec<RunRow> = rows
        .into_iter()
        .zip(&runs)
        .filter_map(|(m, j)| {
            let row = m.into_inner().ok().flatten();
            if row.is_none() {
                missing.push(format!(
                    "{}: not run (interrupted)",
                    Job::Run((*j).clone()).label()
                ));
            }
            row
        })
        .collect();
    Ok(Executed {
        rows,
        ran: ran.into_inner(),
        missing,
    })
}

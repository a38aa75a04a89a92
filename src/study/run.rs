//! The orchestration of a study: prepare once (or reuse a packed log), record
//! every load position one after the other (each record has the machine to
//! itself), run the kinematics and the analysis on each log, and write the
//! report. Everything is called in-process; one progress bar spans the whole
//! study, measured in simulated time recorded.
//!
//! A position whose recording fails (the watchdog, a blow-up) or whose
//! kinematics or analysis fails does not stop the study: its row says what
//! happened and what was found, the other positions still run, and
//! [`StudyReport::failures`] lists it so the command exits non-zero.

use super::error::{Cause, StudyError};
use super::figures::{self, Curve};
use super::html::{self, Figure, Link, Page, Section};
use super::table::{self, Row};
use crate::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use crate::cli_sim::{self, PrepareArgs, SourceArgs};
use crate::kinematics::cli::KinematicsArgs;
use crate::presets::paper;
use crate::record::{McapOptions, McapSink, RunOutcome, Sink, CODE_VERSION};
use crate::run::{self, RecordPlan};
use crate::sim::WorldOptions;
use indicatif::{ProgressBar, ProgressStyle};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// Times of the velocity and speed figures, as fractions of the duration
/// (the paper's Fig. 2: 0.2, 0.6, 0.8 and 1 s of a 1 s run).
pub const FIGURE_FRACTIONS: [f64; 4] = [0.2, 0.6, 0.8, 1.0];

/// Times of the barcode and network figures, as fractions of the duration
/// (the paper's Fig. 6–8: 0.2, 0.6 and 1 s).
pub const BARCODE_FRACTIONS: [f64; 3] = [0.2, 0.6, 1.0];

/// A load position of the paper.
#[derive(Debug, Clone, PartialEq)]
pub struct Position {
    /// Letter, `A`–`D`.
    pub letter: String,
    /// Plate centre, m.
    pub x_m: f64,
}

/// The valid letters with their x, for error messages.
fn valid_positions() -> String {
    paper::LOAD_POSITIONS
        .iter()
        .map(|(l, x)| format!("{l} (x = {:.1} mm)", x * 1e3))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parses `--positions`: comma-separated letters of the paper's load
/// positions, case-insensitive, each at most once, in the order given.
pub fn parse_positions(text: &str) -> Result<Vec<Position>, StudyError> {
    let mut out: Vec<Position> = Vec::new();
    for item in text.split(',').map(str::trim) {
        let found = paper::LOAD_POSITIONS
            .iter()
            .find(|(l, _)| l.eq_ignore_ascii_case(item));
        let Some((l, x)) = found else {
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

/// What a study runs.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// The positions, in order.
    pub positions: Vec<Position>,
    /// Simulated loading time per position, s.
    pub duration: f64,
    /// Time between recorded frames, s.
    pub frame_interval: f64,
    /// A packed log (`slope-sim prepare`) to start from; `None`: prepare
    /// into `out/packed.mcap` first.
    pub from: Option<PathBuf>,
    /// Output directory.
    pub out: PathBuf,
    /// Threads of each recording's force loops.
    pub threads: usize,
    /// Positions recorded at once (each on `threads` threads).
    pub jobs: usize,
    /// Moving-average window of E's y-velocity, s (`None`: raw frames).
    pub smooth: Option<f64>,
    /// Analyse every Nth frame.
    pub every: usize,
    /// Show the progress bar on stderr.
    pub progress: bool,
    /// The command line, shown on the page.
    pub command: String,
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
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(bad(
                "--duration",
                self.duration,
                "must be a positive time, e.g. 1s or 20ms",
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
        Ok(())
    }
}

/// What a study did.
#[derive(Debug, Clone)]
pub struct StudyReport {
    /// One row per position, in order.
    pub rows: Vec<Row>,
    /// Files of the report (index.html, summary.csv, summary.md, study.json, figures).
    pub files: Vec<PathBuf>,
    /// Wall time of the whole study, s.
    pub wall_s: f64,
    /// Wall time of each stage, (label, s).
    pub stages: Vec<(String, f64)>,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
}

impl StudyReport {
    /// Rows whose recording did not complete or whose stages failed.
    pub fn failures(&self) -> Vec<&Row> {
        self.rows
            .iter()
            .filter(|r| r.run_status != "complete" || !r.problems.is_empty())
            .collect()
    }
}

fn io_dir(path: &Path) -> impl Fn(std::io::Error) -> StudyError + '_ {
    move |source| StudyError::OutputDir {
        path: path.display().to_string(),
        source,
    }
}

fn write_file(path: &Path, text: &str) -> Result<PathBuf, StudyError> {
    std::fs::write(path, text).map_err(|source| StudyError::Write {
        path: path.display().to_string(),
        source,
    })?;
    Ok(path.to_path_buf())
}

/// `path` relative to `base`, with `/` separators (for links in the page).
fn relative(base: &Path, path: &Path) -> String {
    let p = path.strip_prefix(base).unwrap_or(path);
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// The last component of `path`, as text.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// Creates `dir` and proves it writable, before minutes of simulation.
fn prepare_out_dir(dir: &Path) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(io_dir(dir))?;
    let probe = dir.join(".study-write-test");
    std::fs::write(&probe, b"").map_err(io_dir(dir))?;
    std::fs::remove_file(&probe).map_err(io_dir(dir))?;
    Ok(())
}

fn bar(progress: bool, total: u64) -> ProgressBar {
    if !progress {
        return ProgressBar::hidden();
    }
    let b = ProgressBar::new(total);
    b.set_style(
        ProgressStyle::with_template(
            "{spinner} study [{elapsed_precise}] {bar:30} {percent:>3}% {msg} ETA {eta}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b.enable_steady_tick(Duration::from_millis(200));
    b
}

/// A line above the bar; on stderr when the bar is not drawn (no terminal,
/// e.g. a CI log), nothing with `progress` off.
fn say(progress: bool, pb: &ProgressBar, line: String) {
    if !progress {
    } else if pb.is_hidden() {
        eprintln!("{line}");
    } else {
        pb.println(line);
    }
}

/// Caption of a kinematics figure by its file name.
fn kinematics_caption(name: &str) -> String {
    let stem = name.trim_end_matches(".svg");
    if let Some(t) = stem.strip_prefix("velocity_") {
        format!("Velocity vectors at {t} (paper Fig. 2)")
    } else if let Some(t) = stem.strip_prefix("speed_") {
        format!("Speed at {t} (paper Fig. 3)")
    } else if let Some(m) = stem.strip_prefix("monitor_") {
        format!("Mean y-velocity of monitoring point {m} (paper Fig. 4)")
    } else {
        match stem {
            "plate_force" => "Plate force against displacement".into(),
            "bonds_broken_time" => "Broken bonds over time".into(),
            "bonds_broken_map" => "Where bonds broke, with the slip line".into(),
            other => other.replace('_', " "),
        }
    }
}

/// Caption of an analysis figure by its file name.
fn analysis_caption(name: &str) -> String {
    let stem = name.trim_end_matches(".svg");
    let ms = |s: &str| s.trim_end_matches("ms").trim_start_matches('0').to_string();
    if let Some(t) = stem.strip_prefix("barcode_") {
        format!("Barcode at {} ms (paper Fig. 6–8)", ms(t))
    } else if let Some(t) = stem.strip_prefix("network_") {
        format!("Force-chain network at {} ms (paper Fig. 5)", ms(t))
    } else {
        match stem {
            "betti" => "Betti curves over time and ε".into(),
            "indicators" => "Indicators over time, with the early-warning trigger".into(),
            other => other.replace('_', " "),
        }
    }
}

/// Where a position's outputs go and what they hold.
struct PositionOutput {
    section: Section,
    curve: Option<Curve>,
    stage_s: [f64; 3],
}

/// Runs the study (see the module doc). `stop` (Ctrl-C) ends the current
/// recording early, skips the remaining positions and still writes the report.
pub fn run_study(opts: &StudyOptions, stop: &AtomicBool) -> Result<StudyReport, StudyError> {
    opts.validate()?;
    let started = Instant::now();
    let out = opts.out.as_path();
    prepare_out_dir(out)?;
    let mut stages: Vec<(String, f64)> = Vec::new();

    let n = opts.positions.len() as u64;
    let per_us = (opts.duration * 1e6).round().max(1.0) as u64;
    let pb = bar(opts.progress, n * per_us);

    // The packed slope every position starts from.
    let (packed, source_note) = match &opts.from {
        Some(p) => {
            cli_sim::read_checkpoint(p, None).map_err(|e| StudyError::Source {
                path: p.display().to_string(),
                source: Cause::from(e),
            })?;
            (p.clone(), format!("{} (given with --from)", p.display()))
        }
        None => {
            pb.set_message("preparing the paper's slope (rain, settle, carve, bond)");
            let t = Instant::now();
            let packed = out.join("packed.mcap");
            let args = PrepareArgs {
                preset: "paper".into(),
                out: packed.clone(),
                threads: 2,
                seed: 1,
                crest_x: None,
                quiet: true,
            };
            pb.suspend(|| cli_sim::prepare(&args))
                .map_err(|e| StudyError::Prepare {
                    source: Cause::from(e),
                })?;
            let s = t.elapsed().as_secs_f64();
            stages.push(("prepare".into(), s));
            (
                packed,
                format!("packed.mcap, prepared by this study in {s:.1} s"),
            )
        }
    };

    let mut rows: Vec<Row> = opts
        .positions
        .iter()
        .map(|p| Row::new(&p.letter, p.x_m))
        .collect();
    let mut outputs: Vec<PositionOutput> = Vec::new();
    let mut interrupted = false;
    // Positions run `jobs` at a time, each taking the next one in order; a
    // log does not depend on what runs beside it. Results are kept in order.
    let progress = Progress {
        pb: &pb,
        done_us: (0..n).map(|_| AtomicU64::new(0)).collect(),
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    let results: Vec<std::sync::Mutex<Option<PositionResult>>> =
        (0..n).map(|_| std::sync::Mutex::new(None)).collect();
    std::thread::scope(|scope| {
        for _ in 0..opts.jobs.max(1).min(n as usize) {
            scope.spawn(|| loop {
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= n as usize || stop.load(Ordering::SeqCst) {
                    break;
                }
                let pos = &opts.positions[k];
                let label = format!("{} ({}/{})", pos.letter, k + 1, n);
                let mut row = Row::new(&pos.letter, pos.x_m);
                let o = run_position(opts, &packed, pos, &mut row, &progress, k, &label, stop);
                if let Ok(o) = &o {
                    say(
                        opts.progress,
                        &pb,
                        format!(
                        "{}: {} | slip {} | warning {} | record {:.1} s, kinematics {:.1} s, analyze {:.1} s",
                        pos.letter,
                        row.run_status,
                        row.cells()[1],
                        row.cells()[5],
                        o.stage_s[0],
                        o.stage_s[1],
                        o.stage_s[2]
                    ),
                    );
                }
                if let Ok(mut slot) = results[k].lock() {
                    *slot = Some((row, o));
                }
            });
        }
    });
    for (k, slot) in results.into_iter().enumerate() {
        let Some((row, o)) = slot.into_inner().ok().flatten() else {
            // Not run: Ctrl-C came first.
            interrupted = true;
            break;
        };
        let o = o?;
        let pos = &opts.positions[k];
        for (name, s) in ["record", "kinematics", "analyze"].iter().zip(o.stage_s) {
            stages.push((format!("{} {name}", pos.letter), s));
        }
        rows[k] = row;
        outputs.push(o);
        if rows[k].run_status.starts_with("interrupted") {
            interrupted = true;
            break;
        }
    }
    pb.set_message("writing the report");

    // The report.
    let mut files = Vec::new();
    let curves: Vec<Curve> = outputs.iter().filter_map(|o| o.curve.clone()).collect();
    let mut overview = Vec::new();
    if !curves.is_empty() {
        files.push(write_file(
            &out.join("E_velocity.svg"),
            &figures::e_velocity_svg("E", &curves),
        )?);
        overview.push(Figure {
            path: "E_velocity.svg".into(),
            caption: "Mean y-velocity of E at every position, with the upward and downward peaks (paper Fig. 4)"
                .into(),
        });
    }
    files.push(write_file(&out.join("summary.csv"), &table::to_csv(&rows))?);
    files.push(write_file(
        &out.join("summary.md"),
        &table::to_markdown(&rows),
    )?);
    let wall_s = started.elapsed().as_secs_f64();
    let study_json = json!({
        "study": "paper",
        "command": opts.command,
        "source": relative(out, &packed),
        "duration_s": opts.duration,
        "frame_interval_s": opts.frame_interval,
        "threads": opts.threads,
        "jobs": opts.jobs,
        "code_version": CODE_VERSION,
        "wall_s": wall_s,
        "stages_s": stages.iter().map(|(l, s)| json!({"stage": l, "wall_s": s})).collect::<Vec<_>>(),
        "interrupted": interrupted,
        "rows": rows,
    });
    files.push(write_file(
        &out.join("study.json"),
        &(serde_json::to_string_pretty(&study_json).unwrap_or_default() + "\n"),
    )?);
    let stage_text = stages
        .iter()
        .map(|(l, s)| format!("{l} {s:.1} s"))
        .collect::<Vec<_>>()
        .join(", ");
    let mut meta = vec![
        ("command".to_string(), opts.command.clone()),
        ("start state".into(), source_note),
        (
            "loading".into(),
            format!(
                "{} s per position, plate at {:.3} m/s down until {} s, frames every {} ms, {} thread(s) per recording, {} position(s) at once",
                opts.duration,
                paper::PLATE_SPEED,
                paper::PLATE_STOP,
                opts.frame_interval * 1e3,
                opts.threads,
                opts.jobs
            ),
        ),
        ("code version".into(), CODE_VERSION.to_string()),
        (
            "wall time".into(),
            format!("{wall_s:.1} s in all; {stage_text}"),
        ),
    ];
    if interrupted {
        meta.push((
            "interrupted".into(),
            "Ctrl-C stopped the study; the positions after the stop were not run".into(),
        ));
    }
    let page = Page {
        title: "slope: the paper's load positions A–D (Zhang et al.)".into(),
        meta,
        rows: &rows,
        overview,
        links: vec![
            Link {
                path: "summary.csv".into(),
                label: "summary.csv".into(),
            },
            Link {
                path: "summary.md".into(),
                label: "summary.md".into(),
            },
            Link {
                path: "study.json".into(),
                label: "study.json".into(),
            },
        ],
        sections: outputs.iter().map(|o| o.section.clone()).collect(),
    };
    files.push(write_file(
        &out.join("index.html"),
        &html::index_html(&page),
    )?);
    pb.finish_and_clear();
    Ok(StudyReport {
        rows,
        files,
        wall_s,
        stages,
        interrupted,
    })
}

/// A position's row and what it produced (or why it stopped the study).
type PositionResult = (Row, Result<PositionOutput, StudyError>);

/// The study's progress bar over positions that may run side by side: each
/// position reports its own simulated microseconds, the bar shows the sum.
struct Progress<'a> {
    pb: &'a ProgressBar,
    done_us: Vec<AtomicU64>,
}

impl Progress<'_> {
    fn set(&self, k: usize, us: u64) {
        self.done_us[k].store(us, Ordering::Relaxed);
        self.pb
            .set_position(self.done_us.iter().map(|d| d.load(Ordering::Relaxed)).sum());
    }
}

/// Records, then analyses, one position into `out/<letter>/`.
#[allow(clippy::too_many_arguments)]
fn run_position(
    opts: &StudyOptions,
    packed: &Path,
    pos: &Position,
    row: &mut Row,
    progress: &Progress,
    k: usize,
    label: &str,
    stop: &AtomicBool,
) -> Result<PositionOutput, StudyError> {
    let pb = progress.pb;
    let out = opts.out.as_path();
    let dir = out.join(&pos.letter);
    std::fs::create_dir_all(&dir).map_err(io_dir(&dir))?;
    let log = dir.join("run.mcap");
    let mut section = Section {
        row: opts
            .positions
            .iter()
            .position(|p| p.letter == pos.letter)
            .unwrap_or(0),
        figures: vec![],
        links: vec![],
    };
    let mut stage_s = [0.0; 3];

    // Record.
    pb.set_message(format!("{label}: recording"));
    let t = Instant::now();
    let recorded = record_position(opts, packed, pos, &log, progress, k, label, stop);
    stage_s[0] = t.elapsed().as_secs_f64();
    progress.set(k, (opts.duration * 1e6).round() as u64);
    match recorded {
        Ok(RunOutcome::Complete) => row.run_status = "complete".into(),
        Ok(RunOutcome::Interrupted) => {
            row.run_status = "interrupted (Ctrl-C)".into();
            return Ok(PositionOutput {
                section,
                curve: None,
                stage_s,
            });
        }
        Ok(other) => row.run_status = other.as_str().to_string(),
        Err(e) => row.run_status = format!("failed: {}", crate::error_chain::describe(&e)),
    }
    if !log.exists() {
        row.problems.push("no log was written".into());
        return Ok(PositionOutput {
            section,
            curve: None,
            stage_s,
        });
    }
    section.links.push(Link {
        path: relative(out, &log),
        label: "run.mcap".into(),
    });

    // Kinematics.
    pb.set_message(format!("{label}: kinematics"));
    let t = Instant::now();
    let kin_dir = dir.join("kinematics");
    // Figure times count from the first frame (a --from log may start its
    // loading clock later than 0) and stop at the last one, which can fall a
    // step short of the end time, so "1.0 of the duration" shows the last frame.
    let (first_frame, last_frame) = crate::replay::Log::open(&log)
        .and_then(|l| l.frame_times(crate::record::Topic::Particles))
        .ok()
        .and_then(|t| Some((*t.first()?, *t.last()?)))
        .map_or((0.0, opts.duration), |(a, b)| {
            (crate::record::ns_to_time(a), crate::record::ns_to_time(b))
        });
    let at = |f: &f64| (first_frame + f * opts.duration).min(last_frame);
    let kargs = KinematicsArgs {
        log: log.clone(),
        times: FIGURE_FRACTIONS.iter().map(at).collect(),
        out: kin_dir.clone(),
        monitor: None,
        smooth: opts.smooth,
        quiet: true,
    };
    let mut curve = None;
    match crate::kinematics::cli::run(&kargs) {
        Ok(rep) => {
            row.fill_kinematics(&rep.json);
            // Two requested times can land on frames with the same file name
            // (names keep 3 decimals): list each file once.
            let mut seen = std::collections::HashSet::new();
            for f in rep.files.iter().filter(|f| seen.insert(f.as_str())) {
                let path = relative(out, &kin_dir.join(f));
                if f.ends_with(".svg") {
                    section.figures.push(Figure {
                        path,
                        caption: format!("{}: {}", pos.letter, kinematics_caption(f)),
                    });
                } else {
                    section.links.push(Link {
                        path,
                        label: format!("kinematics/{f}"),
                    });
                }
            }
            if let Some(name) = rep.json["monitor"]["name"].as_str() {
                if let Ok(text) =
                    std::fs::read_to_string(kin_dir.join(format!("monitor_{name}.csv")))
                {
                    curve = Some(Curve {
                        position: pos.letter.clone(),
                        points: figures::read_monitor_csv(&text),
                        up: row.e_up,
                        down: row.e_down,
                    });
                }
            }
        }
        Err(e) => row.problems.push(format!("kinematics failed: {e}")),
    }
    stage_s[1] = t.elapsed().as_secs_f64();

    // Force-chain topology and the early warning.
    pb.set_message(format!("{label}: analyze"));
    let t = Instant::now();
    let an_dir = dir.join("analysis");
    let aopts = AnalyzeOptions {
        window: WindowSpec::Range(0.0, 1e9),
        every: opts.every.max(1),
        out: an_dir.clone(),
        plot_times: Some(BARCODE_FRACTIONS.iter().map(at).collect()),
        progress: false,
        ..AnalyzeOptions::default()
    };
    match analyze(&log, &aopts) {
        Ok(rep) => {
            row.fill_warning(&rep.warning);
            let mut svgs: Vec<&PathBuf> = rep
                .files
                .iter()
                .filter(|f| f.extension().is_some_and(|e| e == "svg"))
                .collect();
            // Network and barcode of a time side by side, then the series.
            svgs.sort_by_key(|p| {
                let name = file_name(p);
                let rank = if name.starts_with("network_") || name.starts_with("barcode_") {
                    0
                } else {
                    1
                };
                let time = name.split('_').nth(1).unwrap_or("").to_string();
                (rank, time, !name.starts_with("network_"))
            });
            for f in svgs {
                let name = file_name(f);
                section.figures.push(Figure {
                    path: relative(out, f),
                    caption: format!("{}: {}", pos.letter, analysis_caption(&name)),
                });
            }
            for f in rep
                .files
                .iter()
                .filter(|f| f.extension().is_some_and(|e| e != "svg"))
            {
                let name = file_name(f);
                section.links.push(Link {
                    path: relative(out, f),
                    label: format!("analysis/{name}"),
                });
            }
        }
        Err(e) => row.problems.push(format!("analysis failed: {e}")),
    }
    stage_s[2] = t.elapsed().as_secs_f64();
    Ok(PositionOutput {
        section,
        curve,
        stage_s,
    })
}

/// Records one position from the packed log into `log`.
#[allow(clippy::too_many_arguments)]
fn record_position(
    opts: &StudyOptions,
    packed: &Path,
    pos: &Position,
    log: &Path,
    progress: &Progress,
    k: usize,
    label: &str,
    stop: &AtomicBool,
) -> anyhow::Result<RunOutcome> {
    let pb = progress.pb;
    let src = SourceArgs {
        scene: None,
        preset: None,
        from: Some(packed.to_path_buf()),
        at: None,
    };
    let wopts = WorldOptions {
        threads: opts.threads,
        ..WorldOptions::default()
    };
    let mut w = cli_sim::start_world(&src, Some(&pos.letter), Some(opts.duration), wopts, false)?;
    let t0 = w.time;
    let end_time = t0 + opts.duration;
    let mut sink = McapSink::create(log, McapOptions::default())?;
    let plan = RecordPlan {
        end_time,
        frame_interval: opts.frame_interval,
        checkpoint_every: None,
        progress: false,
    };
    let mut last = Instant::now();
    let mut on_progress = |w: &crate::sim::World| {
        if last.elapsed() > Duration::from_millis(100) {
            last = Instant::now();
            progress.set(k, ((w.time - t0) * 1e6).round().max(0.0) as u64);
            pb.set_message(format!(
                "{label}: recording t = {:.4} / {:.4} s",
                w.time, end_time
            ));
        }
    };
    let r = run::record_with_progress(
        &mut w,
        &mut sink as &mut dyn Sink,
        &plan,
        stop,
        &mut on_progress,
    )?;
    Ok(r.outcome)
}

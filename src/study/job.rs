//! The jobs a study is made of: preparing a packing, and one run (a packing
//! loaded at one position in one condition, recorded, read, and reduced to
//! its row). Each job is independent, runs on one thread, and is the same
//! whether the local runner executes it or a scheduler does through
//! `slope-sim study job …` ([`Job::argv`] renders that command, and the
//! command parses back to the same job).

use super::h1_place;
use super::row::RunRow;
use super::variant::{PackingSpec, Variant};
use crate::analysis::filtration::{self, FiltrationOptions};
use crate::analysis::indicators::H1_CUT;
use crate::analysis::levels::levels;
use crate::analysis::network::{self, NetworkOptions, NodeRule, RegionFrame};
use crate::analysis::region::Region;
use crate::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use crate::config::RawScene;
use crate::kinematics::pipeline::{self, KinematicsOptions};
use crate::presets::paper::{self, Condition};
use crate::record::{McapOptions, RunOutcome, Topic};
use crate::replay::{Frame, Log, Window};
use crate::runs::recording::{record_run, Hooks, RecordingOptions, Start};
use crate::runs::start::{RunSetup, Source};
use crate::sim::timestep::TimeStepLimits;
use crate::sim::WorldOptions;
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Times of the velocity and speed figures, as fractions of the duration
/// (the paper's Fig. 2: 0.2, 0.6, 0.8 and 1 s of a 1 s run).
pub const FIGURE_FRACTIONS: [f64; 4] = [0.2, 0.6, 0.8, 1.0];

/// Times of the barcode and network figures, as fractions of the duration
/// (the paper's Fig. 6–8: 0.2, 0.6 and 1 s).
pub const BARCODE_FRACTIONS: [f64; 3] = [0.2, 0.6, 1.0];

/// The time of the paper's Fig. 6 barcode ("three levels"), s.
pub const LEVELS_AT_S: f64 = 0.2;

/// Frames every 0.25 ms for the first 10 ms of a run: the `soil` condition
/// starts to fail within a few ms of the plate's contact, and the early
/// warning needs five frames of baseline before that.
pub const DENSE_START: (f64, f64) = (0.25e-3, 10e-3);

/// The topics a run records: what its readings read.
pub const RUN_TOPICS: &str = "particles,contacts,plate,stats,events";

/// One job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // a study plans hundreds of jobs, not millions
pub enum Job {
    /// Prepare the packing of a rain seed into `out`.
    Prepare {
        /// Rain seed.
        seed: u64,
        /// The packed log to write.
        out: PathBuf,
        /// Its geometry, where it is not the paper scene's.
        #[serde(default, skip_serializing_if = "PackingSpec::is_default")]
        packing: PackingSpec,
    },
    /// One run.
    Run(RunJob),
}

/// A packing loaded at one position in one condition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunJob {
    /// `literal` or `soil`.
    pub condition: String,
    /// Rain seed of the packing (`None`: a packing given with `--from`).
    pub seed: Option<u64>,
    /// Load position, `A`–`D`.
    pub position: String,
    /// The packed log it starts from.
    pub packing: PathBuf,
    /// Simulated loading time, s.
    pub duration_s: f64,
    /// Time between frames, s.
    pub frame_interval_s: f64,
    /// Moving average of E's peaks, s.
    pub smooth_s: f64,
    /// The run's directory: `run.mcap`, `kinematics/`, `analysis/`, `row.json`.
    pub dir: PathBuf,
    /// Changes to the condition's model and loading (a sweep's level).
    #[serde(default, skip_serializing_if = "Variant::is_default")]
    pub variant: Variant,
    /// The geometry of the seed's packing, where it is not the paper scene's
    /// (part of the job's key: its packing is not run again from the path).
    #[serde(default, skip_serializing_if = "PackingSpec::is_default")]
    pub geometry: PackingSpec,
    /// The record the job writes when it finishes (`super::records`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<PathBuf>,
    /// Keep E's velocity curve in the record (a study of one packing draws it).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub e_curve: bool,
}

fn secs(s: f64) -> String {
    format!("{s}s")
}

impl Job {
    /// The `slope-sim` arguments that run this job (without the program name).
    pub fn argv(&self) -> Vec<String> {
        match self {
            Job::Prepare { seed, out, packing } => {
                let mut v: Vec<String> = vec![
                    "prepare".into(),
                    "--threads".into(),
                    "1".into(),
                    "--seed".into(),
                    seed.to_string(),
                    "--out".into(),
                    out.display().to_string(),
                ];
                v.extend(packing.prepare_flags());
                v.push("-q".into());
                v
            }
            Job::Run(r) => {
                let mut v = vec![
                    "study".into(),
                    "job".into(),
                    "--condition".into(),
                    r.condition.clone(),
                    "--position".into(),
                    r.position.clone(),
                    "--packing".into(),
                    r.packing.display().to_string(),
                    "--duration".into(),
                    secs(r.duration_s),
                    "--frame-interval".into(),
                    secs(r.frame_interval_s),
                    "--smooth".into(),
                    secs(r.smooth_s),
                    "--dir".into(),
                    r.dir.display().to_string(),
                ];
                if let Some(s) = r.seed {
                    v.extend(["--seed".into(), s.to_string()]);
                }
                if !r.variant.is_default() {
                    v.extend([
                        "--variant".into(),
                        serde_json::to_string(&r.variant).unwrap_or_default(),
                    ]);
                }
                if !r.geometry.is_default() {
                    v.extend([
                        "--geometry".into(),
                        serde_json::to_string(&r.geometry).unwrap_or_default(),
                    ]);
                }
                if let Some(p) = &r.record {
                    v.extend(["--record".into(), p.display().to_string()]);
                }
                if r.e_curve {
                    v.push("--e-curve".into());
                }
                v
            }
        }
    }

    /// The command line, with arguments quoted where a shell needs it.
    pub fn command_line(&self, program: &str) -> String {
        std::iter::once(program.to_string())
            .chain(self.argv().iter().map(|a| shell_quote(a)))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The run, if this is one.
    pub fn as_run(&self) -> Option<&RunJob> {
        match self {
            Job::Run(r) => Some(r),
            Job::Prepare { .. } => None,
        }
    }

    /// A label for progress lines.
    pub fn label(&self) -> String {
        match self {
            Job::Prepare { seed, .. } => format!("packing {seed}"),
            Job::Run(r) => format!(
                "{} {}{}",
                r.condition,
                r.seed.map_or("packing ".into(), |s| format!("seed {s} ")),
                r.position
            ),
        }
    }
}

/// `a` as one shell word: as it is when that is safe, else in single quotes.
pub fn shell_quote(a: &str) -> String {
    if !a.is_empty()
        && a.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=+,".contains(c))
    {
        a.to_string()
    } else {
        format!("'{}'", a.replace('\'', "'\\''"))
    }
}

impl RunJob {
    /// The run's log.
    pub fn log(&self) -> PathBuf {
        self.dir.join("run.mcap")
    }

    /// The run's row.
    pub fn row_path(&self) -> PathBuf {
        self.dir.join("row.json")
    }

    fn condition(&self) -> anyhow::Result<Condition> {
        Condition::parse(&self.condition).map_err(anyhow::Error::msg)
    }

    fn x_m(&self) -> anyhow::Result<f64> {
        paper::load_position(&self.position).with_context(|| {
            format!(
                "`{}` is not a load position; use A, B, C or D",
                self.position
            )
        })
    }
}

/// Records the run's log; the limits it ran with.
fn record(j: &RunJob, stop: &AtomicBool) -> anyhow::Result<(RunOutcome, TimeStepLimits)> {
    let src = Source {
        scene: None,
        preset: None,
        from: Some(j.packing.clone()),
        at: None,
    };
    j.variant.check().map_err(anyhow::Error::msg)?;
    let edit = |raw: &mut RawScene| j.variant.edit_model(raw);
    let setup = RunSetup {
        duration_s: Some(j.duration_s),
        frame_interval_s: Some(j.frame_interval_s),
        ..j.variant.setup(j.condition()?, j.x_m()?, &edit)
    };
    let recorded = record_run(
        RecordingOptions {
            start: Start::Source(&src, setup),
            world: WorldOptions {
                threads: 1,
                ..WorldOptions::default()
            },
            until: None,
            dense_start: (j.frame_interval_s > DENSE_START.0).then_some(DENSE_START),
            checkpoint_every: None,
            out: j.log(),
            log: McapOptions {
                topics: RUN_TOPICS.parse().map_err(anyhow::Error::msg)?,
                ..McapOptions::default()
            },
            progress: false,
            phase_timing: false,
        },
        Hooks::default(),
        stop,
    )?;
    Ok((recorded.report.outcome, recorded.world.limits))
}

/// The frame nearest `at` (if the run reaches it), with the slope-top
/// region and its material members (the region's grains in the first
/// frame), as the study's analysis reads it.
fn frame_near(log: &Log, at: f64) -> anyhow::Result<Option<(Frame, Vec<bool>, Region)>> {
    let times = log.frame_times(Topic::Particles)?;
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Ok(None);
    };
    let ns = crate::record::time_to_ns(at).unwrap_or(u64::MAX);
    if ns > last + (last - first) / times.len().max(1) as u64 {
        return Ok(None);
    }
    let near = *times
        .iter()
        .min_by_key(|t| t.abs_diff(ns))
        .unwrap_or(&first);
    let region = Region::resolve("slope-top", log.scene())?;
    let first_frame = log
        .frames(Window::ALL)?
        .next()
        .transpose()?
        .context("the log has no frames")?;
    let members = network::members_of(&first_frame.particles, &region);
    let frame = log
        .frames(Window {
            start_ns: near,
            end_ns: near + 1,
        })?
        .next()
        .transpose()?
        .context("a frame the readings ask for is missing")?;
    Ok(Some((frame, members, region)))
}

/// The slope-top network of `frame` with `nodes`.
fn slope_top_network(
    log: &Log,
    frame: &Frame,
    members: &[bool],
    region: &Region,
    nodes: NodeRule,
) -> network::Network {
    let o = NetworkOptions {
        nodes,
        members: Some(members.to_vec()),
        ..NetworkOptions::space(region.clone())
    };
    network::build(frame, &log.scene().radius, &o)
}

/// H0 levels of the frame nearest `at` (if the run reaches it) under both node rules.
fn h0_levels(log: &Log, at: f64) -> anyhow::Result<(Option<usize>, Option<usize>)> {
    let Some((frame, members, region)) = frame_near(log, at)? else {
        return Ok((None, None));
    };
    let count = |nodes: NodeRule| -> anyhow::Result<usize> {
        let net = slope_top_network(log, &frame, &members, &region, nodes);
        let bars = filtration::barcode(&net, &FiltrationOptions::default())?;
        let deaths: Vec<f64> = bars
            .dims
            .first()
            .map_or(vec![], |d| d.iter().map(|b| b.death).collect());
        Ok(levels(&deaths).len())
    };
    Ok((Some(count(NodeRule::All)?), Some(count(NodeRule::Loaded)?)))
}

/// Rule 7b's reading at the analysed frame nearest the slip's formation:
/// the H1 bars dying beyond ε = 1.5 (their count), their birth edges' mean
/// distance to the traced boundary and that of as many random edges of the
/// analysed network, d. `None` without a formation or a traced boundary.
fn h1_place(
    log: &Log,
    analysis: &Path,
    kinematics: &serde_json::Value,
) -> anyhow::Result<Option<H1Place>> {
    let m = &kinematics["mechanism"];
    let (Some(formed), Some(trace), Some(d_m)) = (
        m["formed_at_s"].as_f64(),
        m["at_formation"]["trace"].as_array(),
        m["at_formation"]["d_m"].as_f64(),
    ) else {
        return Ok(None);
    };
    let boundary_mm: Vec<[f64; 2]> = trace
        .iter()
        .filter_map(|p| Some([p[0].as_f64()? * 1e3, p[1].as_f64()? * 1e3]))
        .collect();
    let bars = crate::analysis::places::read(analysis)?;
    let Some(at) = bars
        .frames
        .iter()
        .min_by(|a, b| (a.time - formed).abs().total_cmp(&(b.time - formed).abs()))
    else {
        return Ok(None);
    };
    let beyond: Vec<[f64; 2]> = at
        .h1_bars
        .iter()
        .flatten()
        .filter(|b| b.bar.death.is_some_and(|d| d > H1_CUT))
        .map(|b| b.birth_midpoint_mm)
        .collect();
    let Some((frame, members, region)) = frame_near(log, at.time)? else {
        return Ok(None);
    };
    let net = slope_top_network(log, &frame, &members, &region, NodeRule::Loaded);
    let edges_mm: Vec<[f64; 2]> = net
        .edges
        .iter()
        .map(|&(u, v, _)| {
            let (a, b) = (net.pos[u as usize], net.pos[v as usize]);
            [0.5e3 * (a[0] + b[0]), 0.5e3 * (a[1] + b[1])]
        })
        .collect();
    let seed = (formed * 1e9) as u64;
    Ok(Some(H1Place {
        bars: beyond.len(),
        mean_d: h1_place::bars_against_random(&beyond, &edges_mm, &boundary_mm, d_m * 1e3, seed),
    }))
}

/// Rule 7b's reading at one frame: how many bars, and (when there are
/// enough network edges to compare) their mean distance to the boundary
/// and that of as many random edges, d.
struct H1Place {
    bars: usize,
    mean_d: Option<(f64, f64)>,
}

/// Runs one job: records its log (a study skips a job whose record is
/// there, [`super::records`]; this records again), reads the
/// kinematics and the topology, and writes `row.json`. A stage that fails is
/// noted in the row; the row is always written.
pub fn run_job(j: &RunJob, stop: &AtomicBool) -> anyhow::Result<RunRow> {
    let x_m = j.x_m()?;
    j.condition()?;
    std::fs::create_dir_all(&j.dir)
        .with_context(|| format!("cannot create {}", j.dir.display()))?;
    let mut row = RunRow::new(&j.condition, j.seed, &j.position, x_m, j.duration_s);
    row.commit = crate::build_info::GIT_COMMIT.to_string();
    match record(j, stop) {
        Ok((outcome, limits)) => {
            row.run_status = match outcome {
                RunOutcome::Complete => "complete".into(),
                RunOutcome::Failed(why) => format!("failed: {why}"),
                o => o.as_str().to_string(),
            };
            row.fill_limits(&limits);
        }
        Err(e) => row.run_status = format!("failed: {}", crate::error_chain::describe(&e)),
    }
    let log_path = j.log();
    let log = match Log::open(&log_path) {
        Ok(l) => Some(l),
        Err(e) => {
            row.problems.push(format!("the log does not open: {e}"));
            None
        }
    };
    if let Some(log) = &log {
        let (t0, t1) = log
            .frame_times(Topic::Particles)
            .ok()
            .and_then(|t| Some((*t.first()?, *t.last()?)))
            .map_or((0.0, j.duration_s), |(a, b)| {
                (crate::record::ns_to_time(a), crate::record::ns_to_time(b))
            });
        let at = |f: &f64| (t0 + f * j.duration_s).min(t1);
        let ko = KinematicsOptions {
            times: FIGURE_FRACTIONS.iter().map(at).collect(),
            smooth: Some(j.smooth_s),
            ..KinematicsOptions::new(&log_path, j.dir.join("kinematics"))
        };
        let kinematics = match pipeline::run(&ko) {
            Ok(rep) => {
                row.fill_kinematics(&rep.json);
                Some(rep.json)
            }
            Err(e) => {
                row.problems.push(format!("kinematics failed: {e}"));
                None
            }
        };
        let ao = AnalyzeOptions {
            window: WindowSpec::Range(0.0, 1e9),
            out: j.dir.join("analysis"),
            plot_times: Some(BARCODE_FRACTIONS.iter().map(at).collect()),
            distances: false,
            region_frame: RegionFrame::Material,
            nodes: NodeRule::Loaded,
            ..AnalyzeOptions::default()
        };
        match analyze(&log_path, &ao) {
            Ok(rep) => {
                let w = &rep.warning;
                row.failure_onset_s = w.onset.time_s;
                row.baseline_frames = Some(w.baseline_frames);
                row.warning_s = w.trigger_time;
                row.warning_indicators = w.fired.clone();
                row.warning_note = w.note.clone();
                let beyond = |t: f64| {
                    rep.series
                        .iter()
                        .min_by(|a, b| (a.time - t).abs().total_cmp(&(b.time - t).abs()))
                        .and_then(|i| i.dims.get(1))
                        .map(|d| d.death_gt_cut)
                };
                row.h1_beyond_preload = rep
                    .series
                    .first()
                    .and_then(|i| i.dims.get(1))
                    .map(|d| d.death_gt_cut);
                row.h1_beyond_at_formation = row.formed_s.and_then(beyond);
                row.h1_beyond_5ms = on_grid(t0, t1, crate::study::claims::H1_GRID_S)
                    .filter_map(beyond)
                    .collect();
            }
            Err(e) => row.problems.push(format!("analysis failed: {e}")),
        }
        if let Some(k) = &kinematics {
            match h1_place(log, &j.dir.join("analysis"), k) {
                Ok(Some(place)) => {
                    row.h1_place_n = Some(place.bars);
                    (row.h1_place_mean_d, row.h1_place_random_mean_d) = place.mean_d.unzip();
                }
                Ok(None) => {}
                Err(e) => row.problems.push(format!("H1 place failed: {e:#}")),
            }
        }
        match h0_levels(log, t0 + LEVELS_AT_S) {
            Ok((all, loaded)) => {
                row.h0_levels_all = all;
                row.h0_levels_loaded = loaded;
            }
            Err(e) => row.problems.push(format!("H0 levels failed: {e:#}")),
        }
    }
    row.update_lead();
    let text = serde_json::to_string_pretty(&row)? + "\n";
    std::fs::write(j.row_path(), text)
        .with_context(|| format!("cannot write {}", j.row_path().display()))?;
    Ok(row)
}

/// The times t0, t0 + step, ... up to t1 (within half a step), s.
fn on_grid(t0: f64, t1: f64, step: f64) -> impl Iterator<Item = f64> {
    let n = ((t1 - t0) / step + 0.5).floor().max(0.0) as usize;
    (0..=n).map(move |k| t0 + k as f64 * step)
}

/// Runs a prepare job (one thread), unless a readable packing is there.
pub fn run_prepare(seed: u64, out: &Path, packing: &PackingSpec) -> anyhow::Result<()> {
    crate::runs::packed::ensure(out, seed, packing.geometry())
}

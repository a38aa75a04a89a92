//! The single-trajectory speed–accuracy study (`slope-sim study trajectory`): the same load case
//! run with one knob changed at a time (dt fraction, normal law, skin, frame
//! interval, threads), each scored by its wall time and by the error of what
//! users look at against the finest run: E's y-velocity curve and the plate
//! force curve (relative L2), the bond breaks (count and time shift), the
//! slip angle, and the bottleneck distance of the slope-top H1 barcode at the
//! last frame. Writes `accuracy.csv`, `accuracy.md` and `pareto.svg`.
//!
//! Velocity Verlet is the only integrator, so the integrator knob has one
//! value; the table says so rather than inventing a second one.

pub mod metrics;
pub mod report;
pub mod variant;

use crate::analysis::filtration::{self, FiltrationOptions};
use crate::analysis::network::{self, ForceThreshold, Links, NetworkOptions, NodeRule};
use crate::analysis::region::Region;
use crate::kinematics::pipeline::{self, KinematicsOptions};
use crate::presets::paper;
use crate::record::{McapOptions, Topic};
use crate::replay::{Log, Window};
use crate::runs::recording::{record_run, Hooks, RecordingOptions, Start};
use crate::runs::start::{RunSetup, Source};
use crate::sim::WorldOptions;
use crate::units::parse_time;
use anyhow::Context;
use metrics::Curve;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use variant::{Defaults, Variant};

/// What the study runs (`slope-sim study trajectory`); `duration` and
/// `smooth` are times as written (`30ms`), checked when the study starts.
#[derive(Debug, Clone)]
pub struct AccuracyOptions {
    /// Packed slope to load (from `slope-sim prepare`).
    pub from: PathBuf,
    /// Plate centre x, m.
    pub load_x_m: f64,
    /// Simulated time of each run.
    pub duration: String,
    /// dt fraction of the reference run (the finest step).
    pub finest: f64,
    /// Output directory (runs, table, figure).
    pub out: PathBuf,
    /// Only these variants (names as in the table, e.g. dt-0.05,dt-0.4,threads-2).
    pub only: Vec<String>,
    /// Moving average applied to E's y-velocity before it is compared (the
    /// paper's Fig. 4 curves are smooth; raw 1 ms samples of a mean over ~10
    /// grains carry bond-break spikes whose 50 µs shifts dominate a pointwise
    /// error). The raw error is reported too.
    pub smooth: String,
    /// Reuse the logs already in OUT/runs (their recorded wall time and
    /// outcome) instead of running again: rescoring costs seconds.
    pub reuse: bool,
    /// No progress output.
    pub quiet: bool,
}

/// What one run gave.
#[derive(Debug, Clone, Default)]
pub struct Measured {
    /// Wall time of the simulation, s.
    pub wall_s: f64,
    /// The time step the run took, s (from its log).
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// "complete" or the reason it stopped.
    pub outcome: String,
    /// E's mean y-velocity, m/s.
    pub monitor_vy: Curve,
    /// The same, smoothed (`--smooth`), m/s.
    pub monitor_vy_smooth: Curve,
    /// Plate force y, N.
    pub plate_force: Curve,
    /// Bond break times, s.
    pub breaks: Vec<f64>,
    /// Slip angle, degrees (None: no slip surface).
    pub slip_deg: Option<f64>,
    /// Slope-top H1 bars at the last frame.
    pub h1: Vec<crate::topo::Bar>,
    /// Time of that frame, s.
    pub last_frame_s: f64,
    /// Force-weighted mean normal force of the particle-particle contacts at
    /// the last frame (sum f^2 / sum f), N: the load-bearing contacts' scale.
    pub mean_force_n: f64,
}

/// One table row: a run and its errors against the reference.
#[derive(Debug, Clone)]
pub struct Row {
    /// The variant.
    pub variant: Variant,
    /// Its measurements.
    pub m: Measured,
    /// Relative L2 error of E's smoothed y-velocity.
    pub err_monitor: Option<f64>,
    /// Relative L2 error of E's raw y-velocity samples.
    pub err_monitor_raw: Option<f64>,
    /// Relative L2 error of the plate force.
    pub err_plate: Option<f64>,
    /// The same, over the reference's frames before its first bond break:
    /// the elastic loading, before the failure sequence (sensitive to the
    /// last bit, docs/accuracy.md) can branch.
    pub err_plate_pre_break: Option<f64>,
    /// Mean shift of the break times, s.
    pub break_shift_s: Option<f64>,
    /// |slip angle - reference|, degrees.
    pub err_slip_deg: Option<f64>,
    /// Bottleneck distance of the H1 barcode to the reference's.
    pub h1_bottleneck: f64,
}

/// Run the study.
pub fn run(a: &AccuracyOptions) -> anyhow::Result<Vec<Row>> {
    let duration = parse_time(&a.duration).map_err(|e| anyhow::anyhow!("--duration: {e}"))?;
    let smooth = parse_time(&a.smooth).map_err(|e| anyhow::anyhow!("--smooth: {e}"))?;
    if !(a.finest > 0.0 && a.finest <= 1.0) {
        anyhow::bail!(
            "--finest {} must be in (0, 1] (a fraction of the critical step)",
            a.finest
        );
    }
    std::fs::create_dir_all(a.out.join("runs"))
        .with_context(|| format!("cannot create {}", a.out.display()))?;
    let defaults = Defaults::default();
    let mut plan = variant::default_plan(a.finest);
    if !a.only.is_empty() {
        let known: Vec<String> = plan.iter().map(|v| v.name()).collect();
        for n in &a.only {
            if !known.contains(n) {
                anyhow::bail!("--only: unknown variant `{n}`; known: {}", known.join(", "));
            }
        }
        let reference = plan[0].name();
        plan.retain(|v| v.name() == reference || a.only.contains(&v.name()));
    }
    let total = plan.len();
    let mut rows: Vec<Row> = Vec::with_capacity(total);
    let mut reference: Option<Measured> = None;
    for (k, mut v) in plan.into_iter().enumerate() {
        if let (Variant::Hooke(stiffness), Some(r)) = (&mut v, &reference) {
            let e_star = hertz_e_star(a)?;
            *stiffness = crate::sim::contact::kernels::hertz_secant_stiffness(
                e_star,
                0.5 * paper::RADIUS,
                r.mean_force_n,
            );
        }
        if !a.quiet {
            eprintln!("[{}/{}] {} = {}", k + 1, total, v.knob(), v.value());
        }
        let m = run_one(a, &v, &defaults, duration, smooth)?;
        if !a.quiet {
            eprintln!(
                "      {:.1} s wall, {} steps, {}",
                m.wall_s, m.steps, m.outcome
            );
        }
        let row = match &reference {
            None => {
                reference = Some(m.clone());
                score(v, m, None)
            }
            Some(r) => score(v, m, Some(r)),
        };
        rows.push(row);
    }
    report::write(&a.out, a, &rows)?;
    Ok(rows)
}

/// E* of the soil-soil contact of the packed slope, Pa.
fn hertz_e_star(a: &AccuracyOptions) -> anyhow::Result<f64> {
    let ck = crate::runs::start::read_checkpoint(&a.from, None)?;
    let raw = crate::config::parse_toml(&ck.scene_toml, &a.from.display().to_string())?;
    let materials = raw.resolved_materials()?;
    let soil = materials
        .first()
        .ok_or_else(|| anyhow::anyhow!("{}: the scene has no materials", a.from.display()))?;
    Ok(soil.e_star_with(soil))
}

fn source(a: &AccuracyOptions) -> Source {
    Source {
        scene: None,
        preset: None,
        from: Some(a.from.clone()),
        at: None,
    }
}

/// Record one variant (or reuse its log) and read back what the study compares.
fn run_one(
    a: &AccuracyOptions,
    v: &Variant,
    d: &Defaults,
    duration: f64,
    smooth: f64,
) -> anyhow::Result<Measured> {
    let log_path = a.out.join("runs").join(format!("{}.mcap", v.name()));
    let kin_dir = a.out.join("runs").join(v.name());
    if a.reuse && log_path.exists() {
        let log = Log::open(&log_path)?;
        let st = log.run_status().cloned().unwrap_or_default();
        let mut m = read_back(&log_path, &kin_dir, smooth)?;
        m.wall_s = st
            .get("wall_time_s")
            .and_then(|s| s.parse().ok())
            .unwrap_or(f64::NAN);
        m.steps = st.get("steps").and_then(|s| s.parse().ok()).unwrap_or(0);
        m.outcome = match st.get("status").map(String::as_str) {
            Some("complete") => "complete".into(),
            Some(other) => format!(
                "stopped: {}",
                st.get("error").map(String::as_str).unwrap_or(other)
            ),
            None => "unknown (no run status)".into(),
        };
        return Ok(m);
    }
    let dd = *d;
    let vv = v.clone();
    let edit = move |raw: &mut crate::config::RawScene| vv.edit_scene(raw, &dd);
    let src = source(a);
    let t0 = std::time::Instant::now();
    let recorded = record_run(
        RecordingOptions {
            start: Start::Source(
                &src,
                RunSetup {
                    load_x_m: Some(a.load_x_m),
                    condition: paper::Condition::Literal,
                    dt_fraction: Some(v.dt_fraction(d)),
                    duration_s: Some(duration),
                    frame_interval_s: Some(v.frame_interval(d)),
                    model_edit: Some(&edit),
                    ..RunSetup::default()
                },
            ),
            world: WorldOptions {
                threads: v.threads(d),
                ..WorldOptions::default()
            },
            until: None,
            dense_start: None,
            checkpoint_every: None,
            out: log_path.clone(),
            log: McapOptions::default(),
            progress: false,
            phase_timing: false,
        },
        Hooks::default(),
        &AtomicBool::new(false),
    )?;
    // A failed run's log is finished up to the failure; score what it holds.
    let steps = recorded.report.steps;
    let outcome = match &recorded.error {
        None => "complete".to_string(),
        Some(e) => format!("stopped: {}", crate::error_chain::describe(e)),
    };
    let wall_s = t0.elapsed().as_secs_f64();
    let mut m = read_back(&log_path, &kin_dir, smooth)?;
    m.wall_s = wall_s;
    m.steps = steps;
    m.outcome = outcome;
    Ok(m)
}

fn read_csv(path: &Path, cols: &[&str]) -> anyhow::Result<Vec<Vec<f64>>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let idx: Vec<usize> = cols
        .iter()
        .map(|c| {
            header
                .iter()
                .position(|h| h == c)
                .with_context(|| format!("{} has no column `{c}`", path.display()))
        })
        .collect::<anyhow::Result<_>>()?;
    Ok(lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            idx.iter()
                .map(|&i| f.get(i).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN))
                .collect()
        })
        .collect())
}

/// The curves, breaks and slip from `slope-topo kinematics`, and the H1 barcode.
fn read_back(log_path: &Path, kin_dir: &Path, smooth: f64) -> anyhow::Result<Measured> {
    let k = pipeline::run(&KinematicsOptions {
        times: vec![],
        monitor: None,
        smooth: Some(smooth),
        progress: false,
        ..KinematicsOptions::new(log_path, kin_dir)
    })?;
    let curve = |file: &str, col: &str| -> anyhow::Result<Curve> {
        Ok(read_csv(&kin_dir.join(file), &["time_s", col])?
            .into_iter()
            .filter(|r| r[0].is_finite() && r[1].is_finite())
            .map(|r| (r[0], r[1]))
            .collect())
    };
    let monitor_vy = curve("monitor_E.csv", "tagged_vy_m_s")?;
    let monitor_vy_smooth = curve("monitor_E.csv", "tagged_vy_smoothed_m_s")?;
    let plate_force = curve("plate.csv", "force_y_n")?;
    let mut breaks: Vec<f64> = read_csv(&kin_dir.join("bonds_broken.csv"), &["time_s"])?
        .into_iter()
        .map(|r| r[0])
        .collect();
    breaks.sort_by(f64::total_cmp);
    // The study's angle: the slip's chord when it forms.
    let slip_deg = k.json["mechanism"]["at_formation"]["angle_deg"].as_f64();

    let log = Log::open(log_path)?;
    let times = log.frame_times(Topic::Particles)?;
    let last = *times.last().context("the run recorded no frame")?;
    let frame = log
        .frames(Window {
            start_ns: last,
            end_ns: last + 1,
        })?
        .next()
        .context("the last frame is missing")??;
    let scene = log.scene();
    let dt_s = scene.dt;
    let region = Region::resolve("slope-top", scene)?;
    let net = network::build(
        &frame,
        &scene.radius,
        &NetworkOptions {
            region,
            links: Links::Contacts,
            threshold: ForceThreshold::None,
            nodes: NodeRule::Loaded,
            members: None,
        },
    );
    let bars = filtration::barcode(&net, &FiltrationOptions::default())?;
    Ok(Measured {
        monitor_vy,
        monitor_vy_smooth,
        plate_force,
        breaks,
        slip_deg,
        h1: bars.dims.get(1).cloned().unwrap_or_default(),
        last_frame_s: frame.time,
        mean_force_n: force_weighted_mean(&frame),
        dt_s,
        ..Measured::default()
    })
}

/// sum f^2 / sum f over the compressive particle-particle contacts: the plain
/// mean is dominated by the many grains that carry only their weight, while
/// the plate curve is set by the chains that carry the load.
fn force_weighted_mean(frame: &crate::replay::Frame) -> f64 {
    let links = network::links(frame.contacts.as_ref(), None, Links::Contacts);
    let (s1, s2) = links
        .iter()
        .fold((0.0, 0.0), |(a, b), l| (a + l.2, b + l.2 * l.2));
    if s1 > 0.0 {
        s2 / s1
    } else {
        0.0
    }
}

/// Errors of a run against the reference; a run that stopped early gets none
/// (its few frames would compare as spuriously good).
fn score(variant: Variant, m: Measured, r: Option<&Measured>) -> Row {
    if m.outcome != "complete" {
        return Row {
            err_monitor: None,
            err_monitor_raw: None,
            err_plate: None,
            err_plate_pre_break: None,
            break_shift_s: None,
            err_slip_deg: None,
            h1_bottleneck: f64::NAN,
            variant,
            m,
        };
    }
    let own;
    let r = match r {
        Some(r) => r,
        None => {
            own = m.clone();
            &own
        }
    };
    Row {
        err_monitor: metrics::relative_l2(&m.monitor_vy_smooth, &r.monitor_vy_smooth),
        err_monitor_raw: metrics::relative_l2(&m.monitor_vy, &r.monitor_vy),
        err_plate: metrics::relative_l2(&m.plate_force, &r.plate_force),
        err_plate_pre_break: metrics::relative_l2(
            &m.plate_force,
            &metrics::before(&r.plate_force, r.breaks.first().copied()),
        ),
        break_shift_s: metrics::break_time_shift(&m.breaks, &r.breaks),
        err_slip_deg: match (m.slip_deg, r.slip_deg) {
            (Some(a), Some(b)) => Some((a - b).abs()),
            _ => None,
        },
        h1_bottleneck: crate::analysis::distance::bottleneck(&m.h1, &r.h1),
        variant,
        m,
    }
}

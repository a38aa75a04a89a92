//! The recording loop: steps a [`World`] and streams the scene, frames at the
//! chosen cadence, every event at its exact step, and checkpoints into a
//! [`Sink`]. A run that stops (error, Ctrl-C) still finishes the log with
//! everything recorded so far and the reason in its `slope.run` metadata.

use crate::record::{pb, RunOutcome, RunStatus, Sink, Topic};
use crate::sim::bonds::BreakMode;
use crate::sim::neighbor_list::{ContactEventKind, PLATE_BODY};
use crate::sim::scene_message::scene_message;
use crate::sim::World;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// What to record and until when.
#[derive(Debug, Clone)]
pub struct RecordPlan {
    /// Stop at this simulated time, s.
    pub end_time: f64,
    /// Simulated time between frames, s (0 = every step).
    pub frame_interval: f64,
    /// Denser frames at the start of a fresh run: (interval, until), s. A
    /// failure that starts within a few frames of the plate's contact leaves
    /// an early-warning baseline too short to read at the main interval.
    pub dense_start: Option<(f64, f64)>,
    /// Simulated time between checkpoints, s (a final one is always written).
    pub checkpoint_every: Option<f64>,
    /// Show a progress bar on stderr.
    pub progress: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct RunReport {
    /// Steps taken.
    pub steps: u64,
    /// Frames written.
    pub frames: u64,
    /// Events written.
    pub events: u64,
    /// Bonds broken during the run.
    pub bonds_broken: u64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Bytes in the log.
    pub bytes: u64,
    /// How it ended.
    pub outcome: RunOutcome,
}

/// Rough size of a log with `frames` frames of the default layout (5 floats
/// a particle, 2 floats and the pair a contact, 3 floats a bond; zstd keeps
/// about 3/4 of f32 data).
pub fn estimate_bytes(w: &World, frames: u64, topics: &crate::record::TopicSet) -> u64 {
    let n = w.p.len() as u64;
    let contacts = w.pairs.out.iter().filter(|o| o.overlap > 0.0).count() as u64
        + w.wall_pairs.out.iter().filter(|o| o.overlap > 0.0).count() as u64;
    let bonds = w.bonds.as_ref().map(|b| b.len() as u64).unwrap_or(0);
    let mut per = 100;
    if topics.contains(Topic::Particles) {
        per += n * 20;
    }
    if topics.contains(Topic::Contacts) {
        per += contacts * 10;
    }
    if topics.contains(Topic::Bonds) {
        per += bonds * 13;
    }
    per * 3 / 4 * frames
}

/// Write every wanted frame topic of the current state.
pub fn write_frame(
    w: &World,
    sink: &mut dyn Sink,
    rate: f64,
) -> Result<(), crate::record::RecordError> {
    if sink.wants(Topic::Particles) {
        sink.particles(&w.particle_frame())?;
    }
    if sink.wants(Topic::Contacts) {
        sink.contacts(&w.contact_frame())?;
    }
    if sink.wants(Topic::Bonds) {
        if let Some(b) = w.bond_frame() {
            sink.bonds(&b)?;
        }
    }
    if sink.wants(Topic::Plate) {
        if let Some(p) = w.plate_frame() {
            sink.plate(&p)?;
        }
    }
    if sink.wants(Topic::Stats) {
        sink.stats(&w.stats_frame(rate))?;
    }
    sink.end_frame()
}

fn write_events(w: &World, sink: &mut dyn Sink) -> Result<u64, crate::record::RecordError> {
    if !sink.wants(Topic::Events) {
        return Ok(0);
    }
    let mut n = 0;
    if w.last.bonds_created_now > 0 {
        sink.event(&pb::Event {
            step: w.step,
            time: w.time,
            kind: pb::EventKind::BondsCreated as i32,
            i: w.last.bonds_created_now as u32,
            ..Default::default()
        })?;
        n += 1;
    }
    for e in &w.last.events {
        let partner = if !e.rigid {
            pb::PartnerKind::Particle
        } else if e.j == PLATE_BODY {
            pb::PartnerKind::Plate
        } else {
            pb::PartnerKind::Wall
        };
        sink.event(&pb::Event {
            step: w.step,
            time: w.time,
            kind: if e.kind == ContactEventKind::Made {
                pb::EventKind::ContactMade
            } else {
                pb::EventKind::ContactLost
            } as i32,
            i: e.i,
            j: if e.j == PLATE_BODY { 0 } else { e.j },
            partner: partner as i32,
            x: e.point.x,
            y: e.point.y,
            ..Default::default()
        })?;
        n += 1;
    }
    for b in &w.last.bond_breaks {
        sink.event(&pb::Event {
            step: w.step,
            time: w.time,
            kind: pb::EventKind::BondBroken as i32,
            i: b.i,
            j: b.j,
            partner: pb::PartnerKind::Particle as i32,
            x: b.point.x,
            y: b.point.y,
            mode: match b.mode {
                BreakMode::Tension => pb::BondBreakMode::Tension,
                BreakMode::Shear => pb::BondBreakMode::Shear,
            } as i32,
            tensile_stress: b.tensile_stress,
            shear_stress: b.shear_stress,
            force_n: b.force_n,
        })?;
        n += 1;
    }
    Ok(n)
}

/// Step `w` to `plan.end_time`, recording into `sink`. The sink is always
/// finished, also when the run fails or `stop` is raised (Ctrl-C). The
/// library records through [`super::recording::record_run`]; this is the
/// loop alone, for tests and benches that bring their own world and sink.
pub fn record(
    w: &mut World,
    sink: &mut dyn Sink,
    plan: &RecordPlan,
    stop: &AtomicBool,
) -> anyhow::Result<RunReport> {
    record_with_progress(w, sink, plan, stop, &mut |_| {})
}

/// [`record`] that also calls `on_progress` with the world every 512 steps.
pub fn record_with_progress(
    w: &mut World,
    sink: &mut dyn Sink,
    plan: &RecordPlan,
    stop: &AtomicBool,
    on_progress: &mut dyn FnMut(&World),
) -> anyhow::Result<RunReport> {
    match record_from(w, sink, plan, None, stop, on_progress) {
        (report, None) => Ok(report),
        (_, Some(e)) => Err(e),
    }
}

/// The recording loop: frames on the grid `grid_origin + k *
/// plan.frame_interval` when given (a run resumed from a checkpoint taken
/// between frames goes on with the frames of the original run), else on
/// one that starts at the world's time. Returns what it did and, for a run
/// that failed, why; the sink is finished either way.
pub fn record_from(
    w: &mut World,
    sink: &mut dyn Sink,
    plan: &RecordPlan,
    grid_origin: Option<f64>,
    stop: &AtomicBool,
    on_progress: &mut dyn FnMut(&World),
) -> (RunReport, Option<anyhow::Error>) {
    let t0 = Instant::now();
    let start_step = w.step;
    let broken0 = w.bonds.as_ref().map(|b| b.broken).unwrap_or(0);
    let mut report = RunReport {
        steps: 0,
        frames: 0,
        events: 0,
        bonds_broken: 0,
        wall_s: 0.0,
        bytes: 0,
        outcome: RunOutcome::Complete,
    };
    let result = record_inner(w, sink, plan, grid_origin, stop, &mut report, on_progress);
    w.set_contact_outputs_every_step(true);
    report.steps = w.step - start_step;
    report.wall_s = t0.elapsed().as_secs_f64();
    report.bonds_broken = w.bonds.as_ref().map(|b| b.broken).unwrap_or(0) - broken0;
    let outcome = match &result {
        Ok(o) => o.clone(),
        Err(e) => RunOutcome::Failed(crate::error_chain::describe(e)),
    };
    let mut status = RunStatus::new(outcome.clone());
    status.wall_time_s = report.wall_s;
    status.steps = report.steps;
    status.extra.extend(provenance(w));
    // A failed step leaves the state at the step before; record it for a restart.
    if !matches!(outcome, RunOutcome::Failed(_)) && sink.wants(Topic::Checkpoint) {
        let _ = sink.checkpoint(&w.checkpoint());
    }
    let finished = sink.finish(&status);
    report.bytes = sink.bytes_written();
    report.outcome = outcome;
    let error = match (result, finished) {
        (Err(e), _) => Some(e),
        (Ok(_), Err(e)) => {
            report.outcome = RunOutcome::Failed(e.to_string());
            Some(e.into())
        }
        (Ok(_), Ok(())) => None,
    };
    (report, error)
}

/// What the run metadata says of how the run was made: the commit, the
/// threads, where it ended, and the time-step limits it used, s.
fn provenance(w: &World) -> Vec<(String, String)> {
    let l = &w.limits;
    let bond = if l.bond.is_finite() { l.bond } else { 0.0 };
    [
        ("commit", crate::build_info::GIT_COMMIT.to_string()),
        ("threads", w.threads().to_string()),
        ("end_time_s", format!("{}", w.time)),
        ("dt_s", format!("{:e}", l.dt)),
        ("dt_fraction", format!("{}", l.fraction())),
        ("dt_rayleigh_s", format!("{:e}", l.rayleigh)),
        ("dt_bond_s", format!("{bond:e}")),
        ("dt_critical_s", format!("{:e}", l.critical)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

fn record_inner(
    w: &mut World,
    sink: &mut dyn Sink,
    plan: &RecordPlan,
    grid_origin: Option<f64>,
    stop: &AtomicBool,
    report: &mut RunReport,
    on_progress: &mut dyn FnMut(&World),
) -> anyhow::Result<RunOutcome> {
    sink.scene(&scene_message(w, plan.end_time, plan.frame_interval))?;
    let dt = w.dt();
    let first_step = w.step;
    let total_steps = ((plan.end_time - w.time) / dt).round().max(0.0) as u64;
    let bar = plan.progress.then(|| {
        crate::progress::bar(
            true,
            total_steps,
            "{spinner} [{elapsed_precise}] {bar:30} {msg} ETA {eta}",
        )
    });
    write_frame(w, sink, 0.0)?;
    report.frames += 1;
    w.set_contact_outputs_every_step(false);
    let frame_every = plan.frame_interval;
    // A fresh run's dense start (a resumed one keeps its grid).
    let dense = plan
        .dense_start
        .filter(|&(i, until)| grid_origin.is_none() && i > 0.0 && until > w.time);
    let interval_after = |t: f64| match dense {
        Some((i, until)) if t < until - 0.5 * dt => i,
        _ => frame_every,
    };
    let mut next_frame = match grid_origin {
        // The first grid time more than half a step after now.
        Some(origin) if frame_every > 0.0 => {
            let k = ((w.time + 0.5 * dt - origin) / frame_every).floor() + 1.0;
            origin + k * frame_every
        }
        _ => w.time + interval_after(w.time),
    };
    let mut next_ckpt = plan.checkpoint_every.map(|c| w.time + c);
    let mut last_report = (Instant::now(), w.step);
    let mut rate = 0.0;
    let eps = 1e-6 * dt;
    while w.time < plan.end_time - 0.5 * dt {
        if stop.load(Ordering::Relaxed) {
            if let Some(b) = &bar {
                b.abandon_with_message("interrupted");
            }
            if !w.contact_outputs_fresh() {
                // The last step skipped the contact outputs: one more step
                // with them, so the closing frame is complete.
                w.request_contact_outputs();
                w.step()?;
                report.events += write_events(w, sink)?;
            }
            write_frame(w, sink, rate)?;
            report.frames += 1;
            return Ok(RunOutcome::Interrupted);
        }
        // A frame goes at the step nearest its time (within half a step), so
        // a run whose dt does not divide the interval still ends on a frame.
        // Only frame steps write the per-contact outputs the frame records.
        let frame_due = |t: f64, next: f64| frame_every == 0.0 || t >= next - 0.5 * dt;
        if frame_due(w.time + dt, next_frame) {
            w.request_contact_outputs();
        }
        w.step()?;
        report.events += write_events(w, sink)?;
        if frame_due(w.time, next_frame) {
            write_frame(w, sink, rate)?;
            report.frames += 1;
            while next_frame <= w.time + 0.5 * dt {
                next_frame += interval_after(next_frame).max(dt);
            }
        }
        if let Some(nc) = next_ckpt {
            if w.time >= nc - eps {
                sink.checkpoint(&w.checkpoint())?;
                next_ckpt = Some(nc + plan.checkpoint_every.unwrap_or(f64::INFINITY));
            }
        }
        if w.step.is_multiple_of(512) {
            on_progress(w);
            let el = last_report.0.elapsed().as_secs_f64();
            if el > 0.25 {
                rate = (w.step - last_report.1) as f64 / el;
                last_report = (Instant::now(), w.step);
                if let Some(b) = &bar {
                    b.set_position(w.step - first_step);
                    b.set_message(format!(
                        "t = {:.4} / {:.4} s | {:.0} steps/s | {} frames | {:.1} MB",
                        w.time,
                        plan.end_time,
                        rate,
                        report.frames,
                        sink.bytes_written() as f64 / 1e6
                    ));
                }
            }
        }
    }
    if let Some(b) = &bar {
        b.finish_with_message(format!(
            "t = {:.4} s | {} frames | {:.1} MB",
            w.time,
            report.frames,
            sink.bytes_written() as f64 / 1e6
        ));
    }
    Ok(RunOutcome::Complete)
}

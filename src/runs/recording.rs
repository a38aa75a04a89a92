//! The one way a run is recorded: start the world ([`super::start`]), check
//! that the log fits and does not overwrite its input, open the log, plan
//! the frames, and run the recording loop ([`super::record`]).
//! `slope-sim record`, a study's job, the soil rule's standing runs, the
//! trajectory study and the preparation all record through
//! [`record_run`].

use super::record::{self as recording_loop, RecordPlan, RunReport};
use super::start::{start_world, RunSetup, Source};
use crate::record::{McapOptions, McapSink, RunOutcome, Sink};
use crate::replay::Log;
use crate::sim::{World, WorldOptions};
use crate::units::parse_time;
use anyhow::{bail, Context};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

/// Where a recording's world comes from.
pub enum Start<'a> {
    /// A source with the run's setup applied to its scene.
    Source(&'a Source, RunSetup<'a>),
    /// A world already built in memory (the preparation's), run for
    /// `duration_s` with frames every `frame_interval_s` (0: every step).
    World {
        /// The world (boxed: a world is large beside a source).
        world: Box<World>,
        /// Simulated time to run, s.
        duration_s: f64,
        /// Simulated time between frames, s.
        frame_interval_s: f64,
    },
}

/// A run to go on to the end of the log it resumes (`--until`).
#[derive(Debug, Clone, PartialEq)]
pub enum Until {
    /// The end time that log planned.
    End,
    /// A simulated time, s.
    Time(f64),
}

impl Until {
    /// Parses `end` or a time (`--until`).
    pub fn parse(text: &str) -> anyhow::Result<Until> {
        if text == "end" {
            return Ok(Until::End);
        }
        parse_time(text)
            .map(Until::Time)
            .map_err(|e| anyhow::anyhow!("--until: {e}, or `end`"))
    }
}

/// What to record, and how.
pub struct RecordingOptions<'a> {
    /// The world to run.
    pub start: Start<'a>,
    /// Threads, forced steps, contact events of a world built from a source.
    pub world: WorldOptions,
    /// With a `--from` source: go on to this time on the log's frame grid
    /// (`None`: run the scene's duration from the checkpoint).
    pub until: Option<Until>,
    /// Denser frames at a fresh run's start: (interval, until), s.
    pub dense_start: Option<(f64, f64)>,
    /// Simulated time between checkpoints, s (a final one is always written).
    pub checkpoint_every: Option<f64>,
    /// The log to write.
    pub out: PathBuf,
    /// Its topics and encoding.
    pub log: McapOptions,
    /// Progress on stderr (the preparation's, then a bar).
    pub progress: bool,
    /// Time the parts of each step (`--phases`; the log is the same).
    pub phase_timing: bool,
}

impl RecordingOptions<'_> {
    /// Checks the options before anything runs: the setup's overrides
    /// ([`RunSetup::check`]) and the checkpoint interval; the message names
    /// the flag and its range.
    pub fn check(&self) -> anyhow::Result<()> {
        if let Start::Source(_, setup) = &self.start {
            setup.check()?;
        }
        if let Some(c) = self.checkpoint_every {
            if !(c.is_finite() && c > 0.0) {
                bail!("--checkpoint-every {c} s must be a finite time > 0");
            }
        }
        Ok(())
    }
}

/// Sinks layered over the log (the viewer topics of `--viz-every`,
/// `--live`): called once with the open log, after every check passed.
pub trait SinkLayer {
    /// The sink the run writes into, writing through to `log`.
    fn wrap<'a>(&self, log: &'a mut McapSink) -> anyhow::Result<Box<dyn Sink + 'a>>;
}

/// A call with the built world and its plan.
pub type OnStart<'a> = &'a mut dyn FnMut(&World, &RecordPlan);

/// Optional calls into a recording.
#[derive(Default)]
pub struct Hooks<'a> {
    /// The sink over the log (none: the log itself).
    pub layer: Option<&'a dyn SinkLayer>,
    /// Called once the world is built and the plan made, before the log is
    /// opened (a command prints the run's set-up here).
    pub on_start: Option<OnStart<'a>>,
    /// Called with the world every 512 steps (a caller's own progress, or a
    /// check that raises the stop flag).
    pub on_progress: Option<&'a mut dyn FnMut(&World)>,
}

/// A finished recording: the world at its end and what the loop did. A run
/// that failed part-way is a recording too: its log is finished up to the
/// failure, `report.outcome` says why, and `error` holds the cause.
pub struct Recorded {
    /// The world where the run stopped.
    pub world: World,
    /// Steps, frames, events, bytes, outcome.
    pub report: RunReport,
    /// Why the run stopped before its end, if it failed.
    pub error: Option<anyhow::Error>,
}

/// Records a run. Errors before the log is opened (a bad scene, an unstable
/// step, no room on the disk) leave any existing file at `out` untouched.
pub fn record_run(
    o: RecordingOptions,
    hooks: Hooks,
    stop: &AtomicBool,
) -> anyhow::Result<Recorded> {
    o.check()?;
    let Hooks {
        layer,
        on_start,
        on_progress,
    } = hooks;
    let mut frame_interval = None;
    let (mut w, grid) = match o.start {
        Start::Source(src, setup) => {
            refuse_overwriting_input(&o.out, src)?;
            let grid = match (&o.until, &src.from) {
                (Some(u), Some(from)) => Some(until_grid(from, u)?),
                (Some(_), None) => {
                    bail!("--until goes on with the log given by --from; add --from LOG or use --duration")
                }
                (None, _) => None,
            };
            (start_world(src, &setup, o.world, o.progress)?, grid)
        }
        Start::World {
            world,
            duration_s,
            frame_interval_s,
        } => {
            frame_interval = Some(frame_interval_s);
            let end_time = world.time + duration_s;
            let origin = world.time;
            (*world, Some(Grid { end_time, origin }))
        }
    };
    if w.p.is_empty() {
        bail!("the scene has no particles: nothing to simulate; add a [[particles]] group");
    }
    let (end_time, frame_origin) = match grid {
        Some(g) if frame_interval.is_some() => (g.end_time, None),
        Some(g) => {
            if g.end_time <= w.time {
                bail!(
                    "--until: the checkpoint is already at t = {:.6} s, at or after {:.6} s; give a later time",
                    w.time,
                    g.end_time
                );
            }
            (g.end_time, Some(g.origin))
        }
        None => (w.time + w.scene.run.duration, None),
    };
    let plan = RecordPlan {
        end_time,
        frame_interval: frame_interval.unwrap_or(w.scene.run.frame_interval),
        dense_start: o.dense_start,
        checkpoint_every: o.checkpoint_every,
        progress: o.progress,
    };
    check_disk(&w, &plan, &o.log, &o.out)?;
    w.set_phase_timing(o.phase_timing);
    if let Some(f) = on_start {
        f(&w, &plan);
    }
    if let Some(dir) = o.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mut log = McapSink::create(&o.out, o.log.clone())?;
    let mut none = |_: &World| {};
    let progress = on_progress.unwrap_or(&mut none);
    let (report, error) = match layer {
        Some(l) => {
            let mut sink = l.wrap(&mut log)?;
            recording_loop::record_from(&mut w, sink.as_mut(), &plan, frame_origin, stop, progress)
        }
        None => recording_loop::record_from(&mut w, &mut log, &plan, frame_origin, stop, progress),
    };
    Ok(Recorded {
        world: w,
        report,
        error,
    })
}

impl Recorded {
    /// The report, or the run's error with `what` as its context (a command
    /// that stops on a failed run).
    pub fn into_result(self, what: impl FnOnce() -> String) -> anyhow::Result<(World, RunReport)> {
        match self.error {
            Some(e) => Err(e.context(what())),
            None => Ok((self.world, self.report)),
        }
    }

    /// How the run ended.
    pub fn outcome(&self) -> &RunOutcome {
        &self.report.outcome
    }
}

/// The end and frame grid of a run that goes on with a log.
struct Grid {
    end_time: f64,
    origin: f64,
}

/// The run's end time for `--until` on a `--from` log, and that log's frame
/// grid origin (a resumed run goes on with the frames of the original).
fn until_grid(from: &Path, until: &Until) -> anyhow::Result<Grid> {
    let log = Log::open(from).with_context(|| format!("cannot resume from {}", from.display()))?;
    let s = log.scene();
    Ok(Grid {
        end_time: match until {
            Until::End => s.duration,
            Until::Time(t) => *t,
        },
        origin: s.start_time,
    })
}

/// Refuses an output path that is one of the inputs (it would be truncated
/// before it is read).
fn refuse_overwriting_input(out: &Path, src: &Source) -> anyhow::Result<()> {
    let Ok(out_abs) = out.canonicalize() else {
        return Ok(()); // no such file yet
    };
    for input in [&src.from, &src.scene].into_iter().flatten() {
        if input.canonicalize().is_ok_and(|i| i == out_abs) {
            bail!(
                "--out {} is the input of the run; give another output path (the input would be overwritten before it is read)",
                out.display()
            );
        }
    }
    Ok(())
}

/// Refuses a run whose log would not fit on the disk that holds `out`.
fn check_disk(w: &World, plan: &RecordPlan, log: &McapOptions, out: &Path) -> anyhow::Result<()> {
    let span = plan.end_time - w.time;
    let frames = planned_frames(w, plan);
    let estimate = recording_loop::estimate_bytes(w, 1, &log.topics) as f64 * frames;
    if let Some(free) = free_bytes(out) {
        if estimate > free as f64 {
            bail!(
                "the log would need about {:.3e} MB ({frames:.3e} frames over {span} s of simulated time), but only {:.0} MB are free for {}; shorten --duration, raise --frame-interval or record fewer --topics",
                estimate / 1e6,
                free as f64 / 1e6,
                out.display()
            );
        }
    }
    Ok(())
}

/// Free bytes on the filesystem that holds `path` (`None` if unknown).
fn free_bytes(path: &Path) -> Option<u64> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let c = std::ffi::CString::new(dir.as_os_str().as_encoded_bytes()).ok()?;
    let mut st = std::mem::MaybeUninit::<libc::statvfs>::uninit();
    // SAFETY: `c` is a valid NUL-terminated path and `st` a writable statvfs.
    let rc = unsafe { libc::statvfs(c.as_ptr(), st.as_mut_ptr()) };
    if rc != 0 {
        return None;
    }
    // SAFETY: statvfs returned 0, so it filled `st`.
    let st = unsafe { st.assume_init() };
    // The field types differ between platforms (u32 on some).
    #[allow(clippy::unnecessary_cast)]
    let (blocks, size) = (st.f_bavail as u64, st.f_frsize as u64);
    Some(blocks.saturating_mul(size))
}

/// The number of frames a plan writes from `w`'s time (for a command's
/// set-up line).
pub fn planned_frames(w: &World, plan: &RecordPlan) -> f64 {
    let span = plan.end_time - w.time;
    if plan.frame_interval > 0.0 {
        span / plan.frame_interval + 1.0
    } else {
        span / w.dt() + 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options<'a>(
        source: &'a Source,
        setup: RunSetup<'a>,
        every: Option<f64>,
    ) -> RecordingOptions<'a> {
        RecordingOptions {
            start: Start::Source(source, setup),
            world: WorldOptions::default(),
            until: None,
            dense_start: None,
            checkpoint_every: every,
            out: PathBuf::from("unused.mcap"),
            log: McapOptions::default(),
            progress: false,
            phase_timing: false,
        }
    }

    #[test]
    fn the_checks_name_the_flag_of_a_bad_time() {
        let source = Source {
            scene: None,
            preset: Some("paper".into()),
            from: None,
            at: None,
        };
        let setup = |duration_s| RunSetup {
            duration_s,
            ..RunSetup::default()
        };
        assert!(options(&source, setup(Some(0.05)), Some(0.01))
            .check()
            .is_ok());
        let e = options(&source, setup(Some(0.0)), None)
            .check()
            .unwrap_err();
        assert!(e.to_string().starts_with("--duration 0 s"), "{e}");
        for bad in [0.0, -1e-3, f64::INFINITY] {
            let e = options(&source, setup(None), Some(bad))
                .check()
                .unwrap_err();
            assert!(
                e.to_string().starts_with("--checkpoint-every"),
                "{bad}: {e}"
            );
        }
    }
}

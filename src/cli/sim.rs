//! The `slope-sim record` and `slope-sim prepare` commands: their arguments,
//! overrides, the log sink, Ctrl-C, and a summary line; where a run starts is
//! [`crate::runs::start`].

use crate::presets::{paper, paper::Condition};
use crate::record::{McapOptions, McapSink, Sink, Topic, TopicSet};
use crate::replay::Log;
use crate::runs::prepare::{self, PrepareOptions};
use crate::runs::record::{self as run, RecordPlan};
use crate::runs::start::{start_world_edited, LoadCase, Source};
use crate::sim::WorldOptions;
use crate::units::{parse_length, parse_time};
use anyhow::{bail, Context};
use clap::Args;
use std::path::PathBuf;

/// Where the initial state comes from.
#[derive(Debug, Args, Clone)]
pub struct SourceArgs {
    /// Scene file (TOML).
    #[arg(long, conflicts_with_all = ["preset", "from"])]
    pub scene: Option<PathBuf>,
    /// Built-in scene: `paper` (prepared in memory, bonded) or `liggghts-slope` (unbonded peer scene).
    #[arg(long, conflicts_with = "from")]
    pub preset: Option<String>,
    /// Resume from the checkpoint of a log (e.g. `slope-sim prepare`'s output).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// With --from: the checkpoint nearest this time (default: the last one).
    #[arg(long, requires = "from")]
    pub at: Option<String>,
}

impl SourceArgs {
    /// The source these flags name.
    pub fn to_source(&self) -> Source {
        Source {
            scene: self.scene.clone(),
            preset: self.preset.clone(),
            from: self.from.clone(),
            at: self.at.clone(),
        }
    }
}

/// `slope-sim record` options.
#[derive(Debug, Args, Clone)]
pub struct RecordArgs {
    /// Where the initial state comes from.
    #[command(flatten)]
    pub source: SourceArgs,
    /// Plate position for the paper slope: A, B, C, D or an x such as -62.5mm.
    #[arg(long, allow_hyphen_values = true)]
    pub load_position: Option<String>,
    /// The paper scene's condition with --load-position: `literal` (Tab. 2 as
    /// printed, local damping 0.7) or `soil` (bonds weakened and softened by
    /// the calibrated factor, no local damping; docs/paper-study.md).
    #[arg(long, default_value = "literal", value_parser = Condition::parse)]
    pub condition: Condition,
    /// Simulated time to run, e.g. 1s or 200ms (default: the scene's run.duration).
    #[arg(long)]
    pub duration: Option<String>,
    /// With --from: run until this simulated time, or `end` for the end the
    /// log was planned to reach, on the log's frame grid (resumes an
    /// interrupted run).
    #[arg(long, requires = "from", conflicts_with = "duration")]
    pub until: Option<String>,
    /// Time between recorded frames (1ms, ...) or `step` for every step
    /// (default: the scene's run.frame_interval; with --until, the log's).
    #[arg(long)]
    pub frame_interval: Option<String>,
    /// Threads for the force loops; 0 = one per core (the default); capped
    /// at the core count. Results are identical for any count (docs/design.md, Determinism).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Output log.
    #[arg(long, short, default_value = "run.mcap")]
    pub out: PathBuf,
    /// Write a checkpoint every T of simulated time (one is always written at the end).
    #[arg(long)]
    pub checkpoint_every: Option<String>,
    /// Topics to record (comma separated: particles,contacts,bonds,plate,stats,events,checkpoint or all).
    #[arg(long, default_value = "all")]
    pub topics: String,
    /// Run even if dt is above the stability limit.
    #[arg(long)]
    pub force: bool,
    /// Cundall local damping alpha (overrides the scene's run.local_damping;
    /// 0 = none, as in EDEM; PFC's bonded-particle model uses 0.7).
    #[arg(long)]
    pub local_damping: Option<f64>,
    /// Bond dashpot as a fraction of critical damping (overrides the scene's
    /// bonds.damping_ratio; 0 = none, as in EDEM).
    #[arg(long)]
    pub bond_damping: Option<f64>,
    /// Time step as a fraction of the critical step (overrides the scene's run.dt_fraction).
    #[arg(long)]
    pub dt_fraction: Option<f64>,
    /// Also record contact made/lost events (chatty: ~7000 per ms in the loaded paper slope).
    #[arg(long)]
    pub contact_events: bool,
    /// How the log stores its floats: `--compact`, `--zstd-level`.
    #[command(flatten)]
    pub encoding: LogEncodingArgs,
    /// Also record particle rotation angles (theta) and contact overlaps,
    /// which no reader of the log needs (~12 kB/frame more on the paper slope).
    #[arg(long)]
    pub full_frames: bool,
    /// Viewer topics: `--viz-every N`, `--live HOST:PORT`.
    #[command(flatten)]
    pub viz: super::viz::RecordVizArgs,
    /// At the end, print where the run's time went (as `slope-sim bench --phases`,
    /// plus the time outside the steps: frames, events, progress). Five more clock
    /// reads per step; the log is the same.
    #[arg(long)]
    pub phases: bool,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// How a log stores its frames (docs/log-format.md, "Float encoding").
#[derive(Debug, Args, Clone, Default)]
pub struct LogEncodingArgs {
    /// Store the frames' floats byte-shuffled in one `shuffled_f32` block:
    /// a smaller log that slope-topo reads, but generic protobuf readers
    /// (Python, Foxglove) then see empty arrays. Default: plain repeated floats.
    #[arg(long)]
    pub compact: bool,
    /// Plain repeated floats: the default (accepted so older scripts still run).
    #[arg(long, hide = true, conflicts_with = "compact")]
    pub plain_floats: bool,
    /// zstd level of the log's chunks, 1 (fastest) to 22 (smallest); default 6.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=22))]
    pub zstd_level: Option<u32>,
}

impl LogEncodingArgs {
    /// The writer options with this encoding.
    pub fn apply(&self, mut options: McapOptions) -> McapOptions {
        options.shuffle_floats = self.compact;
        if let Some(level) = self.zstd_level {
            options.compression_level = level;
        }
        options
    }
}

/// `slope-sim prepare` options.
#[derive(Debug, Args, Clone)]
pub struct PrepareArgs {
    /// Preset to prepare (only `paper`).
    #[arg(long, default_value = "paper")]
    pub preset: String,
    /// Output log (scene + one frame + checkpoint).
    #[arg(long, short, default_value = "paper-packed.mcap")]
    pub out: PathBuf,
    /// Threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Seed of the rain.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Crest edge in the paper's x (the load positions A-D are fixed x), e.g.
    /// -45mm, the default (docs/design.md, The paper scene); the box moves with it.
    #[arg(long, allow_hyphen_values = true)]
    pub crest_x: Option<String>,
    /// Face angle from the horizontal, degrees (the paper scene's: 55).
    #[arg(long)]
    pub face_angle: Option<f64>,
    /// Grain radii uniform in 1.5 mm × (1 ± SPREAD), e.g. 0.1; 0 (the default): one size.
    #[arg(long)]
    pub radius_spread: Option<f64>,
    /// Left wall in the paper's x, e.g. -100mm (the paper scene's: -165mm).
    #[arg(long, allow_hyphen_values = true)]
    pub left_wall: Option<String>,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

impl PrepareArgs {
    /// The packing geometry the flags give (the paper scene's where absent).
    pub fn geometry(&self) -> anyhow::Result<prepare::PackingGeometry> {
        let d = prepare::PackingGeometry::default();
        let g = prepare::PackingGeometry {
            face_angle_deg: self.face_angle.unwrap_or(d.face_angle_deg),
            radius_spread: self.radius_spread.unwrap_or(d.radius_spread),
            left_wall_x: match &self.left_wall {
                Some(t) => parse_length(t).map_err(|e| anyhow::anyhow!("--left-wall: {e}"))?,
                None => d.left_wall_x,
            },
        };
        g.check()?;
        Ok(g)
    }
}

/// A CLI time that must be a finite number > 0 s; the error names the flag.
fn positive_time(flag: &str, text: &str) -> anyhow::Result<f64> {
    let t = parse_time(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))?;
    if t <= 0.0 {
        bail!("{flag}: `{text}` must be more than 0 s");
    }
    Ok(t)
}

/// `--threads` capped at the cores of the machine (more only adds waiting),
/// with a one-line note; 0 stays 0 (one per core).
pub fn capped_threads(requested: usize) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if requested > cores {
        eprintln!("note: --threads {requested} capped at {cores}, the cores of this machine (more threads only wait on each other; the results are the same)");
        return cores;
    }
    requested
}

/// Refuses an output path that is one of the inputs (it would be truncated
/// before it is read).
fn refuse_overwriting_input(out: &std::path::Path, src: &SourceArgs) -> anyhow::Result<()> {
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

/// Free bytes on the filesystem that holds `path` (`None` if unknown).
fn free_bytes(path: &std::path::Path) -> Option<u64> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => std::path::Path::new("."),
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

/// The run's end time for `--until T|end` on a `--from` log, and the frame
/// grid (origin, interval) of that log.
fn until_plan(from: &std::path::Path, until: &str) -> anyhow::Result<(f64, f64, f64)> {
    let log = Log::open(from).with_context(|| format!("cannot resume from {}", from.display()))?;
    let s = log.scene();
    let end = if until == "end" {
        s.duration
    } else {
        parse_time(until).map_err(|e| anyhow::anyhow!("--until: {e}, or `end`"))?
    };
    Ok((end, s.start_time, s.frame_interval))
}

/// `slope-sim record`; the exit code is 128 + the signal when a signal stopped the run.
pub fn record(args: &RecordArgs) -> anyhow::Result<std::process::ExitCode> {
    // First: a signal during the set-up then stops the run at its start.
    let interrupt = crate::signals::install();
    args.viz.check()?;
    let topics: TopicSet = args
        .topics
        .parse()
        .map_err(|e| anyhow::anyhow!("--topics: {e}"))?;
    let frame_interval = match args.frame_interval.as_deref() {
        None => None,
        Some("step") => Some(0.0),
        Some(t) => Some(positive_time("--frame-interval", t)?),
    };
    let duration = args
        .duration
        .as_deref()
        .map(|t| positive_time("--duration", t))
        .transpose()?;
    let checkpoint_every = args
        .checkpoint_every
        .as_deref()
        .map(|t| positive_time("--checkpoint-every", t))
        .transpose()?;
    refuse_overwriting_input(&args.out, &args.source)?;
    let until = match (&args.until, &args.source.from) {
        (Some(u), Some(from)) => Some(until_plan(from, u)?),
        _ => None,
    };
    let opts = WorldOptions {
        threads: capped_threads(args.threads),
        force_dt: args.force,
        contact_events: args.contact_events && topics.contains(Topic::Events),
        ..WorldOptions::default()
    };
    let mut w = start_world_edited(
        &args.source.to_source(),
        LoadCase {
            position: args.load_position.as_deref(),
            plate: paper::PlateShape::PAPER,
            condition: args.condition,
        },
        duration,
        opts,
        !args.quiet,
        &|_| {},
    )?;
    if w.p.is_empty() {
        bail!("the scene has no particles: nothing to simulate; add a [[particles]] group");
    }
    if w.p.len() == 1 {
        eprintln!("note: the scene has one particle, so there are no particle contacts (walls and the plate still act)");
    }
    if let Some(a) = args.local_damping {
        w.set_local_damping(a)
            .map_err(|e| anyhow::anyhow!("--local-damping: {e}"))?;
    }
    if let Some(z) = args.bond_damping {
        w.set_bond_damping(z)
            .map_err(|e| anyhow::anyhow!("--bond-damping: {e}"))?;
    }
    if let Some(f) = args.dt_fraction {
        w.set_dt_fraction(f, args.force)
            .map_err(|e| anyhow::anyhow!("--dt-fraction: {e}"))?;
    }
    let (end_time, frame_origin, frame_interval) = match until {
        Some((end, origin, log_interval)) => {
            if end <= w.time {
                bail!(
                    "--until {}: the checkpoint is already at t = {:.6} s; give a later time",
                    args.until.as_deref().unwrap_or(""),
                    w.time
                );
            }
            (end, origin, frame_interval.unwrap_or(log_interval))
        }
        None => (
            w.time + duration.unwrap_or(w.scene.run.duration),
            w.time,
            frame_interval.unwrap_or(w.scene.run.frame_interval),
        ),
    };
    let l = w.limits;
    let mut damping = String::new();
    if w.scene.run.local_damping > 0.0 {
        damping += &format!(", local damping {}", w.scene.run.local_damping);
    }
    if let Some(b) = w.scene.bonds.filter(|b| b.damping_ratio > 0.0) {
        damping += &format!(", bond damping ratio {}", b.damping_ratio);
    }
    eprintln!(
        "scene `{}`: {} particles, {} bonds{damping}, dt = {:.4e} s ({:.3} of the critical step {:.4e} s; Rayleigh {:.4e} s, bond {:.4e} s{}), t = {:.4} → {:.4} s",
        w.scene.name,
        w.p.len(),
        w.bonds.as_ref().map(|b| b.len()).unwrap_or(0),
        l.dt,
        l.fraction(),
        l.critical,
        l.rayleigh,
        l.bond,
        if l.damping < 1.0 {
            format!(", x {:.3} for local damping", l.damping)
        } else {
            String::new()
        },
        w.time,
        end_time
    );
    let mopts = McapOptions {
        topics,
        full_frames: args.full_frames,
        ..args.encoding.apply(McapOptions::default())
    };
    let span = end_time - w.time;
    let frames = if frame_interval > 0.0 {
        span / frame_interval + 1.0
    } else {
        span / w.dt() + 1.0
    };
    let estimate = run::estimate_bytes(&w, 1, &topics) as f64 * frames;
    if let Some(free) = free_bytes(&args.out) {
        if estimate > free as f64 {
            bail!(
                "the log would need about {:.3e} MB ({frames:.3e} frames over {span} s of simulated time), but only {:.0} MB are free for {}; shorten --duration, raise --frame-interval or record fewer --topics",
                estimate / 1e6,
                free as f64 / 1e6,
                args.out.display()
            );
        }
    }
    let mut sink = McapSink::create(&args.out, mopts)?;
    eprintln!(
        "recording {} frames to {} (about {:.0} MB)",
        frames as u64,
        args.out.display(),
        estimate / 1e6
    );
    let plan = RecordPlan {
        end_time,
        frame_interval,
        dense_start: None,
        checkpoint_every,
        progress: !args.quiet,
    };
    let mut viz = args.viz.sink(&mut sink)?;
    w.set_phase_timing(args.phases);
    let report = run::record_on_grid(
        &mut w,
        &mut viz as &mut dyn Sink,
        &plan,
        frame_origin,
        interrupt.flag(),
    );
    if let (Some(p), Ok(r)) = (w.phase_times(), &report) {
        print_run_phases(p, w.threads(), r.wall_s);
    }
    match report {
        Ok(r) => {
            eprintln!(
                "{}: {} steps in {:.1} s ({:.2} M particle-steps/s), {} frames, {} events, {} bonds broken, {:.1} MB → {}",
                r.outcome.as_str(),
                r.steps,
                r.wall_s,
                r.steps as f64 * w.p.len() as f64 / r.wall_s.max(1e-9) / 1e6,
                r.frames,
                r.events,
                r.bonds_broken,
                r.bytes as f64 / 1e6,
                args.out.display()
            );
            match interrupt.exit_code() {
                Some(code) if r.outcome == crate::record::RunOutcome::Interrupted => {
                    eprintln!(
                        "stopped by signal {}: resume with `slope-sim record --from {} --until end --out NEXT.mcap`",
                        interrupt.signal().unwrap_or(0),
                        args.out.display()
                    );
                    Ok(std::process::ExitCode::from(code))
                }
                _ => Ok(std::process::ExitCode::SUCCESS),
            }
        }
        Err(e) => Err(e.context(format!("the run stopped; {} holds everything recorded up to the failure (status `failed` in its metadata)", args.out.display()))),
    }
}

/// The `--phases` table of a recorded run: µs per step of each part of
/// the steps, and of the time outside them (frames, events, progress).
fn print_run_phases(p: &crate::sim::PhaseTimes, threads: usize, wall_s: f64) {
    use crate::sim::phase_times::{table_rule, TABLE_COLUMNS};
    println!("# where the run's time goes, us per step (force phase: its slowest member, then each member's part; serial: the force pass outside its phase, and the rest of the step; outside: frames, events and progress between the steps)");
    println!("| threads | steps | {TABLE_COLUMNS} | outside the steps |");
    println!("{}", table_rule(2, 1));
    println!(
        "| {} | {} | {} | {:.1} |",
        threads,
        p.steps,
        p.table_cells(),
        p.per_step_us((wall_s - p.step_s).max(0.0))
    );
}

/// `slope-sim prepare`.
pub fn prepare(args: &PrepareArgs) -> anyhow::Result<()> {
    if args.preset != "paper" {
        bail!("unknown preset `{}` for prepare; known: paper", args.preset);
    }
    // Before the preparation, not after it: a missing folder would cost the run.
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        if !dir.is_dir() {
            bail!(
                "--out {}: the folder {} does not exist; create it or pick another --out",
                args.out.display(),
                dir.display()
            );
        }
    }
    let t0 = std::time::Instant::now();
    let crest_x = match &args.crest_x {
        Some(t) => parse_length(t).map_err(|e| anyhow::anyhow!("--crest-x: {e}"))?,
        None => crate::presets::paper::CREST_X,
    };
    let p = prepare::write_packed(
        &PrepareOptions {
            threads: capped_threads(args.threads),
            seed: args.seed,
            crest_x,
            geometry: args.geometry()?,
            progress: !args.quiet,
            ..PrepareOptions::default()
        },
        &args.out,
    )?;
    eprintln!(
        "prepared `paper`: {} particles, {} bonds ({:.2} per particle), crest {:.1} mm, kinetic energy {:.2e} J, {} steps in {:.1} s → {} ({:.1} MB)",
        p.particles,
        p.bonds,
        2.0 * p.bonds as f64 / p.particles.max(1) as f64,
        p.crest_height * 1e3,
        p.kinetic_energy,
        p.steps,
        t0.elapsed().as_secs_f64(),
        args.out.display(),
        p.bytes as f64 / 1e6
    );
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Record {
        #[command(flatten)]
        args: RecordArgs,
    }

    #[test]
    fn floats_are_plain_unless_compact_and_the_zstd_level_is_checked() {
        let opts = |args: &[&str]| {
            let mut all = vec!["record"];
            all.extend(args);
            Record::try_parse_from(all).map(|r| r.args.encoding.apply(McapOptions::default()))
        };
        let default = opts(&[]).unwrap();
        assert!(!default.shuffle_floats && default.compression_level == 6);
        assert!(opts(&["--compact"]).unwrap().shuffle_floats);
        assert!(!opts(&["--plain-floats"]).unwrap().shuffle_floats);
        assert!(opts(&["--compact", "--plain-floats"]).is_err());
        assert_eq!(opts(&["--zstd-level", "19"]).unwrap().compression_level, 19);
        for bad in ["0", "23", "-1", "six"] {
            assert!(opts(&["--zstd-level", bad]).is_err(), "{bad}");
        }
    }

    #[test]
    fn load_position_takes_a_negative_length_as_the_help_says() {
        let r = Record::try_parse_from(["record", "--load-position", "-62.5mm"]).unwrap();
        assert_eq!(r.args.load_position.as_deref(), Some("-62.5mm"));
    }
}

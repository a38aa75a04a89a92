//! The `slope-sim record` and `slope-sim prepare` commands: their arguments
//! turned into the library's recording options, Ctrl-C, and the set-up and
//! summary lines; the recording itself is [`crate::runs::recording`].

use crate::presets::{paper, paper::Condition};
use crate::record::{McapOptions, McapSink, Sink, Topic, TopicSet};
use crate::runs::prepare::{self, PrepareOptions};
use crate::runs::record::{self as run, RecordPlan};
use crate::runs::recording::{self, Hooks, RecordingOptions, SinkLayer, Start, Until};
use crate::runs::start::{RunSetup, Source};
use crate::sim::{World, WorldOptions};
use crate::units::{parse_length, parse_time};
use anyhow::bail;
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
fn time_arg(flag: &str, text: &str) -> anyhow::Result<f64> {
    parse_time(text).map_err(|e| anyhow::anyhow!("{flag}: {e}"))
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

/// `--load-position`: A, B, C, D or an x such as -62.5mm, in m.
pub fn parse_load_position(text: &str) -> anyhow::Result<f64> {
    if let Some(x) = paper::load_position(text) {
        return Ok(x);
    }
    parse_length(text).map_err(|e| anyhow::anyhow!("--load-position: {e}; or one of A, B, C, D"))
}

/// The run's set-up line: particles, bonds, damping and the time step with
/// the limits it is a fraction of.
fn print_setup(w: &World, plan: &RecordPlan, out: &std::path::Path, log: &McapOptions) {
    let l = w.limits;
    let mut damping = String::new();
    if w.scene.run.local_damping > 0.0 {
        damping += &format!(", local damping {}", w.scene.run.local_damping);
    }
    if let Some(b) = w.scene.bonds.filter(|b| b.damping_ratio > 0.0) {
        damping += &format!(", bond damping ratio {}", b.damping_ratio);
    }
    if w.p.len() == 1 {
        eprintln!("note: the scene has one particle, so there are no particle contacts (walls and the plate still act)");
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
        plan.end_time
    );
    let frames = recording::planned_frames(w, plan);
    let estimate = run::estimate_bytes(w, 1, &log.topics) as f64 * frames;
    eprintln!(
        "recording {} frames to {} (about {:.0} MB)",
        frames as u64,
        out.display(),
        estimate / 1e6
    );
}

/// The viewer topics (`--viz-every`, `--live`) layered over the log.
impl SinkLayer for super::viz::RecordVizArgs {
    fn wrap<'a>(&self, log: &'a mut McapSink) -> anyhow::Result<Box<dyn Sink + 'a>> {
        Ok(Box::new(self.sink(log)?))
    }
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
    let frame_interval_s = match args.frame_interval.as_deref() {
        None => None,
        Some("step") => Some(0.0),
        // 0 means every step inside; a typed 0 is more likely a slip than
        // a wish for a frame per step, so it must be spelled `step`.
        Some(t) => match time_arg("--frame-interval", t)? {
            0.0 => anyhow::bail!(
                "--frame-interval {t}: write `step` for a frame every step, or a time > 0"
            ),
            z => Some(z),
        },
    };
    let duration_s = args
        .duration
        .as_deref()
        .map(|t| time_arg("--duration", t))
        .transpose()?;
    let checkpoint_every = args
        .checkpoint_every
        .as_deref()
        .map(|t| time_arg("--checkpoint-every", t))
        .transpose()?;
    let until = args.until.as_deref().map(Until::parse).transpose()?;
    let load_x_m = args
        .load_position
        .as_deref()
        .map(parse_load_position)
        .transpose()?;
    let source = args.source.to_source();
    let log = McapOptions {
        topics,
        full_frames: args.full_frames,
        ..args.encoding.apply(McapOptions::default())
    };
    let mut on_start = |w: &World, plan: &RecordPlan| print_setup(w, plan, &args.out, &log);
    let options = RecordingOptions {
        start: Start::Source(
            &source,
            RunSetup {
                load_x_m,
                condition: args.condition,
                dt_fraction: args.dt_fraction,
                local_damping: args.local_damping,
                bond_damping: args.bond_damping,
                duration_s,
                frame_interval_s,
                ..RunSetup::default()
            },
        ),
        world: WorldOptions {
            threads: capped_threads(args.threads),
            force_dt: args.force,
            contact_events: args.contact_events && topics.contains(Topic::Events),
            ..WorldOptions::default()
        },
        phase_timing: args.phases,
        until,
        dense_start: None,
        checkpoint_every,
        out: args.out.clone(),
        log: log.clone(),
        progress: !args.quiet,
    };
    let recorded = recording::record_run(
        options,
        Hooks {
            layer: Some(&args.viz),
            on_start: Some(&mut on_start),
            on_progress: None,
        },
        interrupt.flag(),
    )?;
    let (w, r) = recorded.into_result(|| format!("the run stopped; {} holds everything recorded up to the failure (status `failed` in its metadata)", args.out.display()))?;
    if let Some(p) = w.phase_times() {
        print_run_phases(p, w.threads(), r.wall_s);
    }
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
    let p = crate::runs::packed::write_packed(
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

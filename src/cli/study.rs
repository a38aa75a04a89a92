//! `slope-sim study paper|sensitivity|accuracy|soil-rule|job|collect`: the
//! arguments, turned into the option structs of [`crate::study`]
//! ([`StudyOptions`], the soil rule's, a job's, a sweep's, the emit's of
//! [`cluster`]) and the library's calls, with the summaries they print.

use crate::presets::paper::Condition;
use crate::study::cluster::{self, EmitOptions, SlurmOptions};
use crate::study::collect;
use crate::study::ensemble::{plan, run_study, StudyReport};
use crate::study::job::{run_job, RunJob};
use crate::study::options::{parse_positions, parse_seeds, StudyOptions};
use crate::study::records::{self, RunKey};
use crate::study::spec::{StudySpec, SweepEmitted};
use crate::study::variant::{PackingSpec, Variant};
use crate::study::{self, StudyError};
use crate::units::parse_time;
use std::path::PathBuf;

pub use super::records::RecordsArgs;
pub use super::soil_rule::{run_soil_rule, SoilRuleArgs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `slope-sim study paper`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Conditions: `literal` (Tab. 2 as printed), `soil` (docs/paper-study.md), or `both`.
    #[arg(long, default_value = "literal")]
    pub condition: String,
    /// Rain seeds of an ensemble of packings, e.g. 1..15 or 1,4,9 (each prepared into
    /// OUT/packings/). Without it: the one packing of --from (or seed 1, prepared), one draw.
    #[arg(long)]
    pub seeds: Option<String>,
    /// Load positions, comma separated, in the order to run them.
    #[arg(long, default_value = "A,B,C,D")]
    pub positions: String,
    /// Simulated loading time per run, e.g. 1s (the paper's) or 0.3s.
    #[arg(long, default_value = "1s")]
    pub duration: String,
    /// Time between recorded frames.
    #[arg(long, default_value = "1ms")]
    pub frame_interval: String,
    /// Without --seeds: start every run from this packed log (`slope-sim prepare`'s output,
    /// e.g. recordings/paper-packed/packed.mcap) instead of preparing one.
    #[arg(long, conflicts_with = "seeds")]
    pub from: Option<PathBuf>,
    /// Output directory: index.html, rows.csv, summary.md, summary.json, angles.svg,
    /// jobs.txt, and runs/ (each run's log, kinematics, analysis and row).
    #[arg(
        long,
        short,
        required_unless_present = "emit_jobs",
        conflicts_with = "emit_jobs"
    )]
    pub out: Option<PathBuf>,
    /// Jobs at once, one thread each (default: one per core). Finished jobs are not run again.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Moving average of E's y-velocity for its peaks.
    #[arg(long, default_value = "5ms")]
    pub smooth: String,
    /// No progress bar and no summary on standard output.
    #[arg(long, short)]
    pub quiet: bool,
    /// Hand the jobs to a scheduler instead of running them.
    #[command(flatten)]
    pub emit: EmitArgs,
    /// The records, the deadline, stale records.
    #[command(flatten)]
    pub records: RecordsArgs,
}

/// `--emit-jobs DIR` and the scheduler's settings (any study's jobs).
#[derive(Debug, Clone, clap::Args)]
pub struct EmitArgs {
    /// Run nothing: write the jobs into DIR (the study's directory, in place of --out) as a
    /// manifest (jobs.txt, jobs.json) and Slurm job arrays (DIR/slurm/submit.sh submits them),
    /// to be gathered with `slope-sim study collect DIR` (docs/cluster.md).
    #[arg(long, value_name = "DIR")]
    pub emit_jobs: Option<PathBuf>,
    /// Slurm partition of every task (default: the cluster's default).
    #[arg(long)]
    pub slurm_partition: Option<String>,
    /// Slurm account to charge (default: the user's default).
    #[arg(long)]
    pub slurm_account: Option<String>,
    /// Time limit of each task, in Slurm's syntax [default: 01:00:00].
    #[arg(long)]
    pub slurm_time: Option<String>,
    /// Memory of each task, in Slurm's syntax (a 0.5 s run peaks near 60 MB; docs/cluster.md)
    /// [default: 1G].
    #[arg(long)]
    pub slurm_mem: Option<String>,
}

impl EmitArgs {
    /// Refuses scheduler settings without `--emit-jobs` (they would do nothing).
    pub fn check(&self) -> Result<(), StudyError> {
        let given = [
            ("--slurm-partition", &self.slurm_partition),
            ("--slurm-account", &self.slurm_account),
            ("--slurm-time", &self.slurm_time),
            ("--slurm-mem", &self.slurm_mem),
        ]
        .into_iter()
        .find(|(_, v)| v.is_some());
        match (given, &self.emit_jobs) {
            (Some((option, v)), None) => Err(StudyError::BadOption {
                option,
                text: v.clone().unwrap_or_default(),
                reason: "is a setting of the emitted Slurm jobs; add --emit-jobs DIR (in place of --out DIR)".into(),
            }),
            _ => Ok(()),
        }
    }

    /// The emit options for the study directory `dir` (absolute), with the
    /// running `slope-sim` as the program of every command.
    pub fn options(&self, dir: PathBuf) -> anyhow::Result<EmitOptions> {
        let program = std::env::current_exe()
            .and_then(std::fs::canonicalize)
            .map_err(|e| {
                anyhow::anyhow!("cannot find the running slope-sim for the job commands: {e}")
            })?;
        let o = EmitOptions {
            dir,
            program: program.display().to_string(),
            slurm: SlurmOptions {
                partition: self.slurm_partition.clone(),
                account: self.slurm_account.clone(),
                time: self.slurm_time.clone().unwrap_or_else(|| "01:00:00".into()),
                mem: self.slurm_mem.clone().unwrap_or_else(|| "1G".into()),
            },
        };
        o.slurm.validate()?;
        Ok(o)
    }
}

/// Arguments of `slope-sim study collect`.
#[derive(Debug, Clone, clap::Args)]
pub struct CollectArgs {
    /// The directory of `--emit-jobs DIR`.
    pub dir: PathBuf,
    /// Print only the jobs that lack a result, not the summary.
    #[arg(long, short)]
    pub quiet: bool,
    /// Summarize records that another engine made with this binary's; the summary says so.
    #[arg(long)]
    pub accept_mixed: bool,
}

/// Arguments of `slope-sim study job`: one run of a study (the command its
/// manifest lists; the local runner executes the same job).
#[derive(Debug, Clone, clap::Args)]
pub struct JobArgs {
    /// `literal` or `soil`.
    #[arg(long, value_parser = Condition::parse)]
    pub condition: Condition,
    /// Rain seed of the packing (recorded in the row).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Load position, A–D.
    #[arg(long)]
    pub position: String,
    /// The packed log the run starts from.
    #[arg(long)]
    pub packing: PathBuf,
    /// Simulated loading time.
    #[arg(long)]
    pub duration: String,
    /// Time between recorded frames.
    #[arg(long, default_value = "1ms")]
    pub frame_interval: String,
    /// Moving average of E's y-velocity for its peaks.
    #[arg(long, default_value = "5ms")]
    pub smooth: String,
    /// The run's directory (run.mcap, kinematics/, analysis/, row.json).
    #[arg(long)]
    pub dir: PathBuf,
    /// Changes to the condition as JSON, e.g. '{"plate_width_m":0.02}' (a sweep's level;
    /// keys: plate_width_m, plate_speed_m_s, local_damping, bond_strength_factor,
    /// dt_fraction, normal (hertz|hooke), rolling (none|a|c)).
    #[arg(long, value_parser = parse_variant)]
    pub variant: Option<Variant>,
    /// The geometry of the seed's packing as JSON, where not the paper scene's, e.g.
    /// '{"face_angle_deg":45.0}' (part of the job's record key).
    #[arg(long, value_parser = parse_geometry)]
    pub geometry: Option<PackingSpec>,
    /// Write the job's record here when it finishes (with its wall time beside it in
    /// `….wall.json`), as a study's runner does.
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// Keep E's velocity curve in the record (a study of one packing draws it).
    #[arg(long, requires = "record")]
    pub e_curve: bool,
}

fn parse_geometry(text: &str) -> Result<PackingSpec, String> {
    let g: PackingSpec = serde_json::from_str(text).map_err(|e| {
        format!("`{text}` is not a packing geometry: {e}; write e.g. '{{\"face_angle_deg\":45.0}}'")
    })?;
    g.geometry().check().map_err(|e| e.to_string())?;
    Ok(g)
}

fn parse_variant(text: &str) -> Result<Variant, String> {
    let v: Variant = serde_json::from_str(text).map_err(|e| {
        format!("`{text}` is not a variant: {e}; write e.g. '{{\"plate_width_m\":0.02}}'")
    })?;
    v.check()?;
    Ok(v)
}

pub(super) fn time(option: &'static str, text: &str) -> Result<f64, StudyError> {
    parse_time(text).map_err(|reason| StudyError::BadOption {
        option,
        text: text.to_string(),
        reason,
    })
}

/// The conditions of `--condition`.
pub fn parse_conditions(text: &str) -> Result<Vec<Condition>, StudyError> {
    if text.trim().eq_ignore_ascii_case("both") {
        return Ok(Condition::ALL.to_vec());
    }
    let mut out = Vec::new();
    for item in text.split(',') {
        let c = Condition::parse(item).map_err(|reason| StudyError::BadOption {
            option: "--condition",
            text: text.to_string(),
            reason,
        })?;
        if !out.contains(&c) {
            out.push(c);
        }
    }
    Ok(out)
}

/// The options of a study from its arguments (checked).
pub fn options(a: &StudyArgs, command: String) -> Result<StudyOptions, StudyError> {
    a.emit.check()?;
    let seeds = a
        .seeds
        .as_deref()
        .map(parse_seeds)
        .transpose()
        .map_err(|reason| StudyError::BadOption {
            option: "--seeds",
            text: a.seeds.clone().unwrap_or_default(),
            reason,
        })?;
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let o = StudyOptions {
        conditions: parse_conditions(&a.condition)?,
        seeds,
        from: a.from.clone(),
        positions: parse_positions(&a.positions)?,
        duration: time("--duration", &a.duration)?,
        frame_interval: time("--frame-interval", &a.frame_interval)?,
        smooth: time("--smooth", &a.smooth)?,
        out: a
            .emit
            .emit_jobs
            .clone()
            .or_else(|| a.out.clone())
            .ok_or_else(|| StudyError::BadOption {
                option: "--out",
                text: String::new(),
                reason: "give the output directory, e.g. --out study/ (or --emit-jobs DIR)".into(),
            })?,
        jobs: a.jobs.unwrap_or(cores).max(1),
        progress: !a.quiet,
        command,
        records: a.records.options(),
    };
    o.validate()?;
    Ok(o)
}

/// `slope-sim study paper`: runs the study, or with `--emit-jobs` writes its jobs.
pub fn paper(a: &StudyArgs, command: String) -> anyhow::Result<()> {
    match a.emit.emit_jobs {
        Some(_) => emit_paper(a, command),
        None => run(a, command).map(|_| ()),
    }
}

/// An absolute form of `p` (created when `create`), for the job commands.
fn absolute(p: &std::path::Path, create: bool) -> anyhow::Result<PathBuf> {
    if create {
        crate::files::create_dir(p).map_err(StudyError::OutputDir)?;
    }
    std::fs::canonicalize(p).map_err(|e| anyhow::anyhow!("cannot resolve {}: {e}", p.display()))
}

/// `--emit-jobs DIR`: the paper study's jobs for a scheduler; runs nothing.
fn emit_paper(a: &StudyArgs, command: String) -> anyhow::Result<()> {
    let mut o = options(a, command)?;
    o.out = absolute(&o.out, true)?;
    o.records.dir = a
        .records
        .emitted()?
        .map(|r| absolute(r, true))
        .transpose()?;
    if let Some(p) = &o.from {
        crate::runs::start::read_checkpoint(p, None).map_err(|e| StudyError::Source {
            path: p.display().to_string(),
            source: e.into(),
        })?;
        o.from = Some(absolute(p, false)?);
    }
    let e = cluster::emit(
        &plan(&o),
        &StudySpec::Paper(Box::new(o.clone())),
        &a.emit.options(o.out.clone())?,
    )?;
    if !a.quiet {
        say_emitted(&e, &o.out);
    }
    Ok(())
}

/// What an emit wrote and what to do next.
fn say_emitted(e: &cluster::Emitted, dir: &std::path::Path) {
    println!(
        "wrote {} packing job(s) and {} run job(s) to {} (jobs.txt, jobs.json, slurm/)\nsubmit: {}\ncollect when they are done: slope-sim study collect {}",
        e.prepares,
        e.runs,
        dir.display(),
        e.submit.display(),
        dir.display()
    );
}

/// `slope-sim study collect DIR`: the report of the jobs' results; fails
/// (after writing it) when a job lacks a result or failed.
pub fn run_collect(a: &CollectArgs) -> anyhow::Result<()> {
    let c = collect::collect(&a.dir, a.accept_mixed)?;
    eprint!("{}", c.describe());
    if !a.quiet {
        // A paper study's summary, or a sweep's table.
        if let Ok(md) = std::fs::read_to_string(c.dir.join("summary.md"))
            .or_else(|_| std::fs::read_to_string(c.dir.join("levels.md")))
        {
            print!("{md}");
        }
        println!(
            "{} rows collected; wrote {}",
            c.rows.len(),
            c.dir.join("index.html").display()
        );
    }
    let (m, f) = (c.missing.len(), c.failed.len());
    if m + f > 0 {
        anyhow::bail!(
            "the report is written ({}), but {m} job(s) lack a result and {f} run(s) failed; their rerun commands are listed above",
            c.dir.join("index.html").display()
        );
    }
    Ok(())
}

/// Runs `slope-sim study paper`, then prints the summary. Fails (after
/// writing the report) when a run did not run through.
pub fn run(a: &StudyArgs, command: String) -> anyhow::Result<StudyReport> {
    let opts = options(a, command)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        // Installed once per process; a second call (tests) keeps the first.
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    }
    let report = run_study(&opts, &stop)?;
    if !a.quiet {
        if let Ok(md) = std::fs::read_to_string(opts.out.join("summary.md")) {
            print!("{md}");
        }
        println!(
            "{} of {} runs ({} run now) in {:.1} s; wrote {} and the records in {}",
            report.rows.len(),
            report.planned,
            report.ran,
            report.wall_s,
            opts.out.join("index.html").display(),
            opts.records_dir().join("rows").display()
        );
    }
    if report.deadline_reached {
        eprintln!(
            "the deadline passed: {} of {} runs have a record; commit {} and run the same command again to go on",
            report.rows.len(),
            report.planned,
            opts.records_dir().display()
        );
        return Ok(report);
    }
    if report.interrupted {
        anyhow::bail!(
            "interrupted; the report of the runs finished so far is in {} (run the same command again to go on)",
            opts.out.join("index.html").display()
        );
    }
    let failed = report.failures();
    if !failed.is_empty() {
        let what: Vec<String> = failed
            .iter()
            .map(|r| {
                format!(
                    "{} {} {}: {}",
                    r.condition,
                    r.seed.map_or("-".into(), |s| s.to_string()),
                    r.position,
                    r.run_status
                )
            })
            .collect();
        anyhow::bail!(
            "the report is written ({}), but {} run(s) did not run through: {}",
            opts.out.join("index.html").display(),
            failed.len(),
            what.join(" | ")
        );
    }
    Ok(report)
}

/// Arguments of `slope-sim study sensitivity|accuracy`: a sweep from a spec file.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// The committed spec (TOML): the condition, seeds, positions, duration, the base
    /// level and the levels (e.g. recordings/sensitivity/spec.toml).
    #[arg(long)]
    pub spec: PathBuf,
    /// Output directory: levels.md, levels.json, rows.csv, packings.csv, effects.svg,
    /// scatter.svg (and pareto.svg with a rule), jobs.txt, and runs/.
    #[arg(
        long,
        short,
        required_unless_present = "emit_jobs",
        conflicts_with = "emit_jobs"
    )]
    pub out: Option<PathBuf>,
    /// Hand the jobs to a scheduler instead of running them.
    #[command(flatten)]
    pub emit: EmitArgs,
    /// Jobs at once, one thread each (default: one per core). Finished jobs are not run again.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Where the packings go, `DIR/<geometry>/seed-N.mcap` (default OUT/packings): sweeps of
    /// the same seeds can share them.
    #[arg(long)]
    pub packings: Option<PathBuf>,
    /// No progress bar and no table on standard output.
    #[arg(long, short)]
    pub quiet: bool,
    /// The records, the deadline, stale records.
    #[command(flatten)]
    pub records: RecordsArgs,
}

/// This process's command line, each argument quoted where a shell needs it.
pub fn command_line() -> String {
    std::env::args()
        .map(|a| crate::study::job::shell_quote(&a))
        .collect::<Vec<_>>()
        .join(" ")
}

/// Runs a sweep and prints its table.
pub fn run_sweep(a: &SweepArgs) -> anyhow::Result<()> {
    a.emit.check()?;
    let out = a
        .emit
        .emit_jobs
        .clone()
        .or_else(|| a.out.clone())
        .unwrap_or_default();
    let mut s = study::sweep::Sweep::load(&a.spec, out)?;
    if let Some(p) = &a.packings {
        s.packings = p.clone();
    }
    if a.emit.emit_jobs.is_some() {
        s.records.dir = a
            .records
            .emitted()?
            .map(|r| absolute(r, true))
            .transpose()?;
        return emit_sweep(a, s);
    }
    s.records = a.records.options();
    let out = s.out.clone();
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    }
    let started = std::time::Instant::now();
    let rep = study::sweep_run::run_sweep(
        &s,
        a.jobs.unwrap_or(cores).max(1),
        !a.quiet,
        &stop,
        &command_line(),
    )?;
    if !a.quiet {
        if let Ok(md) = std::fs::read_to_string(out.join("levels.md")) {
            print!("{}", md.split("\n## Every statistic").next().unwrap_or(&md));
        }
    }
    eprintln!(
        "{} of {} runs ({} ran now) in {:.0} s wall; wrote {} and the records in {}",
        rep.rows.len(),
        rep.planned,
        rep.ran,
        started.elapsed().as_secs_f64(),
        out.join("levels.md").display(),
        s.records_dir().join("rows").display()
    );
    if rep.interrupted {
        anyhow::bail!(
            "interrupted; the table of the runs finished so far is written (run the same command again to go on)"
        );
    }
    if rep.deadline_reached {
        eprintln!(
            "the deadline passed: commit {} and run the same command again to go on",
            s.records_dir().display()
        );
        return Ok(());
    }
    let failed: Vec<String> = rep
        .rows
        .iter()
        .filter(|r| !r.row.ok())
        .map(|r| {
            format!(
                "{} seed {:?} {}: {}",
                r.level, r.row.seed, r.row.position, r.row.run_status
            )
        })
        .collect();
    if !failed.is_empty() {
        anyhow::bail!(
            "the table is written, but {} run(s) did not run through: {}",
            failed.len(),
            failed.join(" | ")
        );
    }
    Ok(())
}

/// `--emit-jobs DIR` of a sweep: its jobs for a scheduler; runs nothing.
fn emit_sweep(a: &SweepArgs, mut s: study::sweep::Sweep) -> anyhow::Result<()> {
    s.out = absolute(&s.out, true)?;
    s.packings = absolute(&s.packings, true)?;
    s.write_spec()?;
    // `prepare` writes into an existing folder: one per packing geometry.
    for j in s.plan() {
        if let study::job::Job::Prepare { out, .. } = j {
            if let Some(dir) = out.parent() {
                absolute(dir, true)?;
            }
        }
    }
    let e = cluster::emit(
        &s.plan(),
        &StudySpec::Sweep(Box::new(SweepEmitted {
            spec: s.spec.clone(),
            out: s.out.clone(),
            packings: s.packings.clone(),
            records: s.records.dir.clone(),
        })),
        &a.emit.options(s.out.clone())?,
    )?;
    if !a.quiet {
        say_emitted(&e, &s.out);
    }
    Ok(())
}

/// Runs `slope-sim study job`: one run into its directory, and with
/// `--record` its record (the engine fingerprint computed first).
pub fn run_one(a: &JobArgs) -> anyhow::Result<()> {
    let j = RunJob {
        condition: a.condition.name().into(),
        seed: a.seed,
        position: a.position.to_ascii_uppercase(),
        packing: a.packing.clone(),
        duration_s: time("--duration", &a.duration)?,
        frame_interval_s: time("--frame-interval", &a.frame_interval)?,
        smooth_s: time("--smooth", &a.smooth)?,
        dir: a.dir.clone(),
        variant: a.variant.clone().unwrap_or_default(),
        geometry: a.geometry.clone().unwrap_or_default(),
        record: a.record.clone(),
        e_curve: a.e_curve,
    };
    parse_positions(&j.position)?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let s = stop.clone();
        let _ = ctrlc::set_handler(move || s.store(true, Ordering::SeqCst));
    }
    let keyed = match &j.record {
        Some(_) => Some((
            study::fingerprint::fingerprint_in(&j.dir, false)?,
            RunKey::of(&j)?,
        )),
        None => None,
    };
    let t = std::time::Instant::now();
    let row = run_job(&j, &stop)?;
    if let (Some(path), Some((engine, key))) = (&j.record, keyed) {
        if records::is_result(&row) {
            let rec = records::run_record(&j, key, &engine, row.clone());
            records::write(path, &rec, t.elapsed().as_secs_f64())?;
        }
    }
    eprintln!(
        "{}: {} | {} | {}",
        j.dir.display(),
        row.run_status,
        row.class.as_deref().unwrap_or("n/a"),
        row.angle_deg
            .map_or("no face slip".into(), |a| format!("{a:.1}°"))
    );
    if !row.ok() {
        anyhow::bail!(
            "the run did not run through: {} {}",
            row.run_status,
            row.problems.join("; ")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        a: StudyArgs,
    }

    fn parse(extra: &[&str]) -> Result<StudyOptions, StudyError> {
        let mut v = vec!["slope-sim", "--out", "x"];
        v.extend_from_slice(extra);
        options(&Cli::parse_from(v).a, "c".into())
    }

    #[test]
    fn defaults_are_the_papers_study_on_one_packing() {
        let o = parse(&[]).unwrap();
        let letters: Vec<&str> = o.positions.iter().map(|p| p.letter.as_str()).collect();
        assert_eq!(letters, ["A", "B", "C", "D"]);
        assert_eq!((o.duration, o.frame_interval, o.smooth), (1.0, 1e-3, 5e-3));
        assert_eq!(o.conditions, vec![Condition::Literal]);
        assert!(o.from.is_none() && o.seeds.is_none());
        let o = parse(&["--condition", "both", "--seeds", "3..5", "--jobs", "1"]).unwrap();
        assert_eq!(o.conditions, Condition::ALL.to_vec());
        assert_eq!((o.seeds, o.jobs), (Some(vec![3, 4, 5]), 1));
    }

    #[test]
    fn bad_values_name_the_option() {
        let e = parse(&["--duration", "0s"]).unwrap_err();
        assert!(e.to_string().starts_with("--duration"), "{e}");
        let e = parse(&["--duration", "fast"]).unwrap_err();
        assert!(e.to_string().starts_with("--duration `fast`"), "{e}");
        let e = parse(&["--duration", "10ms", "--frame-interval", "20ms"]).unwrap_err();
        assert!(e.to_string().starts_with("--frame-interval"), "{e}");
        let e = parse(&["--positions", "B,X"]).unwrap_err();
        assert!(e.to_string().contains("`X`"), "{e}");
        let e = parse(&["--condition", "rock"]).unwrap_err();
        assert!(e.to_string().starts_with("--condition"), "{e}");
        let e = parse(&["--seeds", "5..3"]).unwrap_err();
        assert!(e.to_string().starts_with("--seeds"), "{e}");
        assert_eq!(parse_seeds("1,3,2").unwrap(), vec![1, 3, 2]);
        assert!(parse_seeds("1,1").is_err() && parse_seeds("x").is_err());
        let e = parse(&["--slurm-partition", "main"]).unwrap_err();
        assert!(e.to_string().starts_with("--slurm-partition `main`"), "{e}");
    }

    #[test]
    fn the_records_flags_reach_the_options() {
        let o = parse(&["--deadline", "2h30m", "--records", "rec", "--accept-mixed"]).unwrap();
        assert_eq!(
            o.records.deadline,
            Some(std::time::Duration::from_secs(9000))
        );
        assert_eq!(o.records.dir.as_deref(), Some(std::path::Path::new("rec")));
        assert!(o.records.accept_mixed && !o.records.rerun_stale);
        assert_eq!(o.records_dir(), std::path::Path::new("rec"));
        assert_eq!(parse(&[]).unwrap().records_dir(), std::path::Path::new("x"));
    }
}

//! `slope-sim study paper [--positions A,B,C,D] [--duration T] [--from LOG] --out DIR`.

use super::run::{parse_positions, run_study, StudyOptions, StudyReport};
use super::StudyError;
use crate::units::parse_time;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Arguments of `slope-sim study`.
#[derive(Debug, Clone, clap::Args)]
pub struct StudyArgs {
    /// Load positions, comma separated, in the order to run them.
    #[arg(long, default_value = "A,B,C,D")]
    pub positions: String,
    /// Simulated loading time per position, e.g. 1s (the paper's) or 20ms.
    #[arg(long, default_value = "1s")]
    pub duration: String,
    /// Time between recorded frames.
    #[arg(long, default_value = "1ms")]
    pub frame_interval: String,
    /// Start every position from this packed log (`slope-sim prepare`'s
    /// output, e.g. recordings/paper-packed/packed.mcap) instead of preparing
    /// the slope first (about 30 s).
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Output directory: index.html, summary.csv, summary.md, study.json and
    /// one folder per position (log, kinematics, analysis).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Threads of each recording (results are identical for any count; 1 is
    /// the fastest on 2 cores, see the README's benchmarks).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Positions recorded at once. Default with 1 thread: all of them, and
    /// the cores are shared among them, so the study takes its total CPU
    /// time over the cores however long each run turns out to be (a run the
    /// watchdog stops early frees its share at once). With more threads:
    /// the cores divided by --threads (a thread team must not share a core).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Moving-average window of E's y-velocity for its peaks, e.g. 10ms (default: the raw frames).
    #[arg(long)]
    pub smooth: Option<String>,
    /// Analyse every Nth recorded frame.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// No progress bar and no table on standard output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Parses `--seeds`: a range `a..b` (inclusive) or a comma list, e.g.
/// `101..105` or `1,3,7`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, String> {
    let t = text.trim();
    let num = |v: &str| {
        v.trim().parse::<u64>().map_err(|_| {
            format!("`{v}` is not a seed (a whole number ≥ 0); write e.g. 1..15 or 1,2,5")
        })
    };
    let seeds: Vec<u64> = match t.split_once("..") {
        Some((a, b)) => {
            let (a, b) = (num(a)?, num(b)?);
            if b < a {
                return Err(format!(
                    "`{t}`: the range ends before it starts; write e.g. 1..15"
                ));
            }
            (a..=b).collect()
        }
        None => t.split(',').map(num).collect::<Result<_, _>>()?,
    };
    let mut sorted = seeds.clone();
    sorted.sort_unstable();
    sorted.dedup();
    if sorted.len() != seeds.len() {
        return Err(format!("`{t}` names a seed twice"));
    }
    if seeds.len() > 10_000 {
        return Err(format!("`{t}` is {} seeds; at most 10000", seeds.len()));
    }
    Ok(seeds)
}

/// Arguments of `slope-sim study soil-rule`.
#[derive(Debug, Clone, clap::Args)]
pub struct SoilRuleArgs {
    /// Rain seeds of the calibration packings (never the study's).
    #[arg(long, default_value = "101..105")]
    pub seeds: String,
    /// Bond-strength factors, comma separated (default: the rule's grid).
    #[arg(long, value_delimiter = ',')]
    pub scales: Vec<f64>,
    /// Simulated time unloaded.
    #[arg(long, default_value = "0.5s")]
    pub duration: String,
    /// Runs at once, one thread each.
    #[arg(long, default_value_t = 2)]
    pub jobs: usize,
    /// Scale the bond stiffnesses with the strengths (the `soil` condition's final form).
    #[arg(long)]
    pub scale_stiffness: bool,
    /// Output directory (packings, logs, rows.csv, summary.md, summary.json).
    #[arg(long, short)]
    pub out: PathBuf,
    /// No line per finished run.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `slope-sim study soil-rule` and prints its summary.
pub fn run_soil_rule(a: &SoilRuleArgs) -> anyhow::Result<()> {
    use super::soil_rule::{self, SoilRuleOptions};
    let seeds = parse_seeds(&a.seeds).map_err(|e| anyhow::anyhow!("--seeds: {e}"))?;
    let scales = if a.scales.is_empty() {
        soil_rule::GRID.to_vec()
    } else {
        a.scales.clone()
    };
    if let Some(bad) = scales.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
        anyhow::bail!("--scales: {bad} is not a factor > 0; write e.g. 1e-3,3e-4");
    }
    let o = SoilRuleOptions {
        seeds,
        scales,
        duration: time("--duration", &a.duration)?,
        out: a.out.clone(),
        jobs: a.jobs.max(1),
        scale_stiffness: a.scale_stiffness,
        progress: !a.quiet,
        ..SoilRuleOptions::default()
    };
    let (rows, v) = soil_rule::run(&o)?;
    print!("{}", soil_rule::summary_markdown(&rows, &o, &v));
    Ok(())
}

/// Positions at once by default: all of them on one thread each (the cores
/// are shared), else one team per group of `threads` cores.
fn default_jobs(threads: usize, positions: usize) -> usize {
    if threads == 1 {
        return positions.max(1);
    }
    let cores = std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1);
    (cores / threads).max(1)
}

fn time(option: &'static str, text: &str) -> Result<f64, StudyError> {
    parse_time(text).map_err(|reason| StudyError::BadOption {
        option,
        text: text.to_string(),
        reason,
    })
}

/// The options of a study from its arguments (checked).
pub fn options(a: &StudyArgs, command: String) -> Result<StudyOptions, StudyError> {
    let positions = parse_positions(&a.positions)?;
    let o = StudyOptions {
        jobs: a
            .jobs
            .unwrap_or_else(|| default_jobs(a.threads.max(1), positions.len())),
        positions,
        duration: time("--duration", &a.duration)?,
        frame_interval: time("--frame-interval", &a.frame_interval)?,
        from: a.from.clone(),
        out: a.out.clone(),
        threads: a.threads.max(1),
        smooth: a
            .smooth
            .as_deref()
            .map(|s| time("--smooth", s))
            .transpose()?,
        every: a.every.max(1),
        progress: !a.quiet,
        command,
    };
    o.validate()?;
    Ok(o)
}

/// Runs `slope-sim study`: the study, then the table on stdout. Fails
/// (after writing the report) when a position's recording or analysis failed.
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
        print!("{}", super::table::to_markdown(&report.rows));
        println!(
            "study of {} position(s) in {:.1} s; wrote {}",
            report.rows.len(),
            report.wall_s,
            opts.out.join("index.html").display()
        );
    }
    let failed = report.failures();
    if !failed.is_empty() {
        let what: Vec<String> = failed
            .iter()
            .map(|r| {
                let mut n = r.notes();
                n.retain(|x| !x.starts_with("no slip surface") && !x.starts_with("early warning"));
                format!("{}: {}", r.position, n.join("; "))
            })
            .collect();
        anyhow::bail!(
            "the report is written ({}), but {} position(s) did not run through: {}",
            opts.out.join("index.html").display(),
            failed.len(),
            what.join(" | ")
        );
    }
    if report.interrupted {
        anyhow::bail!(
            "interrupted; the report of the positions run so far is in {}",
            opts.out.join("index.html").display()
        );
    }
    Ok(report)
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
    fn defaults_are_the_papers_study() {
        let o = parse(&[]).unwrap();
        let letters: Vec<&str> = o.positions.iter().map(|p| p.letter.as_str()).collect();
        assert_eq!(letters, ["A", "B", "C", "D"]);
        assert_eq!(o.duration, 1.0);
        assert_eq!(o.frame_interval, 1e-3);
        assert!(o.from.is_none());
        // One thread each: every position at once, the cores shared.
        assert_eq!((o.threads, o.jobs), (1, 4));
        assert_eq!(parse(&["--positions", "B,D"]).unwrap().jobs, 2);
        assert_eq!(parse(&["--jobs", "1"]).unwrap().jobs, 1);
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        assert_eq!(parse(&["--threads", "2"]).unwrap().jobs, (cores / 2).max(1));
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
    }
}

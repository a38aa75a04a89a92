//! `slope-sim study soil-rule`: the arguments of the `soil` condition's
//! calibration, turned into [`SoilRuleOptions`](crate::study::soil_rule::SoilRuleOptions).

use super::records::RecordsArgs;
use super::study::{command_line, time};
use crate::study::options::parse_seeds;
use std::path::PathBuf;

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
    /// The records, the deadline, stale records.
    #[command(flatten)]
    pub records: RecordsArgs,
}

/// Runs `slope-sim study soil-rule` and prints its summary.
pub fn run_soil_rule(a: &SoilRuleArgs) -> anyhow::Result<()> {
    use crate::study::soil_rule::{self, SoilRuleOptions};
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
        records: a.records.options(),
        command: command_line(),
        ..SoilRuleOptions::default()
    };
    let r = soil_rule::run(&o)?;
    print!("{}", soil_rule::summary_markdown(&r.rows, &o, &r.verdict));
    eprintln!(
        "{} of {} runs ({} ran now); the records are in {}",
        r.rows.len(),
        r.planned,
        r.ran,
        o.records.dir_or(&o.out).join("rows").display()
    );
    if r.deadline_reached {
        eprintln!(
            "the deadline passed: commit the records and run the same command again to go on"
        );
    }
    Ok(())
}

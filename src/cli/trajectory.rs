//! `slope-sim study trajectory`: the arguments of [`crate::study::trajectory`]'s study,
//! and the table on standard output.

use crate::study::trajectory::{self, AccuracyOptions};
use std::path::PathBuf;

/// `slope-sim study trajectory` options.
#[derive(Debug, Clone, clap::Args)]
pub struct AccuracyArgs {
    /// Packed slope to load (from `slope-sim prepare`).
    #[arg(long, default_value = "recordings/paper-packed/packed.mcap")]
    pub from: PathBuf,
    /// Plate position: A, B, C, D or an x such as -62.5mm.
    #[arg(long, default_value = "B")]
    pub load_position: String,
    /// Simulated time of each run.
    #[arg(long, default_value = "30ms")]
    pub duration: String,
    /// dt fraction of the reference run (the finest step).
    #[arg(long, default_value_t = 0.05)]
    pub finest: f64,
    /// Output directory (runs, table, figure).
    #[arg(long, default_value = "accuracy")]
    pub out: PathBuf,
    /// Only these variants (names as in the table, e.g. dt-0.05,dt-0.4,threads-2).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// Moving average applied to E's y-velocity before it is compared (the
    /// paper's Fig. 4 curves are smooth; raw 1 ms samples of a mean over ~10
    /// grains carry bond-break spikes whose 50 µs shifts dominate a pointwise
    /// error). The raw error is reported too.
    #[arg(long, default_value = "5ms")]
    pub smooth: String,
    /// Reuse the logs already in OUT/runs (their recorded wall time and
    /// outcome) instead of running again: rescoring costs seconds.
    #[arg(long)]
    pub reuse: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
}

impl AccuracyArgs {
    /// The study's options.
    pub fn options(&self) -> anyhow::Result<AccuracyOptions> {
        Ok(AccuracyOptions {
            from: self.from.clone(),
            load_x_m: super::sim::parse_load_position(&self.load_position)?,
            duration: self.duration.clone(),
            finest: self.finest,
            out: self.out.clone(),
            only: self.only.clone(),
            smooth: self.smooth.clone(),
            reuse: self.reuse,
            quiet: self.quiet,
        })
    }
}

/// `slope-sim study trajectory`: runs the study, then prints its table.
pub fn trajectory(a: &AccuracyArgs) -> anyhow::Result<()> {
    trajectory::run(&a.options()?).map(|rows| {
        if let Ok(md) = std::fs::read_to_string(a.out.join("accuracy.md")) {
            print!("{md}");
        }
        eprintln!("{} runs; wrote {}", rows.len(), a.out.display());
    })
}

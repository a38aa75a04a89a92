//! The `slope-topo export` subcommand: its arguments, turned into [`ExportOptions`].

use crate::export::{export, ExportError, ExportFormat, ExportOptions};
use crate::replay::window::WindowSpec;
use std::path::PathBuf;

super::value_enum!(ExportFormat {
    Vtk => "vtk", "VTK XML PolyData: `frame_NNNNNN.vtp` per frame and `frames.pvd` (ParaView)";
    Csv => "csv", "`particles.csv`, `links.csv` and `broken_bonds.csv` in long format (pandas)";
});

/// Arguments of `slope-topo export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The log (`slope-sim record` output; plain or `--compact`).
    pub log: PathBuf,
    /// `vtk`: a .vtp per frame and frames.pvd (ParaView); `csv`: long tables (pandas).
    #[arg(long, value_enum)]
    pub format: ExportFormat,
    /// One time (`0.6s`: the recorded frame nearest it) or a range (`0.2s..1.0s`, inclusive), as in `analyze`.
    #[arg(long, default_value = "0s..1e9s")]
    pub window: WindowSpec,
    /// Export every Nth frame of the window, as in `analyze`.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Output directory (created if missing; files of the same names are replaced).
    #[arg(long)]
    pub out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `export` and prints what it wrote.
pub fn run(a: &ExportArgs) -> Result<(), ExportError> {
    let opts = ExportOptions {
        format: a.format,
        window: a.window,
        every: a.every,
        out: a.out.clone(),
        progress: !a.quiet,
    };
    let r = export(&a.log, &opts)?;
    println!(
        "exported {} frames [{:.4} s, {:.4} s] of {} ({} bonds broken by the last), {} files → {}",
        r.frames,
        r.time_range.0,
        r.time_range.1,
        a.log.display(),
        r.broken_bonds,
        r.files.len(),
        a.out.display()
    );
    Ok(())
}

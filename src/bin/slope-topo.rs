//! `slope-topo`: replay a log and analyse it.
use clap::{CommandFactory, Parser, Subcommand};
use slope::cli;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "slope-topo",
    version = slope::build_info::VERSION,
    about = "Replay slope logs and compute force-chain topology"
)]
struct Cli {
    /// Read damaged logs: skip their damaged chunks and say so on stderr,
    /// instead of refusing them (not for export-viz, which copies the file
    /// as it is: `recover` it first).
    #[arg(long, global = true)]
    allow_damaged: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Topics, time range, scene summary and run status of a log.
    Info(cli::replay::InfoArgs),
    /// Check a log: CRCs, indexes, statistics, decoding, finite values (exit 1 on problems).
    Verify(cli::replay::VerifyArgs),
    /// Rebuild a truncated, unfinished or damaged log from its intact chunks (docs/reliability.md).
    Recover(cli::replay::RecoverArgs),
    /// Persistence barcodes (H0–H2) of a point cloud, distance matrix (Rips) or filtered graph (flag).
    Ph(cli::topo::PhArgs),
    /// Velocity fields, monitoring point, plate force, broken bonds and the slip surface (figures, CSV, JSON).
    Kinematics(cli::kinematics::KinematicsArgs),
    /// Force-chain topology of a window: barcodes, indicators, figures and the early warning.
    Analyze(cli::analyze::AnalyzeArgs),
    /// A log's frames as VTK XML PolyData (.vtp per frame + .pvd, ParaView) or long CSV tables (pandas).
    Export(cli::export::ExportArgs),
    /// Copy a log and add the viewer topics (/viz/*, /tf) for Foxglove-style viewers.
    ExportViz(cli::viz::ExportVizArgs),
    /// Print a shell completion script (bash, zsh, fish, elvish, powershell).
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
}

fn main() -> ExitCode {
    slope::signals::default_sigpipe();
    let cli = Cli::parse();
    if cli.allow_damaged && matches!(cli.cmd, Cmd::ExportViz(_)) {
        eprintln!("error: export-viz copies the log record by record and cannot leave damage out; run `slope-topo recover LOG FIXED.mcap` and export FIXED.mcap (its damage stays on record)");
        return ExitCode::from(2);
    }
    slope::replay::set_allow_damaged(cli.allow_damaged);
    let result = match cli.cmd {
        Cmd::Info(a) => cli::replay::info(&a),
        Cmd::Verify(a) => cli::replay::verify(&a),
        Cmd::Recover(a) => cli::replay::recover(&a),
        Cmd::Ph(a) => cli::topo::run(&a).map(|()| ExitCode::SUCCESS),
        Cmd::Kinematics(a) => cli::kinematics::run(&a)
            .map(|_| ExitCode::SUCCESS)
            .map_err(Into::into),
        Cmd::Analyze(a) => cli::analyze::run(&a)
            .map(|()| ExitCode::SUCCESS)
            .map_err(Into::into),
        Cmd::Export(a) => cli::export::run(&a)
            .map(|()| ExitCode::SUCCESS)
            .map_err(Into::into),
        Cmd::ExportViz(a) => cli::viz::run(&a)
            .map(|()| ExitCode::SUCCESS)
            .map_err(Into::into),
        Cmd::Completions { shell } => {
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "slope-topo",
                &mut std::io::stdout(),
            );
            Ok(ExitCode::SUCCESS)
        }
    };
    result.unwrap_or_else(|e| {
        eprintln!("error: {}", slope::error_chain::describe(&e));
        ExitCode::from(2)
    })
}

//! `slope-topo`: replay a log and analyse it.
use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "slope-topo",
    version,
    about = "Replay slope logs and compute force-chain topology"
)]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Persistence barcodes (H0–H2) of a point cloud, distance matrix (Rips) or filtered graph (flag).
    Ph(slope::topo::cli::PhArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.cmd {
        Cmd::Ph(args) => slope::topo::cli::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("slope-topo: error: {e:#}");
            ExitCode::from(2)
        }
    }
}

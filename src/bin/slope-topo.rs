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
enum Cmd {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.cmd {}
}

//! `slope-sim bench`: particle-steps per second on the peer scene.
use clap::Args;

/// Benchmark options.
#[derive(Debug, Args)]
pub struct BenchArgs {}

/// Run the benchmark.
pub fn run(_args: &BenchArgs) -> anyhow::Result<()> {
    Ok(())
}

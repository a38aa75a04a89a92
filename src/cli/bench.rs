//! `slope-sim bench`: the arguments of [`crate::bench`].

use crate::bench::{self, BenchOptions};
use clap::Args;

/// Benchmark options.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Settling steps before the timed segments (LIGGGHTS peer: 200000).
    #[arg(long, default_value_t = 200_000)]
    pub settle: u64,
    /// Steps of each timed segment (LIGGGHTS peer: 50000).
    #[arg(long, default_value_t = 50_000)]
    pub steps: u64,
    /// Thread counts to measure.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub threads: Vec<usize>,
    /// Particle counts for the scaling table (`--scaling` with no value: skip it).
    #[arg(long, value_delimiter = ',', num_args = 0.., default_value = "1000,4000,16000,64000")]
    pub scaling: Vec<usize>,
    /// Steps per scaling point.
    #[arg(long, default_value_t = 2_000)]
    pub scaling_steps: u64,
    /// Add a 100 000-particle point to the scaling table (opt-in: about a minute).
    #[arg(long)]
    pub large: bool,
    /// Skip the peer-slope segments (e.g. to run only the scaling table).
    #[arg(long)]
    pub no_peer: bool,
    /// Print only the slot-cost table: the same settled pile with one slot
    /// changed at a time, measured side by side, interleaved.
    #[arg(long)]
    pub slots: bool,
    /// Particles of the slot-cost pile.
    #[arg(long, default_value_t = 4_000)]
    pub slot_particles: usize,
    /// Timed steps per slot variant and round.
    #[arg(long, default_value_t = 1_000)]
    pub slot_steps: u64,
    /// Rounds over all slot variants (the fastest round of each is reported).
    #[arg(long, default_value_t = 5)]
    pub slot_rounds: usize,
    /// Also print where each segment's step time goes: the first half kick,
    /// neighbour rebuilds, the force phase (slowest member and each
    /// member) and the serial rest (five more clock reads per step).
    #[arg(long)]
    pub phases: bool,
}

impl BenchArgs {
    /// The benchmark's options.
    pub fn options(&self) -> BenchOptions {
        BenchOptions {
            settle: self.settle,
            steps: self.steps,
            threads: self.threads.clone(),
            scaling: self.scaling.clone(),
            scaling_steps: self.scaling_steps,
            large: self.large,
            no_peer: self.no_peer,
            slots: self.slots,
            slot_particles: self.slot_particles,
            slot_steps: self.slot_steps,
            slot_rounds: self.slot_rounds,
            phases: self.phases,
        }
    }
}

/// Runs `slope-sim bench`.
pub fn run(a: &BenchArgs) -> anyhow::Result<()> {
    bench::run(&a.options())
}

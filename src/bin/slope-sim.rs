//! `slope-sim`: run DEM scenes, verify the physics, benchmark.
use clap::{CommandFactory, Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "slope-sim",
    version = slope::build_info::VERSION,
    about = "Planar DEM for granular slopes (Hertz-Mindlin + bonded particles), recorded to MCAP"
)]
struct Cli {
    /// Read damaged logs (`record --from`, `study --from`): skip their damaged
    /// chunks and say so, instead of refusing them.
    #[arg(long, global = true)]
    allow_damaged: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run the built-in verification suite (Chung & Ooi 2011 tests 1-8 and more) and print a table.
    Verify {
        /// Only the fast subset (what `cargo test` runs).
        #[arg(long)]
        fast: bool,
    },
    /// Benchmark particle-steps per second on the 1637-sphere slope, 1 and 2 threads.
    Bench(slope::cli::bench::BenchArgs),
    /// Run a scene and record every frame and event to an MCAP log.
    Record(Box<slope::cli::sim::RecordArgs>),
    /// Prepare the paper's slope once (rain, settle, carve, settle, bond) and save it as a checkpoint log.
    Prepare(slope::cli::sim::PrepareArgs),
    /// Studies over many runs: `paper` (the A–D load positions with an HTML report),
    /// `sensitivity` and `accuracy` (sweeps from a spec), `trajectory` (one run against the finest dt).
    #[command(subcommand)]
    Study(StudyCmd),
    /// Print a shell completion script: `slope-sim completions bash > ~/.local/share/bash-completion/completions/slope-sim`.
    Completions {
        /// The shell (bash, zsh, fish, elvish, powershell).
        shell: clap_complete::Shell,
    },
}

#[derive(Subcommand)]
enum StudyCmd {
    /// The paper's study: conditions x packings x load positions A-D, each run read the same way,
    /// statistics and the paper's claims with verdicts in DIR/index.html.
    Paper(Box<slope::cli::study::StudyArgs>),
    /// What the paper leaves out: one-at-a-time levels around the soil condition on the same
    /// packings, each level's change in the slip-angle trend with its interval (--spec).
    Sensitivity(slope::cli::study::SweepArgs),
    /// Speed against accuracy on ensemble statistics: knob levels against a fine reference on
    /// the same packings, and the declared rule's pick (--spec).
    Accuracy(slope::cli::study::SweepArgs),
    /// One trajectory against the finest dt, point by point: where runs are comparable (before
    /// the first bond break) and the convergence order there (table + Pareto figure).
    Trajectory(slope::cli::trajectory::AccuracyArgs),
    /// One run of a study (the command a study's manifest lists for each run).
    Job(slope::cli::study::JobArgs),
    /// Gather a study whose jobs ran elsewhere (`study paper --emit-jobs DIR`, then Slurm) into
    /// the same summary and report as a local run; lists each missing or failed job's rerun command.
    Collect(slope::cli::study::CollectArgs),
    /// The `soil` condition's calibration: the unloaded slope of calibration packings at each
    /// bond-strength factor of the rule's grid (docs/paper-study.md, Conditions).
    SoilRule(slope::cli::study::SoilRuleArgs),
}

fn main() -> ExitCode {
    slope::signals::default_sigpipe();
    let cli = Cli::parse();
    slope::replay::set_allow_damaged(cli.allow_damaged);
    let result = match cli.cmd {
        Cmd::Verify { fast } => {
            let level = if fast {
                slope::verification::Level::Fast
            } else {
                slope::verification::Level::Full
            };
            let rows = slope::verification::run_suite(level);
            print!("{}", slope::verification::format_table(&rows));
            if !rows.iter().all(|r| r.pass()) {
                // A failed check, not a usage error: exit 1 (docs/cli.md).
                eprintln!("error: verification failed (the rows marked FAIL above)");
                return ExitCode::from(1);
            }
            Ok(())
        }
        Cmd::Bench(args) => slope::cli::bench::run(&args),
        Cmd::Completions { shell } => {
            clap_complete::generate(
                shell,
                &mut Cli::command(),
                "slope-sim",
                &mut std::io::stdout(),
            );
            Ok(())
        }
        Cmd::Record(args) => match slope::cli::sim::record(&args) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Cmd::Prepare(args) => slope::cli::sim::prepare(&args),
        Cmd::Study(StudyCmd::Sensitivity(args)) | Cmd::Study(StudyCmd::Accuracy(args)) => {
            slope::cli::study::run_sweep(&args)
        }
        Cmd::Study(StudyCmd::Trajectory(args)) => slope::cli::trajectory::trajectory(&args),
        Cmd::Study(StudyCmd::SoilRule(args)) => slope::cli::study::run_soil_rule(&args),
        Cmd::Study(StudyCmd::Job(args)) => slope::cli::study::run_one(&args),
        Cmd::Study(StudyCmd::Collect(args)) => slope::cli::study::run_collect(&args),
        Cmd::Study(StudyCmd::Paper(args)) => {
            let command = std::env::args().collect::<Vec<_>>().join(" ");
            slope::cli::study::paper(&args, command)
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", slope::error_chain::describe(&e));
            ExitCode::from(2)
        }
    }
}

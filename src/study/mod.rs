//! The paper's study (`slope-sim study paper`): conditions × packings ×
//! the load positions A–D of Zhang et al. §3.3, every run an independent
//! job, read the same way, gathered into statistics, the paper's claims with
//! verdicts, and one report.
//!
//! One concept per module:
//! - [`options`]: what a paper study runs; its seeds and positions parsed.
//! - [`ensemble`]: the plan (packings, runs), the manifest, the local runner.
//! - [`cluster`]: the jobs for a Slurm cluster (`--emit-jobs`): manifest, job arrays, per-task logs.
//! - [`spec`]: what an emitted study is (`study.json`), for `collect` to rebuild it.
//! - [`collect`]: `study collect`: the report of jobs that ran elsewhere, and what they lack.
//! - [`job`]: one job: prepare a packing, or record, read and reduce a run to its row.
//! - [`records`]: each finished job's committed record and the resume from records.
//! - [`pool`]: jobs a few at a time, none started after Ctrl-C or the deadline.
//! - [`fingerprint`]: the engine fingerprint every record carries.
//! - [`row`]: one run's readings; CSV.
//! - [`stats`]: means, bootstrap and Wilson intervals, binomial tails,
//!   Spearman with a permutation test, Kolmogorov–Smirnov.
//! - [`summary`]: per-condition statistics and the claims table with its verdict rules.
//! - [`claims`]: the v2 claims table, each claim against a declared null or
//!   control; [`nulls`]: its geometric nulls; [`hypothesis`]: its tests and Holm's adjustment;
//!   [`h1_place`]: where a run's H1 bars lie against its slip boundary.
//! - [`report`], [`html`], [`figures`]: the files and the page.
//! - [`order`]: a packing's hexatic order (ψ6).
//! - [`variant`]: what a sweep changes around a condition (model, loading, packing geometry).
//! - [`sweep`], [`sweep_stats`], [`sweep_report`], [`sweep_run`]: one-at-a-time levels around
//!   a base on the same packings (the sensitivity and accuracy studies), paired statistics,
//!   the files, and the runner that ties them together; [`floor_rule`]: accuracy rule v2.
//! - [`soil_rule`]: the `soil` condition's calibration (unloaded standing runs).
//! - [`trajectory`]: the single-trajectory speed–accuracy study (`slope-sim study
//!   trajectory`): one load case, one knob at a time, each scored against the finest run
//!   (not the `study accuracy` sweep, which is a [`sweep`]).
//!
//! The subcommands' arguments are in `crate::cli::study`.

pub mod claims;
pub mod cluster;
pub mod collect;
pub mod ensemble;
mod error;
pub mod figures;
pub mod fingerprint;
pub mod floor_rule;
pub mod h1_place;
pub mod html;
pub mod hypothesis;
pub mod job;
pub mod nulls;
pub mod options;
pub mod order;
pub mod pool;
pub mod records;
pub mod report;
pub mod row;
pub mod soil_rule;
pub mod spec;
pub mod stats;
pub mod summary;
pub mod sweep;
pub mod sweep_report;
pub mod sweep_run;
pub mod sweep_stats;
pub mod trajectory;
pub mod variant;

pub use error::{Cause, StudyError};

//! Running a sweep ([`super::sweep`]): the plan's manifest, the jobs not yet
//! finished, then the rows, the level table ([`super::sweep_stats`]) and
//! the files ([`super::sweep_report`]).

use super::ensemble::{execute, write_manifest, Executed};
use super::job::{wall_s, Job, RunJob};
use super::row::RunRow;
use super::sweep::{Sweep, SweepRow};
use super::{sweep_report, sweep_stats, StudyError};
use std::sync::atomic::AtomicBool;

/// Runs a sweep: plans, writes the manifest, runs what is not finished,
/// and writes the rows, the level table and the figures.
pub fn run_sweep(
    s: &Sweep,
    n_jobs: usize,
    progress: bool,
    stop: &AtomicBool,
) -> Result<SweepReport, StudyError> {
    std::fs::create_dir_all(&s.out).map_err(|source| StudyError::OutputDir {
        path: s.out.display().to_string(),
        source,
    })?;
    let jobs = s.plan();
    write_manifest(&s.out, &jobs, "slope-sim")?;
    s.write_spec()?;
    let Executed { rows, ran, .. } = execute(&jobs, n_jobs, progress, stop)?;
    let runs: Vec<&RunJob> = jobs.iter().filter_map(Job::as_run).collect();
    if rows.len() != runs.len() {
        return Err(StudyError::Interrupted {
            done: rows.len(),
            total: runs.len(),
        });
    }
    let (rows, table) = write_report(s, rows.into_iter().map(Some).collect())?;
    Ok(SweepReport { rows, table, ran })
}

/// Writes the rows, the level table and the figures from each planned
/// run's row in plan order (`None`: the run gave none; it is left out of
/// every statistic, and `levels.md` counts it as planned).
pub fn write_report(
    s: &Sweep,
    rows: Vec<Option<RunRow>>,
) -> Result<(Vec<SweepRow>, sweep_stats::LevelTable), StudyError> {
    let jobs = s.plan();
    let runs: Vec<&RunJob> = jobs.iter().filter_map(Job::as_run).collect();
    let mut level_of = Vec::new();
    for l in s.levels() {
        for _ in &s.seeds {
            for _ in s.positions_of(l) {
                level_of.push(l);
            }
        }
    }
    let packing_order = sweep_stats::packing_order(s);
    let order_of = |j: &RunJob| {
        let key = j.packing.display().to_string();
        packing_order.iter().find(|o| o.packing == key)
    };
    let mut sweep_rows = Vec::new();
    let mut walls = Vec::new();
    for ((row, l), j) in rows.into_iter().zip(&level_of).zip(&runs) {
        let Some(row) = row else { continue };
        walls.push(wall_s(j));
        sweep_rows.push(SweepRow {
            level: l.name.clone(),
            factor: l.factor.clone(),
            psi6_mean: order_of(j).map(|o| o.psi6_mean),
            psi6_above_0_9: order_of(j).map(|o| o.psi6_above_0_9),
            row,
        });
    }
    let table = sweep_stats::level_table(s, &sweep_rows, &walls);
    sweep_report::write(s, &sweep_rows, &table, &packing_order)?;
    Ok((sweep_rows, table))
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Every run's row, in plan order.
    pub rows: Vec<SweepRow>,
    /// The statistics per level.
    pub table: sweep_stats::LevelTable,
    /// Runs that ran now.
    pub ran: usize,
}

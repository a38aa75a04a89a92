//! Running a sweep ([`super::sweep`]): the plan's manifest, the jobs that
//! have no record yet, then the rows, the level table
//! ([`super::sweep_stats`]) and the files ([`super::sweep_report`]).

use super::ensemble::{execute, write_manifest, Execution};
use super::fingerprint::fingerprint_in;
use super::job::{Job, RunJob};
use super::order::PackingOrder;
use super::pool::Gate;
use super::records::{Done, Provenance};
use super::sweep::{Sweep, SweepRow};
use super::{floor_rule, sweep_report, sweep_stats, StudyError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Runs a sweep: plans, writes the manifest, runs what has no record, and
/// writes the rows, the level table and the figures (`command`: the
/// study's command line, for the rerun of stale records).
pub fn run_sweep(
    s: &Sweep,
    n_jobs: usize,
    progress: bool,
    stop: &AtomicBool,
    command: &str,
) -> Result<SweepReport, StudyError> {
    let started = Instant::now();
    crate::files::create_dir(&s.out).map_err(StudyError::OutputDir)?;
    let engine = fingerprint_in(&s.out, progress)?;
    let jobs = s.plan();
    write_manifest(&s.out, &jobs, "slope-sim")?;
    s.write_spec()?;
    let gate = Gate {
        stop,
        deadline: s.records.deadline.map(|d| started + d),
    };
    let ex = execute(
        &jobs,
        &Execution {
            n_jobs,
            progress,
            gate: &gate,
            engine: &engine,
            records: &s.records,
        },
    )?;
    ex.refuse_stale(&engine, &s.records, command)?;
    let prov = ex.provenance(&engine);
    let (rows, table) = write_report(s, ex.results, &prov)?;
    Ok(SweepReport {
        rows,
        table,
        ran: ex.ran,
        planned: prov.planned,
        interrupted: stop.load(Ordering::SeqCst),
        deadline_reached: ex.deadline_reached,
    })
}

/// Writes the rows, the level table and the figures from each planned
/// run's result in plan order (`None`: the run has none; it is left out of
/// every statistic, and `levels.md` counts it as planned).
pub fn write_report(
    s: &Sweep,
    results: Vec<Option<Done>>,
    prov: &Provenance,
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
    // Each packing's order, from the first record of a run on it.
    let order: Vec<PackingOrder> = jobs
        .iter()
        .filter_map(|j| match j {
            Job::Prepare { seed, out, .. } => {
                let p = &runs
                    .iter()
                    .zip(&results)
                    .find_map(|(r, d)| d.as_ref().filter(|_| r.packing == *out))?
                    .record
                    .body
                    .packing;
                let name = out.strip_prefix(&s.packings).unwrap_or(out);
                Some(PackingOrder {
                    packing: name
                        .components()
                        .map(|c| c.as_os_str().to_string_lossy().into_owned())
                        .collect::<Vec<_>>()
                        .join("/"),
                    seed: *seed,
                    psi6_mean: p.psi6_mean?,
                    psi6_above_0_9: p.psi6_above_0_9?,
                })
            }
            Job::Run(_) => None,
        })
        .collect();
    let mut sweep_rows = Vec::new();
    let mut walls = Vec::new();
    for (done, l) in results.into_iter().zip(&level_of) {
        let Some(done) = done else { continue };
        walls.push(done.wall_s);
        let p = &done.record.body.packing;
        sweep_rows.push(SweepRow {
            level: l.name.clone(),
            factor: l.factor.clone(),
            psi6_mean: p.psi6_mean,
            psi6_above_0_9: p.psi6_above_0_9,
            row: done.record.body.row,
        });
    }
    let table = sweep_stats::level_table(s, &sweep_rows);
    let walls = sweep_stats::walls(&table, &sweep_rows, &walls);
    let floor = match (&s.spec.floor_rule, &s.spec.rule) {
        (Some(f), Some(widths)) => Some(floor_rule::judge(s, f, widths, &sweep_rows)),
        _ => None,
    };
    let mut dirs = vec![s.out.as_path()];
    if s.records_dir() != s.out {
        dirs.push(s.records_dir());
    }
    let summary = sweep_report::Summary {
        rows: &sweep_rows,
        table: &table,
        walls: &walls,
        floor: floor.as_ref(),
        order: &order,
    };
    for d in dirs {
        sweep_report::write(d, s, &summary, prov)?;
    }
    Ok((sweep_rows, table))
}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepReport {
    /// Every run's row that has a record, in plan order.
    pub rows: Vec<SweepRow>,
    /// The statistics per level.
    pub table: sweep_stats::LevelTable,
    /// Runs that ran now.
    pub ran: usize,
    /// Runs planned.
    pub planned: usize,
    /// Whether Ctrl-C stopped it.
    pub interrupted: bool,
    /// Whether the deadline left runs unstarted.
    pub deadline_reached: bool,
}

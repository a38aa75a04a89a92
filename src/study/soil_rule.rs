//! The `soil` condition's calibration (docs/paper-study.md, Conditions): the
//! prepared slope, unloaded, in the `soil` condition with both bond strengths
//! scaled by each factor of a grid, on calibration packings never used in the
//! study. The weakest factor at which every packing stands (and every
//! stronger one too) is s*; the condition uses the smallest grid value at or
//! above 3·s*.
//!
//! A slope *stands* at a factor when, after the run: no grain is more than
//! 1 d from where it started, at most 0.5 % of the bonds have broken, and
//! every grain within 1.5 d of the crest corner has moved less than 0.1 d.
//! A run stops as soon as it fails a criterion that cannot recover (too many
//! bonds broken, a grain more than 1 d away).
//!
//! Each finished run writes its record ([`super::records`]) into
//! `rows/scale-S/seed-N.json` of the records' directory (`--records`,
//! default the output directory); a run whose record is there is not run
//! again, and its packing is not prepared.

use super::fingerprint::fingerprint_in;
use super::pool::{pool, Gate};
use super::records::{self, describe_stale, Found, Provenance, Record, RecordsOptions, Stale};
use super::StudyError;
use crate::config::raw::RawScene;
use crate::kinematics::profile::SlopeProfile;
use crate::presets::paper;
use crate::record::{McapOptions, RunOutcome};
use crate::runs::recording::{record_run, Hooks, RecordingOptions, Start};
use crate::runs::start::{RunSetup, Source};
use crate::sim::{World, WorldOptions};
use anyhow::Context;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// The grid of the rule, strongest first.
pub const GRID: [f64; 7] = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5];

/// The rule's factor of safety on s*.
pub const SAFETY: f64 = 3.0;

/// "No grain left the slope": no grain farther than this from its start, d.
pub const LEFT_SLOPE_D: f64 = 1.0;
/// Bonds that may break, fraction of those formed.
pub const MAX_BROKEN_FRACTION: f64 = 0.005;
/// Grains within this distance of the crest corner are the crest's, d.
pub const CREST_RADIUS_D: f64 = 1.5;
/// How far the crest may move, d.
pub const CREST_MOVE_D: f64 = 0.1;

/// What the calibration runs.
#[derive(Debug, Clone)]
pub struct SoilRuleOptions {
    /// Rain seeds of the calibration packings.
    pub seeds: Vec<u64>,
    /// The bond-strength factors.
    pub scales: Vec<f64>,
    /// Simulated time unloaded, s.
    pub duration: f64,
    /// Time step as a fraction of the condition's stability limit.
    pub dt_fraction: f64,
    /// Scale the bond stiffnesses with the strengths (the `soil` condition's
    /// final form), keeping Tab. 2's breaking displacements.
    pub scale_stiffness: bool,
    /// Output directory: packings, logs, rows, summary.
    pub out: PathBuf,
    /// Runs at once, one thread each.
    pub jobs: usize,
    /// Print a line per finished run on stderr.
    pub progress: bool,
    /// Where the records go, the deadline, and how stale records are met.
    pub records: RecordsOptions,
    /// The command line, for the rerun of stale records.
    pub command: String,
}

impl Default for SoilRuleOptions {
    fn default() -> Self {
        SoilRuleOptions {
            seeds: (101..=105).collect(),
            scales: GRID.to_vec(),
            duration: 0.5,
            dt_fraction: paper::LOADING_DT_FRACTION,
            scale_stiffness: false,
            out: PathBuf::from("soil-rule"),
            jobs: 2,
            progress: true,
            records: RecordsOptions::default(),
            command: "slope-sim study soil-rule".into(),
        }
    }
}

/// One standing run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandingRow {
    /// Rain seed of the packing.
    pub seed: u64,
    /// Bond-strength factor.
    pub scale: f64,
    /// All three criteria hold.
    pub stands: bool,
    /// The largest distance a grain moved, d.
    pub max_move_d: f64,
    /// Grains farther than 1 d from their start.
    pub grains_left: usize,
    /// Bonds formed at the start.
    pub bonds: usize,
    /// Bonds broken during the run.
    pub bonds_broken: u64,
    /// Grains within 1.5 d of the crest corner.
    pub crest_grains: usize,
    /// The largest distance a crest grain moved, d.
    pub crest_move_d: f64,
    /// Kinetic energy at the end, J.
    pub kinetic_energy_j: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// The critical step it is a fraction of, s.
    pub dt_critical_s: f64,
    /// The commit the run was made with.
    pub commit: String,
    /// How the run ended (`complete`, or why not).
    pub status: String,
    /// Wall time, s (the machine's: kept beside the record, not in it).
    #[serde(skip)]
    pub wall_s: f64,
}

/// What makes two standing runs the same job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandingKey {
    /// Rain seed of the packing.
    pub seed: u64,
    /// Bond-strength factor.
    pub scale: f64,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Time step as a fraction of the limit.
    pub dt_fraction: f64,
    /// Stiffnesses scaled with the strengths.
    pub scale_stiffness: bool,
}

/// A standing run's result in its record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Standing {
    /// The row.
    pub row: StandingRow,
}

/// A standing run's record.
pub type StandingRecord = Record<StandingKey, Standing>;

/// The rule's outcome.
#[derive(Debug, Clone, Serialize)]
pub struct SoilRuleVerdict {
    /// The weakest factor at which every packing stands, with every stronger one.
    pub s_star: Option<f64>,
    /// The weakest factor of the grid stands: s* may lie lower.
    pub s_star_is_upper_bound: bool,
    /// The factor the `soil` condition uses: the smallest grid value ≥ 3·s*.
    pub s_soil: Option<f64>,
    /// Whether the slope stands at the "kPa reading" of Tab. 2 (factor 1e-3) in every packing.
    pub kpa_reading_stands: Option<bool>,
}

fn packing_path(out: &Path, seed: u64) -> PathBuf {
    out.join("packings").join(format!("seed-{seed}.mcap"))
}

/// The scene edit of a standing run: both bond strengths × `scale` (and
/// both stiffnesses with `scale_stiffness`), no plate. The packing's scene
/// must be bonded.
fn unloaded_edit(scale: f64, scale_stiffness: bool) -> impl Fn(&mut RawScene) {
    move |raw: &mut RawScene| {
        if let Some(b) = raw.bonds.as_mut() {
            b.normal_strength *= scale;
            b.shear_strength *= scale;
            if scale_stiffness {
                b.normal_stiffness *= scale;
                b.shear_stiffness *= scale;
            }
        }
        raw.plate = None;
    }
}

/// Runs one packing at one factor into `log` and measures the criteria.
pub fn standing_run(
    packed: &Path,
    seed: u64,
    scale: f64,
    o: &SoilRuleOptions,
    log: &Path,
) -> anyhow::Result<StandingRow> {
    let started = std::time::Instant::now();
    // The criteria are measured from the packing as it was checkpointed.
    let ck = crate::runs::start::read_checkpoint(packed, None)?;
    if !ck.bonds_created {
        anyhow::bail!(
            "{} is not bonded; give a packing from `slope-sim prepare`",
            packed.display()
        );
    }
    let start: Vec<[f64; 2]> = ck.x.iter().zip(&ck.y).map(|(&x, &y)| [x, y]).collect();
    let raw = crate::config::parse_toml(&ck.scene_toml, &packed.display().to_string())?;
    let mut radius = crate::runs::start::list_radii(&raw, start.len());
    radius.resize(start.len(), paper::RADIUS);
    let bonds = ck.bond_i.len();
    let profile = SlopeProfile::new(&start, &radius).context("the packing has no particles")?;
    let d = profile.d;
    let crest: Vec<usize> = (0..start.len())
        .filter(|&k| {
            (start[k][0] - profile.crest[0]).hypot(start[k][1] - profile.crest[1])
                <= CREST_RADIUS_D * d
        })
        .collect();
    // A run that has already failed a criterion that cannot recover (more
    // bonds broken than allowed, a grain more than 1 d away) stops there.
    let stop = AtomicBool::new(false);
    let broken0 = ck.bonds_broken as u64;
    let mut failed_at: Option<f64> = None;
    let mut check = |w: &World| {
        let broken = w.bonds.as_ref().map_or(0, |b| b.broken) - broken0;
        let left =
            w.p.pos
                .iter()
                .zip(&start)
                .any(|(p, s)| (p.x - s[0]).hypot(p.y - s[1]) > LEFT_SLOPE_D * d);
        if failed_at.is_none() && ((broken as f64) > MAX_BROKEN_FRACTION * bonds as f64 || left) {
            failed_at = Some(w.time);
            stop.store(true, Ordering::SeqCst);
        }
    };
    let edit = unloaded_edit(scale, o.scale_stiffness);
    let src = Source {
        from: Some(packed.to_path_buf()),
        ..Source::default()
    };
    let recorded = record_run(
        RecordingOptions {
            start: Start::Source(
                &src,
                RunSetup {
                    // The soil condition's dissipation: none but the contacts'.
                    local_damping: Some(0.0),
                    dt_fraction: Some(o.dt_fraction),
                    duration_s: Some(o.duration),
                    frame_interval_s: Some(0.01),
                    model_edit: Some(&edit),
                    ..RunSetup::default()
                },
            ),
            world: WorldOptions {
                threads: 1,
                ..WorldOptions::default()
            },
            until: None,
            dense_start: None,
            checkpoint_every: None,
            out: log.to_path_buf(),
            log: McapOptions {
                topics: "particles,stats,events,checkpoint"
                    .parse()
                    .map_err(anyhow::Error::msg)?,
                ..McapOptions::default()
            },
            progress: false,
            phase_timing: false,
        },
        Hooks {
            on_progress: Some(&mut check),
            ..Hooks::default()
        },
        &stop,
    )?;
    let w = &recorded.world;
    let status = match (&recorded.report.outcome, failed_at) {
        (RunOutcome::Failed(why), _) => format!("failed: {why}"),
        (_, Some(t)) => format!("stopped at {t:.4} s: failed"),
        (RunOutcome::Complete, None) => "complete".to_string(),
        (o, None) => o.as_str().to_string(),
    };
    let moved = |k: usize| (w.p.pos[k].x - start[k][0]).hypot(w.p.pos[k].y - start[k][1]) / d;
    let max_move_d = (0..start.len()).map(moved).fold(0.0, f64::max);
    let grains_left = (0..start.len())
        .filter(|&k| moved(k) > LEFT_SLOPE_D)
        .count();
    let crest_move_d = crest.iter().map(|&k| moved(k)).fold(0.0, f64::max);
    let bonds_broken = recorded.report.bonds_broken;
    let stands = status == "complete"
        && grains_left == 0
        && (bonds_broken as f64) <= MAX_BROKEN_FRACTION * bonds as f64
        && crest_move_d < CREST_MOVE_D;
    Ok(StandingRow {
        seed,
        scale,
        stands,
        max_move_d,
        grains_left,
        bonds,
        bonds_broken,
        crest_grains: crest.len(),
        crest_move_d,
        kinetic_energy_j: w.last.kinetic_energy,
        dt_s: w.dt(),
        dt_critical_s: w.limits.critical,
        commit: crate::build_info::GIT_COMMIT.to_string(),
        status,
        wall_s: started.elapsed().as_secs_f64(),
    })
}

/// The rule applied to the rows (see the module doc).
pub fn verdict(rows: &[StandingRow], scales: &[f64]) -> SoilRuleVerdict {
    let mut grid: Vec<f64> = scales.to_vec();
    grid.sort_by(|a, b| b.total_cmp(a));
    let all_stand = |s: f64| {
        let at: Vec<&StandingRow> = rows.iter().filter(|r| r.scale == s).collect();
        !at.is_empty() && at.iter().all(|r| r.stands)
    };
    // walk down from the strongest while every packing stands
    let mut s_star = None;
    for &s in &grid {
        if all_stand(s) {
            s_star = Some(s);
        } else {
            break;
        }
    }
    let weakest = grid.last().copied();
    let s_star_is_upper_bound = s_star.is_some() && s_star == weakest;
    let s_soil = s_star.map(|s| {
        let target = SAFETY * s * (1.0 - 1e-9);
        let mut up: Vec<f64> = GRID.iter().copied().filter(|g| *g >= target).collect();
        up.sort_by(f64::total_cmp);
        up.first().copied().unwrap_or(SAFETY * s)
    });
    let kpa = rows
        .iter()
        .any(|r| r.scale == 1e-3)
        .then(|| all_stand(1e-3));
    SoilRuleVerdict {
        s_star,
        s_star_is_upper_bound,
        s_soil,
        kpa_reading_stands: kpa,
    }
}

/// The rows as CSV.
pub fn rows_csv(rows: &[StandingRow]) -> String {
    let mut s = String::from(
        "seed,scale,stands,max_move_d,grains_left,bonds,bonds_broken,crest_grains,crest_move_d,kinetic_energy_j,dt_s,dt_critical_s,status,wall_s,commit\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},{:e},{},{:.6},{},{},{},{},{:.6},{:e},{:e},{:e},{},{},{}",
            r.seed,
            r.scale,
            r.stands,
            r.max_move_d,
            r.grains_left,
            r.bonds,
            r.bonds_broken,
            r.crest_grains,
            r.crest_move_d,
            r.kinetic_energy_j,
            r.dt_s,
            r.dt_critical_s,
            r.status,
            if r.wall_s.is_finite() {
                format!("{:.1}", r.wall_s)
            } else {
                String::new()
            },
            r.commit
        );
    }
    s
}

/// A Markdown table: one row per factor, a column per packing.
pub fn summary_markdown(rows: &[StandingRow], o: &SoilRuleOptions, v: &SoilRuleVerdict) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| factor | σc, τc (MPa) | {} |",
        o.seeds
            .iter()
            .map(|x| format!("seed {x}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(o.seeds.len()));
    let mut scales = o.scales.clone();
    scales.sort_by(|a, b| b.total_cmp(a));
    for sc in scales {
        let cells: Vec<String> = o
            .seeds
            .iter()
            .map(
                |&seed| match rows.iter().find(|r| r.seed == seed && r.scale == sc) {
                    Some(r) => format!(
                        "{} (max {:.2} d, {} left, {}/{} broken, crest {:.3} d)",
                        if r.stands { "stands" } else { "**fails**" },
                        r.max_move_d,
                        r.grains_left,
                        r.bonds_broken,
                        r.bonds,
                        r.crest_move_d
                    ),
                    None => "not run".into(),
                },
            )
            .collect();
        let _ = writeln!(
            s,
            "| {sc:e} | {:.3}, {:.3} | {} |",
            36.0 * sc,
            24.0 * sc,
            cells.join(" | ")
        );
    }
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "s* = {}{}; s_soil = {}; the kPa reading (1e-3) {}.",
        v.s_star
            .map_or("none (the strongest factor fails)".into(), |x| format!(
                "{x:e}"
            )),
        if v.s_star_is_upper_bound {
            " (the weakest factor of the grid: s* may lie lower)"
        } else {
            ""
        },
        v.s_soil.map_or("none".into(), |x| format!("{x:e}")),
        match v.kpa_reading_stands {
            Some(true) => "stands in every packing",
            Some(false) => "fails in at least one packing",
            None => "was not run",
        }
    );
    s
}

/// The record of one standing run.
fn record_path(o: &SoilRuleOptions, seed: u64, scale: f64) -> PathBuf {
    o.records
        .dir_or(&o.out)
        .join("rows")
        .join(format!("scale-{scale:e}"))
        .join(format!("seed-{seed}.json"))
}

/// What [`run()`] found and ran.
pub struct SoilRuleReport {
    /// Every run with a record (and the stale ones with `--accept-mixed`), by seed and factor.
    pub rows: Vec<StandingRow>,
    /// The rule's outcome over them.
    pub verdict: SoilRuleVerdict,
    /// Runs planned.
    pub planned: usize,
    /// Runs that ran now.
    pub ran: usize,
    /// Whether the deadline left runs unstarted.
    pub deadline_reached: bool,
}

/// Runs the calibration (the packings the runs without a record need,
/// then every seed × factor without a record) and writes `rows.csv`,
/// `summary.md` and `summary.json` into `o.out` and the records' directory.
pub fn run(o: &SoilRuleOptions) -> anyhow::Result<SoilRuleReport> {
    let started = std::time::Instant::now();
    std::fs::create_dir_all(&o.out)
        .with_context(|| format!("cannot create {}", o.out.display()))?;
    let engine = fingerprint_in(&o.out, o.progress)?;
    let stop = AtomicBool::new(false);
    let gate = Gate {
        stop: &stop,
        deadline: o.records.deadline.map(|d| started + d),
    };
    let cases: Vec<(u64, f64)> = o
        .seeds
        .iter()
        .flat_map(|&s| o.scales.iter().map(move |&f| (s, f)))
        .collect();
    let Recorded {
        mut have,
        stale,
        to_run,
    } = look_up_all(o, &cases, &engine);
    prepare_packings(o, &cases, &to_run, &gate)?;
    let ran = run_standing(o, &cases, &to_run, &gate, &engine)?;
    let n_ran = ran.len();
    for (k, r) in ran {
        have[k] = Some(r);
    }
    if !stale.is_empty() && !o.records.accept_mixed {
        return Err(StudyError::StaleRecords {
            list: describe_stale(&stale, &engine),
            hint: format!("them all with `{} --rerun-stale`", o.command),
        }
        .into());
    }
    let mut rows: Vec<StandingRow> = have.iter().flatten().cloned().collect();
    rows.sort_by(|a, b| a.seed.cmp(&b.seed).then(b.scale.total_cmp(&a.scale)));
    let engines = record_engines(o, &cases, &have, &engine);
    let prov = Provenance::of(cases.len(), engines.iter().map(String::as_str), &engine);
    let v = verdict(&rows, &o.scales);
    write_summaries(o, &rows, &v, &prov)?;
    Ok(SoilRuleReport {
        rows,
        verdict: v,
        planned: cases.len(),
        ran: n_ran,
        deadline_reached: gate.past_deadline() && prov.done < cases.len(),
    })
}

/// The key of the standing run of `seed` at strength factor `scale`.
fn key(o: &SoilRuleOptions, seed: u64, scale: f64) -> StandingKey {
    StandingKey {
        seed,
        scale,
        duration_s: o.duration,
        dt_fraction: o.dt_fraction,
        scale_stiffness: o.scale_stiffness,
    }
}

/// What the records hold before any run: each case's row (`None`: none to
/// use), the records of another engine, and the cases to run.
struct Recorded {
    have: Vec<Option<StandingRow>>,
    stale: Vec<Stale>,
    to_run: Vec<usize>,
}

fn look_up_all(o: &SoilRuleOptions, cases: &[(u64, f64)], engine: &str) -> Recorded {
    let mut have: Vec<Option<StandingRow>> = vec![None; cases.len()];
    let mut stale = Vec::new();
    let mut to_run = Vec::new();
    for (k, &(seed, scale)) in cases.iter().enumerate() {
        let path = record_path(o, seed, scale);
        let with_wall = |r: StandingRecord| StandingRow {
            wall_s: records::wall_of(&path).unwrap_or(f64::NAN),
            ..r.body.row
        };
        match records::look_up::<StandingKey, Standing>(&path, &key(o, seed, scale), engine) {
            Found::Fresh(r) => have[k] = Some(with_wall(r)),
            Found::Stale(_) if o.records.rerun_stale => to_run.push(k),
            Found::Stale(r) => {
                stale.push(Stale {
                    path: path.clone(),
                    engine: r.engine.clone(),
                    command: format!("{} --rerun-stale", o.command),
                });
                if o.records.accept_mixed {
                    have[k] = Some(with_wall(r));
                }
            }
            Found::Absent(_) => to_run.push(k),
        }
    }
    Recorded {
        have,
        stale,
        to_run,
    }
}

/// The packing of each seed the cases `to_run` need, made where absent.
fn prepare_packings(
    o: &SoilRuleOptions,
    cases: &[(u64, f64)],
    to_run: &[usize],
    gate: &Gate,
) -> anyhow::Result<()> {
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let mut seeds: Vec<u64> = to_run.iter().map(|&k| cases[k].0).collect();
    seeds.dedup();
    pool(seeds.len(), o.jobs, gate, &|k| {
        let seed = seeds[k];
        if let Err(e) = crate::runs::packed::ensure(
            &packing_path(&o.out, seed),
            seed,
            crate::runs::prepare::PackingGeometry::default(),
        ) {
            errors
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(format!("seed {seed}: {e:#}"));
        } else if o.progress {
            eprintln!("packing of seed {seed} ready");
        }
    });
    if let Some(e) = errors.lock().unwrap_or_else(|e| e.into_inner()).first() {
        anyhow::bail!("a calibration packing could not be prepared: {e}");
    }
    Ok(())
}

/// Runs the cases `to_run` in parallel, each written to its record as it
/// ends; their rows by case index.
fn run_standing(
    o: &SoilRuleOptions,
    cases: &[(u64, f64)],
    to_run: &[usize],
    gate: &Gate,
    engine: &str,
) -> anyhow::Result<Vec<(usize, StandingRow)>> {
    let errors: Mutex<Vec<String>> = Mutex::new(Vec::new());
    let ran: Mutex<Vec<(usize, StandingRow)>> = Mutex::new(Vec::new());
    pool(to_run.len(), o.jobs, gate, &|i| {
        let k = to_run[i];
        let (seed, scale) = cases[k];
        let log = o
            .out
            .join("runs")
            .join(format!("seed-{seed}"))
            .join(format!("scale-{scale:e}.mcap"));
        match standing_run(&packing_path(&o.out, seed), seed, scale, o, &log) {
            Ok(r) => {
                if o.progress {
                    eprintln!(
                        "seed {seed} × {scale:e}: {} (max {:.3} d, {} broken, crest {:.4} d) in {:.0} s",
                        if r.stands { "stands" } else { "fails" },
                        r.max_move_d,
                        r.bonds_broken,
                        r.crest_move_d,
                        r.wall_s
                    );
                }
                let rec = Record::new(key(o, seed, scale), engine, Standing { row: r.clone() });
                if let Err(e) = records::write(&record_path(o, seed, scale), &rec, r.wall_s) {
                    errors
                        .lock()
                        .unwrap_or_else(|e| e.into_inner())
                        .push(e.to_string());
                }
                ran.lock().unwrap_or_else(|e| e.into_inner()).push((k, r));
            }
            Err(e) => errors
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(format!("seed {seed} × {scale:e}: {e:#}")),
        }
    });
    if let Some(e) = errors.lock().unwrap_or_else(|e| e.into_inner()).first() {
        anyhow::bail!("a standing run could not start or be recorded: {e}");
    }
    Ok(ran.into_inner().unwrap_or_else(|e| e.into_inner()))
}

/// The engine of each case's record that has a row (this one's when the
/// record does not read).
fn record_engines(
    o: &SoilRuleOptions,
    cases: &[(u64, f64)],
    have: &[Option<StandingRow>],
    engine: &str,
) -> Vec<String> {
    cases
        .iter()
        .zip(have)
        .filter(|(_, h)| h.is_some())
        .map(|(&(seed, scale), _)| {
            std::fs::read_to_string(record_path(o, seed, scale))
                .ok()
                .and_then(|t| serde_json::from_str::<StandingRecord>(&t).ok())
                .map_or_else(|| engine.to_string(), |r| r.engine)
        })
        .collect()
}

/// `rows.csv`, `summary.md` and `summary.json`, in `o.out` and in the
/// records' directory when that is elsewhere.
fn write_summaries(
    o: &SoilRuleOptions,
    rows: &[StandingRow],
    v: &SoilRuleVerdict,
    prov: &Provenance,
) -> anyhow::Result<()> {
    let md = prov.markdown() + &summary_markdown(rows, o, v);
    let json = serde_json::json!({
        "rule": "docs/paper-study.md, Conditions",
        "seeds": o.seeds, "scales": o.scales, "duration_s": o.duration, "dt_fraction": o.dt_fraction,
        "stiffness_scaled_with_strength": o.scale_stiffness,
        "records": prov.json(),
        "verdict": v, "rows": rows,
    });
    let mut dirs = vec![o.out.as_path()];
    if o.records.dir_or(&o.out) != o.out {
        dirs.push(o.records.dir_or(&o.out));
    }
    for d in dirs {
        std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
        std::fs::write(d.join("rows.csv"), rows_csv(rows))?;
        std::fs::write(d.join("summary.md"), &md)?;
        std::fs::write(
            d.join("summary.json"),
            serde_json::to_string_pretty(&json)? + "\n",
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(seed: u64, scale: f64, stands: bool) -> StandingRow {
        StandingRow {
            seed,
            scale,
            stands,
            max_move_d: 0.0,
            grains_left: 0,
            bonds: 100,
            bonds_broken: 0,
            crest_grains: 3,
            crest_move_d: 0.0,
            kinetic_energy_j: 0.0,
            dt_s: 1e-6,
            dt_critical_s: 1.4e-6,
            commit: "0123456789ab".into(),
            status: "complete".into(),
            wall_s: 0.0,
        }
    }

    #[test]
    fn the_rule_takes_the_weakest_standing_factor_and_a_safety_of_three() {
        // every packing stands down to 1e-4; one fails at 3e-5
        let mut rows = Vec::new();
        for seed in [1, 2] {
            for s in GRID {
                rows.push(row(seed, s, s >= 1e-4 || (seed == 1 && s == 3e-5)));
            }
        }
        let v = verdict(&rows, &GRID);
        assert_eq!(v.s_star, Some(1e-4));
        assert_eq!(v.s_soil, Some(3e-4), "3 x 1e-4 is on the grid");
        assert_eq!(v.kpa_reading_stands, Some(true));
        // 3 x 3e-5 = 9e-5 rounds up to the grid's 1e-4
        let rows: Vec<StandingRow> = GRID.iter().map(|&s| row(1, s, s >= 3e-5)).collect();
        assert_eq!(verdict(&rows, &GRID).s_soil, Some(1e-4));
        // a failure above a standing factor stops the walk there
        let rows: Vec<StandingRow> = GRID.iter().map(|&s| row(1, s, s != 1e-3)).collect();
        assert_eq!(verdict(&rows, &GRID).s_star, Some(3e-3));
        // the whole grid stands: s* is only an upper bound
        let rows: Vec<StandingRow> = GRID.iter().map(|&s| row(1, s, true)).collect();
        let v = verdict(&rows, &GRID);
        assert!(v.s_star_is_upper_bound && v.s_soil == Some(3e-5));
        // nothing stands
        let rows: Vec<StandingRow> = GRID.iter().map(|&s| row(1, s, false)).collect();
        assert_eq!(verdict(&rows, &GRID).s_soil, None);
    }
}

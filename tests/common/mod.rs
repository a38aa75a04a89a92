//! Set-ups shared by several integration tests (each test binary uses a part).
#![allow(dead_code)]

use slope::config::raw::{RawParticles, RawPlate, RawScene};
use slope::presets;
use slope::sim::World;

/// Top of the 20 x 8 hexagonal pile of [`pile_under_plate`], m.
pub const PILE_TOP: f64 = 1.5e-3 + 7.0 * 3.0e-3 * 0.866 + 1.5e-3;

/// The paper's materials and bonds on a 20 x 8 hexagonal pile of 3 mm
/// grains, with the steel plate just above its top moving down at 5 cm/s.
pub fn pile_under_plate() -> RawScene {
    let mut raw = presets::paper_base();
    raw.particles = vec![RawParticles::HexLattice {
        material: "soil".into(),
        radius: 1.5e-3,
        spacing: 3.0e-3,
        origin: [-0.03, 1.5e-3],
        columns: 20,
        rows: 8,
    }];
    raw.run.initial_overlap_limit = 1e-6;
    raw.plate = Some(RawPlate {
        material: "steel".into(),
        width: 0.01,
        height: 0.005,
        bottom_center: [-0.002, PILE_TOP + 2e-5],
        velocity: [0.0, -0.05],
        t_start: 0.0,
        t_stop: 1.0,
    });
    raw
}

/// Every bit of the dynamic state: particles (position, velocity, spin,
/// rotation, force, torque), bonds (forces, moment, broken count), time, step.
pub fn state_bits(w: &World) -> Vec<u64> {
    let p = &w.p;
    let mut v: Vec<u64> = Vec::new();
    for k in 0..p.len() {
        v.extend(
            [
                p.pos[k].x,
                p.pos[k].y,
                p.vel[k].x,
                p.vel[k].y,
                p.omega[k],
                p.theta[k],
                p.force[k].x,
                p.force[k].y,
                p.torque[k],
            ]
            .map(f64::to_bits),
        );
    }
    if let Some(b) = &w.bonds {
        v.extend(
            b.force_n
                .iter()
                .chain(&b.force_t)
                .chain(&b.moment)
                .map(|x| x.to_bits()),
        );
        v.push(b.broken);
    }
    v.push(w.time.to_bits());
    v.push(w.step);
    v
}

/// The committed packed paper slope with a 10 mm steel plate just above the
/// crest at B, moving down at `speed_m_s` (m/s), restored with `opts`.
pub fn packed_slope_under_plate(speed_m_s: f64, opts: slope::sim::WorldOptions) -> World {
    packed_slope_under_plate_with(speed_m_s, opts, |_| {}).unwrap()
}

/// [`packed_slope_under_plate`] with `edit` applied to its raw scene before
/// it is resolved; the restore's error when the edited scene is refused.
pub fn packed_slope_under_plate_with(
    speed_m_s: f64,
    opts: slope::sim::WorldOptions,
    edit: impl Fn(&mut slope::config::RawScene),
) -> Result<World, slope::sim::SimError> {
    use slope::config::{parse_toml, Scene};
    use slope::runs::start::read_checkpoint;
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("recordings/paper-packed/packed.mcap");
    let ck = read_checkpoint(&path, None).unwrap();
    let mut raw = parse_toml(&ck.scene_toml, "packed").unwrap();
    // The plate's bottom on the crest (the highest grain's top), at B.
    let crest = ck.y.iter().fold(f64::MIN, |m, &y| m.max(y)) + slope::presets::paper::RADIUS;
    raw.plate = Some(RawPlate {
        material: "steel".into(),
        width: 0.01,
        height: 0.005,
        bottom_center: [-0.0625, crest],
        velocity: [0.0, -speed_m_s],
        t_start: 0.0,
        t_stop: 1.0,
    });
    edit(&mut raw);
    World::restore(Scene::resolve(raw).unwrap(), &ck, opts)
}

/// The rows of the Markdown table in `text` whose header line starts with
/// `header`, each as its trimmed cells.
pub fn table_rows<'a>(text: &'a str, header: &str) -> Vec<Vec<&'a str>> {
    text.lines()
        .skip_while(|l| !l.starts_with(header))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|row| row.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

/// Check one row of a `--phases` table (`bench` or `record`): two cells of
/// its own, then `sim::phase_times::TABLE_COLUMNS`. One force-phase part per
/// thread, and the parts (kick, rebuilds, force phase, serial, rest) add up
/// to the step within the rounding of each cell to 0.1 us.
pub fn check_phases_cells(cells: &[&str], threads: usize) {
    let row = cells.join(" | ");
    assert_eq!(
        cells[6].split(" / ").count(),
        threads,
        "one force-phase part per thread: {row}"
    );
    let step: f64 = cells[2].parse().unwrap();
    let parts: f64 = [3, 4, 5, 7, 8]
        .iter()
        .map(|&c| cells[c].parse::<f64>().unwrap())
        .sum();
    assert!(
        step > 0.0 && (parts - step).abs() <= 0.3,
        "the parts add up to the step: {row}"
    );
}

/// A finished synthetic log `DIR/good.mcap` of `frames` frames, chunks ended every 10 frames.
pub fn synthetic_log(dir: &std::path::Path, frames: usize) -> std::path::PathBuf {
    use slope::record::synthetic::{Synthetic, SyntheticRun};
    use slope::record::{McapOptions, McapSink};
    let path = dir.join("good.mcap");
    let mut sink = McapSink::create(
        &path,
        McapOptions {
            flush_every_frames: 10,
            ..Default::default()
        },
    )
    .unwrap();
    Synthetic::new(SyntheticRun {
        frames,
        ..Default::default()
    })
    .record(&mut sink)
    .unwrap();
    path
}

/// The committed packed paper slope (`slope-sim prepare`'s output).
pub fn packed_slope() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap")
}

/// A sweep of two levels (the base, local damping 0.1) on one packing at
/// B for 3 ms, its spec written into `dir/spec.toml` with `extra` appended
/// (e.g. a `[rule]`), and its packings in `dir/packings` (the committed
/// packing stands for seed 1's). Returns (spec, packings).
pub fn tiny_sweep(dir: &std::path::Path, extra: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let packings = dir.join("packings");
    std::fs::create_dir_all(packings.join("paper")).unwrap();
    std::fs::copy(packed_slope(), packings.join("paper/seed-1.mcap")).unwrap();
    let spec = dir.join("spec.toml");
    std::fs::write(
        &spec,
        format!(
            r#"
title = "two levels"
condition = "soil"
seeds = "1"
positions = ["B"]
duration = "3ms"
frame_interval = "0.5ms"
smooth = "1ms"
[base]
name = "base"
factor = "base"
[[levels]]
name = "damping-0.1"
factor = "local damping"
variant = {{ local_damping = 0.1 }}
{extra}"#
        ),
    )
    .unwrap();
    (spec, packings)
}

/// A tiny paper study of the committed packing: both conditions at
/// `positions`, 4 ms, frames every 0.5 ms, two jobs at once, into `out`.
pub fn tiny_study(out: &std::path::Path, positions: &str) -> slope::study::options::StudyOptions {
    slope::study::options::StudyOptions {
        conditions: slope::presets::paper::Condition::ALL.to_vec(),
        seeds: None,
        from: Some(packed_slope()),
        positions: slope::study::options::parse_positions(positions).unwrap(),
        duration: 4e-3,
        frame_interval: 0.5e-3,
        smooth: 1e-3,
        out: out.to_path_buf(),
        jobs: 2,
        progress: false,
        command: "slope-sim study paper".into(),
        records: Default::default(),
    }
}

//! `slope-sim bench`: particle-steps per second on the LIGGGHTS peer scene
//! (settle, then a timed gravity segment A and a timed plate segment B), for
//! each thread count, the cost per step against particle count, and
//! (`--slots`) the cost of each contact-model slot on one settled pile.

use crate::config::raw::{RawDamping, RawNormal, RawPlate, RawRolling, RawScene, RawTangential};
use crate::config::Scene;
use crate::presets;
use crate::sim::{World, WorldOptions};
use nalgebra::Vector2;
use std::time::Instant;

/// What `slope-sim bench` measures.
#[derive(Debug, Clone)]
pub struct BenchOptions {
    /// Settling steps before the timed segments (LIGGGHTS peer: 200000).
    pub settle: u64,
    /// Steps of each timed segment (LIGGGHTS peer: 50000).
    pub steps: u64,
    /// Thread counts to measure.
    pub threads: Vec<usize>,
    /// Particle counts for the scaling table (empty: skip it).
    pub scaling: Vec<usize>,
    /// Steps per scaling point.
    pub scaling_steps: u64,
    /// Add a 100 000-particle point to the scaling table (opt-in: about a minute).
    pub large: bool,
    /// Skip the peer-slope segments (e.g. to run only the scaling table).
    pub no_peer: bool,
    /// Print only the slot-cost table: the same settled pile with one slot
    /// changed at a time, measured side by side, interleaved.
    pub slots: bool,
    /// Particles of the slot-cost pile.
    pub slot_particles: usize,
    /// Timed steps per slot variant and round.
    pub slot_steps: u64,
    /// Rounds over all slot variants (the fastest round of each is reported).
    pub slot_rounds: usize,
    /// Also print where each segment's step time goes: the first half kick,
    /// neighbour rebuilds, the force phase (slowest member and each
    /// member) and the serial rest (five more clock reads per step).
    pub phases: bool,
}

/// One timed segment.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Threads.
    pub threads: usize,
    /// "A gravity" or "B plate".
    pub name: &'static str,
    /// Steps timed.
    pub steps: u64,
    /// Wall seconds.
    pub seconds: f64,
    /// Particle-steps per second.
    pub rate: f64,
    /// Contacts at the end.
    pub contacts: usize,
    /// Where the time went (with `phases`).
    pub phases: Option<crate::sim::PhaseTimes>,
}

fn contacts(w: &World) -> usize {
    w.touching_pairs()
}

/// Settle the peer slope and time segments A (gravity) and B (plate down at
/// 0.02 m/s); with `phases`, also time the parts of their steps.
pub fn peer_slope(
    threads: usize,
    settle: u64,
    steps: u64,
    phases: bool,
) -> anyhow::Result<(Vec<Segment>, World)> {
    let mut w = peer_world(presets::liggghts_slope(), threads)?;
    let n = w.p.len() as f64;
    w.run_steps(settle)?;
    let mut out = Vec::new();
    let mut timed = |w: &mut World, name: &'static str| -> anyhow::Result<()> {
        w.set_phase_timing(phases);
        let t = Instant::now();
        w.run_steps(steps)?;
        let seconds = t.elapsed().as_secs_f64();
        out.push(Segment {
            threads,
            name,
            steps,
            seconds,
            rate: n * steps as f64 / seconds,
            contacts: contacts(w),
            phases: w.phase_times().cloned(),
        });
        w.set_phase_timing(false);
        Ok(())
    };
    timed(&mut w, "A gravity (settled)")?;
    lower_peer_plate(&mut w);
    timed(&mut w, "B plate")?;
    Ok((out, w))
}

/// A world of the peer scene `raw` (the preset, or a variant of it) on
/// `threads`, with per-contact outputs only on frame steps (none here), as
/// `record` runs.
pub fn peer_world(raw: RawScene, threads: usize) -> anyhow::Result<World> {
    let mut w = World::new(
        Scene::resolve(raw)?,
        WorldOptions {
            threads,
            ..WorldOptions::default()
        },
    )?;
    w.set_contact_outputs_every_step(false);
    Ok(w)
}

/// Segment B's plate: 50 um above the highest sphere, moving down from now
/// on (as the peer input).
pub fn lower_peer_plate(w: &mut World) {
    let top = (0..w.p.len())
        .map(|k| w.p.pos[k].y + w.p.radius[k])
        .fold(f64::MIN, f64::max);
    w.place_plate(Vector2::new(0.035, top + 50e-6), w.time, f64::INFINITY);
}

/// Cost per step of a lattice pile of n particles: (particles, seconds per
/// step, touching pairs per particle at the end).
pub fn scaling_point(n: usize, threads: usize, steps: u64) -> anyhow::Result<(usize, f64, f64)> {
    let scene = Scene::resolve(presets::lattice_pile(n))?;
    let n_actual = scene.particles.len();
    let mut w = World::new(
        scene,
        WorldOptions {
            threads,
            ..WorldOptions::default()
        },
    )?;
    w.set_contact_outputs_every_step(false);
    w.run_steps(steps)?;
    let t = Instant::now();
    w.run_steps(steps)?;
    let s = t.elapsed().as_secs_f64() / steps as f64;
    Ok((n_actual, s, w.touching_pairs() as f64 / n_actual as f64))
}

/// One row of the slot-cost table.
#[derive(Debug, Clone)]
pub struct SlotCost {
    /// What differs from the base scene.
    pub variant: &'static str,
    /// Fastest round, seconds per step.
    pub seconds_per_step: f64,
    /// Particles.
    pub particles: usize,
    /// Particle pairs in contact at the end of the timed steps.
    pub contacts: usize,
    /// Particle-wall and particle-plate pairs in contact.
    pub wall_contacts: usize,
    /// Intact bonds at the end.
    pub bonds: usize,
}

/// Time step of every slot variant: below the Rayleigh step (2.08 us for 3 mm
/// soil grains at 0.2) and below the bond-graph limit of a bonded pile
/// (about 1.7 us), so one dt serves all rows and only the model differs.
const SLOT_DT: f64 = 1.0e-6;

/// The slot variants: (name, edit of the base scene). The base is the peer
/// model (Hertz, Tsuji damping, Mindlin, rolling CDT) in a walled box, no
/// plate, no bonds.
#[allow(clippy::type_complexity)]
fn slot_variants(top: f64, width: f64) -> Vec<(&'static str, Box<dyn Fn(&mut RawScene)>)> {
    let plate = RawPlate {
        material: "steel".into(),
        width: 0.25 * width,
        height: 0.005,
        bottom_center: [0.5 * width, top + 1e-6],
        velocity: [0.0, -0.02],
        t_start: 0.0,
        t_stop: f64::MAX,
    };
    // The paper's Tab. 2 bonds, formed at the first step.
    let bonds = presets::paper_base().bonds;
    let (plate2, bonds2) = (plate.clone(), bonds);
    vec![
        (
            "base: hertz + tsuji + mindlin + cdt, walls",
            Box::new(|_| {}),
        ),
        (
            "rolling none",
            Box::new(|s| s.contact.rolling = RawRolling::None),
        ),
        (
            "rolling epsd",
            Box::new(|s| {
                s.contact.rolling = RawRolling::Epsd {
                    friction: 0.001,
                    damping: 0.3,
                }
            }),
        ),
        (
            "tangential none",
            Box::new(|s| s.contact.tangential = RawTangential::None),
        ),
        (
            "damping none",
            Box::new(|s| s.contact.damping = RawDamping::None),
        ),
        (
            // The Hertz tangent stiffness under self-weight (notes/dem.md).
            "normal hooke (k = 2.8e4 N/m)",
            Box::new(|s| s.contact.normal = RawNormal::Hooke { stiffness: 2.8e4 }),
        ),
        (
            "+ plate (on the pile, 0.02 m/s down)",
            Box::new(move |s| s.plate = Some(plate.clone())),
        ),
        (
            "+ bonds (paper Tab. 2, formed at the first step)",
            Box::new(move |s| s.bonds = bonds),
        ),
        ("walls none", Box::new(|s| s.walls.clear())),
        (
            "minimal: hertz only, walls",
            Box::new(|s| {
                s.contact.damping = RawDamping::None;
                s.contact.tangential = RawTangential::None;
                s.contact.rolling = RawRolling::None;
            }),
        ),
        (
            "full: base + plate + bonds",
            Box::new(move |s| {
                s.plate = Some(plate2.clone());
                s.bonds = bonds2;
            }),
        ),
    ]
}

/// Settle a lattice pile of `n` particles, then time `steps` steps of each
/// slot variant restored from the same settled state; `rounds` interleaved
/// rounds, the fastest kept (the machine is shared). One thread.
pub fn slot_costs(n: usize, steps: u64, rounds: usize) -> anyhow::Result<Vec<SlotCost>> {
    let mut base = presets::lattice_pile(n);
    base.run.dt = Some(SLOT_DT);
    base.run.dt_fraction = None;
    let mut settle = World::new(Scene::resolve(base.clone())?, WorldOptions::default())?;
    // 30 ms: the lattice drops onto the floor and settles (e = 0.5).
    settle.run_steps(30_000)?;
    let ck = settle.checkpoint();
    let top = (0..settle.p.len())
        .map(|k| settle.p.pos[k].y + settle.p.radius[k])
        .fold(f64::MIN, f64::max);
    let width = base.walls.iter().map(|w| w.to[0]).fold(0.0_f64, f64::max);
    let variants = slot_variants(top, width);
    let mut best: Vec<Option<SlotCost>> = vec![None; variants.len()];
    for _ in 0..rounds.max(1) {
        for (k, (name, edit)) in variants.iter().enumerate() {
            let mut raw = base.clone();
            edit(&mut raw);
            let mut w = World::restore(Scene::resolve(raw)?, &ck, WorldOptions::default())?;
            w.set_contact_outputs_every_step(false);
            // One step first: bonds form at the first step and the lists settle.
            w.run_steps(1)?;
            let t = Instant::now();
            w.run_steps(steps)?;
            let s = t.elapsed().as_secs_f64() / steps as f64;
            if best[k].as_ref().is_none_or(|b| s < b.seconds_per_step) {
                best[k] = Some(SlotCost {
                    variant: name,
                    seconds_per_step: s,
                    particles: w.p.len(),
                    contacts: contacts(&w),
                    wall_contacts: w.wall_pairs.out.iter().filter(|o| o.overlap > 0.0).count(),
                    bonds: w.bonds.as_ref().map(|b| b.len()).unwrap_or(0),
                });
            }
        }
    }
    Ok(best.into_iter().flatten().collect())
}

fn print_slots(args: &BenchOptions) -> anyhow::Result<()> {
    let rows = slot_costs(args.slot_particles, args.slot_steps, args.slot_rounds)?;
    let base = rows[0].seconds_per_step;
    println!(
        "# slot costs: settled lattice pile, {} particles, dt = {SLOT_DT:e} s, 1 thread, {} steps per variant, fastest of {} interleaved rounds",
        rows[0].particles, args.slot_steps, args.slot_rounds
    );
    println!("| variant | us per step | ns per particle-step | vs base | particle contacts | wall/plate contacts | bonds |");
    println!("|---|---|---|---|---|---|---|");
    for r in &rows {
        println!(
            "| {} | {:.1} | {:.1} | {:+.0} % | {} | {} | {} |",
            r.variant,
            r.seconds_per_step * 1e6,
            r.seconds_per_step * 1e9 / r.particles as f64,
            100.0 * (r.seconds_per_step / base - 1.0),
            r.contacts,
            r.wall_contacts,
            r.bonds
        );
    }
    Ok(())
}

/// Run the benchmark and print the tables.
pub fn run(args: &BenchOptions) -> anyhow::Result<()> {
    // Which copy of the lane kernels runs (the figures depend on it, the results do not).
    println!(
        "# vector unit of the force kernels: {}",
        crate::sim::lanes::unit()
    );
    if args.slots {
        return print_slots(args);
    }
    if args.no_peer {
        return print_scaling(args);
    }
    println!("# slope-sim bench: LIGGGHTS peer slope (1637 spheres, Hertz-Mindlin + CDT, dt = 2.0844e-6 s = 0.2 T_R)");
    println!(
        "# settle {} steps, then A and B of {} steps each",
        args.settle, args.steps
    );
    println!("| threads | segment | steps | seconds | particle-steps/s | contacts |");
    println!("|---|---|---|---|---|---|");
    let mut timed = Vec::new();
    for &th in &args.threads {
        let (segs, _) = peer_slope(th, args.settle, args.steps, args.phases)?;
        for s in segs {
            println!(
                "| {} | {} | {} | {:.2} | {:.2} M | {} |",
                s.threads,
                s.name,
                s.steps,
                s.seconds,
                s.rate / 1e6,
                s.contacts
            );
            timed.push(s);
        }
    }
    if args.phases {
        print_phases(&timed);
    }
    print_scaling(args)
}

/// The `--phases` table: µs per step of each part of the segments' steps.
fn print_phases(segments: &[Segment]) {
    use crate::sim::phase_times::{table_rule, TABLE_COLUMNS};
    println!();
    println!("# where the step time goes, us per step (force phase: its slowest member, then each member's part; serial: the force pass outside its phase, and the rest of the step)");
    println!("| threads | segment | {TABLE_COLUMNS} |");
    println!("{}", table_rule(2, 0));
    for s in segments {
        let Some(p) = &s.phases else { continue };
        println!("| {} | {} | {} |", s.threads, s.name, p.table_cells());
    }
}

fn print_scaling(args: &BenchOptions) -> anyhow::Result<()> {
    let mut counts = args.scaling.clone();
    if args.large && !counts.contains(&100_000) {
        counts.push(100_000);
    }
    if !counts.is_empty() {
        println!();
        println!(
            "| particles | threads | us per step | ns per particle-step | contacts per particle |"
        );
        println!("|---|---|---|---|---|");
        for &n in &counts {
            for &th in &args.threads {
                let (na, s, c) = scaling_point(n, th, args.scaling_steps)?;
                println!(
                    "| {} | {} | {:.1} | {:.1} | {:.2} |",
                    na,
                    th,
                    s * 1e6,
                    s * 1e9 / na as f64,
                    c
                );
            }
        }
    }
    Ok(())
}

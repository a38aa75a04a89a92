//! Parallel-bond checks with the paper's Tab. 2 bonds (notes/dem.md §2, §3.2):
//! break strengths and modes of a driven pair, rigid rotation, overlap at
//! creation, the dashpot's ring-down, wave speed, energy, stability and the
//! critical step of bonded lattices.

use super::fixtures::*;
use super::{CaseResult, Level};
use crate::config::raw::*;
use crate::config::Scene;
use crate::presets::{self, paper};
use crate::sim::{World, WorldOptions};
use std::f64::consts::PI;

/// Soil 1e12 times denser: its motion is prescribed, as forces cannot change it.
fn heavy_soil() -> RawMaterial {
    RawMaterial {
        name: "heavy".into(),
        density: paper::SOIL_DENSITY * 1e12,
        ..presets::soil()
    }
}

/// Paper Tab. 2 bond parameters with the given bonding distance ratio.
fn paper_bonds(ratio: f64, t_bond: f64) -> RawBonds {
    RawBonds {
        contact_radius_ratio: ratio,
        t_bond,
        ..presets::paper_bonds()
    }
}

/// A bonded pair of heavy spheres (density x 1e12, so their motion is
/// prescribed: bond forces cannot change it) driven at the given velocities.
/// Returns (bond state just before the break, break mode) or None if it never breaks.
fn driven_pair(
    v1: [f64; 2],
    omega0: f64,
    omega1: f64,
    dt: f64,
    max_steps: u64,
    criterion: crate::sim::bonds::BreakCriterion,
) -> Option<((f64, f64, f64), crate::sim::bonds::BreakMode)> {
    let r = paper::RADIUS;
    let heavy = heavy_soil();
    let mut raw = base_scene(vec![heavy], 1.0, 0.0, dt);
    raw.bonds = Some(paper_bonds(1.001, 0.0));
    raw.particles = vec![
        particle("heavy", r, [0.0, 0.0], [0.0, 0.0], omega0),
        particle("heavy", r, [2.0 * r, 0.0], v1, omega1),
    ];
    let scene = Scene::resolve(raw).expect("valid");
    let mut w = World::new(
        scene,
        WorldOptions {
            force_dt: true,
            break_criterion: criterion,
            ..WorldOptions::default()
        },
    )
    .expect("world");
    let mut last = (0.0, 0.0, 0.0);
    for _ in 0..max_steps {
        w.step().expect("bond step");
        if let Some(b) = w.last.bond_breaks.first() {
            return Some((last, b.mode));
        }
        let bs = w.bonds.as_ref().expect("bonds exist");
        last = (bs.force_n[0], bs.force_t[0], bs.moment[0]);
    }
    None
}

/// Bond unit tests of notes/dem.md §3.2 (two spheres, Tab. 2 parameters).
pub(super) fn bond_pair_cases(out: &mut Vec<CaseResult>, _level: Level) {
    use crate::sim::bonds::{BondConstants, BreakCriterion, BreakMode};
    let p = paper_bonds(1.001, 0.0);
    let c = BondConstants::new(&crate::config::BondParams {
        normal_stiffness: p.normal_stiffness,
        shear_stiffness: p.shear_stiffness,
        normal_strength: p.normal_strength,
        shear_strength: p.shear_strength,
        bond_radius: p.bond_radius,
        contact_radius_ratio: p.contact_radius_ratio,
        t_bond: 0.0,
        damping_ratio: 0.0,
    });
    let v = 0.01;
    let dt = 1e-7; // force step per step: Kn v dt = 3.4e-3 N (5e-5 of the strength)
                   // (a) tension
    let res = driven_pair([v, 0.0], 0.0, 0.0, dt, 1_000_000, BreakCriterion::Edem);
    let (state, mode) = res.expect("tension bond breaks");
    out.push(CaseResult::rel(
        "bond: pure tension (2 spheres)",
        "tensile force at break (N)",
        c.sigma_c * c.area,
        -state.0,
        5e-3,
    ));
    out.push(CaseResult::abs(
        "bond: pure tension (2 spheres)",
        "break mode = tension (1 = yes)",
        1.0,
        (mode == BreakMode::Tension) as u8 as f64,
        0.0,
    ));
    // (b) shear with rotations fixed (heavy spheres do not turn)
    let (state, mode) = driven_pair([0.0, v], 0.0, 0.0, dt, 1_000_000, BreakCriterion::Edem)
        .expect("shear bond breaks");
    out.push(CaseResult::rel(
        "bond: pure shear, rotations fixed",
        "shear force at break (N)",
        c.tau_c * c.area,
        state.1.abs(),
        5e-3,
    ));
    out.push(CaseResult::abs(
        "bond: pure shear, rotations fixed",
        "break mode = shear (1 = yes)",
        1.0,
        (mode == BreakMode::Shear) as u8 as f64,
        0.0,
    ));
    // (c) bending: counter-rotation, so the contact point does not slip.
    let w_rot = 1.0;
    let (state, mode) = driven_pair(
        [0.0, 0.0],
        -w_rot,
        w_rot,
        1e-6,
        1_000_000,
        BreakCriterion::Edem,
    )
    .expect("bending bond breaks");
    out.push(CaseResult::rel(
        "bond: pure bending",
        "moment at break (N m)",
        c.sigma_c * c.polar / (2.0 * c.radius),
        state.2.abs(),
        5e-3,
    ));
    out.push(CaseResult::abs(
        "bond: pure bending",
        "break mode = tension (1 = yes)",
        1.0,
        (mode == BreakMode::Tension) as u8 as f64,
        0.0,
    ));
    // (e) combined tension + bending: the stress at break is sigma_c.
    let (state, _) = driven_pair(
        [v, 0.0],
        -3.0 * w_rot,
        3.0 * w_rot,
        1e-7,
        2_000_000,
        BreakCriterion::Edem,
    )
    .expect("combined bond breaks");
    let (sigma, _) = c.stresses(state.0, state.1, state.2);
    out.push(CaseResult::rel(
        "bond: tension + bending",
        "-Fn/A + 2|M| R_B/J at break (Pa)",
        c.sigma_c,
        sigma,
        5e-3,
    ));
    let share = 2.0 * state.2.abs() * c.radius / c.polar / sigma;
    out.push(CaseResult::abs(
        "bond: tension + bending",
        "bending share of the stress in (0.2, 0.8) (1 = yes)",
        1.0,
        ((0.2..0.8).contains(&share)) as u8 as f64,
        0.0,
    ));
    // The paper's eq. 7 as printed never breaks the tension case.
    let typo = driven_pair([v, 0.0], 0.0, 0.0, dt, 300_000, BreakCriterion::PaperTypo);
    out.push(CaseResult::abs(
        "bond: paper eq. 7 typo, pure tension",
        "breaks (1 = yes; must not)",
        0.0,
        typo.is_some() as u8 as f64,
        0.0,
    ));
}

/// A bonded pair (or triangle) in prescribed rigid rotation keeps zero bond forces.
#[allow(clippy::needless_range_loop)]
pub(super) fn bond_rigid_rotation(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let heavy = heavy_soil();
    let mut raw = base_scene(vec![heavy], 1.0, 0.0, 1e-6);
    raw.bonds = Some(paper_bonds(1.01, 0.0));
    let h = 2.0 * r * 3f64.sqrt() / 2.0;
    let pts = [[0.0, 0.0], [2.0 * r + 1e-6, 0.0], [r, h + 1e-6]];
    raw.particles = pts
        .iter()
        .map(|p| particle("heavy", r, *p, [0.0, 0.0], 0.0))
        .collect();
    let mut w = world(raw);
    let omega = 50.0; // rad/s; a quarter turn in 31416 steps
    let centre = (w.p.pos[0] + w.p.pos[1] + w.p.pos[2]) / 3.0;
    let start: Vec<_> = w.p.pos.clone();
    let steps = (0.5 * PI / omega / 1e-6) as u64;
    let mut worst: f64 = 0.0;
    let c = w.bond_constants.expect("bond model");
    let rot = |phi: f64, d: nalgebra::Vector2<f64>| {
        nalgebra::Vector2::new(
            phi.cos() * d.x - phi.sin() * d.y,
            phi.sin() * d.x + phi.cos() * d.y,
        )
    };
    for s in 0..steps {
        // Exact rigid motion: positions on the circle, chord velocities to the next point.
        let (t0, t1) = (s as f64 * 1e-6, (s + 1) as f64 * 1e-6);
        for k in 0..3 {
            let now = centre + rot(omega * t0, start[k] - centre);
            let next = centre + rot(omega * t1, start[k] - centre);
            w.p.pos[k] = now;
            w.p.vel[k] = (next - now) / 1e-6;
            w.p.omega[k] = omega;
        }
        w.reset_energy_ledger(); // the rotation is prescribed: energy is put in by hand
        w.step().expect("rotation step");
        let b = w.bonds.as_ref().expect("bonds");
        for k in 0..b.len() {
            let (s, t) = c.stresses(b.force_n[k], b.force_t[k], b.moment[k]);
            worst = worst.max(s.abs().max(t) / c.tau_c);
        }
    }
    let n = w.bonds.as_ref().map(|b| b.len()).unwrap_or(0);
    out.push(CaseResult::abs(
        "bond: rigid rotation of a bonded triangle (90 deg)",
        "bonds intact",
        3.0,
        n as f64,
        0.0,
    ));
    // Residual: the chord velocities differ from Omega x r at O((Omega dt)^2) = 1e-10, which
    // integrates to ~1.3e-8 tau_c over the quarter turn; a law that took the normal at the
    // end of the step instead of mid-step would give 1.6e-2 here.
    out.push(CaseResult::abs(
        "bond: rigid rotation of a bonded triangle (90 deg)",
        "max bond stress / tau_c",
        0.0,
        worst,
        1e-7,
    ));
}

/// Spheres overlapping at t_BOND: zero bond force, Hertz force unchanged.
pub(super) fn bond_overlap_at_creation(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let delta0 = 1e-5;
    let heavy = heavy_soil();
    let mut raw = base_scene(vec![heavy], 1.0, 0.5, 1e-6);
    raw.run.initial_overlap_limit = 0.01;
    raw.bonds = Some(paper_bonds(1.001, 0.0));
    raw.particles = vec![
        particle("heavy", r, [0.0, 0.0], [0.0, 0.0], 0.0),
        particle("heavy", r, [2.0 * r - delta0, 0.0], [0.0, 0.0], 0.0),
    ];
    let mut w = world(raw);
    w.run_steps(100).expect("steps");
    let b = w.bonds.as_ref().expect("bonds");
    let e_star = e_star_pair(SOIL, Some(SOIL));
    let hertz = 4.0 / 3.0 * e_star * (r / 2.0).sqrt() * delta0.powf(1.5);
    out.push(CaseResult::abs(
        "bond: spheres overlapping at t_BOND",
        "bond normal force (N)",
        0.0,
        b.force_n[0].abs() + b.force_t[0].abs(),
        1e-9,
    ));
    out.push(CaseResult::rel(
        "bond: spheres overlapping at t_BOND",
        "Hertz force goes on (N)",
        hertz,
        w.pairs.out[0].force_n,
        1e-6,
    ));
}

/// A free bonded pair with a dashpot of ratio zeta rings down with the
/// logarithmic decrement of a damped oscillator: successive tensile peaks of
/// the bond force shrink by exp(-2 pi zeta / sqrt(1 - zeta^2)), and their
/// spacing is the damped period 2 pi / (omega sqrt(1 - zeta^2)),
/// omega = sqrt(Kn / m*). A gap keeps Hertz out (the amplitude is 1e-8 m).
pub(super) fn bond_damped_pair(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let zeta = 0.1;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 2e-9);
    let mut bonds = paper_bonds(1.001, 0.0);
    bonds.damping_ratio = zeta;
    raw.bonds = Some(bonds);
    raw.particles = vec![
        particle("soil", r, [0.0, 0.0], [-0.005, 0.0], 0.0),
        particle("soil", r, [2.0005 * r, 0.0], [0.005, 0.0], 0.0),
    ];
    let mut w = world(raw);
    let c = *w.bond_constants.as_ref().expect("bond constants");
    let m = mass(SOIL, r);
    let omega = (c.k_n / (0.5 * m)).sqrt();
    let period = 2.0 * std::f64::consts::PI / (omega * (1.0 - zeta * zeta).sqrt());
    // Tensile peaks (most negative F_n), refined by a parabola through 3 samples.
    let mut peaks: Vec<(f64, f64)> = Vec::new();
    let mut hist = [0.0f64; 3];
    let steps = (3.2 * period / w.dt()) as usize;
    for k in 0..steps {
        w.step().expect("damped pair step");
        let f = w.bonds.as_ref().expect("bond intact").force_n[0];
        hist = [hist[1], hist[2], f];
        if k >= 2 && hist[1] < hist[0] && hist[1] <= hist[2] {
            let (a, b, cc) = (hist[0], hist[1], hist[2]);
            let denom = a - 2.0 * b + cc;
            let off = if denom != 0.0 {
                0.5 * (a - cc) / denom
            } else {
                0.0
            };
            let t = w.time - w.dt() * (1.0 - off);
            peaks.push((t, b - 0.25 * (a - cc) * off));
        }
    }
    let case = "bond dashpot: free pair rings down (zeta 0.1)";
    if peaks.len() < 3 {
        out.push(CaseResult::abs(
            case,
            "tensile peaks seen (>= 3)",
            3.0,
            peaks.len() as f64,
            0.0,
        ));
        return;
    }
    let decrement = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
    out.push(CaseResult::rel(
        case,
        "peak ratio F(k+1)/F(k)",
        (-decrement).exp(),
        peaks[2].1 / peaks[1].1,
        5e-3,
    ));
    out.push(CaseResult::rel(
        case,
        "damped period (s)",
        period,
        peaks[2].0 - peaks[1].0,
        5e-3,
    ));
}

/// A smooth pulse travels along a bonded chain at sqrt(Kn/m) L.
pub(super) fn bond_chain_wave(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let n = 260;
    let l = 2.0 * r + 1e-6;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 2e-8);
    raw.bonds = Some(paper_bonds(1.01, 0.0));
    let positions: Vec<[f64; 2]> = (0..n).map(|k| [k as f64 * l, 0.0]).collect();
    raw.particles = vec![soil_at_rest(r, positions)];
    let mut w = world(raw);
    let c = w.bond_constants.expect("bonds");
    let m = mass(SOIL, r);
    let speed = (c.k_n / m).sqrt() * l;
    // Drive sphere 0 with v = V sin^2(pi t / T): long pulse (60 spheres), so dispersion < 0.2 %.
    let period = 60.0 * l / speed;
    let (probe_a, probe_b) = (60usize, 160usize);
    let mut peak = [(0.0f64, 0.0f64, 0.0f64, 0.0f64); 2]; // (best v, t at best, v before, v after) handled below
    let mut hist: [Vec<(f64, f64)>; 2] = [Vec::new(), Vec::new()];
    let t_end = period + (probe_b as f64 + 20.0) * l / speed;
    while w.time < t_end {
        let t = w.time;
        let v0 = if t < period {
            1e-2 * (PI * t / period).sin().powi(2)
        } else {
            0.0
        };
        w.p.vel[0] = nalgebra::Vector2::new(v0, 0.0);
        w.ledger.kinetic0 = w
            .ledger
            .kinetic0
            .max(w.p.kinetic_energy() + w.bond_energy()); // driven end
        w.step().expect("chain step");
        hist[0].push((w.time, w.p.vel[probe_a].x));
        hist[1].push((w.time, w.p.vel[probe_b].x));
    }
    for (q, h) in hist.iter().enumerate() {
        let k = (1..h.len() - 1)
            .max_by(|&a, &b| {
                h[a].1
                    .partial_cmp(&h[b].1)
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .unwrap_or(1);
        // Parabola through the three samples around the maximum.
        let (y0, y1, y2) = (h[k - 1].1, h[k].1, h[k + 1].1);
        let dtp = h[k].0 - h[k - 1].0;
        let off = 0.5 * (y0 - y2) / (y0 - 2.0 * y1 + y2);
        peak[q] = (y1, h[k].0 + off * dtp, 0.0, 0.0);
    }
    let measured = (probe_b - probe_a) as f64 * l / (peak[1].1 - peak[0].1);
    out.push(CaseResult::rel(
        "bond: pulse along a bonded chain (260 spheres)",
        "wave speed sqrt(Kn/m) L (m/s)",
        speed,
        measured,
        5e-3,
    ));
}

/// Undamped bonded lattice: energy (kinetic + bond springs) is conserved.
/// A hexagonal `n` x `n` layer of soil spheres, bonded at the first step,
/// with small random velocities and spins (seeded), stepped at `dt_fraction`.
fn shaken_bonded_lattice(n: usize, dt_fraction: f64, bonds: RawBonds, seed: u64) -> World {
    let r = paper::RADIUS;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 0.0);
    raw.run.dt = None;
    raw.run.dt_fraction = Some(dt_fraction);
    raw.bonds = Some(bonds);
    raw.particles = vec![RawParticles::HexLattice {
        material: "soil".into(),
        radius: r,
        spacing: 2.0 * r + 1e-6,
        origin: [0.0, 0.0],
        columns: n,
        rows: n,
    }];
    let mut w = world(raw);
    let mut rng = crate::geom::rng::Rng::new(seed);
    for v in w.p.vel.iter_mut() {
        *v = nalgebra::Vector2::new(1e-3 * (rng.uniform() - 0.5), 1e-3 * (rng.uniform() - 0.5));
    }
    for om in w.p.omega.iter_mut() {
        *om = 0.5 * (rng.uniform() - 0.5);
    }
    w
}

pub(super) fn bond_lattice_energy(out: &mut Vec<CaseResult>, level: Level) {
    // Verlet's energy error oscillates with (omega dt)^2 / 8 for the fastest mode: 2e-4 at 0.02.
    let mut w = shaken_bonded_lattice(10, 0.02, paper_bonds(1.01, 0.0), 9);
    w.reset_energy_ledger();
    let energy = |w: &World| w.p.kinetic_energy() + w.bond_energy();
    let e0 = energy(&w);
    let steps = if level == Level::Fast { 5_000 } else { 50_000 };
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        w.step().expect("lattice step");
        worst = worst.max(((energy(&w) - e0) / e0).abs());
    }
    let bonds = w.bonds.as_ref().map(|b| b.len()).unwrap_or(0);
    out.push(CaseResult::abs(
        &format!("bond: undamped bonded lattice (100 spheres, {bonds} bonds, {steps} steps)"),
        "max |E(t) - E0| / E0",
        0.0,
        worst,
        1e-3,
    ));
}

/// A bonded lattice with bond dashpots (zeta 0.3) at 0.98 of the damped
/// critical step: the central-difference scheme must stay stable, so the
/// energy (kinetic + bond) late in the run is no larger than early on. A
/// limit that ignored the dashpot (or the slip mode's higher damping ratio)
/// lets the fastest mode grow without bound here.
pub(super) fn bond_damped_lattice_stability(out: &mut Vec<CaseResult>, level: Level) {
    let mut bonds = paper_bonds(1.01, 0.0);
    bonds.damping_ratio = 0.3;
    let mut w = shaken_bonded_lattice(8, 0.98, bonds, 11);
    let energy = |w: &World| w.p.kinetic_energy() + w.bond_energy();
    let steps = if level == Level::Fast { 4_000 } else { 40_000 };
    let (mut early, mut late) = (0.0f64, 0.0f64);
    for k in 0..steps {
        w.step().expect("damped lattice step");
        let e = energy(&w);
        if k < 200 {
            early = early.max(e);
        } else if k >= steps - 200 {
            late = late.max(e);
        }
    }
    out.push(CaseResult::abs(
        "bond dashpot 0.3: lattice stable at 0.98 x damped limit",
        "max(0, E_late / E_early - 1)",
        0.0,
        (late / early - 1.0).max(0.0),
        0.0,
    ));
}

/// Critical step of a fully bonded hexagonal layer against notes/dem.md §2 (1.68 us).
pub(super) fn bond_critical_step(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 0.0);
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.2);
    raw.bonds = Some(paper_bonds(1.001, 0.0));
    raw.particles = vec![RawParticles::HexLattice {
        material: "soil".into(),
        radius: r,
        spacing: 2.0 * r,
        origin: [0.0, 0.0],
        columns: 30,
        rows: 30,
    }];
    raw.run.initial_overlap_limit = 1e-6;
    let w = world(raw);
    out.push(CaseResult::rel(
        "bond: critical step, hexagonal layer 30x30",
        "2/omega_max of the bond graph (s)",
        1.68e-6,
        w.limits.bond,
        1e-2,
    ));
}

//! Checks beyond Chung & Ooi on the paper's soil: a static column against
//! Hertz, energy and momentum conservation, the rolling-friction stopping
//! distance and Cundall local damping in free fall.

use super::fixtures::*;
use super::{CaseResult, Level};
use crate::config::raw::*;
use crate::presets::paper;
use crate::sim::contact::kernels::hertz_energy;
use crate::sim::World;

/// A settled column of spheres on a rigid floor: each overlap against Hertz.
pub(super) fn static_column(out: &mut Vec<CaseResult>, _level: Level) {
    let (r, n) = (paper::RADIUS, 10usize);
    let m = SOIL;
    let mut raw = base_scene(
        vec![raw_material(m, "soil"), rigid_material(0.3)],
        0.3,
        0.5,
        0.0,
    );
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.2);
    raw.gravity = [0.0, -9.81];
    let positions: Vec<[f64; 2]> = (0..n).map(|k| [0.0, r + 2.0 * r * k as f64]).collect();
    raw.particles = vec![soil_at_rest(r, positions)];
    raw.walls = vec![RawWall {
        name: "floor".into(),
        from: [-0.01, 0.0],
        to: [0.01, 0.0],
        material: "rigid".into(),
    }];
    let mut w = world(raw);
    w.run_steps(100_000).expect("column settles");
    let mg = mass(m, r) * 9.81;
    let e_pp = e_star_pair(m, Some(m));
    for k in [1usize, 5, 9] {
        // Contact between particle n-k-1 and n-k carries the weight of the k particles above.
        let expected = (3.0 * k as f64 * mg / (4.0 * e_pp * (r / 2.0).sqrt())).powf(2.0 / 3.0);
        let idx = (0..w.pairs.i.len())
            .find(|&q| w.pairs.i[q] as usize == n - k - 1 && w.pairs.j[q] as usize == n - k)
            .expect("column pair");
        out.push(CaseResult::rel(
            "static column (10 spheres)",
            &format!("overlap under {k} spheres (m)"),
            expected,
            w.pairs.out[idx].overlap,
            1e-6,
        ));
    }
    let expected = (3.0 * n as f64 * mg / (4.0 * e_star_pair(m, None) * r.sqrt())).powf(2.0 / 3.0);
    let wall_overlap = w
        .wall_pairs
        .out
        .iter()
        .map(|o| o.overlap)
        .fold(0.0, f64::max);
    out.push(CaseResult::rel(
        "static column (10 spheres)",
        "floor overlap (m)",
        expected,
        wall_overlap,
        1e-6,
    ));
}

/// Total energy of an elastic, frictionless gas of spheres in a box.
pub(super) fn energy_conservation(out: &mut Vec<CaseResult>, level: Level) {
    let m = SOIL;
    let r = paper::RADIUS;
    let mut raw = base_scene(
        vec![raw_material(m, "soil"), rigid_material(0.3)],
        1.0,
        0.0,
        0.0,
    );
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.05);
    raw.run.seed = 11;
    let side = 0.06;
    raw.particles = vec![RawParticles::RandomFill {
        material: "soil".into(),
        radius: r,
        radius_max: None,
        region: [0.0, 0.0, side, side],
        count: 60,
    }];
    raw.walls = vec![
        RawWall {
            name: "floor".into(),
            from: [0.0, 0.0],
            to: [side, 0.0],
            material: "rigid".into(),
        },
        RawWall {
            name: "top".into(),
            from: [0.0, side],
            to: [side, side],
            material: "rigid".into(),
        },
        RawWall {
            name: "left".into(),
            from: [0.0, 0.0],
            to: [0.0, side],
            material: "rigid".into(),
        },
        RawWall {
            name: "right".into(),
            from: [side, 0.0],
            to: [side, side],
            material: "rigid".into(),
        },
    ];
    let mut w = world(raw);
    // Random velocities ~1 m/s.
    let mut rng = crate::geom::rng::Rng::new(5);
    for v in w.p.vel.iter_mut() {
        *v = nalgebra::Vector2::new(rng.uniform() * 2.0 - 1.0, rng.uniform() * 2.0 - 1.0);
    }
    let total = |w: &World| -> f64 {
        let mut e = w.p.kinetic_energy();
        let e_pp = e_star_pair(m, Some(m));
        let e_pw = e_star_pair(m, None);
        for o in &w.pairs.out {
            if o.overlap > 0.0 {
                e += hertz_energy(e_pp, r / 2.0, o.overlap);
            }
        }
        for o in &w.wall_pairs.out {
            if o.overlap > 0.0 {
                e += hertz_energy(e_pw, r, o.overlap);
            }
        }
        e
    };
    w.reset_energy_ledger();
    w.compute_forces();
    let e0 = total(&w);
    let steps = if level == Level::Fast {
        20_000
    } else {
        200_000
    };
    let mut worst: f64 = 0.0;
    let mut collisions = 0usize;
    for _ in 0..steps {
        w.step().expect("elastic gas step");
        collisions += w.pairs.out.iter().filter(|o| o.event > 0).count();
        worst = worst.max(((total(&w) - e0) / e0).abs());
    }
    out.push(CaseResult::abs(
        &format!(
            "energy: elastic frictionless gas (60 spheres, {steps} steps, {collisions} collisions)"
        ),
        "max |E(t) - E0| / E0",
        0.0,
        worst,
        1e-3,
    ));
}

/// A sphere rolling on a floor under type A or type C rolling friction stops at
/// 0.7 v0^2 / (mu_r g) (rolling without slip, moment of inertia 0.4 m r^2).
pub(super) fn rolling_distance(out: &mut Vec<CaseResult>, level: Level) {
    let m = SOIL;
    let r = paper::RADIUS;
    let (v0, g) = (0.1, 9.81);
    let mu_r = if level == Level::Fast { 0.05 } else { 0.01 };
    for (name, rolling) in [
        ("type A (CDT)", RawRolling::Cdt { friction: mu_r }),
        (
            "type C (EPSD)",
            RawRolling::Epsd {
                friction: mu_r,
                damping: 0.3,
            },
        ),
    ] {
        let mut raw = base_scene(
            vec![raw_material(m, "soil"), rigid_material(0.3)],
            0.5,
            0.5,
            0.0,
        );
        raw.run.dt = None;
        raw.run.dt_fraction = Some(0.2);
        raw.gravity = [0.0, -g];
        raw.contact.rolling = rolling;
        raw.run.initial_overlap_limit = 1e-3;
        let weight = mass(m, r) * g;
        let delta = (3.0 * weight / (4.0 * e_star_pair(m, None) * r.sqrt())).powf(2.0 / 3.0);
        raw.particles = vec![particle("soil", r, [0.0, r - delta], [v0, 0.0], -v0 / r)];
        raw.walls = vec![RawWall {
            name: "floor".into(),
            from: [-1.0, 0.0],
            to: [10.0, 0.0],
            material: "rigid".into(),
        }];
        let mut w = world(raw);
        let expected = 0.7 * v0 * v0 / (mu_r * g);
        let max_steps = (3.0 * 1.4 * v0 / (mu_r * g) / w.dt()) as u64;
        let mut prev = (w.p.pos[0].x, w.p.vel[0].x);
        let mut stop = f64::NAN;
        for _ in 0..max_steps {
            w.step().expect("rolling step");
            let (x, vx) = (w.p.pos[0].x, w.p.vel[0].x);
            if vx <= 0.0 {
                // Interpolate where the speed crossed zero.
                let f = prev.1 / (prev.1 - vx);
                stop = prev.0 + f * (x - prev.0);
                break;
            }
            prev = (x, vx);
        }
        out.push(CaseResult::rel(
            &format!("rolling friction {name}, mu_r={mu_r}"),
            "stopping distance (m)",
            expected,
            stop,
            1e-2,
        ));
    }
}

/// Linear momentum of an isolated pair through an oblique, frictional, damped impact.
pub(super) fn momentum(out: &mut Vec<CaseResult>, _level: Level) {
    let m = SOIL;
    let mut raw = base_scene(vec![raw_material(m, "soil")], 0.5, 0.5, 0.0);
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.1);
    raw.contact.rolling = RawRolling::Cdt { friction: 0.01 };
    raw.particles = vec![
        particle("soil", 1.5e-3, [0.0, 0.0], [0.5, 0.1], 30.0),
        particle("soil", 1.0e-3, [3.0e-3, 1.0e-3], [-0.3, 0.0], -10.0),
    ];
    let mut w = world(raw);
    let p0 = w.p.momentum();
    run_until_separated(&mut w, 100_000);
    let p1 = w.p.momentum();
    out.push(CaseResult::abs(
        "momentum: isolated oblique pair",
        "|p1 - p0| / |p0|",
        0.0,
        (p1 - p0).norm() / p0.norm(),
        1e-12,
    ));
}

/// Cundall local damping on a particle in free fall: the unbalanced force mg
/// is cut by alpha, so the particle falls at (1 - alpha) g.
pub(super) fn local_damping_free_fall(out: &mut Vec<CaseResult>, _level: Level) {
    let r = paper::RADIUS;
    let alpha = 0.7;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 1e-5);
    raw.gravity = [0.0, -9.81];
    raw.run.local_damping = alpha;
    raw.particles = vec![particle("soil", r, [0.0, 0.0], [0.0, -0.01], 0.0)];
    let mut w = world(raw);
    w.run_steps(10_000).expect("free fall");
    let t = w.time;
    let expected = -0.01 * t - 0.5 * (1.0 - alpha) * 9.81 * t * t;
    out.push(CaseResult::rel(
        "local damping 0.7: free fall at (1 - alpha) g",
        "drop after 0.1 s (m)",
        expected,
        w.p.pos[0].y,
        1e-9, // Verlet is exact for a constant acceleration: round-off only
    ));
}

//! The built-in verification suite (`slope-sim verify`): each case runs a small
//! scene and compares one measured quantity with an analytic or rigid-body
//! value. Cases follow Chung & Ooi (2011, Granular Matter 13:643) tests 1–8
//! with the benchmark's materials, plus a static column, energy conservation,
//! the rolling-friction stopping distance and momentum conservation.
//!
//! Where the benchmark's reference is only a finite-element curve (the
//! non-sliding branches of tests 4–6 and 8), only the analytic (gross sliding,
//! rigid-body) branch is checked, and the case says so.

use crate::config::raw::*;
use crate::config::{damping_beta, Scene};
use crate::sim::contact::kernels::hertz_energy;
use crate::sim::{World, WorldOptions};
use std::f64::consts::PI;

/// One row of the verification table.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Quantity checked.
    pub quantity: String,
    /// Analytic value.
    pub expected: f64,
    /// Simulated value.
    pub measured: f64,
    /// |measured - expected| / |expected| (absolute error when expected = 0).
    pub error: f64,
    /// Allowed error.
    pub tolerance: f64,
    /// True when the error is a relative one.
    pub relative: bool,
}

impl CaseResult {
    fn rel(case: &str, quantity: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        let error = ((measured - expected) / expected).abs();
        CaseResult {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            measured,
            error,
            tolerance,
            relative: true,
        }
    }
    fn abs(case: &str, quantity: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        CaseResult {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            measured,
            error: (measured - expected).abs(),
            tolerance,
            relative: false,
        }
    }
    /// Within tolerance (NaN fails).
    pub fn pass(&self) -> bool {
        self.error <= self.tolerance
    }
}

/// How much to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// A subset of angles/speeds, short runs (for `cargo test`).
    Fast,
    /// Every case of the suite.
    Full,
}

/// A material of the benchmark.
#[derive(Clone, Copy)]
struct Mat {
    name: &'static str,
    e: f64,
    nu: f64,
    rho: f64,
}

const GLASS: Mat = Mat {
    name: "glass",
    e: 48e9,
    nu: 0.20,
    rho: 2800.0,
};
const LIMESTONE: Mat = Mat {
    name: "limestone",
    e: 20e9,
    nu: 0.25,
    rho: 2500.0,
};
const AL_ALLOY_030: Mat = Mat {
    name: "al-alloy",
    e: 70e9,
    nu: 0.30,
    rho: 2699.0,
};
const AL_ALLOY: Mat = Mat {
    name: "al-alloy",
    e: 70e9,
    nu: 0.33,
    rho: 2700.0,
};
const MG_ALLOY: Mat = Mat {
    name: "mg-alloy",
    e: 40e9,
    nu: 0.35,
    rho: 1800.0,
};
const AL_OXIDE: Mat = Mat {
    name: "al-oxide",
    e: 380e9,
    nu: 0.23,
    rho: 4000.0,
};
const CAST_IRON: Mat = Mat {
    name: "cast-iron",
    e: 100e9,
    nu: 0.25,
    rho: 7000.0,
};
const STEEL: Mat = Mat {
    name: "steel",
    e: 208e9,
    nu: 0.30,
    rho: 7850.0,
};
const POLYETHYLENE: Mat = Mat {
    name: "polyethylene",
    e: 1e9,
    nu: 0.40,
    rho: 1400.0,
};
const NYLON: Mat = Mat {
    name: "nylon",
    e: 2.5e9,
    nu: 0.40,
    rho: 1000.0,
};
const COPPER: Mat = Mat {
    name: "copper",
    e: 120e9,
    nu: 0.35,
    rho: 8900.0,
};
const SOIL: Mat = Mat {
    name: "soil",
    e: 2.0 * 469e6 * 1.35,
    nu: 0.35,
    rho: 2000.0,
};

fn raw_material(m: Mat, name: &str) -> RawMaterial {
    RawMaterial {
        name: name.into(),
        density: m.rho,
        youngs_modulus: Some(m.e),
        shear_modulus: None,
        poisson_ratio: m.nu,
    }
}

fn rigid_material(nu: f64) -> RawMaterial {
    RawMaterial {
        name: "rigid".into(),
        density: 1000.0,
        youngs_modulus: Some(f64::INFINITY),
        shear_modulus: None,
        poisson_ratio: nu,
    }
}

/// A scene with no gravity and the given contact slots.
fn base_scene(materials: Vec<RawMaterial>, restitution: f64, friction: f64, dt: f64) -> RawScene {
    RawScene {
        name: "verify".into(),
        gravity: [0.0, 0.0],
        run: RawRun {
            dt: Some(dt),
            duration: 1.0,
            initial_overlap_limit: 1e-6,
            overlap_limit: 0.5,
            ..RawRun::default()
        },
        materials,
        contact: RawContact {
            normal: RawNormal::Hertz,
            damping: if restitution < 1.0 {
                RawDamping::Tsuji { restitution }
            } else {
                RawDamping::None
            },
            tangential: if friction > 0.0 {
                RawTangential::Mindlin {
                    friction,
                    coulomb: CoulombBasis::Elastic,
                }
            } else {
                RawTangential::None
            },
            rolling: RawRolling::None,
        },
        interactions: vec![],
        particles: vec![],
        walls: vec![],
        plate: None,
        bonds: None,
        regions: vec![],
        monitors: vec![],
    }
}

fn particle(material: &str, radius: f64, pos: [f64; 2], vel: [f64; 2], omega: f64) -> RawParticles {
    RawParticles::List {
        material: material.into(),
        radius: Some(radius),
        radii: None,
        positions: vec![pos],
        velocities: Some(vec![vel]),
        omegas: Some(vec![omega]),
    }
}

fn world(raw: RawScene) -> World {
    let scene = Scene::resolve(raw).expect("verification scene is valid");
    World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .expect("verification world builds")
}

fn touching(w: &World) -> bool {
    w.pairs
        .out
        .iter()
        .chain(w.wall_pairs.out.iter())
        .any(|o| o.overlap > 0.0)
}

/// Peak values over one impact: (max overlap, max normal force, contact
/// duration = steps with overlap × dt, good to ±1 step).
fn run_impact(w: &mut World, max_steps: u64) -> (f64, f64, f64) {
    let (mut dmax, mut fmax) = (0.0f64, 0.0f64);
    let mut touching_steps = 0u64;
    for _ in 0..max_steps {
        w.step().expect("verification step");
        let o = w
            .pairs
            .out
            .iter()
            .chain(w.wall_pairs.out.iter())
            .fold((0.0f64, 0.0f64), |a, o| {
                (a.0.max(o.overlap), a.1.max(o.force_n))
            });
        if o.0 > 0.0 {
            touching_steps += 1;
            dmax = dmax.max(o.0);
            fmax = fmax.max(o.1);
        } else if touching_steps > 0 {
            break;
        }
    }
    (dmax, fmax, touching_steps as f64 * w.dt())
}

fn run_until_separated(w: &mut World, max_steps: u64) {
    let mut started = false;
    for _ in 0..max_steps {
        w.step().expect("verification step");
        let t = touching(w);
        if t {
            started = true;
        } else if started {
            return;
        }
    }
}

fn hertz_peak(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> (f64, f64, f64) {
    let dmax = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let fmax = 4.0 / 3.0 * e_star * r_eff.sqrt() * dmax.powf(1.5);
    // t_c = 2 (dmax / v) * integral_0^1 (1 - x^2.5)^-1/2 dx, the integral = 0.4 B(0.4, 0.5) = 1.471640.
    let tc = 2.0 * 1.471_640 * dmax / v;
    (dmax, fmax, tc)
}

fn e_star_pair(a: Mat, b: Option<Mat>) -> f64 {
    let ca = (1.0 - a.nu * a.nu) / a.e;
    let cb = b.map(|b| (1.0 - b.nu * b.nu) / b.e).unwrap_or(0.0);
    1.0 / (ca + cb)
}

fn mass(m: Mat, r: f64) -> f64 {
    m.rho * 4.0 / 3.0 * PI * r.powi(3)
}

/// Test 1: elastic normal impact of two identical spheres.
fn test1(out: &mut Vec<CaseResult>) {
    for m in [GLASS, LIMESTONE] {
        let (r, v) = (0.01, 10.0);
        let (dmax, fmax, tc) =
            hertz_peak(mass(m, r) / 2.0, r / 2.0, e_star_pair(m, Some(m)), 2.0 * v);
        let dt = tc / 4000.0;
        let mut raw = base_scene(vec![raw_material(m, m.name)], 1.0, 0.35, dt);
        raw.particles = vec![
            particle(m.name, r, [-r - 1e-6, 0.0], [v, 0.0], 0.0),
            particle(m.name, r, [r + 1e-6, 0.0], [-v, 0.0], 0.0),
        ];
        let mut w = world(raw);
        let (d, f, t) = run_impact(&mut w, 20_000);
        let case = format!("C&O 1 sphere-sphere {}", m.name);
        out.push(CaseResult::rel(&case, "max overlap (m)", dmax, d, 1e-3));
        out.push(CaseResult::rel(
            &case,
            "max normal force (N)",
            fmax,
            f,
            1e-3,
        ));
        out.push(CaseResult::rel(&case, "contact duration (s)", tc, t, 2e-3));
        out.push(CaseResult::rel(
            &case,
            "exit speed / entry speed",
            1.0,
            -w.p.vel[0].x / v,
            1e-4,
        ));
    }
}

/// Test 2: elastic normal impact of a sphere on a rigid plane.
fn test2(out: &mut Vec<CaseResult>) {
    for m in [AL_ALLOY_030, MG_ALLOY] {
        let (r, v) = (0.1, 0.2);
        let (dmax, fmax, tc) = hertz_peak(mass(m, r), r, e_star_pair(m, None), v);
        let dt = tc / 4000.0;
        let mut raw = base_scene(
            vec![raw_material(m, m.name), rigid_material(m.nu)],
            1.0,
            0.0,
            dt,
        );
        raw.particles = vec![particle(m.name, r, [0.0, r + 1e-7], [0.0, -v], 0.0)];
        raw.walls = vec![RawWall {
            name: "plane".into(),
            from: [-1.0, 0.0],
            to: [1.0, 0.0],
            material: "rigid".into(),
        }];
        let mut w = world(raw);
        let (d, f, t) = run_impact(&mut w, 20_000);
        let case = format!("C&O 2 sphere-plane {}", m.name);
        out.push(CaseResult::rel(&case, "max overlap (m)", dmax, d, 1e-3));
        out.push(CaseResult::rel(
            &case,
            "max normal force (N)",
            fmax,
            f,
            1e-3,
        ));
        out.push(CaseResult::rel(&case, "contact duration (s)", tc, t, 2e-3));
    }
}

/// Impact of one sphere on a rigid plane; returns the world after separation.
#[allow(clippy::too_many_arguments)]
fn plane_impact(
    m: Mat,
    r: f64,
    v: [f64; 2],
    omega: f64,
    e: f64,
    mu: f64,
    steps_per_contact: f64,
    max_contacts: f64,
) -> World {
    let vn = -v[1];
    let (_, _, tc) = hertz_peak(mass(m, r), r, e_star_pair(m, None), vn);
    let dt = tc / steps_per_contact;
    let mut raw = base_scene(
        vec![raw_material(m, m.name), rigid_material(m.nu)],
        e,
        mu,
        dt,
    );
    raw.particles = vec![particle(m.name, r, [0.0, r + 1e-9], v, omega)];
    raw.walls = vec![RawWall {
        name: "plane".into(),
        from: [-10.0, 0.0],
        to: [10.0, 0.0],
        material: "rigid".into(),
    }];
    let mut w = world(raw);
    run_until_separated(&mut w, (steps_per_contact * max_contacts) as u64);
    w
}

/// Test 3: restitution of a normal impact on a plane, for a range of e.
fn test3(out: &mut Vec<CaseResult>, level: Level) {
    let es: &[f64] = if level == Level::Fast {
        &[0.2, 0.6, 1.0]
    } else {
        &[0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    };
    for m in [AL_OXIDE, CAST_IRON] {
        for &e in es {
            let v = 3.9;
            let w = plane_impact(m, 2.5e-3, [0.0, -v], 0.0, e, 0.0, 2000.0, 20.0);
            let e_out = w.p.vel[0].y / v;
            let case = format!("C&O 3 restitution {} e={e}", m.name);
            if e == 0.0 {
                // beta = -1 (critical): no rebound; relative error is undefined, so absolute.
                out.push(CaseResult::abs(
                    &case,
                    "rebound / impact speed",
                    0.0,
                    e_out,
                    0.01,
                ));
            } else {
                out.push(CaseResult::rel(
                    &case,
                    "rebound / impact speed",
                    e,
                    e_out,
                    2e-3,
                ));
            }
        }
    }
}

/// Rigid-body gross-sliding impact of a sphere on a plane: (v_t', omega').
/// Normal impulse (1 + e) m v_n; tangential impulse mu times that, opposing slip.
fn sliding_rebound(m: f64, r: f64, vn: f64, vt: f64, omega: f64, e: f64, mu: f64) -> (f64, f64) {
    let slip = vt + omega * r; // our sign: slip velocity of the contact point along +x for a floor
    let jn = (1.0 + e) * m * vn;
    let jt = -mu * jn * slip.signum();
    let inertia = 0.4 * m * r * r;
    (vt + jt / m, omega + jt * r / inertia)
}

/// The two rigid-body rebound checks of the sliding branch (tests 6 and 8).
fn push_rebound(out: &mut Vec<CaseResult>, case: &str, v_t: f64, omega: f64, w: &World) {
    out.push(CaseResult::rel(
        case,
        "rebound tangential speed (m/s)",
        v_t,
        w.p.vel[0].x,
        5e-3,
    ));
    out.push(CaseResult::rel(
        case,
        "rebound spin (rad/s)",
        omega,
        w.p.omega[0],
        5e-3,
    ));
}

/// Test 4: oblique impact at constant speed and varying angle (sliding branch).
fn test4(out: &mut Vec<CaseResult>, level: Level) {
    let angles: &[f64] = if level == Level::Fast {
        &[45.0, 80.0]
    } else {
        &[40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0]
    };
    let (e, mu, v, r) = (0.98, 0.092, 3.9, 2.5e-3);
    for m in [AL_OXIDE, AL_ALLOY] {
        for &deg in angles {
            let th = deg.to_radians();
            let (vt, vn) = (v * th.sin(), v * th.cos());
            let w = plane_impact(m, r, [vt, -vn], 0.0, e, mu, 2000.0, 20.0);
            let (vt2, om2) = sliding_rebound(mass(m, r), r, vn, vt, 0.0, e, mu);
            let case = format!("C&O 4 oblique {} {deg} deg (sliding)", m.name);
            out.push(CaseResult::rel(
                &case,
                "tangential restitution e_t",
                vt2 / vt,
                w.p.vel[0].x / vt,
                5e-3,
            ));
            out.push(CaseResult::rel(
                &case,
                "rebound spin (rad/s)",
                om2,
                w.p.omega[0],
                5e-3,
            ));
        }
    }
}

/// Test 5: constant normal speed, varying tangential speed (sliding branch psi1 > 7).
fn test5(out: &mut Vec<CaseResult>, level: Level) {
    let psis: &[f64] = if level == Level::Fast {
        &[12.0]
    } else {
        &[10.0, 12.0, 16.0, 20.0]
    };
    let (vn, mu, r) = (5.0, 0.3, 1e-5);
    for m in [STEEL, POLYETHYLENE] {
        for &psi1 in psis {
            let vt = psi1 * mu * vn;
            let w = plane_impact(m, r, [vt, -vn], 0.0, 1.0, mu, 2000.0, 20.0);
            let vct = w.p.vel[0].x + w.p.omega[0] * r;
            let psi2 = vct / (mu * w.p.vel[0].y);
            let case = format!("C&O 5 oblique {} psi1={psi1} (sliding)", m.name);
            out.push(CaseResult::rel(
                &case,
                "psi2 = psi1 - 7",
                psi1 - 7.0,
                psi2,
                5e-3,
            ));
            out.push(CaseResult::rel(
                &case,
                "R omega' / (mu v_n) = -5",
                -5.0,
                w.p.omega[0] * r / (mu * vn),
                5e-3,
            ));
        }
    }
}

/// Test 6: normal impact of a spinning sphere on a plane (sliding branch).
fn test6(out: &mut Vec<CaseResult>, level: Level) {
    let omegas: &[f64] = if level == Level::Fast {
        &[10.0]
    } else {
        &[6.0, 10.0, 15.0, 21.0]
    };
    let (vn, mu, e, r) = (0.2, 0.4, 0.5, 0.1);
    for m in [AL_ALLOY, NYLON] {
        for &om in omegas {
            let w = plane_impact(m, r, [0.0, -vn], om, e, mu, 2000.0, 20.0);
            let (vt2, om2) = sliding_rebound(mass(m, r), r, vn, 0.0, om, e, mu);
            let case = format!("C&O 6 spin {} omega0={om} (sliding)", m.name);
            push_rebound(out, &case, vt2, om2, &w);
            out.push(CaseResult::rel(
                &case,
                "normal restitution",
                e,
                w.p.vel[0].y / vn,
                5e-3,
            ));
        }
    }
}

/// Test 7: two counter-rotating spheres: no slip, spin and tangential speed unchanged.
fn test7(out: &mut Vec<CaseResult>, level: Level) {
    let omegas: &[f64] = if level == Level::Fast {
        &[5.0]
    } else {
        &[0.175, 5.0, 21.0]
    };
    let (v, mu, e, r) = (0.2, 0.4, 0.5, 0.1);
    for m in [AL_ALLOY, COPPER] {
        for &om in omegas {
            let (_, _, tc) =
                hertz_peak(mass(m, r) / 2.0, r / 2.0, e_star_pair(m, Some(m)), 2.0 * v);
            let mut raw = base_scene(vec![raw_material(m, m.name)], e, mu, tc / 2000.0);
            raw.particles = vec![
                particle(m.name, r, [-r - 1e-9, 0.0], [v, 0.0], om),
                particle(m.name, r, [r + 1e-9, 0.0], [-v, 0.0], -om),
            ];
            let mut w = world(raw);
            run_until_separated(&mut w, 40_000);
            let case = format!("C&O 7 counter-rotating {} omega0={om}", m.name);
            out.push(CaseResult::rel(
                &case,
                "spin after / before",
                1.0,
                w.p.omega[0] / om,
                1e-9,
            ));
            out.push(CaseResult::abs(
                &case,
                "tangential speed after (m/s)",
                0.0,
                w.p.vel[0].y,
                1e-12,
            ));
            out.push(CaseResult::rel(
                &case,
                "normal restitution",
                e,
                -w.p.vel[0].x / v,
                5e-3,
            ));
        }
    }
}

/// Test 8: a spinning sphere hits a large, 1000x denser sphere at rest (same E, nu):
/// checked against the finite-mass rigid-body sliding solution.
fn test8(out: &mut Vec<CaseResult>, level: Level) {
    let omegas: &[f64] = if level == Level::Fast {
        &[15.0]
    } else {
        &[10.0, 15.0, 21.0]
    };
    let (v, mu, e, r1, r2) = (0.2, 0.4, 0.5, 0.1, 0.5);
    for m in [AL_ALLOY, NYLON] {
        for &om in omegas {
            let heavy = Mat {
                rho: m.rho * 1000.0,
                ..m
            };
            let (m1, m2) = (mass(m, r1), mass(heavy, r2));
            let m_eff = m1 * m2 / (m1 + m2);
            let (_, _, tc) = hertz_peak(m_eff, r1 * r2 / (r1 + r2), e_star_pair(m, Some(m)), v);
            let mut raw = base_scene(
                vec![raw_material(m, "light"), raw_material(heavy, "heavy")],
                e,
                mu,
                tc / 2000.0,
            );
            raw.particles = vec![
                particle("light", r1, [0.0, r2 + r1 + 1e-9], [0.0, -v], om),
                particle("heavy", r2, [0.0, 0.0], [0.0, 0.0], 0.0),
            ];
            let mut w = world(raw);
            run_until_separated(&mut w, 40_000);
            // Normal impulse (1 + e) m* v; tangential mu times it, opposing the slip.
            let jn = (1.0 + e) * m_eff * v;
            // Slip of the light sphere's contact point (below it, n = -y): v_t + omega r along t = (1, 0).
            let jt = -mu * jn * (om * r1).signum();
            let vt1 = jt / m1;
            let om1 = om + jt * r1 / (0.4 * m1 * r1 * r1);
            let case = format!(
                "C&O 8 sphere on heavy sphere {} omega0={om} (sliding)",
                m.name
            );
            push_rebound(out, &case, vt1, om1, &w);
        }
    }
}

/// A settled column of spheres on a rigid floor: each overlap against Hertz.
fn static_column(out: &mut Vec<CaseResult>) {
    let (r, n) = (1.5e-3, 10usize);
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
    raw.particles = vec![RawParticles::List {
        material: "soil".into(),
        radius: Some(r),
        radii: None,
        positions,
        velocities: None,
        omegas: None,
    }];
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
fn energy_conservation(out: &mut Vec<CaseResult>, level: Level) {
    let m = SOIL;
    let r = 1.5e-3;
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
    let scene = Scene::resolve(raw).expect("valid");
    let mut w = World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .expect("world");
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
fn rolling_distance(out: &mut Vec<CaseResult>, level: Level) {
    let m = SOIL;
    let r = 1.5e-3;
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
fn momentum(out: &mut Vec<CaseResult>) {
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

/// Soil 1e12 times denser: its motion is prescribed, as forces cannot change it.
fn heavy_soil() -> RawMaterial {
    RawMaterial {
        name: "heavy".into(),
        density: 2000.0 * 1e12,
        youngs_modulus: None,
        shear_modulus: Some(469e6),
        poisson_ratio: 0.35,
    }
}

/// Paper Tab. 2 bond parameters with the given bonding distance ratio.
fn paper_bonds(ratio: f64, t_bond: f64) -> RawBonds {
    RawBonds {
        normal_stiffness: 1670e9,
        shear_stiffness: 667e9,
        normal_strength: 36e6,
        shear_strength: 24e6,
        bond_radius: 0.8e-3,
        contact_radius_ratio: ratio,
        t_bond,
        damping_ratio: 0.0,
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
    let r = 1.5e-3;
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
        if let Some(b) = w.bond_breaks.first() {
            return Some((last, b.mode));
        }
        let bs = w.bonds.as_ref().expect("bonds exist");
        last = (bs.force_n[0], bs.force_t[0], bs.moment[0]);
    }
    None
}

/// Bond unit tests of notes/dem.md §3.2 (two spheres, Tab. 2 parameters).
fn bond_pair_cases(out: &mut Vec<CaseResult>) {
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
fn bond_rigid_rotation(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
    let heavy = heavy_soil();
    let mut raw = base_scene(vec![heavy], 1.0, 0.0, 1e-6);
    raw.bonds = Some(paper_bonds(1.01, 0.0));
    let h = 2.0 * r * 3f64.sqrt() / 2.0;
    let pts = [[0.0, 0.0], [2.0 * r + 1e-6, 0.0], [r, h + 1e-6]];
    raw.particles = pts
        .iter()
        .map(|p| particle("heavy", r, *p, [0.0, 0.0], 0.0))
        .collect();
    let scene = Scene::resolve(raw).expect("valid");
    let mut w = World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .expect("world");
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
fn bond_overlap_at_creation(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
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
fn bond_damped_pair(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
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

/// Cundall local damping on a particle in free fall: the unbalanced force mg
/// is cut by alpha, so the particle falls at (1 - alpha) g.
fn local_damping_free_fall(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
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

/// A smooth pulse travels along a bonded chain at sqrt(Kn/m) L.
fn bond_chain_wave(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
    let n = 260;
    let l = 2.0 * r + 1e-6;
    let mut raw = base_scene(vec![raw_material(SOIL, "soil")], 1.0, 0.0, 2e-8);
    raw.bonds = Some(paper_bonds(1.01, 0.0));
    let positions: Vec<[f64; 2]> = (0..n).map(|k| [k as f64 * l, 0.0]).collect();
    raw.particles = vec![RawParticles::List {
        material: "soil".into(),
        radius: Some(r),
        radii: None,
        positions,
        velocities: None,
        omegas: None,
    }];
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
    let r = 1.5e-3;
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

fn bond_lattice_energy(out: &mut Vec<CaseResult>, level: Level) {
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
fn bond_damped_lattice_stability(out: &mut Vec<CaseResult>, level: Level) {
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
fn bond_critical_step(out: &mut Vec<CaseResult>) {
    let r = 1.5e-3;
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

/// Run the suite.
pub fn run_suite(level: Level) -> Vec<CaseResult> {
    let mut out = Vec::new();
    test1(&mut out);
    test2(&mut out);
    test3(&mut out, level);
    test4(&mut out, level);
    test5(&mut out, level);
    test6(&mut out, level);
    test7(&mut out, level);
    test8(&mut out, level);
    static_column(&mut out);
    energy_conservation(&mut out, level);
    rolling_distance(&mut out, level);
    momentum(&mut out);
    bond_pair_cases(&mut out);
    bond_rigid_rotation(&mut out);
    bond_overlap_at_creation(&mut out);
    bond_chain_wave(&mut out);
    bond_damped_pair(&mut out);
    local_damping_free_fall(&mut out);
    bond_lattice_energy(&mut out, level);
    bond_damped_lattice_stability(&mut out, level);
    bond_critical_step(&mut out);
    let _ = damping_beta;
    out
}

/// The table as text.
pub fn format_table(rows: &[CaseResult]) -> String {
    let mut s = format!(
        "{:<58} {:<34} {:>13} {:>13} {:>10} {:>10} {}\n",
        "case", "quantity", "expected", "measured", "error", "tolerance", "pass"
    );
    for r in rows {
        s += &format!(
            "{:<58} {:<34} {:>13.6e} {:>13.6e} {:>10.2e} {:>10.1e} {}\n",
            r.case,
            r.quantity,
            r.expected,
            r.measured,
            r.error,
            r.tolerance,
            if r.pass() { "ok" } else { "FAIL" }
        );
    }
    let failed = rows.iter().filter(|r| !r.pass()).count();
    s += &format!("{} checks, {} passed, {} failed (errors are relative, except where the expected value is 0: absolute)\n", rows.len(), rows.len() - failed, failed);
    s
}

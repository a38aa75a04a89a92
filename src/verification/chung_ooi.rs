//! Chung & Ooi (2011, Granular Matter 13:643) tests 1–8 with the
//! benchmark's materials. Where the benchmark's reference is only a
//! finite-element curve (the non-sliding branches of tests 4–6 and 8), only
//! the analytic (gross sliding, rigid-body) branch is checked, and the case
//! says so.

use super::fixtures::*;
use super::{CaseResult, Level};
use crate::config::raw::*;
use crate::sim::World;

/// The three Hertz checks of an elastic impact (tests 1 and 2): peak
/// overlap, peak normal force and contact duration, expected against measured.
fn push_hertz_impact(
    out: &mut Vec<CaseResult>,
    case: &str,
    expected: (f64, f64, f64),
    measured: (f64, f64, f64),
) {
    let ((dmax, fmax, tc), (d, f, t)) = (expected, measured);
    out.push(CaseResult::rel(case, "max overlap (m)", dmax, d, 1e-3));
    out.push(CaseResult::rel(case, "max normal force (N)", fmax, f, 1e-3));
    out.push(CaseResult::rel(case, "contact duration (s)", tc, t, 2e-3));
}

/// Test 1: elastic normal impact of two identical spheres.
pub(super) fn test1(out: &mut Vec<CaseResult>, _level: Level) {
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
        push_hertz_impact(out, &case, (dmax, fmax, tc), (d, f, t));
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
pub(super) fn test2(out: &mut Vec<CaseResult>, _level: Level) {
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
        push_hertz_impact(out, &case, (dmax, fmax, tc), (d, f, t));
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
pub(super) fn test3(out: &mut Vec<CaseResult>, level: Level) {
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
pub(super) fn test4(out: &mut Vec<CaseResult>, level: Level) {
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
pub(super) fn test5(out: &mut Vec<CaseResult>, level: Level) {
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
pub(super) fn test6(out: &mut Vec<CaseResult>, level: Level) {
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
pub(super) fn test7(out: &mut Vec<CaseResult>, level: Level) {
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
pub(super) fn test8(out: &mut Vec<CaseResult>, level: Level) {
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

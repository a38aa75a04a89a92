//! The bond graph's critical time step (docs/design.md "Time step").

use super::law::{bond_mode_inertias, BondConstants};
use super::set::BondSet;
use nalgebra::Vector2;

/// Critical time step of the bond graph: 2/omega_max of the undamped
/// central-difference scheme, with omega_max^2 the largest eigenvalue of
/// M^-1/2 K M^-1/2 over (x, y, theta) of every particle, found by power iteration.
/// K holds each bond's normal spring, shear spring (coupled to the rotations
/// through the lever arms) and bending spring.
#[allow(clippy::needless_range_loop)] // bonds index three parallel columns
pub fn critical_step(
    bonds: &BondSet,
    c: &BondConstants,
    pos: &[Vector2<f64>],
    radius: &[f64],
    mass: &[f64],
    inertia: &[f64],
) -> f64 {
    if bonds.is_empty() {
        return f64::INFINITY;
    }
    let n = pos.len();
    // Work in mass-scaled coordinates: q = M^1/2 u.
    let inv_sqrt_m: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            [
                1.0 / mass[k].sqrt(),
                1.0 / mass[k].sqrt(),
                1.0 / inertia[k].sqrt(),
            ]
        })
        .collect();
    let geo: Vec<(Vector2<f64>, Vector2<f64>, f64, f64)> = (0..bonds.len())
        .map(|k| {
            let (a, b) = (bonds.i[k] as usize, bonds.j[k] as usize);
            let d = pos[b] - pos[a];
            let len = d.norm();
            let nn = d / len;
            let arm_a = len * radius[a] / (radius[a] + radius[b]);
            (nn, Vector2::new(-nn.y, nn.x), arm_a, len - arm_a)
        })
        .collect();
    let mut x: Vec<[f64; 3]> = (0..n)
        .map(|k| {
            [
                1.0 + (k % 7) as f64 * 0.1,
                0.5 - (k % 5) as f64 * 0.1,
                0.3 + (k % 3) as f64 * 0.2,
            ]
        })
        .collect();
    let mut y = vec![[0.0; 3]; n];
    let mut lambda = 0.0;
    for _ in 0..2000 {
        let norm: f64 = x
            .iter()
            .flat_map(|v| v.iter())
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        for v in x.iter_mut() {
            for c in v.iter_mut() {
                *c /= norm;
            }
        }
        y.iter_mut().for_each(|v| *v = [0.0; 3]);
        for k in 0..bonds.len() {
            let (a, b) = (bonds.i[k] as usize, bonds.j[k] as usize);
            let (nn, t, arm_a, arm_b) = geo[k];
            let ua = Vector2::new(x[a][0] * inv_sqrt_m[a][0], x[a][1] * inv_sqrt_m[a][1]);
            let ub = Vector2::new(x[b][0] * inv_sqrt_m[b][0], x[b][1] * inv_sqrt_m[b][1]);
            let (tha, thb) = (x[a][2] * inv_sqrt_m[a][2], x[b][2] * inv_sqrt_m[b][2]);
            let du = ua - ub;
            let stretch = du.dot(&nn);
            let slip = du.dot(&t) + tha * arm_a + thb * arm_b;
            let bend = tha - thb;
            // Generalised forces K u for this bond.
            let fa = c.k_n * stretch * nn + c.k_t * slip * t;
            let ma = c.k_t * slip * arm_a + c.k_b * bend;
            let mb = c.k_t * slip * arm_b - c.k_b * bend;
            y[a][0] += fa.x * inv_sqrt_m[a][0];
            y[a][1] += fa.y * inv_sqrt_m[a][1];
            y[a][2] += ma * inv_sqrt_m[a][2];
            y[b][0] -= fa.x * inv_sqrt_m[b][0];
            y[b][1] -= fa.y * inv_sqrt_m[b][1];
            y[b][2] += mb * inv_sqrt_m[b][2];
        }
        lambda = x
            .iter()
            .zip(&y)
            .map(|(a, b)| a[0] * b[0] + a[1] * b[1] + a[2] * b[2])
            .sum();
        std::mem::swap(&mut x, &mut y);
    }
    let omega_max = lambda.sqrt();
    if c.damping_ratio == 0.0 {
        return 2.0 / omega_max;
    }
    // A mode's damping ratio is zeta times a stiffness-weighted mean of
    // omega / omega_e over the springs it strains (omega_e = sqrt(K/m) of each
    // spring on its own coordinate): bound it by the slowest spring.
    let omega_e_min = (0..bonds.len())
        .map(|k| {
            let (a, b) = (bonds.i[k] as usize, bonds.j[k] as usize);
            let (m_n, m_t, i_b) = bond_mode_inertias(
                mass[a], mass[b], inertia[a], inertia[b], radius[a], radius[b],
            );
            (c.k_n / m_n).min(c.k_t / m_t).min(c.k_b / i_b).sqrt()
        })
        .fold(f64::INFINITY, f64::min);
    let zeta_mode = c.damping_ratio * (omega_max / omega_e_min).max(1.0);
    2.0 / omega_max * ((1.0 + zeta_mode * zeta_mode).sqrt() - zeta_mode)
}

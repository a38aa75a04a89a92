//! Velocity Verlet on runs of particles: the first half kick with the
//! drift, and the second half kick with the kinetic energy by blocks.

use super::lanes;
use super::particles::{particle_kinetic, KE_BLOCK};
use nalgebra::Vector2;

/// What the integrator writes for a run of particles: velocity, position,
/// spin, rotation.
pub(super) type Motion<'a> = (
    &'a mut [Vector2<f64>],
    &'a mut [Vector2<f64>],
    &'a mut [f64],
    &'a mut [f64],
);

lanes::dispatch! {
    /// The first half kick and the drift of a run of particles (every column
    /// starts at the same particle); returns the largest squared displacement
    /// from `reference`, m^2. The one place of this arithmetic, for one thread
    /// and for a team.
    pub(super) fn kick_drift => kick_drift_body(
        motion: Motion,
        loads: (&[Vector2<f64>], &[f64]),
        inverse: (&[f64], &[f64]),
        reference: &[Vector2<f64>],
        step: (f64, Vector2<f64>),
    ) -> f64
}

#[inline(always)]
fn kick_drift_body(
    (vel, pos, omega, theta): Motion,
    (force, torque): (&[Vector2<f64>], &[f64]),
    (inv_mass, inv_inertia): (&[f64], &[f64]),
    reference: &[Vector2<f64>],
    (dt, g): (f64, Vector2<f64>),
) -> f64 {
    let h = 0.5 * dt;
    let n = vel.len();
    let (pos, omega, theta) = (&mut pos[..n], &mut omega[..n], &mut theta[..n]);
    let (force, torque, reference) = (&force[..n], &torque[..n], &reference[..n]);
    let (inv_mass, inv_inertia) = (&inv_mass[..n], &inv_inertia[..n]);
    for q in 0..n {
        vel[q] += h * (force[q] * inv_mass[q] + g);
        pos[q] += dt * vel[q];
        omega[q] += h * torque[q] * inv_inertia[q];
        theta[q] += dt * omega[q];
    }
    // The largest displacement over four running maxima (the maximum does
    // not depend on the order; one running maximum would be a chain).
    let mut d2 = [0.0f64; 4];
    let (whole, rest) = (n / 4 * 4, n % 4);
    for c in (0..whole).step_by(4) {
        for j in 0..4 {
            let d = (pos[c + j] - reference[c + j]).norm_squared();
            d2[j] = if d > d2[j] { d } else { d2[j] };
        }
    }
    for j in 0..rest {
        let d = (pos[whole + j] - reference[whole + j]).norm_squared();
        d2[j] = if d > d2[j] { d } else { d2[j] };
    }
    d2.into_iter().fold(0.0, f64::max)
}

lanes::dispatch! {
    /// The second half kick of a run of particles that starts at a block of
    /// [`KE_BLOCK`] (every column starts there), adding each particle's kinetic
    /// energy to its block's entry of `ke`. The one place of this arithmetic.
    pub(super) fn second_half_kick => second_half_kick_body(
        motion: (&mut [Vector2<f64>], &mut [f64]),
        loads: (&[Vector2<f64>], &[f64]),
        inertia: (&[f64], &[f64], &[f64], &[f64]),
        kick: (f64, Vector2<f64>),
        ke: &mut [f64],
    )
}

#[inline(always)]
fn second_half_kick_body(
    (vel, omega): (&mut [Vector2<f64>], &mut [f64]),
    (force, torque): (&[Vector2<f64>], &[f64]),
    (mass, inv_mass, inertia, inv_inertia): (&[f64], &[f64], &[f64], &[f64]),
    (h, g): (f64, Vector2<f64>),
    ke: &mut [f64],
) {
    let n = vel.len();
    let (omega, force, torque) = (&mut omega[..n], &force[..n], &torque[..n]);
    let (mass, inv_mass) = (&mass[..n], &inv_mass[..n]);
    let (inertia, inv_inertia) = (&inertia[..n], &inv_inertia[..n]);
    for q in 0..n {
        vel[q] += h * (force[q] * inv_mass[q] + g);
        omega[q] += h * torque[q] * inv_inertia[q];
    }
    // Each block sums its particles in order, four blocks side by side in
    // registers: their additions overlap instead of forming one chain, and
    // each entry of `ke` is written once (the entries next to another
    // member's share its cache line).
    let blocks = n.div_ceil(KE_BLOCK);
    for first in (0..blocks).step_by(4) {
        let group = (blocks - first).min(4);
        let mut e = [0.0f64; 4];
        e[..group].copy_from_slice(&ke[first..first + group]);
        for j in 0..KE_BLOCK {
            for (i, e) in e.iter_mut().enumerate().take(group) {
                let q = (first + i) * KE_BLOCK + j;
                if q < n {
                    *e += particle_kinetic(mass[q], vel[q], inertia[q], omega[q]);
                }
            }
        }
        ke[first..first + group].copy_from_slice(&e[..group]);
    }
}

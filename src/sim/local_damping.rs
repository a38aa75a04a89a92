//! Cundall's local damping on the force pass's sums (docs/design.md "Damping").

use super::lanes;
use nalgebra::Vector2;

lanes::dispatch! {
    /// [`local_damping`] on a run of particles (force, torque) with their
    /// (mass, mid-step velocity, spin).
    pub(super) fn local_damping_part => local_damping_part_body(
        columns: (&mut [Vector2<f64>], &mut [f64]),
        state: (&[f64], &[Vector2<f64>], &[f64]),
        g: Vector2<f64>,
        alpha: f64,
    )
}

#[inline(always)]
fn local_damping_part_body(
    (force, torque): (&mut [Vector2<f64>], &mut [f64]),
    (mass, vel, omega): (&[f64], &[Vector2<f64>], &[f64]),
    g: Vector2<f64>,
    alpha: f64,
) {
    let n = force.len();
    let (torque, mass, vel, omega) = (&mut torque[..n], &mass[..n], &vel[..n], &omega[..n]);
    for q in 0..n {
        local_damping(
            &mut force[q],
            &mut torque[q],
            mass[q] * g,
            vel[q],
            omega[q],
            alpha,
        );
    }
}

/// Cundall's local damping (PFC; Potyondy & Cundall 2004 use alpha = 0.7):
/// each degree of freedom's unbalanced force (gravity included) is reduced by
/// `alpha |F|` against the direction of its mid-step velocity, so energy is
/// removed where a particle accelerates, not where it moves steadily. It also
/// slows free fall to (1 - alpha) g: meant for quasi-static loading.
#[inline(always)]
fn local_damping(
    force: &mut Vector2<f64>,
    torque: &mut f64,
    weight: Vector2<f64>,
    v: Vector2<f64>,
    omega: f64,
    alpha: f64,
) {
    let net = *force + weight;
    force.x -= alpha * net.x.abs() * signum0(v.x);
    force.y -= alpha * net.y.abs() * signum0(v.y);
    *torque -= alpha * torque.abs() * signum0(omega);
}

/// sign(v) with sign(0) = 0 (a particle at rest is not pushed). Without
/// branches: velocity signs are random, a branch would miss half the time.
#[inline]
fn signum0(v: f64) -> f64 {
    f64::from(u8::from(v > 0.0)) - f64::from(u8::from(v < 0.0))
}

//! The critical time step: the Rayleigh step of the smallest particle, the
//! spring limit of a linear normal law, and (when bonds exist) the bond-graph
//! limit. A dt above the critical step is refused unless forced.

use crate::config::{NormalLaw, Scene, TimeStep};

/// The limits and the chosen step, all in s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeStepLimits {
    /// Rayleigh step `pi R sqrt(rho/G) / (0.1631 nu + 0.8766)` of the most restrictive particle.
    pub rayleigh: f64,
    /// Linear-spring limit (Hooke), infinite for Hertz.
    pub spring: f64,
    /// Bond-graph limit (infinite without bonds).
    pub bond: f64,
    /// min of the above.
    pub critical: f64,
    /// The step used.
    pub dt: f64,
}

impl TimeStepLimits {
    /// dt / critical.
    pub fn fraction(&self) -> f64 {
        self.dt / self.critical
    }
}

/// Why a time step was refused.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("time step {dt:.4e} s is {ratio:.2} x the stability limit {critical:.4e} s (Rayleigh {rayleigh:.4e} s, bond {bond:.4e} s); lower run.dt / run.dt_fraction to at most {critical:.4e} s / 1.0 (0.2 is usual), or pass --force to run anyway")]
pub struct UnstableTimeStep {
    /// Requested dt.
    pub dt: f64,
    /// Critical step.
    pub critical: f64,
    /// dt / critical.
    pub ratio: f64,
    /// Rayleigh step.
    pub rayleigh: f64,
    /// Bond limit.
    pub bond: f64,
}

/// Rayleigh step of every particle, minimum (infinite for no particles).
pub fn rayleigh_step(scene: &Scene) -> f64 {
    let p = &scene.particles;
    let mut t = f64::INFINITY;
    for k in 0..p.len() {
        let m = &scene.materials[p.material[k] as usize];
        let tr = std::f64::consts::PI * p.radius[k] * (m.density / m.shear_modulus).sqrt()
            / (0.1631 * m.poisson_ratio + 0.8766);
        t = t.min(tr);
    }
    t
}

/// Spring limit of a linear normal law: 2/omega for the lightest particle held
/// by six neighbours (hexagonal coordination), omega = sqrt(6 k / m).
pub fn spring_step(scene: &Scene) -> f64 {
    match scene.model.normal {
        NormalLaw::Hertz => f64::INFINITY,
        NormalLaw::Hooke { stiffness } => {
            let p = &scene.particles;
            let mut m_min = f64::INFINITY;
            for k in 0..p.len() {
                let m = scene.materials[p.material[k] as usize].density * 4.0 / 3.0
                    * std::f64::consts::PI
                    * p.radius[k].powi(3);
                m_min = m_min.min(m);
            }
            2.0 / (6.0 * stiffness / m_min).sqrt()
        }
    }
}

/// Choose dt from the scene's setting and the limits; refuse an unstable one unless `force`.
pub fn choose(
    scene: &Scene,
    bond_limit: f64,
    force: bool,
) -> Result<TimeStepLimits, UnstableTimeStep> {
    let rayleigh = rayleigh_step(scene);
    let spring = spring_step(scene);
    let critical = rayleigh.min(spring).min(bond_limit);
    // No particles: nothing limits the step; use a nominal 10 us.
    let critical = if critical.is_finite() { critical } else { 1e-5 };
    let dt = match scene.run.time_step {
        TimeStep::Absolute(dt) => dt,
        TimeStep::Fraction(f) => f * critical,
    };
    let limits = TimeStepLimits {
        rayleigh,
        spring,
        bond: bond_limit,
        critical,
        dt,
    };
    if dt > critical * (1.0 + 1e-12) && !force {
        return Err(UnstableTimeStep {
            dt,
            critical,
            ratio: dt / critical,
            rayleigh,
            bond: bond_limit,
        });
    }
    Ok(limits)
}

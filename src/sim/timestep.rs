//! The critical time step: the Rayleigh step of the smallest particle, the
//! spring limit of a linear normal law, and (when bonds exist) the bond-graph
//! limit, lowered by Cundall local damping when it is on. A dt above the
//! critical step is refused unless forced.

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
    /// Factor of local damping on the limits (1 without, see [`local_damping_factor`]).
    pub damping: f64,
    /// min of the above, times `damping`.
    pub critical: f64,
    /// The step used.
    pub dt: f64,
}

impl TimeStepLimits {
    /// dt / critical.
    pub fn fraction(&self) -> f64 {
        self.dt / self.critical
    }

    /// The error for a dt above the limit.
    pub fn check(&self) -> Result<(), UnstableTimeStep> {
        if self.dt > self.critical * (1.0 + 1e-12) {
            return Err(UnstableTimeStep {
                dt: self.dt,
                critical: self.critical,
                ratio: self.fraction(),
                rayleigh: self.rayleigh,
                bond: self.bond,
                damping: self.damping,
            });
        }
        Ok(())
    }

    /// Recompute `critical` from the parts (after one of them changed).
    pub fn update_critical(&mut self) {
        self.critical = critical_of(self.rayleigh, self.spring, self.bond, self.damping);
    }

    /// The limits as a log stores them (`/dem/scene` and every checkpoint).
    pub fn logged(&self) -> LoggedLimits {
        LoggedLimits {
            dt: self.dt,
            rayleigh: self.rayleigh,
            bond: if self.bond.is_finite() {
                self.bond
            } else {
                0.0
            },
            critical: self.critical,
        }
    }

    /// The limits a run logged, going on: its step, Rayleigh, bond and
    /// critical figures as logged, with this run's spring limit and damping
    /// factor (the same, when the scene is the same).
    pub fn continued(&self, logged: LoggedLimits) -> TimeStepLimits {
        TimeStepLimits {
            rayleigh: logged.rayleigh,
            spring: self.spring,
            bond: if logged.bond > 0.0 {
                logged.bond
            } else {
                f64::INFINITY
            },
            damping: self.damping,
            critical: logged.critical,
            dt: logged.dt,
        }
    }
}

/// Everything in a scene that the limits and the chosen step depend on,
/// besides the particles' positions and the bond graph: two scenes with the
/// same inputs give the same limits for the same state.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitInputs {
    radius: Vec<f64>,
    material: Vec<u16>,
    /// (density, shear modulus, Poisson ratio) of each material.
    elastic: Vec<(f64, f64, f64)>,
    normal: NormalLaw,
    /// (Sn, St, R_B, damping ratio): what the bond springs are made of.
    bonds: Option<(f64, f64, f64, f64)>,
    local_damping: f64,
    time_step: TimeStep,
}

impl LimitInputs {
    /// The inputs of `scene`.
    pub fn of(scene: &Scene) -> LimitInputs {
        LimitInputs {
            radius: scene.particles.radius.clone(),
            material: scene.particles.material.clone(),
            elastic: scene
                .materials
                .iter()
                .map(|m| (m.density, m.shear_modulus, m.poisson_ratio))
                .collect(),
            normal: scene.model.normal,
            bonds: scene.bonds.map(|b| {
                (
                    b.normal_stiffness,
                    b.shear_stiffness,
                    b.bond_radius,
                    b.damping_ratio,
                )
            }),
            local_damping: scene.run.local_damping,
            time_step: scene.run.time_step,
        }
    }
}

/// The time-step fields of a log (`dt`, `dt_rayleigh`, `dt_bond`,
/// `dt_critical` of `/dem/scene` and of a checkpoint, schemas/slope/v1),
/// all in s; a bond limit of 0 means none (no bonds yet).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoggedLimits {
    /// The step used.
    pub dt: f64,
    /// Rayleigh step.
    pub rayleigh: f64,
    /// Bond-graph limit, 0 without bonds.
    pub bond: f64,
    /// Critical step.
    pub critical: f64,
}

/// Factor on the stability limit of Cundall local damping with coefficient
/// alpha: `1 / sqrt(1 + alpha)`. The damping force `-alpha |F| sign(v)` adds
/// to the restoring force over the half of each cycle where the force and
/// the velocity point opposite ways, so a spring acts up to (1 + alpha) times
/// stiffer there and 2/omega shrinks by sqrt(1 + alpha). Measured on the
/// loaded paper slope (alpha = 0.7, factor 0.767 of the bond limit): 0.75
/// runs, 0.78 stops within 20 steps.
pub fn local_damping_factor(alpha: f64) -> f64 {
    if alpha > 0.0 {
        1.0 / (1.0 + alpha).sqrt()
    } else {
        1.0
    }
}

fn critical_of(rayleigh: f64, spring: f64, bond: f64, damping: f64) -> f64 {
    let c = rayleigh.min(spring).min(bond) * damping;
    // No particles: nothing limits the step; use a nominal 10 us.
    if c.is_finite() {
        c
    } else {
        1e-5
    }
}

/// Why a time step was refused.
#[derive(Debug, Clone, thiserror::Error, PartialEq)]
#[error("time step {dt:.4e} s is {ratio:.2} x the stability limit {critical:.4e} s (Rayleigh {rayleigh:.4e} s, bond {bond:.4e} s, x {damping:.3} for local damping); lower run.dt / run.dt_fraction to at most {critical:.4e} s / 1.0 (0.2 is usual), or pass --force to run anyway")]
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
    /// Local damping factor.
    pub damping: f64,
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
    let damping = local_damping_factor(scene.run.local_damping);
    let critical = critical_of(rayleigh, spring, bond_limit, damping);
    let dt = match scene.run.time_step {
        TimeStep::Absolute(dt) => dt,
        TimeStep::Fraction(f) => f * critical,
    };
    let limits = TimeStepLimits {
        rayleigh,
        spring,
        bond: bond_limit,
        damping,
        critical,
        dt,
    };
    if !force {
        limits.check()?;
    }
    Ok(limits)
}

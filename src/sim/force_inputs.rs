//! What a force evaluation reads: the particle columns (on a team, with the
//! velocity copy), the contact model and pair table, and what every pair
//! shares when the particles are alike.

use super::bonds::BondInputs;
use super::particles::Particles;
use crate::config::{ContactModel, PairCoefficients, PairTable};
use nalgebra::Vector2;

/// What every particle pair shares when all particles have one radius, mass
/// and inertia (monodisperse scenes, such as the paper's): computed once
/// from the same expressions as per pair, so the pair kernel gives the same
/// bits with fewer divisions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Alike {
    pub(super) radius: f64,
    pub(super) r_eff: f64,
    pub(super) m_eff: f64,
    pub(super) rolling_inertia: f64,
}

impl Alike {
    pub(super) fn of(radius: &[f64], mass: &[f64], inertia: &[f64]) -> Option<Alike> {
        let (&r, &m, &i) = (radius.first()?, mass.first()?, inertia.first()?);
        let same = |col: &[f64], x: f64| col.iter().all(|&y| y.to_bits() == x.to_bits());
        if !(same(radius, r) && same(mass, m) && same(inertia, i)) {
            return None;
        }
        let i_roll = i + m * r * r;
        Some(Alike {
            radius: r,
            r_eff: r * r / (r + r),
            m_eff: m * m / (m + m),
            rolling_inertia: i_roll * i_roll / (i_roll + i_roll),
        })
    }
}

/// The particle columns a force evaluation reads. On a team the velocities
/// are a copy taken after the first half kick, so that members can give
/// their own particles the second half kick while others still read them.
#[derive(Clone, Copy)]
pub(super) struct ParticleView<'a> {
    pub(super) pos: &'a [Vector2<f64>],
    pub(super) vel: &'a [Vector2<f64>],
    pub(super) omega: &'a [f64],
    pub(super) radius: &'a [f64],
    pub(super) mass: &'a [f64],
    pub(super) inertia: &'a [f64],
    pub(super) material: &'a [u16],
}

/// Read-only data every contact evaluation needs.
pub(super) struct ForceCtx<'a> {
    pub(super) p: ParticleView<'a>,
    pub(super) model: &'a ContactModel,
    pub(super) pairs: &'a PairTable,
    /// The coefficients of every particle pair when all particles share one
    /// material (then a batch's coefficient lanes are filled once).
    pub(super) uniform: Option<&'a PairCoefficients>,
    /// What every pair shares when the particles are alike.
    pub(super) alike: Option<Alike>,
    pub(super) dt: f64,
}

impl<'a> ParticleView<'a> {
    pub(super) fn of(p: &'a Particles) -> Self {
        ParticleView {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
            mass: &p.mass,
            inertia: &p.inertia,
            material: &p.material,
        }
    }
}

/// What the bonds read this step.
pub(super) fn bond_inputs(
    p: ParticleView<'_>,
    dt: f64,
    same_radius: Option<f64>,
) -> BondInputs<'_> {
    BondInputs {
        pos: p.pos,
        vel: p.vel,
        omega: p.omega,
        radius: p.radius,
        mass: p.mass,
        inertia: p.inertia,
        dt,
        same_radius,
    }
}

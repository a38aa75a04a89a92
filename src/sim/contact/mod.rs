//! The contact law, composed of slots (normal, damping, tangential, rolling),
//! as in LAMMPS `pair granular`. [`ContactGeometry`] is built once per contact
//! and passed to each slot; a slot the scene does not use is skipped by a
//! branch that is the same for the whole run.

pub mod kernels;

use crate::config::raw::CoulombBasis;
use crate::config::{ContactModel, NormalLaw, PairCoefficients, RollingLaw};
use kernels::*;

/// History of one contact pair, carried across neighbour-list rebuilds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactHistory {
    /// Tangential spring displacement along t, m.
    pub tangential: f64,
    /// Rolling spring torque on i (EPSD), N m.
    pub rolling: f64,
    /// The pair overlapped at the last step.
    pub touching: bool,
}

/// Geometry and kinematics of one contact (i against a particle or a rigid body).
#[derive(Debug, Clone, Copy)]
pub struct ContactGeometry {
    /// Overlap delta > 0, m.
    pub overlap: f64,
    /// sqrt(R* delta), m (Hertz and Mindlin both scale with it).
    pub sqrt_r_delta: f64,
    /// Approach speed d(delta)/dt, m/s.
    pub v_n: f64,
    /// Slip velocity of i relative to the partner at the contact point, along t, m/s.
    pub v_t: f64,
    /// Effective radius R*, m.
    pub r_eff: f64,
    /// Effective mass m*, kg.
    pub m_eff: f64,
    /// Angular velocity of i, rad/s (type A rolling uses the body's own omega).
    pub omega_i: f64,
    /// Angular velocity of the partner (0 for rigid bodies).
    pub omega_j: f64,
    /// Lever arm of i (its radius), m.
    pub arm_i: f64,
    /// Lever arm of the partner (0 for rigid bodies), m.
    pub arm_j: f64,
    /// Equivalent rolling inertia (EPSD dashpot), kg m^2.
    pub rolling_inertia: f64,
}

/// What a contact does to i and its partner.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactForces {
    /// Total normal force (elastic + damping), compression > 0, N. Acts on i along -n.
    pub force_n: f64,
    /// Elastic part of the normal force, N.
    pub force_elastic: f64,
    /// Tangential force on i along t = (-n_y, n_x), N (the partner gets the opposite).
    pub force_t: f64,
    /// Torque on i about z (tangential + rolling), N m.
    pub torque_i: f64,
    /// Torque on the partner about z, N m.
    pub torque_j: f64,
}

/// Evaluate the contact law for one overlapping contact, updating its history.
#[inline(always)]
pub fn contact_forces(
    model: &ContactModel,
    c: &PairCoefficients,
    g: &ContactGeometry,
    hist: &mut ContactHistory,
    dt: f64,
) -> ContactForces {
    let delta = g.overlap;
    // Normal slot.
    let (force_elastic, k_n_tangent, k_n_secant, linear) = match model.normal {
        NormalLaw::Hertz => {
            let s = g.sqrt_r_delta;
            let f = 4.0 / 3.0 * c.e_star * s * delta;
            (f, 2.0 * c.e_star * s, 4.0 / 3.0 * c.e_star * s, false)
        }
        NormalLaw::Hooke { stiffness } => (stiffness * delta, stiffness, stiffness, true),
    };
    // Damping slot (unclamped: the total may be attractive at the end of a contact,
    // which is what makes the realised restitution equal the input one).
    let force_n = if model.damping && c.beta != 0.0 {
        let gamma_n = if linear {
            linear_damping_coefficient(c.beta, k_n_tangent, g.m_eff)
        } else {
            tsuji_damping_coefficient(c.beta, k_n_tangent, g.m_eff)
        };
        force_elastic + gamma_n * g.v_n
    } else {
        force_elastic
    };
    // Tangential slot.
    let mut force_t = 0.0;
    if model.tangential {
        let k_t = 8.0 * c.g_star * g.sqrt_r_delta; // Mindlin, kernels::mindlin_tangential_stiffness
        let gamma_t = if model.damping {
            tsuji_damping_coefficient(c.beta, k_t, g.m_eff)
        } else {
            0.0
        };
        let cap = match model.coulomb {
            CoulombBasis::Elastic => force_elastic,
            CoulombBasis::Total => force_n,
        };
        force_t = mindlin_coulomb(
            &mut hist.tangential,
            g.v_t,
            dt,
            k_t,
            gamma_t,
            c.friction,
            cap,
        );
    }
    let mut torque_i = g.arm_i * force_t;
    let mut torque_j = g.arm_j * force_t;
    // Rolling slot.
    match model.rolling {
        RollingLaw::None => {}
        RollingLaw::Cdt => {
            // EDEM type A: -mu_r F_n R_i omega_i/|omega_i| on each body, with its own omega.
            let m = c.rolling_friction * force_elastic;
            if g.omega_i != 0.0 {
                torque_i -= m * g.arm_i * g.omega_i.signum();
            }
            if g.omega_j != 0.0 {
                torque_j -= m * g.arm_j * g.omega_j.signum();
            }
        }
        RollingLaw::Epsd { damping } => {
            let k_r = epsd_rolling_stiffness(k_n_secant, c.rolling_friction, g.r_eff);
            let w_rel = g.omega_i - g.omega_j;
            let limit = c.rolling_friction * g.r_eff * force_elastic;
            let mut m_spring = hist.rolling - k_r * w_rel * dt;
            let m = if m_spring.abs() >= limit {
                m_spring = limit * m_spring.signum();
                m_spring
            } else {
                m_spring - damping * 2.0 * (g.rolling_inertia * k_r).sqrt() * w_rel
            };
            hist.rolling = m_spring;
            torque_i += m;
            torque_j -= m;
        }
    }
    ContactForces {
        force_n,
        force_elastic,
        force_t,
        torque_i,
        torque_j,
    }
}

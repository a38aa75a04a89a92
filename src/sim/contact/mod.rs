//! The contact law, composed of slots (normal, damping, tangential, rolling),
//! as in LAMMPS `pair granular`. [`ContactGeometry`] is built once per contact
//! and passed to each slot; a slot the scene does not use is skipped by a
//! branch that is the same for the whole run.

pub mod kernels;

use crate::config::raw::CoulombBasis;
use crate::config::{ContactModel, NormalLaw, PairCoefficients, RollingLaw};
use crate::sim::lanes::{Lane, LANES};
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

/// A batch of contacts for `contact_law_lanes`, one array per quantity (see
/// [`crate::sim::lanes`]): each lane's [`ContactGeometry`],
/// [`PairCoefficients`] and history in, its [`ContactForces`] out.
#[derive(Debug, Clone)]
pub struct ContactLanes {
    // Geometry (the fields of ContactGeometry).
    /// Overlap delta, m.
    pub overlap: Lane,
    /// sqrt(R* delta), m.
    pub sqrt_r_delta: Lane,
    /// Approach speed, m/s.
    pub v_n: Lane,
    /// Slip velocity along t, m/s.
    pub v_t: Lane,
    /// R*, m.
    pub r_eff: Lane,
    /// m*, kg.
    pub m_eff: Lane,
    /// Spin of i, rad/s.
    pub omega_i: Lane,
    /// Spin of the partner, rad/s.
    pub omega_j: Lane,
    /// Lever arm of i, m.
    pub arm_i: Lane,
    /// Lever arm of the partner, m.
    pub arm_j: Lane,
    /// EPSD rolling inertia, kg m^2.
    pub rolling_inertia: Lane,
    // Coefficients (of PairCoefficients).
    /// E*, Pa.
    pub e_star: Lane,
    /// G*, Pa.
    pub g_star: Lane,
    /// Restitution damping ratio (≤ 0).
    pub beta: Lane,
    /// Sliding friction.
    pub friction: Lane,
    /// Rolling friction.
    pub rolling_friction: Lane,
    // History, updated in place (of ContactHistory).
    /// Tangential spring displacement, m.
    pub tangential: Lane,
    /// EPSD rolling spring torque, N m.
    pub rolling: Lane,
    // Forces (of ContactForces).
    /// Total normal force, N.
    pub force_n: Lane,
    /// Elastic normal force, N.
    pub force_elastic: Lane,
    /// Tangential force on i along t, N.
    pub force_t: Lane,
    /// Torque on i, N m.
    pub torque_i: Lane,
    /// Torque on the partner, N m.
    pub torque_j: Lane,
    // Scratch: the normal slot's tangent and secant stiffness.
    k_n_tangent: Lane,
    k_n_secant: Lane,
}

impl Default for ContactLanes {
    fn default() -> Self {
        // Lanes past the batch run on these values and are never read.
        let one = [1.0; LANES];
        let zero = [0.0; LANES];
        ContactLanes {
            overlap: one,
            sqrt_r_delta: one,
            v_n: zero,
            v_t: zero,
            r_eff: one,
            m_eff: one,
            omega_i: zero,
            omega_j: zero,
            arm_i: one,
            arm_j: one,
            rolling_inertia: one,
            e_star: one,
            g_star: one,
            beta: zero,
            friction: zero,
            rolling_friction: zero,
            tangential: zero,
            rolling: zero,
            force_n: zero,
            force_elastic: zero,
            force_t: zero,
            torque_i: zero,
            torque_j: zero,
            k_n_tangent: zero,
            k_n_secant: zero,
        }
    }
}

impl ContactLanes {
    /// Put one contact in lane `q`.
    #[inline(always)]
    pub fn set(&mut self, q: usize, g: &ContactGeometry, c: &PairCoefficients, h: &ContactHistory) {
        self.overlap[q] = g.overlap;
        self.sqrt_r_delta[q] = g.sqrt_r_delta;
        self.v_n[q] = g.v_n;
        self.v_t[q] = g.v_t;
        self.r_eff[q] = g.r_eff;
        self.m_eff[q] = g.m_eff;
        self.omega_i[q] = g.omega_i;
        self.omega_j[q] = g.omega_j;
        self.arm_i[q] = g.arm_i;
        self.arm_j[q] = g.arm_j;
        self.rolling_inertia[q] = g.rolling_inertia;
        self.set_coefficients(q, c);
        self.set_history(q, h);
    }

    /// Lane `q`'s coefficients.
    #[inline(always)]
    pub fn set_coefficients(&mut self, q: usize, c: &PairCoefficients) {
        self.e_star[q] = c.e_star;
        self.g_star[q] = c.g_star;
        self.beta[q] = c.beta;
        self.friction[q] = c.friction;
        self.rolling_friction[q] = c.rolling_friction;
    }

    /// Lane `q`'s history.
    #[inline(always)]
    pub fn set_history(&mut self, q: usize, h: &ContactHistory) {
        self.tangential[q] = h.tangential;
        self.rolling[q] = h.rolling;
    }

    /// Lane `q`'s forces.
    #[inline(always)]
    pub fn forces(&self, q: usize) -> ContactForces {
        ContactForces {
            force_n: self.force_n[q],
            force_elastic: self.force_elastic[q],
            force_t: self.force_t[q],
            torque_i: self.torque_i[q],
            torque_j: self.torque_j[q],
        }
    }

    /// Lane `q`'s updated history (the contact touches).
    #[inline(always)]
    pub fn history(&self, q: usize) -> ContactHistory {
        ContactHistory {
            tangential: self.tangential[q],
            rolling: self.rolling[q],
            touching: true,
        }
    }
}

#[cfg(test)]
crate::sim::lanes::dispatch! {
    /// [`contact_law_lanes`] on its own, dispatched: the copy the lane test
    /// compares with the baseline one (the engine inlines the body into the
    /// pair kernel).
    pub fn contact_law => contact_law_lanes(model: &ContactModel, dt: f64, l: &mut ContactLanes)
}

/// [`contact_forces`] on every lane of a batch, slot by slot: the same
/// arithmetic in the same order, so the same bits (a test checks it), with
/// each slot's branches turned into selects so that a slot is one vector
/// loop. Inlined into a dispatched lane kernel (the pair kernel, which
/// computes the geometry first).
#[inline(always)]
pub(crate) fn contact_law_lanes(model: &ContactModel, dt: f64, l: &mut ContactLanes) {
    // Normal slot.
    match model.normal {
        NormalLaw::Hertz => {
            for q in 0..LANES {
                let (s, e) = (l.sqrt_r_delta[q], l.e_star[q]);
                l.force_elastic[q] = 4.0 / 3.0 * e * s * l.overlap[q];
                l.k_n_tangent[q] = 2.0 * e * s;
                l.k_n_secant[q] = 4.0 / 3.0 * e * s;
            }
        }
        NormalLaw::Hooke { stiffness } => {
            for q in 0..LANES {
                l.force_elastic[q] = stiffness * l.overlap[q];
                l.k_n_tangent[q] = stiffness;
                l.k_n_secant[q] = stiffness;
            }
        }
    }
    let linear = matches!(model.normal, NormalLaw::Hooke { .. });
    // Damping slot (unclamped, see contact_forces).
    if model.damping {
        for q in 0..LANES {
            let (beta, k, m) = (l.beta[q], l.k_n_tangent[q], l.m_eff[q]);
            let gamma_n = if linear {
                linear_damping_coefficient(beta, k, m)
            } else {
                tsuji_damping_coefficient(beta, k, m)
            };
            let damped = l.force_elastic[q] + gamma_n * l.v_n[q];
            l.force_n[q] = if beta != 0.0 {
                damped
            } else {
                l.force_elastic[q]
            };
        }
    } else {
        l.force_n = l.force_elastic;
    }
    // Tangential slot: mindlin_coulomb with its branches as selects.
    if model.tangential {
        for q in 0..LANES {
            let k_t = 8.0 * l.g_star[q] * l.sqrt_r_delta[q];
            let gamma_t = if model.damping {
                tsuji_damping_coefficient(l.beta[q], k_t, l.m_eff[q])
            } else {
                0.0
            };
            let cap = match model.coulomb {
                CoulombBasis::Elastic => l.force_elastic[q],
                CoulombBasis::Total => l.force_n[q],
            };
            let v_t = l.v_t[q];
            let xi = l.tangential[q] + v_t * dt;
            let spring = k_t * xi;
            let limit = l.friction[q] * cap.abs();
            let s = spring.signum();
            let xi_capped = if k_t > 0.0 { s * limit / k_t } else { 0.0 };
            let slips = spring.abs() > limit;
            l.tangential[q] = if slips { xi_capped } else { xi };
            l.force_t[q] = if slips {
                -s * limit
            } else {
                -spring - gamma_t * v_t
            };
        }
    } else {
        l.force_t = [0.0; LANES];
    }
    for q in 0..LANES {
        l.torque_i[q] = l.arm_i[q] * l.force_t[q];
        l.torque_j[q] = l.arm_j[q] * l.force_t[q];
    }
    // Rolling slot.
    match model.rolling {
        RollingLaw::None => {}
        RollingLaw::Cdt => {
            for q in 0..LANES {
                let m = l.rolling_friction[q] * l.force_elastic[q];
                let (wi, wj) = (l.omega_i[q], l.omega_j[q]);
                let (ti, tj) = (l.torque_i[q], l.torque_j[q]);
                let ti_rolled = ti - m * l.arm_i[q] * wi.signum();
                let tj_rolled = tj - m * l.arm_j[q] * wj.signum();
                l.torque_i[q] = if wi != 0.0 { ti_rolled } else { ti };
                l.torque_j[q] = if wj != 0.0 { tj_rolled } else { tj };
            }
        }
        RollingLaw::Epsd { damping } => {
            for q in 0..LANES {
                let r_eff = l.r_eff[q];
                let mu_r = l.rolling_friction[q];
                let k_r = epsd_rolling_stiffness(l.k_n_secant[q], mu_r, r_eff);
                let w_rel = l.omega_i[q] - l.omega_j[q];
                let limit = mu_r * r_eff * l.force_elastic[q];
                let m_spring = l.rolling[q] - k_r * w_rel * dt;
                let yields = m_spring.abs() >= limit;
                let m_yield = limit * m_spring.signum();
                let m_elastic =
                    m_spring - damping * 2.0 * (l.rolling_inertia[q] * k_r).sqrt() * w_rel;
                let m = if yields { m_yield } else { m_elastic };
                l.rolling[q] = if yields { m_yield } else { m_spring };
                l.torque_i[q] += m;
                l.torque_j[q] -= m;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::rng::Rng;

    /// Uniform in [lo, hi).
    fn uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn models() -> Vec<ContactModel> {
        let mut all = Vec::new();
        for normal in [NormalLaw::Hertz, NormalLaw::Hooke { stiffness: 3e4 }] {
            for damping in [false, true] {
                for tangential in [false, true] {
                    for coulomb in [CoulombBasis::Elastic, CoulombBasis::Total] {
                        for rolling in [
                            RollingLaw::None,
                            RollingLaw::Cdt,
                            RollingLaw::Epsd { damping: 0.3 },
                        ] {
                            all.push(ContactModel {
                                normal,
                                damping,
                                tangential,
                                coulomb,
                                rolling,
                            });
                        }
                    }
                }
            }
        }
        all
    }

    /// Contacts that stick and slip, roll and yield, and spin or not, with
    /// some coefficients at zero (no damping, no friction).
    fn random_contact(rng: &mut Rng) -> (ContactGeometry, PairCoefficients, ContactHistory) {
        let pick = |rng: &mut Rng, p: f64| uniform(rng, 0.0, 1.0) < p;
        let spin = |rng: &mut Rng| {
            if pick(rng, 0.2) {
                0.0
            } else {
                uniform(rng, -50.0, 50.0)
            }
        };
        let overlap = uniform(rng, 1e-9, 3e-5);
        let r_eff = uniform(rng, 5e-4, 2e-3);
        let g = ContactGeometry {
            overlap,
            sqrt_r_delta: (r_eff * overlap).sqrt(),
            v_n: uniform(rng, -0.5, 0.5),
            v_t: uniform(rng, -0.5, 0.5),
            r_eff,
            m_eff: uniform(rng, 1e-5, 1e-4),
            omega_i: spin(rng),
            omega_j: spin(rng),
            arm_i: uniform(rng, 1e-3, 2e-3),
            arm_j: if pick(rng, 0.2) {
                0.0
            } else {
                uniform(rng, 1e-3, 2e-3)
            },
            rolling_inertia: uniform(rng, 1e-12, 1e-10),
        };
        let c = PairCoefficients {
            e_star: uniform(rng, 1e7, 1e9),
            g_star: uniform(rng, 1e6, 4e8),
            restitution: 0.5,
            beta: if pick(rng, 0.2) {
                0.0
            } else {
                uniform(rng, -0.9, -0.01)
            },
            friction: if pick(rng, 0.1) {
                0.0
            } else {
                uniform(rng, 0.1, 0.9)
            },
            rolling_friction: uniform(rng, 0.0, 0.3),
        };
        // Large stored springs make the Coulomb and rolling limits bite.
        let h = ContactHistory {
            tangential: uniform(rng, -1e-5, 1e-5),
            rolling: uniform(rng, -1e-4, 1e-4),
            touching: true,
        };
        (g, c, h)
    }

    #[test]
    fn the_lanes_give_the_bits_of_the_scalar_law_for_every_slot_combination() {
        let mut rng = Rng::new(7);
        let dt = 1e-6;
        let (mut slips, mut sticks, mut yields) = (0, 0, 0);
        for model in models() {
            for _batch in 0..8 {
                let mut lanes = ContactLanes::default();
                let mut want = Vec::new();
                for q in 0..LANES {
                    let (g, c, h) = random_contact(&mut rng);
                    lanes.set(q, &g, &c, &h);
                    let mut h_scalar = h;
                    let f = contact_forces(&model, &c, &g, &mut h_scalar, dt);
                    if model.tangential {
                        let cap_hit = h_scalar.tangential != h.tangential + g.v_t * dt;
                        if cap_hit {
                            slips += 1;
                        } else {
                            sticks += 1;
                        }
                    }
                    if matches!(model.rolling, RollingLaw::Epsd { .. })
                        && h_scalar.rolling.abs() == c.rolling_friction * g.r_eff * f.force_elastic
                    {
                        yields += 1;
                    }
                    want.push((f, h_scalar));
                }
                // The dispatched copy (AVX2 where the CPU has it) and the
                // baseline one.
                let mut baseline = lanes.clone();
                contact_law(&model, dt, &mut lanes);
                contact_law_lanes(&model, dt, &mut baseline);
                for (q, (f, h)) in want.iter().enumerate() {
                    let got = lanes.forces(q);
                    let bits = |x: f64| x.to_bits();
                    for (name, a, b) in [
                        ("force_n", got.force_n, f.force_n),
                        ("force_elastic", got.force_elastic, f.force_elastic),
                        ("force_t", got.force_t, f.force_t),
                        ("torque_i", got.torque_i, f.torque_i),
                        ("torque_j", got.torque_j, f.torque_j),
                        ("tangential", lanes.tangential[q], h.tangential),
                        ("rolling", lanes.rolling[q], h.rolling),
                    ] {
                        assert_eq!(
                            bits(a),
                            bits(b),
                            "{name} of lane {q} under {model:?}: {a} vs {b}"
                        );
                    }
                    assert_eq!(
                        format!("{:?}", baseline.forces(q)),
                        format!("{got:?}"),
                        "baseline and dispatched copies differ in lane {q} under {model:?}"
                    );
                    assert_eq!(baseline.history(q), lanes.history(q));
                }
            }
        }
        // The inputs reach both branches of the Coulomb cap and the rolling limit.
        assert!(
            slips > 100 && sticks > 100,
            "slips {slips}, sticks {sticks}"
        );
        assert!(yields > 100, "rolling yields {yields}");
    }
}

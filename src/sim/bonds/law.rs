//! The bond law's kernel: per-bond constants and the break test, the
//! dashpot coefficients, and the law itself on batches of [`LANES`] bonds
//! (vector code, see [`crate::sim::lanes`]) gathered from and applied to the
//! columns in bond order. It owns no bonds ([`super::set`] does).

use crate::config::BondParams;
use crate::sim::lanes::{self, Lane, LANES};
use crate::sim::reduce::Scatter;
use nalgebra::Vector2;

/// Which break test to apply.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreakCriterion {
    /// EDEM / PC2004: tension+bending against sigma_c, shear against tau_c.
    Edem,
    /// The paper's eq. 7 as printed (F_t in the normal test). Wrong; for tests.
    PaperTypo,
}

/// How a bond broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BreakMode {
    /// Tension + bending.
    Tension,
    /// Shear.
    Shear,
}

/// Per-bond stiffnesses and strengths derived from [`BondParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondConstants {
    /// Kn = Sn A, N/m.
    pub k_n: f64,
    /// Kt = St A, N/m.
    pub k_t: f64,
    /// Kb = Sn J/2, N m/rad.
    pub k_b: f64,
    /// A, m^2.
    pub area: f64,
    /// J, m^4.
    pub polar: f64,
    /// R_B, m.
    pub radius: f64,
    /// sigma_c, Pa.
    pub sigma_c: f64,
    /// tau_c, Pa.
    pub tau_c: f64,
    /// Dashpot as a fraction of critical damping (0 = none, EDEM).
    pub damping_ratio: f64,
    /// 1/A, 1/m^2 (the break test runs every step: no divisions there).
    pub inv_area: f64,
    /// 2 R_B / J, 1/m^3: bending stress per unit moment.
    pub bend_stress: f64,
}

impl BondConstants {
    /// From the scene's parameters.
    pub fn new(p: &BondParams) -> Self {
        let (a, j) = (p.area(), p.polar_moment());
        BondConstants {
            k_n: p.normal_stiffness * a,
            k_t: p.shear_stiffness * a,
            k_b: p.normal_stiffness * j / 2.0,
            area: a,
            polar: j,
            radius: p.bond_radius,
            sigma_c: p.normal_strength,
            tau_c: p.shear_strength,
            damping_ratio: p.damping_ratio,
            inv_area: 1.0 / a,
            bend_stress: 2.0 * p.bond_radius / j,
        }
    }

    /// (tensile stress, shear stress) of a bond state.
    #[inline]
    pub fn stresses(&self, force_n: f64, force_t: f64, moment: f64) -> (f64, f64) {
        (
            -force_n * self.inv_area + moment.abs() * self.bend_stress,
            force_t.abs() * self.inv_area,
        )
    }

    /// The break test.
    #[inline]
    pub fn breaks(
        &self,
        force_n: f64,
        force_t: f64,
        moment: f64,
        criterion: BreakCriterion,
    ) -> Option<BreakMode> {
        let (sigma, tau) = match criterion {
            BreakCriterion::Edem => self.stresses(force_n, force_t, moment),
            BreakCriterion::PaperTypo => (
                -force_t / self.area + 2.0 * moment * self.radius / self.polar,
                -force_t / self.area + moment * self.radius / self.polar,
            ),
        };
        if self.sigma_c < sigma {
            Some(BreakMode::Tension)
        } else if self.tau_c < tau {
            Some(BreakMode::Shear)
        } else {
            None
        }
    }

    /// Elastic energy stored in a bond state, J.
    pub fn energy(&self, force_n: f64, force_t: f64, moment: f64) -> f64 {
        0.5 * (force_n * force_n / self.k_n
            + force_t * force_t / self.k_t
            + moment * moment / self.k_b)
    }
}

/// One bond's evaluation for this step.
#[derive(Debug, Clone, Copy, Default)]
pub struct BondOut {
    /// Force on i (spring + dashpot), N.
    pub force: Vector2<f64>,
    /// Torque on i, N m.
    pub torque_a: f64,
    /// Torque on j, N m.
    pub torque_b: f64,
    /// New elastic normal force, N.
    pub force_n: f64,
    /// New elastic shear force, N.
    pub force_t: f64,
    /// New elastic moment, N m.
    pub moment: f64,
    /// The bond breaks this step.
    pub broke: Option<BreakMode>,
}

/// What a bond update reads of the particles.
#[derive(Clone, Copy)]
pub struct BondInputs<'a> {
    /// Positions, m.
    pub pos: &'a [Vector2<f64>],
    /// Velocities (at mid-step in velocity Verlet), m/s.
    pub vel: &'a [Vector2<f64>],
    /// Spins, rad/s.
    pub omega: &'a [f64],
    /// Radii, m.
    pub radius: &'a [f64],
    /// Masses, kg (used by the dashpot only).
    pub mass: &'a [f64],
    /// Moments of inertia, kg m^2 (used by the dashpot only).
    pub inertia: &'a [f64],
    /// Time step, s.
    pub dt: f64,
    /// Set when every particle has this radius, m (the bond kernel then
    /// takes the lever arms' fractions once instead of per bond).
    pub same_radius: Option<f64>,
}

impl<'a> BondInputs<'a> {
    /// The same inputs with every column cut to the particle count, so that
    /// one check of a bond's two indices covers every column in the loop.
    pub fn sliced(&self) -> BondInputs<'a> {
        let n = self.pos.len();
        BondInputs {
            pos: &self.pos[..n],
            vel: &self.vel[..n],
            omega: &self.omega[..n],
            radius: &self.radius[..n],
            mass: &self.mass[..n],
            inertia: &self.inertia[..n],
            dt: self.dt,
            same_radius: self.same_radius,
        }
    }
}

/// The inertia each bond spring sees on its own coordinate: the reduced mass
/// for the stretch, the slip coordinate's mass (1/m = 1/m_a + 1/m_b +
/// r_a^2/I_a + r_b^2/I_b: the spins move the contact point too) and the
/// reduced inertia for bending. A dashpot `2 zeta sqrt(m K)` on each gives
/// every spring of a lone pair the damping ratio zeta.
#[inline]
pub(super) fn bond_mode_inertias(
    ma: f64,
    mb: f64,
    ia: f64,
    ib: f64,
    ra: f64,
    rb: f64,
) -> (f64, f64, f64) {
    let m_n = ma * mb / (ma + mb);
    let m_t = 1.0 / (1.0 / ma + 1.0 / mb + ra * ra / ia + rb * rb / ib);
    (m_n, m_t, ia * ib / (ia + ib))
}

/// The dashpot coefficients `2 zeta sqrt(m K)` of a bond between particles
/// of masses, inertias and radii (a, b).
pub fn dashpot_coefficients(
    c: &BondConstants,
    (ma, ia, ra): (f64, f64, f64),
    (mb, ib, rb): (f64, f64, f64),
) -> [f64; 3] {
    let (m_n, m_t, i_b) = bond_mode_inertias(ma, mb, ia, ib, ra, rb);
    let two_zeta = 2.0 * c.damping_ratio;
    [
        two_zeta * (m_n * c.k_n).sqrt(),
        two_zeta * (m_t * c.k_t).sqrt(),
        two_zeta * (i_b * c.k_b).sqrt(),
    ]
}

/// One batch of bonds, one array per quantity (see [`crate::sim::lanes`]): what
/// the law reads of the particles and of each bond's state, and what it
/// gives back.
#[derive(Clone)]
struct BondBatch {
    n: usize,
    // Inputs: centre offset b - a, velocity difference a - b, radii, spins,
    // elastic state, dashpot coefficients.
    dx: Lane,
    dy: Lane,
    dvx: Lane,
    dvy: Lane,
    ra: Lane,
    rb: Lane,
    wa: Lane,
    wb: Lane,
    f_n: Lane,
    f_t: Lane,
    mom: Lane,
    dash_n: Lane,
    dash_t: Lane,
    dash_b: Lane,
    // Outputs: force on a, torques on a and b, new elastic state, break mode
    // (0 holds, 1 tension, 2 shear).
    fx: Lane,
    fy: Lane,
    ta: Lane,
    tb: Lane,
    fn_new: Lane,
    ft_new: Lane,
    mom_new: Lane,
    mode: [u64; LANES],
    /// Every particle's radius, when they are all alike.
    same_radius: Option<f64>,
}

impl Default for BondBatch {
    fn default() -> Self {
        // Lanes past `n` run on these values and are never read.
        let one = [1.0; LANES];
        let zero = [0.0; LANES];
        BondBatch {
            n: 0,
            dx: one,
            dy: zero,
            dvx: zero,
            dvy: zero,
            ra: one,
            rb: one,
            wa: zero,
            wb: zero,
            f_n: zero,
            f_t: zero,
            mom: zero,
            dash_n: zero,
            dash_t: zero,
            dash_b: zero,
            fx: zero,
            fy: zero,
            ta: zero,
            tb: zero,
            fn_new: zero,
            ft_new: zero,
            mom_new: zero,
            mode: [0; LANES],
            same_radius: None,
        }
    }
}

const HOLDS: u64 = 0;
const TENSION: u64 = 1;
const SHEAR: u64 = 2;

lanes::dispatch! {
    /// The bond law on every lane of a batch (see the module doc).
    fn bond_law => bond_law_lanes(c: &BondConstants, criterion: BreakCriterion, dt: f64, b: &mut BondBatch)
}

#[inline(always)]
fn bond_law_lanes(c: &BondConstants, criterion: BreakCriterion, dt: f64, b: &mut BondBatch) {
    match b.same_radius {
        Some(r) => bond_law_of::<true>(c, criterion, dt, b, r),
        None => bond_law_of::<false>(c, criterion, dt, b, 0.0),
    }
}

/// The bond law; with `SAME` every particle has radius `radius`, and
/// 1/(ra + rb) and ra/(ra + rb) are taken once (the same expressions, so the
/// same bits).
#[inline(always)]
fn bond_law_of<const SAME: bool>(
    c: &BondConstants,
    criterion: BreakCriterion,
    dt: f64,
    b: &mut BondBatch,
    radius: f64,
) {
    let (same_inv_rs, same_share) = if SAME {
        let inv_rs = 1.0 / (radius + radius);
        (inv_rs, radius * inv_rs)
    } else {
        (0.0, 0.0)
    };
    let h = 0.5 * dt;
    for q in 0..LANES {
        let (dx, dy, dvx, dvy) = (b.dx[q], b.dy[q], b.dvx[q], b.dvy[q]);
        // End-of-step axis n, for the direction of the forces and the arms.
        let len = (dx * dx + dy * dy).sqrt();
        let inv = 1.0 / len;
        let (nx, ny) = (dx * inv, dy * inv);
        // Increments use the mid-step axis, where the Verlet velocity lives
        // (x - v dt/2): then a rigid rotation gives no normal or slip
        // velocity to second order in dt.
        let (mx, my) = (dx + h * dvx, dy + h * dvy);
        let len_m = (mx * mx + my * my).sqrt();
        let inv_m = 1.0 / len_m;
        let (nmx, nmy) = (mx * inv_m, my * inv_m);
        // Lever arms summing to the centre distance, so a rigid rotation gives no slip.
        let (ra, rb) = (b.ra[q], b.rb[q]);
        let (inv_rs, share) = if SAME {
            (same_inv_rs, same_share)
        } else {
            let inv_rs = 1.0 / (ra + rb);
            (inv_rs, ra * inv_rs)
        };
        let arm_a = len * share;
        let arm_b = len - arm_a;
        let (wa, wb) = (b.wa[q], b.wb[q]);
        let v_n = dvx * nmx + dvy * nmy;
        let v_t = (dvx * -nmy + dvy * nmx) + (wa * ra + wb * rb) * (len_m * inv_rs);
        let w_rel = wa - wb;
        let force_n = b.f_n[q] + v_n * c.k_n * dt;
        let force_t = b.f_t[q] - v_t * c.k_t * dt;
        let moment = b.mom[q] - w_rel * c.k_b * dt;
        b.mode[q] = match c.breaks(force_n, force_t, moment, criterion) {
            None => HOLDS,
            Some(BreakMode::Tension) => TENSION,
            Some(BreakMode::Shear) => SHEAR,
        };
        // The dashpot acts on the particles but is not part of the cement's
        // stress: the break test sees the elastic state only.
        let (mut fn_total, mut ft_total, mut m_total) = (force_n, force_t, moment);
        if c.damping_ratio > 0.0 {
            fn_total += b.dash_n[q] * v_n;
            ft_total -= b.dash_t[q] * v_t;
            m_total -= b.dash_b[q] * w_rel;
        }
        b.fx[q] = -fn_total * nx + ft_total * -ny;
        b.fy[q] = -fn_total * ny + ft_total * nx;
        b.ta[q] = arm_a * ft_total + m_total;
        b.tb[q] = arm_b * ft_total - m_total;
        (b.fn_new[q], b.ft_new[q], b.mom_new[q]) = (force_n, force_t, moment);
    }
}

/// Evaluate the bonds of the columns `pairs` in order, write the new state
/// of each bond that holds and add its forces to `sink`, and call
/// `on_break(q, out)` for each bond that breaks (q = index in the columns).
/// In batches: gather a batch's inputs, run the law on all its lanes at
/// once ([`bond_law`]), then apply the results in bond order.
#[inline(always)]
#[allow(clippy::too_many_arguments)] // one part of each column
pub(super) fn for_each_bond(
    c: &BondConstants,
    criterion: BreakCriterion,
    p: &BondInputs,
    pairs: (&[u32], &[u32]),
    dash: &[[f64; 3]],
    state: (&mut [f64], &mut [f64], &mut [f64]),
    sink: &mut Scatter,
    mut on_break: impl FnMut(usize, BondOut),
) {
    let n = p.pos.len();
    let (bi, bj) = pairs;
    let m = bi.len();
    let damped = c.damping_ratio > 0.0;
    let (bj, f_n, f_t, mom) = (
        &bj[..m],
        &mut state.0[..m],
        &mut state.1[..m],
        &mut state.2[..m],
    );
    let dash = if damped { &dash[..m] } else { &[][..] };
    let (pos, vel, omega, radius) = (p.pos, p.vel, p.omega, p.radius);
    let mut bt = BondBatch {
        same_radius: p.same_radius,
        ..BondBatch::default()
    };
    if let Some(r) = p.same_radius {
        (bt.ra, bt.rb) = ([r; LANES], [r; LANES]);
    }
    for base in (0..m).step_by(LANES) {
        let end = (base + LANES).min(m);
        bt.n = end - base;
        for q in base..end {
            let (a, b) = (bi[q] as usize, bj[q] as usize);
            assert!(a < n && b < n, "bond ({a}, {b}) beyond {n} particles");
            let l = q - base;
            let d = pos[b] - pos[a];
            let dv = vel[a] - vel[b];
            (bt.dx[l], bt.dy[l], bt.dvx[l], bt.dvy[l]) = (d.x, d.y, dv.x, dv.y);
            if p.same_radius.is_none() {
                (bt.ra[l], bt.rb[l]) = (radius[a], radius[b]);
            }
            (bt.wa[l], bt.wb[l]) = (omega[a], omega[b]);
            (bt.f_n[l], bt.f_t[l], bt.mom[l]) = (f_n[q], f_t[q], mom[q]);
            if damped {
                [bt.dash_n[l], bt.dash_t[l], bt.dash_b[l]] = dash[q];
            }
        }
        bond_law(c, criterion, p.dt, &mut bt);
        let k = end - base;
        if bt.mode[..k].iter().all(|&m| m == HOLDS) {
            // The usual batch, where every bond holds: no per-bond choice.
            f_n[base..end].copy_from_slice(&bt.fn_new[..k]);
            f_t[base..end].copy_from_slice(&bt.ft_new[..k]);
            mom[base..end].copy_from_slice(&bt.mom_new[..k]);
            for l in 0..k {
                let (a, b) = (bi[base + l] as usize, bj[base + l] as usize);
                let force = Vector2::new(bt.fx[l], bt.fy[l]);
                sink.add_pair(a, b, force, bt.ta[l], bt.tb[l]);
            }
            continue;
        }
        for q in base..end {
            let l = q - base;
            let broke = match bt.mode[l] {
                HOLDS => None,
                TENSION => Some(BreakMode::Tension),
                _ => Some(BreakMode::Shear),
            };
            let o = BondOut {
                force: Vector2::new(bt.fx[l], bt.fy[l]),
                torque_a: bt.ta[l],
                torque_b: bt.tb[l],
                force_n: bt.fn_new[l],
                force_t: bt.ft_new[l],
                moment: bt.mom_new[l],
                broke,
            };
            if broke.is_none() {
                (f_n[q], f_t[q], mom[q]) = (o.force_n, o.force_t, o.moment);
                let (a, b) = (bi[q] as usize, bj[q] as usize);
                sink.add_pair(a, b, o.force, o.torque_a, o.torque_b);
            } else {
                on_break(q, o);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::rng::Rng;

    /// Bonds of plausible magnitudes (the bit comparisons need no more).
    fn params(bond_radius: f64) -> BondParams {
        BondParams {
            normal_stiffness: 3.2e11,
            shear_stiffness: 1.6e11,
            normal_strength: 4.0e6,
            shear_strength: 2.67e6,
            bond_radius,
            contact_radius_ratio: 1.05,
            t_bond: 0.0,
            damping_ratio: 0.0,
        }
    }

    #[test]
    fn the_dispatched_bond_law_gives_the_bits_of_the_baseline_copy() {
        let p = params(1.2e-3);
        let mut rng = Rng::new(11);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let mut modes = [0usize; 3];
        for (criterion, zeta) in [
            (BreakCriterion::Edem, 0.0),
            (BreakCriterion::Edem, 0.2),
            (BreakCriterion::PaperTypo, 0.0),
        ] {
            let c = BondConstants::new(&BondParams {
                damping_ratio: zeta,
                ..p
            });
            for _ in 0..64 {
                let mut b = BondBatch {
                    n: LANES,
                    ..BondBatch::default()
                };
                for q in 0..LANES {
                    let angle = u(0.0, std::f64::consts::TAU);
                    let len = u(2.9e-3, 3.1e-3);
                    (b.dx[q], b.dy[q]) = (len * angle.cos(), len * angle.sin());
                    (b.dvx[q], b.dvy[q]) = (u(-0.5, 0.5), u(-0.5, 0.5));
                    (b.ra[q], b.rb[q]) = (1.5e-3, u(1.4e-3, 1.6e-3));
                    (b.wa[q], b.wb[q]) = (u(-80.0, 80.0), u(-80.0, 80.0));
                    // Stored forces near the strengths, so that every mode occurs.
                    b.f_n[q] = u(-1.2, 1.0) * c.sigma_c * c.area;
                    b.f_t[q] = u(-1.1, 1.1) * c.tau_c * c.area;
                    b.mom[q] = u(-0.3, 0.3) * c.sigma_c * c.polar / (2.0 * c.radius);
                    (b.dash_n[q], b.dash_t[q], b.dash_b[q]) =
                        (u(0.0, 1.0), u(0.0, 1.0), u(0.0, 1e-6));
                }
                let mut baseline = b.clone();
                bond_law(&c, criterion, 1e-6, &mut b);
                bond_law_lanes(&c, criterion, 1e-6, &mut baseline);
                for q in 0..LANES {
                    let pick = |x: &BondBatch| {
                        [
                            x.fx[q],
                            x.fy[q],
                            x.ta[q],
                            x.tb[q],
                            x.fn_new[q],
                            x.ft_new[q],
                            x.mom_new[q],
                        ]
                        .map(f64::to_bits)
                    };
                    assert_eq!(
                        pick(&b),
                        pick(&baseline),
                        "lane {q}, {criterion:?}, zeta {zeta}"
                    );
                    assert_eq!(b.mode[q], baseline.mode[q]);
                    modes[b.mode[q] as usize] += 1;
                }
            }
        }
        assert!(
            modes.iter().all(|&m| m > 100),
            "holds / tension / shear: {modes:?}"
        );
    }

    #[test]
    fn the_same_radius_path_gives_the_bits_of_the_general_one() {
        let c = BondConstants::new(&params(1.0e-3));
        let mut rng = Rng::new(3);
        let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let r = 1.5e-3;
        let mut general = BondBatch {
            n: LANES,
            ..BondBatch::default()
        };
        for q in 0..LANES {
            (general.dx[q], general.dy[q]) = (u(-3e-3, 3e-3), u(-3e-3, 3e-3));
            (general.dvx[q], general.dvy[q]) = (u(-0.5, 0.5), u(-0.5, 0.5));
            (general.ra[q], general.rb[q]) = (r, r);
            (general.wa[q], general.wb[q]) = (u(-80.0, 80.0), u(-80.0, 80.0));
            (general.f_n[q], general.f_t[q], general.mom[q]) =
                (u(-5.0, 5.0), u(-5.0, 5.0), u(-1e-3, 1e-3));
        }
        let mut same = general.clone();
        same.same_radius = Some(r);
        bond_law(&c, BreakCriterion::Edem, 1e-6, &mut general);
        bond_law(&c, BreakCriterion::Edem, 1e-6, &mut same);
        for q in 0..LANES {
            let pick =
                |x: &BondBatch| [x.fx[q], x.fy[q], x.ta[q], x.tb[q], x.ft_new[q]].map(f64::to_bits);
            assert_eq!(pick(&general), pick(&same), "lane {q}");
        }
    }
}

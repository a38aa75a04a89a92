//! The bonded-particle model of EDEM "Hertz-Mindlin with bonding"
//! (Potyondy & Cundall 2004 parallel bond, 2D form).
//!
//! Bonds form once, at t_BOND, between every pair whose centre distance is
//! within `contact_radius_ratio * (r_i + r_j)`; a broken bond never re-forms.
//! Forces start at zero and are updated incrementally each step:
//! `dFn = vn Sn A dt` (compression > 0, vn = approach speed),
//! `dFt = -vt St A dt` (vt = slip at the bond point, including omega x r),
//! `dM = -(omega_i - omega_j) Sn (J/2) dt` (bending; 2D has no twist).
//! The shear force is a scalar along t = (-n_y, n_x), so it turns with the bond;
//! no reference orientation is ever assumed (the LAMMPS `bpm/rotational` bug
//! of notes/dem.md finding 5 cannot happen).
//! Break when `sigma_c < -Fn/A + 2|M| R_B/J` (tension + bending) or
//! `tau_c < |Ft|/A` (shear). The paper's eq. 7 writes F_t in the normal test:
//! with it a bond in pure tension never breaks ([`BreakCriterion::PaperTypo`]
//! exists only so a test can show that).
//! No bond damping by default (EDEM documents none). `damping_ratio` > 0 adds
//! a dashpot in parallel with each spring (a documented deviation from EDEM):
//! `c = 2 zeta sqrt(m K)` on each spring, with m the inertia the spring sees
//! on its own coordinate (`bond_mode_inertias`). The dashpot
//! force acts on the particles but not in the break test (the cement's stress
//! is the elastic one), and it lowers the stability limit (see
//! [`critical_step`]). Hertz-Mindlin acts in parallel whenever the
//! spheres overlap (the contact list is independent).

use super::lanes::{self, Lane, LANES};
use super::reduce::Scatter;
use crate::config::BondParams;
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

/// A broken bond (event).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondBreak {
    /// Particle i.
    pub i: u32,
    /// Particle j.
    pub j: u32,
    /// Mode.
    pub mode: BreakMode,
    /// -Fn/A + 2|M| R_B/J, Pa.
    pub tensile_stress: f64,
    /// |Ft|/A, Pa.
    pub shear_stress: f64,
    /// Fn, N.
    pub force_n: f64,
    /// Midpoint, m.
    pub point: Vector2<f64>,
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

/// The intact bonds, sorted by (i, j), as columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BondSet {
    /// Particle i (< j).
    pub i: Vec<u32>,
    /// Particle j.
    pub j: Vec<u32>,
    /// Normal force, compression > 0, N.
    pub force_n: Vec<f64>,
    /// Shear force on i along t, N.
    pub force_t: Vec<f64>,
    /// Bending moment on i about z, N m.
    pub moment: Vec<f64>,
    /// Bonds broken so far.
    pub broken: u64,
    /// Each bond's dashpot coefficients (normal, shear, bending), derived
    /// from its particles' masses: see [`BondSet::ensure_dashpots`].
    pub dashpot: Dashpots,
}

/// Per-bond dashpot coefficients `2 zeta sqrt(m K)` of the normal, shear and
/// bending springs. Derived from the masses and radii, which never change,
/// so computed once instead of every step (three square roots and seven
/// divisions per bond). Not state: it never takes part in a comparison.
#[derive(Debug, Clone, Default)]
pub struct Dashpots(pub Vec<[f64; 3]>);

impl PartialEq for Dashpots {
    fn eq(&self, _: &Self) -> bool {
        true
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
fn bond_mode_inertias(ma: f64, mb: f64, ia: f64, ib: f64, ra: f64, rb: f64) -> (f64, f64, f64) {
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

/// One batch of bonds, one array per quantity (see [`super::lanes`]): what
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
fn for_each_bond(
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

/// The event of a bond that breaks with evaluation `o`.
fn break_event(
    c: &BondConstants,
    p: &BondInputs,
    a: usize,
    b: usize,
    mode: BreakMode,
    o: &BondOut,
) -> BondBreak {
    let (sigma, tau) = c.stresses(o.force_n, o.force_t, o.moment);
    let (ra, rb) = (p.radius[a], p.radius[b]);
    BondBreak {
        i: a as u32,
        j: b as u32,
        mode,
        tensile_stress: sigma,
        shear_stress: tau,
        force_n: o.force_n,
        point: p.pos[a] + (p.pos[b] - p.pos[a]) * (ra / (ra + rb)),
    }
}

impl BondSet {
    /// Number of intact bonds.
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when no bond is intact.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Bond every pair (i < j, from a sorted candidate list) within the bonding distance.
    pub fn create(
        pos: &[Vector2<f64>],
        radius: &[f64],
        candidates: &[(u32, u32)],
        ratio: f64,
    ) -> Self {
        let mut s = BondSet::default();
        for &(a, b) in candidates {
            let d = (pos[b as usize] - pos[a as usize]).norm();
            if d <= ratio * (radius[a as usize] + radius[b as usize]) {
                s.i.push(a);
                s.j.push(b);
                s.force_n.push(0.0);
                s.force_t.push(0.0);
                s.moment.push(0.0);
            }
        }
        s
    }

    /// Update every bond by one step, add its forces and torques to the
    /// particles (in bond order), remove the bonds that break and report
    /// them: [`BondSet::scatter_part`] over all bonds, then [`BondSet::finish`].
    pub fn update(
        &mut self,
        c: &BondConstants,
        criterion: BreakCriterion,
        p: &BondInputs,
        force: &mut [Vector2<f64>],
        torque: &mut [f64],
        breaks: &mut Vec<BondBreak>,
    ) {
        let mut broke = Vec::new();
        let mut sink = Scatter::new(force, torque, 0);
        self.ensure_dashpots(c, p);
        BondSet::scatter_part(
            c,
            criterion,
            p,
            (&self.i, &self.j),
            &self.dashpot.0,
            (&mut self.force_n, &mut self.force_t, &mut self.moment),
            &mut sink,
            0,
            Some(&mut broke),
        );
        self.finish(c, p, &broke, breaks);
    }

    /// Evaluate the bonds `(bi, bj)` (slots `offset..`) with their state
    /// columns, which they update, and add each intact bond's forces and
    /// torques to the particles of `sink` (in bond order). With `broke`,
    /// collect the bonds that break (slot, evaluation), in bond order, for
    /// [`BondSet::finish`]; a member evaluating another's bond on a copy of
    /// its state passes None.
    #[allow(clippy::too_many_arguments)] // one part of each column
    pub fn scatter_part(
        c: &BondConstants,
        criterion: BreakCriterion,
        p: &BondInputs,
        (bi, bj): (&[u32], &[u32]),
        dash: &[[f64; 3]],
        state: (&mut [f64], &mut [f64], &mut [f64]),
        sink: &mut Scatter,
        offset: usize,
        mut broke: Option<&mut Vec<(usize, BondOut)>>,
    ) {
        let p = &p.sliced();
        for_each_bond(c, criterion, p, (bi, bj), dash, state, sink, |q, o| {
            if let Some(list) = broke.as_mut() {
                list.push((offset + q, o));
            }
        });
    }

    /// Report and remove the bonds that broke (from [`BondSet::scatter_part`], in bond order).
    pub fn finish(
        &mut self,
        c: &BondConstants,
        p: &BondInputs,
        broke: &[(usize, BondOut)],
        breaks: &mut Vec<BondBreak>,
    ) {
        let first_break = breaks.len();
        for (k, o) in broke {
            let (a, b) = (self.i[*k] as usize, self.j[*k] as usize);
            let mode = o.broke.expect("only broken bonds are passed");
            breaks.push(break_event(c, p, a, b, mode, o));
        }
        self.remove(breaks, first_break);
    }

    /// Compute the dashpot coefficients of every bond, unless the column
    /// already matches the bonds (it is kept in step by `remove`).
    pub fn ensure_dashpots(&mut self, c: &BondConstants, p: &BondInputs) {
        if self.dashpot.0.len() == self.i.len() {
            return;
        }
        self.dashpot.0 = self
            .i
            .iter()
            .zip(&self.j)
            .map(|(&a, &b)| {
                let (a, b) = (a as usize, b as usize);
                dashpot_coefficients(
                    c,
                    (p.mass[a], p.inertia[a], p.radius[a]),
                    (p.mass[b], p.inertia[b], p.radius[b]),
                )
            })
            .collect();
    }

    /// Drop the bonds of `breaks[first..]` (in bond order) from the columns.
    fn remove(&mut self, breaks: &[BondBreak], first: usize) {
        if breaks.len() == first {
            return;
        }
        // Bonds are sorted by (i, j) and break events come in bond order.
        let gone: Vec<(u32, u32)> = breaks[first..].iter().map(|b| (b.i, b.j)).collect();
        let mut next = gone.iter().peekable();
        let keep: Vec<bool> = self
            .i
            .iter()
            .zip(&self.j)
            .map(|(&a, &b)| {
                if next.peek() == Some(&&(a, b)) {
                    next.next();
                    false
                } else {
                    true
                }
            })
            .collect();
        for col in [&mut self.force_n, &mut self.force_t, &mut self.moment] {
            let mut it = keep.iter();
            col.retain(|_| *it.next().unwrap_or(&true));
        }
        for col in [&mut self.i, &mut self.j] {
            let mut it = keep.iter();
            col.retain(|_| *it.next().unwrap_or(&true));
        }
        if self.dashpot.0.len() == keep.len() {
            let mut it = keep.iter();
            self.dashpot.0.retain(|_| *it.next().unwrap_or(&true));
        } else {
            self.dashpot.0.clear();
        }
        self.broken += gone.len() as u64;
    }

    /// Total elastic energy of the bonds, J.
    pub fn energy(&self, c: &BondConstants) -> f64 {
        (0..self.len())
            .map(|k| c.energy(self.force_n[k], self.force_t[k], self.moment[k]))
            .sum()
    }
}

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

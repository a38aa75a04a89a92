//! The intact bonds as columns (sorted by (i, j)): created once at t_BOND,
//! evaluated through the law ([`super::law`]) into the particle sums, and
//! removed as they break, with a break event each.

use super::law::{
    dashpot_coefficients, for_each_bond, BondConstants, BondInputs, BondOut, BreakCriterion,
    BreakMode,
};
use crate::sim::reduce::Scatter;
use nalgebra::Vector2;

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

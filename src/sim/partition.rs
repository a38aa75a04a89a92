//! How a team splits the force pass (docs/design.md "Determinism"): each
//! member's particles, balanced by the contacts and bonds of their rows, and
//! the cross contacts and bonds a member evaluates a second time
//! ([`super::reduce`]).

use super::bonds::BondSet;
use super::contact::ContactHistory;
use super::particles::KE_BLOCK;

/// How a team splits the force pass: each member's particles (whole blocks
/// of [`KE_BLOCK`], balanced by the contacts and bonds of their rows) and
/// the contact, wall and bond rows of those particles.
#[derive(Debug, Default)]
pub(super) struct Partition {
    /// (neighbour-list generation, (bonds, broken), particles, members) it was built for.
    pub(super) key: Option<(u64, (usize, u64), usize, usize)>,
    /// The shares it was cut to, the weight each member got, force passes since.
    pub(super) shares: Vec<f64>,
    pub(super) weight: Vec<u64>,
    pub(super) age: u32,
    pub(super) particles: Vec<std::ops::Range<usize>>,
    pub(super) rows: Vec<std::ops::Range<usize>>,
    pub(super) walls: Vec<std::ops::Range<usize>>,
    pub(super) bond_rows: Vec<std::ops::Range<usize>>,
}

/// The contacts and bonds a member evaluates a second time (their first
/// particle belongs to an earlier member), with copies of their state.
#[derive(Debug, Default)]
pub(super) struct Cross {
    pub(super) slots: Vec<usize>,
    pub(super) i: Vec<u32>,
    pub(super) j: Vec<u32>,
    pub(super) hist: Vec<ContactHistory>,
    pub(super) bond_slots: Vec<usize>,
    pub(super) bi: Vec<u32>,
    pub(super) bj: Vec<u32>,
    pub(super) dashpot: Vec<[f64; 3]>,
    pub(super) f_n: Vec<f64>,
    pub(super) f_t: Vec<f64>,
    pub(super) moment: Vec<f64>,
}

impl Partition {
    pub(super) fn build(
        n: usize,
        shares: &[f64],
        (pi, hist): (&[u32], &[ContactHistory]),
        walls: &[u32],
        bonds: Option<(&[u32], &[u32])>,
    ) -> Partition {
        let blocks = n.div_ceil(KE_BLOCK);
        // Cost weights: a particle, a candidate pair, a touching one, a wall contact, a bond.
        let mut weight = vec![0u64; blocks];
        for (b, w) in weight.iter_mut().enumerate() {
            *w = ((b + 1) * KE_BLOCK).min(n).saturating_sub(b * KE_BLOCK) as u64 * 2;
        }
        for (k, &a) in pi.iter().enumerate() {
            weight[a as usize / KE_BLOCK] += if hist[k].touching { 6 } else { 1 };
        }
        for &a in walls {
            weight[a as usize / KE_BLOCK] += 4;
        }
        if let Some((bi, _)) = bonds {
            for &a in bi {
                weight[a as usize / KE_BLOCK] += 6;
            }
        }
        let size = shares.len();
        let total: u64 = weight.iter().sum();
        let mut cuts = vec![0usize; size + 1];
        let mut member_weight = vec![0u64; size];
        let (mut acc, mut b, mut goal) = (0u64, 0usize, 0.0);
        for m in 0..size {
            goal += shares[m] * total as f64;
            let start = acc;
            while b < blocks && (m == size - 1 || (acc + weight[b] / 2) as f64 <= goal) {
                acc += weight[b];
                b += 1;
            }
            cuts[m + 1] = b;
            member_weight[m] = acc - start;
        }
        let particles: Vec<_> = (0..size)
            .map(|m| (cuts[m] * KE_BLOCK).min(n)..(cuts[m + 1] * KE_BLOCK).min(n))
            .collect();
        let rows_of = |col: &[u32]| -> Vec<std::ops::Range<usize>> {
            particles
                .iter()
                .map(|r| {
                    col.partition_point(|&a| (a as usize) < r.start)
                        ..col.partition_point(|&a| (a as usize) < r.end)
                })
                .collect()
        };
        Partition {
            key: None,
            shares: shares.to_vec(),
            weight: member_weight,
            age: 0,
            rows: rows_of(pi),
            walls: rows_of(walls),
            bond_rows: bonds
                .map(|(bi, _)| rows_of(bi))
                .unwrap_or_else(|| vec![0..0; size]),
            particles,
        }
    }

    /// The member owning particle `a`.
    fn owner(&self, a: u32) -> usize {
        self.particles
            .iter()
            .position(|r| r.contains(&(a as usize)))
            .unwrap_or(0)
    }

    /// Each member's cross contacts and bonds (state copied per pass).
    pub(super) fn cross_lists(
        &self,
        pi: &[u32],
        pj: &[u32],
        bonds: Option<&BondSet>,
    ) -> Vec<Cross> {
        let size = self.particles.len();
        let mut cross: Vec<Cross> = (0..size).map(|_| Cross::default()).collect();
        if size == 1 {
            return cross;
        }
        for (m, rows) in self.rows.iter().enumerate() {
            for k in rows.clone() {
                let o = self.owner(pj[k]);
                if o != m {
                    let x = &mut cross[o];
                    x.slots.push(k);
                    x.i.push(pi[k]);
                    x.j.push(pj[k]);
                }
            }
        }
        if let Some(b) = bonds {
            for (m, rows) in self.bond_rows.iter().enumerate() {
                for k in rows.clone() {
                    let o = self.owner(b.j[k]);
                    if o != m {
                        let x = &mut cross[o];
                        x.bond_slots.push(k);
                        x.bi.push(b.i[k]);
                        x.bj.push(b.j[k]);
                        x.dashpot.push(b.dashpot.0[k]);
                    }
                }
            }
        }
        for x in &mut cross {
            x.hist = vec![ContactHistory::default(); x.slots.len()];
            x.f_n = vec![0.0; x.bond_slots.len()];
            x.f_t = vec![0.0; x.bond_slots.len()];
            x.moment = vec![0.0; x.bond_slots.len()];
        }
        cross
    }
}

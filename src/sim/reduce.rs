//! Deterministic per-particle sums for the parallel force pass.
//!
//! The serial pass adds each contact to its two particles as soon as it is
//! evaluated, so every particle receives its contributions in ascending
//! contact order. The parallel pass evaluates contacts into a buffer and then
//! lets each thread sum its own particles, reading the buffer through an
//! [`Incidence`]: per particle, the slots of its contacts in ascending order.
//! Same terms, same order, same bits, for any number of threads, with no
//! serial reduction left between the two parallel phases.

use nalgebra::Vector2;

/// Role bit of an incidence entry: the particle is the second of the pair.
pub const SECOND: u32 = 1;

/// Per-particle lists of contact slots (`slot << 1 | role`), ascending by slot.
#[derive(Debug, Clone, Default)]
pub struct Incidence {
    start: Vec<u32>,
    entry: Vec<u32>,
}

impl Incidence {
    /// Build for `n` particles from the pair columns (slot k is the pair `(i[k], j[k])`).
    pub fn build(n: usize, i: &[u32], j: &[u32]) -> Self {
        let mut start = vec![0u32; n + 1];
        for (&a, &b) in i.iter().zip(j) {
            start[a as usize + 1] += 1;
            start[b as usize + 1] += 1;
        }
        for a in 0..n {
            start[a + 1] += start[a];
        }
        let mut fill: Vec<u32> = start[..n].to_vec();
        let mut entry = vec![0u32; 2 * i.len()];
        // Slots in ascending order, so each particle's list comes out sorted.
        for (k, (&a, &b)) in i.iter().zip(j).enumerate() {
            let k = (k as u32) << 1;
            entry[fill[a as usize] as usize] = k;
            fill[a as usize] += 1;
            entry[fill[b as usize] as usize] = k | SECOND;
            fill[b as usize] += 1;
        }
        Incidence { start, entry }
    }

    /// Number of particles it was built for.
    pub fn particles(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// The entries of particle `a`.
    #[inline(always)]
    pub fn of(&self, a: usize) -> &[u32] {
        &self.entry[self.start[a] as usize..self.start[a + 1] as usize]
    }
}

/// What a pair contact does to its two particles (the hot part of a contact
/// evaluation, kept apart from what frames record).
#[derive(Debug, Clone, Copy, Default)]
pub struct PairForce {
    /// Force on the first particle, N (the second gets the opposite).
    pub force: Vector2<f64>,
    /// Torque on the first particle, N m.
    pub torque_i: f64,
    /// Torque on the second particle, N m.
    pub torque_j: f64,
}

/// Sum the pair contributions of particle `a` (ascending slot order) onto `f`, `t`.
#[inline(always)]
pub fn add_pairs(inc: &Incidence, a: usize, out: &[PairForce], f: &mut Vector2<f64>, t: &mut f64) {
    for &e in inc.of(a) {
        let o = &out[(e >> 1) as usize];
        if e & SECOND == 0 {
            *f += o.force;
            *t += o.torque_i;
        } else {
            *f -= o.force;
            *t += o.torque_j;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_are_ascending_and_complete() {
        let i = [0u32, 0, 1, 2, 2];
        let j = [1u32, 3, 3, 3, 4];
        let inc = Incidence::build(5, &i, &j);
        assert_eq!(inc.of(0), &[0, 2]);
        assert_eq!(inc.of(1), &[1, 4]);
        assert_eq!(inc.of(2), &[6, 8]);
        assert_eq!(inc.of(3), &[3, 5, 7]);
        assert_eq!(inc.of(4), &[9]);
        assert_eq!(inc.particles(), 5);
    }

    #[test]
    fn gather_equals_scatter_bit_for_bit() {
        // Scatter in slot order (the serial pass) against the gather.
        let i = [0u32, 0, 1, 1, 2];
        let j = [1u32, 2, 2, 3, 3];
        let out: Vec<PairForce> = (0..5)
            .map(|k| PairForce {
                force: Vector2::new(0.1 * (k as f64 + 1.0).sqrt(), -1.0 / (k as f64 + 3.0)),
                torque_i: 1e-3 * (k as f64).sin(),
                torque_j: 1e-3 * (k as f64).cos(),
            })
            .collect();
        let mut fs = [Vector2::zeros(); 4];
        let mut ts = [0.0; 4];
        for k in 0..5 {
            let (a, b) = (i[k] as usize, j[k] as usize);
            fs[a] += out[k].force;
            fs[b] -= out[k].force;
            ts[a] += out[k].torque_i;
            ts[b] += out[k].torque_j;
        }
        let inc = Incidence::build(4, &i, &j);
        for a in 0..4 {
            let (mut f, mut t) = (Vector2::zeros(), 0.0);
            add_pairs(&inc, a, &out, &mut f, &mut t);
            assert_eq!(f.x.to_bits(), fs[a].x.to_bits());
            assert_eq!(f.y.to_bits(), fs[a].y.to_bits());
            assert_eq!(t.to_bits(), ts[a].to_bits());
        }
    }
}

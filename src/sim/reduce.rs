//! Deterministic per-particle sums on any number of threads.
//!
//! The serial pass adds each contact to its two particles as soon as it is
//! evaluated, so every particle receives its contributions in ascending
//! contact order (pairs sorted by (i, j), then walls, then bonds). On a team
//! each member owns a contiguous range of particles and the contacts whose
//! first particle it owns (their "rows"). A contact whose second particle
//! belongs to a later member is evaluated by both members from the same
//! inputs (the later one on a copy of its history), and each adds it only
//! to its own particle. Every contact of a member's particles with an
//! earlier member's particle has a lower slot than all of the member's own
//! rows, so a member that first evaluates those "cross" contacts and then
//! its rows adds every term in the serial order: same terms, same order,
//! same bits, for any number of threads, with no buffer and no gather. The
//! price is the second evaluation of the cross contacts, which is small
//! when particle indices follow space (scenes are sorted by height).

use nalgebra::Vector2;

/// The force and torque columns of one member's particles `lo..lo + len`:
/// what a contact does to any other particle is dropped (its owner adds it).
pub struct Scatter<'a> {
    force: &'a mut [Vector2<f64>],
    torque: &'a mut [f64],
    lo: usize,
}

impl<'a> Scatter<'a> {
    /// The columns of particles `lo..lo + force.len()`.
    pub fn new(force: &'a mut [Vector2<f64>], torque: &'a mut [f64], lo: usize) -> Self {
        assert_eq!(force.len(), torque.len(), "force and torque columns differ");
        Scatter { force, torque, lo }
    }

    /// Index of particle `a` in the columns, if this member owns it.
    #[inline(always)]
    fn slot(&self, a: usize) -> Option<usize> {
        let q = a.wrapping_sub(self.lo);
        (q < self.force.len()).then_some(q)
    }

    /// A pair contact: `force` on `a` (the opposite on `b`), torques on each.
    #[inline(always)]
    pub fn add_pair(
        &mut self,
        a: usize,
        b: usize,
        force: Vector2<f64>,
        torque_a: f64,
        torque_b: f64,
    ) {
        if let Some(q) = self.slot(a) {
            self.force[q] += force;
            self.torque[q] += torque_a;
        }
        if let Some(q) = self.slot(b) {
            self.force[q] -= force;
            self.torque[q] += torque_b;
        }
    }

    /// A contact of particle `a` with a wall or the plate.
    #[inline(always)]
    pub fn add_one(&mut self, a: usize, force: Vector2<f64>, torque: f64) {
        if let Some(q) = self.slot(a) {
            self.force[q] += force;
            self.torque[q] += torque;
        }
    }

    /// The member's columns, to finish them (local damping).
    pub fn columns(&mut self) -> (&mut [Vector2<f64>], &mut [f64]) {
        (&mut *self.force, &mut *self.torque)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_owned_particles_receive() {
        let mut f = [Vector2::zeros(); 2];
        let mut t = [0.0; 2];
        let mut s = Scatter::new(&mut f, &mut t, 3);
        s.add_pair(2, 3, Vector2::new(1.0, 2.0), 0.5, 0.25);
        s.add_pair(4, 7, Vector2::new(-1.0, 1.0), 0.1, 0.2);
        s.add_one(0, Vector2::new(9.0, 9.0), 9.0);
        s.add_one(4, Vector2::new(0.5, 0.0), 1.0);
        assert_eq!(f, [Vector2::new(-1.0, -2.0), Vector2::new(-0.5, 1.0)]);
        assert_eq!(t, [0.25, 1.1]);
    }
}

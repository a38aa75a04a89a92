//! The force pass of a step ([`World::compute_forces`] and the pass with
//! the second half kick): each team member evaluates the contacts, walls and
//! bonds of its particles, sums them in the serial order
//! ([`crate::sim::reduce`]), applies local damping and kicks its particles;
//! and how the team's partition is kept and balanced.

use super::{Shared, World};
use crate::sim::bonds::{BondOut, BondSet};
use crate::sim::force_inputs::{bond_inputs, Alike, ForceCtx, ParticleView};
use crate::sim::integrate::second_half_kick;
use crate::sim::local_damping::local_damping_part;
use crate::sim::neighbor_list::{ContactEvent, PLATE_BODY};
use crate::sim::pair_kernel::pair_chunk;
use crate::sim::particles::KE_BLOCK;
use crate::sim::partition::Partition;
use crate::sim::reduce::Scatter;
use crate::sim::team::Split;
use crate::sim::walls::wall_pass;
use nalgebra::Vector2;

impl World {
    /// Evaluate every contact and sum forces and torques into the particles.
    ///
    /// Serial: each contact is added to its particles as soon as it is
    /// evaluated (pairs, then walls and the plate, then bonds). On a team
    /// each member sums its own particles in the same order ([`crate::sim::reduce`]).
    /// Both give the same bytes.
    pub fn compute_forces(&mut self) {
        self.force_pass(None);
    }

    /// The force pass: (1) every member evaluates the contacts and bonds of
    /// its particles (cross ones first, see [`crate::sim::reduce`]), sums them
    /// into its particles and applies local damping; (2) with
    /// `kick = (h, g)`, every member gives its particles the second half
    /// kick. Returns the kinetic energy after the kick (0 without).
    pub(super) fn force_pass(&mut self, kick: Option<(f64, Vector2<f64>)>) -> f64 {
        let want_out = self.output.every_step || self.output.requested;
        self.output.requested = false;
        self.output.fresh = want_out;
        self.last.events.clear();
        self.last.bond_breaks.clear();
        let want_events = self.opts.contact_events;
        let team = self.team.clone();
        let size = team.as_ref().map(|t| t.size()).unwrap_or(1);
        let run = |job: &(dyn Fn(usize) + Sync)| match &team {
            Some(t) => t.run(job),
            None => job(0),
        };
        if let (Some(b), Some(c)) = (self.state.bonds.as_mut(), self.bond_constants.as_ref()) {
            b.ensure_dashpots(c, &bond_inputs(ParticleView::of(&self.state.p), 0.0, None));
        }
        self.update_partition(size);
        let n = self.state.p.len();
        let shared = self.particles_share(n);
        let alike = shared.alike;
        let nb = self.state.bonds.as_ref().map(|b| b.len()).unwrap_or(0);
        let bonded = nb > 0 && self.bond_constants.is_some();

        // Phase 1: contacts, walls, bonds and damping, per member; on a team
        // also the second half kick (members read the velocity copy).
        if size > 1 && !self.scratch.velocity_copy_fresh {
            self.scratch.velocity_copy.clone_from(&self.state.p.vel);
            self.scratch.spin_copy.clone_from(&self.state.p.omega);
        }
        self.scratch.velocity_copy_fresh = false;
        let fused = size > 1 && kick.is_some();
        let mut force = std::mem::take(&mut self.state.p.force);
        let mut torque = std::mem::take(&mut self.state.p.torque);
        let (mut vel_live, mut omega_live) = if fused {
            (
                std::mem::take(&mut self.state.p.vel),
                std::mem::take(&mut self.state.p.omega),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let blocks = n.div_ceil(KE_BLOCK);
        let mut block_ke = vec![0.0; blocks];
        let results: Vec<std::sync::Mutex<PartResult>> =
            (0..size).map(|_| Default::default()).collect();
        {
            let part = &self.scratch.partition;
            let p = &self.state.p;
            let (vel, omega) = if size > 1 {
                (&self.scratch.velocity_copy[..], &self.scratch.spin_copy[..])
            } else {
                (&p.vel[..], &p.omega[..])
            };
            let view = ParticleView {
                vel,
                omega,
                ..ParticleView::of(p)
            };
            let (inv_mass, inv_inertia) = (&p.inv_mass, &p.inv_inertia);
            let inputs = bond_inputs(view, self.bond_dt(), alike.map(|a| a.radius));
            let uniform = shared.material.map(|m| self.state.scene.pairs.get(m, m));
            let ctx = ForceCtx {
                p: view,
                model: &self.state.scene.model,
                pairs: &self.state.scene.pairs,
                uniform,
                alike,
                dt: self.state.limits.dt,
            };
            let ranges = || part.particles.iter().cloned();
            let kick_cols = fused.then(|| {
                (
                    Split::new(&mut vel_live, ranges()),
                    Split::new(&mut omega_live, ranges()),
                    Split::new(
                        &mut block_ke,
                        ranges().map(|r| r.start.div_ceil(KE_BLOCK)..r.end.div_ceil(KE_BLOCK)),
                    ),
                )
            });
            let plate_box = self.plate_box();
            let (scene, plate) = (&self.state.scene, self.state.plate.as_ref());
            let plate_vel = plate.map(|s| s.velocity).unwrap_or_else(Vector2::zeros);
            let g = Vector2::new(scene.gravity[0], scene.gravity[1]);
            let alpha = scene.run.local_damping;
            let force = Split::new(&mut force, part.particles.iter().cloned());
            let torque = Split::new(&mut torque, part.particles.iter().cloned());
            let cross = Split::new(&mut self.scratch.cross, (0..size).map(|m| m..m + 1));
            let (pi, pj) = (&self.state.pairs.i, &self.state.pairs.j);
            let hist = Split::new(&mut self.state.pairs.hist, part.rows.iter().cloned());
            let out =
                want_out.then(|| Split::new(&mut self.state.pairs.out, part.rows.iter().cloned()));
            let wp = &mut self.state.wall_pairs;
            let (wi, wb) = (&wp.i, &wp.body);
            let wall_hist = Split::new(&mut wp.hist, part.walls.iter().cloned());
            let wall_out = Split::new(&mut wp.out, part.walls.iter().cloned());
            let (criterion, constants) = (self.opts.break_criterion, self.bond_constants.as_ref());
            let (bond_cols, bond_state) = match self.state.bonds.as_mut().filter(|_| bonded) {
                Some(b) => (
                    Some((&b.i[..], &b.j[..], &b.dashpot.0[..])),
                    Some((
                        Split::new(&mut b.force_n, part.bond_rows.iter().cloned()),
                        Split::new(&mut b.force_t, part.bond_rows.iter().cloned()),
                        Split::new(&mut b.moment, part.bond_rows.iter().cloned()),
                    )),
                ),
                None => (None, None),
            };
            run(&|m| {
                let started = std::time::Instant::now();
                let mut r = PartResult::default();
                let (s, fc) = force.take(m);
                let (_, tc) = torque.take(m);
                fc.iter_mut().for_each(|f| *f = Vector2::zeros());
                tc.iter_mut().for_each(|t| *t = 0.0);
                let mut sink = Scatter::new(fc, tc, s);
                let x = &mut cross.take(m).1[0];
                // Contacts with earlier members' particles, on copies of their history.
                pair_chunk(&ctx, (&x.i, &x.j), &mut x.hist, &mut sink, None, None);
                let rows = part.rows[m].clone();
                let (_, h) = hist.take(m);
                let o = out.as_ref().map(|o| o.take(m).1);
                let ev = want_events.then_some(&mut r.events);
                let list = (&pi[rows.clone()], &pj[rows]);
                r.max_ratio = pair_chunk(&ctx, list, h, &mut sink, o, ev);
                let walls = part.walls[m].clone();
                let (_, wh) = wall_hist.take(m);
                let (_, wo) = wall_out.take(m);
                let ev = want_events.then_some(&mut r.wall_events);
                let (wi, wb) = (&wi[walls.clone()], &wb[walls]);
                let ratio = wall_pass(&ctx, scene, plate_vel, plate_box, (wi, wb), wh, wo, ev);
                r.max_ratio = r.max_ratio.max(ratio);
                for (k, o) in wo.iter().enumerate() {
                    if o.overlap > 0.0 {
                        sink.add_one(wi[k] as usize, o.force, o.torque_i);
                    }
                }
                if let (Some(cols), Some((f_n, f_t, mom)), Some(c)) =
                    (bond_cols, &bond_state, constants)
                {
                    let state = (&mut x.f_n[..], &mut x.f_t[..], &mut x.moment[..]);
                    BondSet::scatter_part(
                        c,
                        criterion,
                        &inputs,
                        (&x.bi, &x.bj),
                        &x.dashpot,
                        state,
                        &mut sink,
                        0,
                        None,
                    );
                    let br = part.bond_rows[m].clone();
                    let state = (f_n.take(m).1, f_t.take(m).1, mom.take(m).1);
                    let dash = &cols.2[br.clone()];
                    let cols = (&cols.0[br.clone()], &cols.1[br.clone()]);
                    BondSet::scatter_part(
                        c,
                        criterion,
                        &inputs,
                        cols,
                        dash,
                        state,
                        &mut sink,
                        br.start,
                        Some(&mut r.broke),
                    );
                }
                let (fc, tc) = sink.columns();
                if alpha > 0.0 {
                    let r = s..s + fc.len();
                    let p = ctx.p;
                    let state = (&p.mass[r.clone()], &p.vel[r.clone()], &p.omega[r]);
                    local_damping_part((fc, tc), state, g, alpha);
                }
                if let (Some(kick), Some((vel, omega, ke))) = (kick, &kick_cols) {
                    let (_, vc) = vel.take(m);
                    let (_, wc) = omega.take(m);
                    let r = s..s + vc.len();
                    second_half_kick(
                        (vc, wc),
                        (fc, tc),
                        (
                            &p.mass[r.clone()],
                            &inv_mass[r.clone()],
                            &p.inertia[r.clone()],
                            &inv_inertia[r],
                        ),
                        kick,
                        ke.take(m).1,
                    );
                }
                r.seconds = started.elapsed().as_secs_f64();
                *results[m].lock().unwrap_or_else(|e| e.into_inner()) = r;
            });
        }
        self.state.p.force = force;
        self.state.p.torque = torque;
        if fused {
            self.state.p.vel = vel_live;
            self.state.p.omega = omega_live;
        }
        let broke = self.merge_parts(results, kick.is_some());
        self.sum_plate_force();
        self.finish_bonds(&broke);
        let Some((h, g)) = kick else {
            return 0.0;
        };

        if fused {
            return block_ke.iter().sum();
        }
        // One member: the second half kick after the pass.
        let p = &mut self.state.p;
        second_half_kick(
            (&mut p.vel, &mut p.omega),
            (&p.force, &p.torque),
            (&p.mass, &p.inv_mass, &p.inertia, &p.inv_inertia),
            (h, g),
            &mut block_ke,
        );
        block_ke.iter().sum()
    }

    /// What all particles share (found once: particles never change size,
    /// mass or material).
    fn particles_share(&mut self, n: usize) -> Shared {
        match self.scratch.shared {
            Some((count, s)) if count == n => s,
            _ => {
                let p = &self.state.p;
                let material = p.material.first().copied();
                let s = Shared {
                    alike: Alike::of(&p.radius, &p.mass, &p.inertia),
                    material: material.filter(|&m| p.material.iter().all(|&x| x == m)),
                };
                self.scratch.shared = Some((n, s));
                s
            }
        }
    }

    /// Merge the members' results in member order: the pairs' events in slot
    /// order, then the walls'; the largest overlap ratio; the members' times
    /// (for the balance, and for the phase times when `of_step`). Returns the
    /// bonds that broke, in bond order.
    fn merge_parts(
        &mut self,
        results: Vec<std::sync::Mutex<PartResult>>,
        of_step: bool,
    ) -> Vec<(usize, BondOut)> {
        let mut max_ratio: f64 = 0.0;
        let mut broke = Vec::new();
        let mut wall_events = Vec::new();
        let mut seconds = Vec::with_capacity(results.len());
        for r in results {
            let r = r.into_inner().unwrap_or_else(|e| e.into_inner());
            seconds.push(r.seconds);
            max_ratio = max_ratio.max(r.max_ratio);
            self.last.events.extend(r.events);
            wall_events.extend(r.wall_events);
            broke.extend(r.broke);
        }
        self.last.events.extend(wall_events);
        self.last.max_overlap_ratio = max_ratio;
        self.learn_balance(&seconds);
        // Only the passes of steps (not `compute_forces`), so the parts
        // stay per step.
        if let (Some(t), true) = (self.output.timing.as_mut(), of_step) {
            t.add_members(&seconds);
        }
        broke
    }

    /// Force of the particles on the plate, summed in contact order.
    fn sum_plate_force(&mut self) {
        if let Some(st) = &mut self.state.plate {
            let wp = &self.state.wall_pairs;
            let mut f = Vector2::zeros();
            for k in 0..wp.i.len() {
                if wp.body[k] == PLATE_BODY && wp.out[k].overlap > 0.0 {
                    f -= wp.out[k].force;
                }
            }
            st.force = f;
        }
    }

    /// Report and remove the bonds that broke in this pass.
    fn finish_bonds(&mut self, broke: &[(usize, BondOut)]) {
        if !broke.is_empty() {
            // Break events read only positions and radii.
            let inputs = bond_inputs(ParticleView::of(&self.state.p), self.bond_dt(), None);
            if let (Some(bonds), Some(c)) =
                (self.state.bonds.as_mut(), self.bond_constants.as_ref())
            {
                bonds.finish(c, &inputs, broke, &mut self.last.bond_breaks);
            }
        }
    }

    /// Move each member's share of the weight towards what would have made
    /// this pass's parts take equally long (slowly: one slow pass of a
    /// shared machine should not swing it).
    fn learn_balance(&mut self, seconds: &[f64]) {
        let size = seconds.len();
        if size < 2 || self.scratch.partition.weight.len() != size {
            return;
        }
        // Seconds per unit of weight of each member, and the shares that equalise them.
        let speed: Vec<f64> = (0..size)
            .map(|m| self.scratch.partition.weight[m].max(1) as f64 / seconds[m].max(1e-9))
            .collect();
        let total: f64 = speed.iter().sum();
        for (b, v) in self.scratch.balance.iter_mut().zip(&speed) {
            let ideal = (v / total).clamp(0.25 / size as f64, 1.75 / size as f64);
            *b = 0.9 * *b + 0.1 * ideal;
        }
        let sum: f64 = self.scratch.balance.iter().sum();
        self.scratch.balance.iter_mut().for_each(|b| *b /= sum);
    }

    /// The step the bonds integrate over: 0 at the step they form, so they
    /// start stress-free where they form (no increment for the motion of the
    /// step that brought the particles there).
    fn bond_dt(&self) -> f64 {
        if self.last.bonds_created_now > 0 {
            0.0
        } else {
            self.state.limits.dt
        }
    }

    /// Split the particles, contacts and bonds among `size` members (again
    /// when the lists or the team changed), and copy the state of the cross
    /// contacts and bonds for the members that evaluate them a second time.
    fn update_partition(&mut self, size: usize) {
        let n = self.state.p.len();
        let bonds = self
            .state
            .bonds
            .as_ref()
            .filter(|_| self.bond_constants.is_some());
        let key = (
            self.scratch.list_generation,
            bonds.map(|b| (b.len(), b.broken)).unwrap_or((0, 0)),
            n,
            size,
        );
        if self.scratch.balance.len() != size {
            self.scratch.balance = vec![1.0 / size as f64; size];
        }
        self.scratch.partition.age += 1;
        let drifted = self.scratch.partition.age >= 64
            && self
                .scratch
                .balance
                .iter()
                .zip(&self.scratch.partition.shares)
                .any(|(a, b)| (a - b).abs() > 0.01);
        if self.scratch.partition.key != Some(key) || drifted {
            self.scratch.partition = Partition::build(
                n,
                &self.scratch.balance,
                (&self.state.pairs.i, &self.state.pairs.hist),
                &self.state.wall_pairs.i,
                bonds.map(|b| (&b.i[..], &b.j[..])),
            );
            self.scratch.partition.key = Some(key);
            self.scratch.cross =
                self.scratch
                    .partition
                    .cross_lists(&self.state.pairs.i, &self.state.pairs.j, bonds);
        }
        for x in &mut self.scratch.cross {
            for (q, &k) in x.slots.iter().enumerate() {
                x.hist[q] = self.state.pairs.hist[k];
            }
            if let Some(b) = bonds {
                for (q, &k) in x.bond_slots.iter().enumerate() {
                    x.f_n[q] = b.force_n[k];
                    x.f_t[q] = b.force_t[k];
                    x.moment[q] = b.moment[k];
                }
            }
        }
    }
}

/// What one member's part of the force pass found.
#[derive(Default)]
struct PartResult {
    seconds: f64,
    max_ratio: f64,
    events: Vec<ContactEvent>,
    wall_events: Vec<ContactEvent>,
    broke: Vec<(usize, BondOut)>,
}

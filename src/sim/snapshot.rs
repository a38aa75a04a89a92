//! Frames (what the log records each frame) and checkpoints (the full
//! restartable state) built from a [`World`], and a world restored from a
//! checkpoint. Restoring rebuilds the neighbour list from the positions it was
//! built from, so the pair order, and with it every sum, is the same as in a
//! run that never stopped.

use super::bonds::BondSet;
use super::contact::kernels::hertz_energy;
use super::contact::ContactHistory;
use super::error::SimError;
use super::neighbor_list::PLATE_BODY;
use super::world::{RunState, World, WorldOptions};
use crate::config::{NormalLaw, Scene};
use crate::record::pb;
use nalgebra::Vector2;

impl World {
    /// `/dem/particles` frame.
    pub fn particle_frame(&self) -> pb::ParticleFrame {
        let p = &self.state.p;
        pb::ParticleFrame {
            step: self.state.step,
            time: self.state.time,
            x: p.pos.iter().map(|v| v.x as f32).collect(),
            y: p.pos.iter().map(|v| v.y as f32).collect(),
            vx: p.vel.iter().map(|v| v.x as f32).collect(),
            vy: p.vel.iter().map(|v| v.y as f32).collect(),
            theta: p.theta.iter().map(|v| *v as f32).collect(),
            omega: p.omega.iter().map(|v| *v as f32).collect(),
            ..Default::default()
        }
    }

    /// `/dem/contacts` frame: every touching pair, particle pairs first, then walls and plate.
    pub fn contact_frame(&self) -> pb::ContactFrame {
        let mut f = pb::ContactFrame {
            step: self.state.step,
            time: self.state.time,
            ..Default::default()
        };
        for k in 0..self.state.pairs.i.len() {
            let o = &self.state.pairs.out[k];
            if o.overlap > 0.0 {
                f.i.push(self.state.pairs.i[k]);
                f.j.push(self.state.pairs.j[k]);
                f.force_n.push(o.force_n as f32);
                f.force_t.push(o.force_t as f32);
                f.overlap.push(o.overlap as f32);
                f.kind.push(pb::PartnerKind::Particle as i32);
            }
        }
        for k in 0..self.state.wall_pairs.i.len() {
            let o = &self.state.wall_pairs.out[k];
            if o.overlap > 0.0 {
                let body = self.state.wall_pairs.body[k];
                f.i.push(self.state.wall_pairs.i[k]);
                f.j.push(if body == PLATE_BODY { 0 } else { body });
                f.force_n.push(o.force_n as f32);
                f.force_t.push(o.force_t as f32);
                f.overlap.push(o.overlap as f32);
                f.kind.push(if body == PLATE_BODY {
                    pb::PartnerKind::Plate
                } else {
                    pb::PartnerKind::Wall
                } as i32);
            }
        }
        f
    }

    /// `/dem/bonds` frame (None before the bonds exist).
    pub fn bond_frame(&self) -> Option<pb::BondFrame> {
        let b = self.state.bonds.as_ref()?;
        Some(pb::BondFrame {
            step: self.state.step,
            time: self.state.time,
            i: b.i.clone(),
            j: b.j.clone(),
            force_n: b.force_n.iter().map(|v| *v as f32).collect(),
            force_t: b.force_t.iter().map(|v| *v as f32).collect(),
            moment: b.moment.iter().map(|v| *v as f32).collect(),
            ..Default::default()
        })
    }

    /// `/dem/plate` frame (None without a plate).
    pub fn plate_frame(&self) -> Option<pb::PlateFrame> {
        let st = self.state.plate.as_ref()?;
        Some(pb::PlateFrame {
            step: self.state.step,
            time: self.state.time,
            x_center: st.bottom_center.x,
            y_bottom: st.bottom_center.y,
            velocity_x: st.velocity.x,
            velocity_y: st.velocity.y,
            force_x: st.force.x,
            force_y: st.force.y,
            displacement: st.displacement,
        })
    }

    /// Each monitor's reading: the particles within its radius and their
    /// mean velocity (none for an empty disc).
    pub fn monitor_readings(&self) -> Vec<pb::MonitorReading> {
        self.state
            .scene
            .monitors
            .iter()
            .map(|m| {
                let c = Vector2::new(m.position[0], m.position[1]);
                let (mut sum, mut n) = (Vector2::zeros(), 0u32);
                for k in 0..self.state.p.len() {
                    if (self.state.p.pos[k] - c).norm() <= m.radius {
                        sum += self.state.p.vel[k];
                        n += 1;
                    }
                }
                crate::record::monitor::from_sum([sum.x, sum.y], n)
            })
            .collect()
    }

    /// `/dem/stats` frame.
    pub fn stats_frame(&self, steps_per_second: f64) -> pb::FrameStats {
        let (mut n, mut sum) = (0u32, 0.0);
        for o in &self.state.pairs.out {
            if o.overlap > 0.0 {
                n += 1;
                sum += o.force_n;
            }
        }
        let walls = self
            .state
            .wall_pairs
            .out
            .iter()
            .filter(|o| o.overlap > 0.0)
            .count() as u32;
        pb::FrameStats {
            step: self.state.step,
            time: self.state.time,
            kinetic_energy: self.last.kinetic_energy,
            n_contacts: n + walls,
            n_bonds_intact: self
                .state
                .bonds
                .as_ref()
                .map(|b| b.len() as u32)
                .unwrap_or(0),
            n_bonds_broken: self
                .state
                .bonds
                .as_ref()
                .map(|b| b.broken as u32)
                .unwrap_or(0),
            max_overlap_ratio: self.last.max_overlap_ratio,
            mean_force_n: if n > 0 { sum / n as f64 } else { 0.0 },
            monitors: self.monitor_readings(),
            steps_per_second: if steps_per_second.is_finite() {
                steps_per_second
            } else {
                0.0
            },
            // The schema v1-v2 monitor arrays stay empty.
            ..Default::default()
        }
    }

    /// Elastic energy of the normal springs of the touching contacts, J: what
    /// particles placed overlapping start with (the energy ledger's `stored0`).
    /// Hertz `8/15 E* sqrt(R*) d^2.5`, Hooke `k d^2 / 2`; walls and the plate
    /// with R* = r.
    pub fn contact_energy(&self) -> f64 {
        let p = &self.state.p;
        let energy =
            |a: usize, partner: u16, r_eff: f64, delta: f64| match self.state.scene.model.normal {
                NormalLaw::Hertz => hertz_energy(
                    self.state.scene.pairs.get(p.material[a], partner).e_star,
                    r_eff,
                    delta,
                ),
                NormalLaw::Hooke { stiffness } => 0.5 * stiffness * delta * delta,
            };
        let mut e = 0.0;
        for k in 0..self.state.pairs.i.len() {
            let (a, b) = (
                self.state.pairs.i[k] as usize,
                self.state.pairs.j[k] as usize,
            );
            let overlap = self.pair_overlap(k);
            if overlap > 0.0 {
                let r_eff = p.radius[a] * p.radius[b] / (p.radius[a] + p.radius[b]);
                e += energy(a, p.material[b], r_eff, overlap);
            }
        }
        for (k, o) in self.state.wall_pairs.out.iter().enumerate() {
            let (a, body) = (
                self.state.wall_pairs.i[k] as usize,
                self.state.wall_pairs.body[k],
            );
            if o.overlap > 0.0 {
                let partner = match (body, &self.state.scene.plate) {
                    (PLATE_BODY, Some(pl)) => pl.material,
                    _ => self.state.scene.walls[body as usize].material,
                };
                e += energy(a, partner, p.radius[a], o.overlap);
            }
        }
        e
    }
}

impl RunState {
    /// The full restartable state. It reads only the [`RunState`]: what a
    /// step leaves in the workspace or the outputs is not part of it.
    pub fn checkpoint(&self) -> pb::Checkpoint {
        let p = &self.p;
        let logged = self.limits.logged();
        let mut c = pb::Checkpoint {
            step: self.step,
            time: self.time,
            scene_toml: self.scene.to_toml(),
            x: p.pos.iter().map(|v| v.x).collect(),
            y: p.pos.iter().map(|v| v.y).collect(),
            vx: p.vel.iter().map(|v| v.x).collect(),
            vy: p.vel.iter().map(|v| v.y).collect(),
            theta: p.theta.clone(),
            omega: p.omega.clone(),
            force_x: p.force.iter().map(|v| v.x).collect(),
            force_y: p.force.iter().map(|v| v.y).collect(),
            torque: p.torque.clone(),
            neighbor_ref_x: self.neighbor_ref.iter().map(|v| v.x).collect(),
            neighbor_ref_y: self.neighbor_ref.iter().map(|v| v.y).collect(),
            dt: logged.dt,
            dt_rayleigh: logged.rayleigh,
            dt_bond: logged.bond,
            dt_critical: logged.critical,
            energy_in: self.ledger.plate_work,
            rebuilds: self.rebuilds,
            ..Default::default()
        };
        let mut push_hist = |i: u32, j: u32, kind: pb::PartnerKind, h: &ContactHistory| {
            if *h != ContactHistory::default() {
                c.hist_i.push(i);
                c.hist_j.push(j);
                c.hist_kind.push(kind as i32);
                c.hist_tangential.push(h.tangential);
                c.hist_rolling.push(h.rolling);
                c.hist_touching.push(h.touching);
            }
        };
        for k in 0..self.pairs.i.len() {
            push_hist(
                self.pairs.i[k],
                self.pairs.j[k],
                pb::PartnerKind::Particle,
                &self.pairs.hist[k],
            );
        }
        for k in 0..self.wall_pairs.i.len() {
            let body = self.wall_pairs.body[k];
            let kind = if body == PLATE_BODY {
                pb::PartnerKind::Plate
            } else {
                pb::PartnerKind::Wall
            };
            push_hist(self.wall_pairs.i[k], body, kind, &self.wall_pairs.hist[k]);
        }
        if let Some(b) = &self.bonds {
            c.bonds_created = true;
            c.bond_i = b.i.clone();
            c.bond_j = b.j.clone();
            c.bond_force_n = b.force_n.clone();
            c.bond_force_t = b.force_t.clone();
            c.bond_moment = b.moment.clone();
            c.bonds_broken = b.broken as u32;
        }
        if let Some(st) = &self.plate {
            c.has_plate = true;
            c.plate_x = st.bottom_center.x;
            c.plate_y = st.bottom_center.y;
            c.plate_displacement = st.displacement;
            c.plate_velocity_x = st.velocity.x;
            c.plate_velocity_y = st.velocity.y;
            let r = self.plate_ref;
            c.plate_ref_x = r.x;
            c.plate_ref_y = r.y;
        }
        c
    }
}

impl World {
    /// A world in the state of `c`, for `scene` (normally the checkpoint's own scene,
    /// possibly with a new duration, plate or recording settings).
    pub fn restore(
        scene: Scene,
        c: &pb::Checkpoint,
        opts: WorldOptions,
    ) -> Result<World, SimError> {
        let n = scene.particles.len();
        let lens = [
            c.x.len(),
            c.y.len(),
            c.vx.len(),
            c.vy.len(),
            c.theta.len(),
            c.omega.len(),
            c.force_x.len(),
            c.force_y.len(),
            c.torque.len(),
            c.neighbor_ref_x.len(),
            c.neighbor_ref_y.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(SimError::Setup(format!("checkpoint holds {:?} values per column but the scene has {n} particles; it belongs to another scene", lens)));
        }
        // The bonds of the checkpoint replace bond creation.
        let had_bonds = c.bonds_created;
        let mut w = World::new_unbonded(scene.clone(), opts)?;
        for k in 0..n {
            w.state.p.pos[k] = Vector2::new(c.neighbor_ref_x[k], c.neighbor_ref_y[k]);
        }
        if let (Some(st), true) = (w.state.plate.as_mut(), c.has_plate) {
            st.bottom_center = Vector2::new(c.plate_ref_x, c.plate_ref_y);
        }
        w.rebuild_neighbors();
        w.state.rebuilds = c.rebuilds;
        w.state
            .pairs
            .hist
            .iter_mut()
            .for_each(|h| *h = ContactHistory::default());
        w.state
            .wall_pairs
            .hist
            .iter_mut()
            .for_each(|h| *h = ContactHistory::default());
        for k in 0..n {
            w.state.p.pos[k] = Vector2::new(c.x[k], c.y[k]);
            w.state.p.vel[k] = Vector2::new(c.vx[k], c.vy[k]);
            w.state.p.theta[k] = c.theta[k];
            w.state.p.omega[k] = c.omega[k];
            w.state.p.force[k] = Vector2::new(c.force_x[k], c.force_y[k]);
            w.state.p.torque[k] = c.torque[k];
        }
        if let (Some(st), true) = (w.state.plate.as_mut(), c.has_plate) {
            st.bottom_center = Vector2::new(c.plate_x, c.plate_y);
            st.velocity = Vector2::new(c.plate_velocity_x, c.plate_velocity_y);
            st.displacement = c.plate_displacement;
        }
        // Contact history by merge (both sorted the same way).
        for q in 0..c.hist_i.len() {
            let h = ContactHistory {
                tangential: c.hist_tangential.get(q).copied().unwrap_or(0.0),
                rolling: c.hist_rolling.get(q).copied().unwrap_or(0.0),
                touching: c.hist_touching.get(q).copied().unwrap_or(false),
            };
            let (i, j) = (c.hist_i[q], c.hist_j[q]);
            if c.hist_kind.get(q).copied().unwrap_or(0) == pb::PartnerKind::Particle as i32 {
                if let Some(k) = w.state.pairs.find(i, j) {
                    w.state.pairs.hist[k] = h;
                }
            } else if let Some(k) = w.state.wall_pairs.find(i, j) {
                w.state.wall_pairs.hist[k] = h;
            }
        }
        if had_bonds {
            let m = c.bond_i.len();
            if [
                c.bond_j.len(),
                c.bond_force_n.len(),
                c.bond_force_t.len(),
                c.bond_moment.len(),
            ]
            .iter()
            .any(|&l| l != m)
            {
                return Err(SimError::Setup(
                    "checkpoint bond columns have different lengths; the log is damaged".into(),
                ));
            }
            w.state.bonds = Some(BondSet {
                i: c.bond_i.clone(),
                j: c.bond_j.clone(),
                force_n: c.bond_force_n.clone(),
                force_t: c.bond_force_t.clone(),
                moment: c.bond_moment.clone(),
                broken: c.bonds_broken as u64,
                dashpot: Default::default(),
            });
        }
        w.state.step = c.step;
        w.state.time = c.time;
        w.state.limits = w.restored_limits(c)?;
        // The contact outputs (what the first frame records: forces, overlaps,
        // plate force) are not state: evaluate them once without touching the
        // history, the bonds or the forces that the next step starts from.
        let (hist, wall_hist) = (w.state.pairs.hist.clone(), w.state.wall_pairs.hist.clone());
        let (force, torque) = (w.state.p.force.clone(), w.state.p.torque.clone());
        let bonds = w.state.bonds.take();
        w.compute_forces();
        w.last.events.clear();
        w.state.pairs.hist = hist;
        w.state.wall_pairs.hist = wall_hist;
        w.state.p.force = force;
        w.state.p.torque = torque;
        w.state.bonds = bonds;
        w.state.ledger.plate_work = c.energy_in;
        w.last.kinetic_energy = w.state.p.kinetic_energy();
        w.state.ledger.kinetic0 = w.last.kinetic_energy;
        w.state.ledger.stored0 = w.contact_energy() + w.bond_energy();
        w.reset_start_positions();
        Ok(w)
    }
}

//! [`World::step`], the phase list: half kick + drift → plate → neighbour
//! rebuild (Verlet criterion) → bonds at t_BOND → force pass with the second
//! half kick → watchdog; and the first half kick on a team.

use super::World;
use crate::sim::error::SimError;
use crate::sim::integrate::kick_drift;
use crate::sim::team::{part, Split, Team};
use nalgebra::Vector2;

impl World {
    /// Advance one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.state.limits.dt;
        let g = Vector2::new(self.state.scene.gravity[0], self.state.scene.gravity[1]);
        let clock = std::time::Instant::now;
        let t_start = self.output.timing.is_some().then(clock);
        // Half kick + drift; track the largest displacement since the last rebuild.
        let max_disp2 = match self.team.clone() {
            Some(team) => self.kick_drift_team(&team, dt, g),
            None => {
                let p = &mut self.state.p;
                kick_drift(
                    (&mut p.vel, &mut p.pos, &mut p.omega, &mut p.theta),
                    (&p.force, &p.torque),
                    (&p.inv_mass, &p.inv_inertia),
                    &self.state.neighbor_ref,
                    (dt, g),
                )
            }
        };
        // Plate: prescribed velocity over this step.
        let mut plate_moved = 0.0;
        if let (Some(pl), Some(st)) = (self.state.scene.plate.as_ref(), self.state.plate.as_mut()) {
            let v = pl.velocity_at(self.state.time);
            st.velocity = Vector2::new(v[0], v[1]);
            st.bottom_center += dt * st.velocity;
            st.displacement += dt * st.velocity.norm();
            plate_moved = (st.bottom_center - self.state.plate_ref).norm();
        }
        let t_kick = t_start.map(|_| clock());
        if max_disp2.sqrt() + plate_moved > 0.5 * self.skin {
            self.rebuild_neighbors();
        }
        let t_rebuild = t_start.map(|_| clock());
        self.last.bonds_created_now = 0;
        if self.state.bonds.is_none() {
            if let Some(b) = self.state.scene.bonds {
                if self.state.time + 0.5 * dt >= b.t_bond {
                    if let Err(e) = self.create_bonds() {
                        self.scratch.velocity_copy_fresh = false;
                        return Err(e);
                    }
                }
            }
        }
        // Forces, then the second half kick.
        self.last.kinetic_energy = self.force_pass(Some((0.5 * dt, g)));
        let t_force = t_start.map(|_| clock());
        if let Some(st) = &self.state.plate {
            // Work of the plate on the particles: -F_on_plate . v dt.
            self.state.ledger.plate_work -= st.force.dot(&st.velocity) * dt;
        }
        self.state.step += 1;
        self.state.time += dt;
        let verdict = self.watchdog();
        if let (Some(t), Some(t0), Some(t1), Some(t2), Some(t3)) = (
            self.output.timing.as_mut(),
            t_start,
            t_kick,
            t_rebuild,
            t_force,
        ) {
            t.add_step([t0, t1, t2, t3, clock()]);
        }
        verdict
    }

    /// The first half kick and drift on the team: each member moves its part.
    fn kick_drift_team(&mut self, team: &Team, dt: f64, g: Vector2<f64>) -> f64 {
        let size = team.size();
        let n = self.state.p.len();
        let p = &mut self.state.p;
        let (force, inv_mass, torque, inv_inertia) =
            (&p.force, &p.inv_mass, &p.torque, &p.inv_inertia);
        // Each member kicks the particles whose forces it computed (and
        // will compute next, unless the partition changes), so that their
        // columns stay in its core's cache: a column that changes cores costs
        // about 10 ns per cache line here (a team with all the work on one
        // member spent 74-88 us on a 58 us force phase while the other
        // member kicked half the particles, 65-77 us when it kicked none).
        let owned = &self.scratch.partition.particles;
        let follows = owned.len() == size && owned.last().map(|r| r.end) == Some(n);
        let ranges = || {
            (0..size).map(move |m| {
                if follows {
                    owned[m].clone()
                } else {
                    part(n, size, m)
                }
            })
        };
        let vel = Split::new(&mut p.vel, ranges());
        let pos = Split::new(&mut p.pos, ranges());
        let omega = Split::new(&mut p.omega, ranges());
        let theta = Split::new(&mut p.theta, ranges());
        // The copy the force pass reads (see ParticleView).
        self.scratch.velocity_copy.resize(n, Vector2::zeros());
        self.scratch.spin_copy.resize(n, 0.0);
        let vel_copy = Split::new(&mut self.scratch.velocity_copy, ranges());
        let spin_copy = Split::new(&mut self.scratch.spin_copy, ranges());
        let reference = &self.state.neighbor_ref;
        let disp: Vec<std::sync::Mutex<f64>> = (0..size).map(|_| Default::default()).collect();
        team.run(&|m| {
            let (s, v) = vel.take(m);
            let (_, x) = pos.take(m);
            let (_, w) = omega.take(m);
            let (_, th) = theta.take(m);
            let r = s..s + v.len();
            let d2 = kick_drift(
                (&mut *v, x, &mut *w, th),
                (&force[r.clone()], &torque[r.clone()]),
                (&inv_mass[r.clone()], &inv_inertia[r.clone()]),
                &reference[r],
                (dt, g),
            );
            vel_copy.take(m).1.copy_from_slice(v);
            spin_copy.take(m).1.copy_from_slice(w);
            *disp[m].lock().unwrap_or_else(|e| e.into_inner()) = d2;
        });
        self.scratch.velocity_copy_fresh = true;
        disp.into_iter()
            .map(|d| d.into_inner().unwrap_or_else(|e| e.into_inner()))
            .fold(0.0, f64::max)
    }

    /// Run `steps` steps.
    pub fn run_steps(&mut self, steps: u64) -> Result<(), SimError> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
    }
}

//! The checks after every step: non-finite state, overlaps beyond
//! `run.overlap_limit` (with the likely cause), and the energy ledger's
//! runaway test.

use super::World;
use crate::sim::error::SimError;
use crate::sim::neighbor_list::PLATE_BODY;
use nalgebra::Vector2;

impl World {
    pub(super) fn watchdog(&mut self) -> Result<(), SimError> {
        if !self.last.kinetic_energy.is_finite() {
            let p = &self.state.p;
            let k = (0..p.len())
                .find(|&k| {
                    !(p.pos[k].x.is_finite()
                        && p.pos[k].y.is_finite()
                        && p.vel[k].x.is_finite()
                        && p.vel[k].y.is_finite()
                        && p.omega[k].is_finite())
                })
                .unwrap_or(0);
            return Err(SimError::NonFinite {
                step: self.state.step,
                time: self.state.time,
                particle: k as u32,
                dt: self.state.limits.dt,
                critical: self.state.limits.critical,
            });
        }
        if self.last.max_overlap_ratio > self.state.scene.run.overlap_limit {
            return Err(self.overlap_error());
        }
        // The budget costs a pass over the particles: refresh it every 64
        // steps, and at once when the kinetic energy passes the last one, so
        // a runaway is stopped at the first step that exceeds the budget.
        if self.state.step.is_multiple_of(64)
            || self.last.kinetic_energy > 2.0 * self.state.ledger.budget
        {
            // Energy ledger: KE can grow only by the stored energy, the gravity work and the plate work.
            let g = Vector2::new(self.state.scene.gravity[0], self.state.scene.gravity[1]);
            let mut grav_work = 0.0;
            let mut mass = 0.0;
            for k in 0..self.state.p.len() {
                grav_work +=
                    self.state.p.mass[k] * g.dot(&(self.state.p.pos[k] - self.start_pos[k]));
                mass += self.state.p.mass[k];
            }
            // Floor: every particle at 1 cm/s, so settled scenes never trip on round-off.
            let budget = self.state.ledger.kinetic0
                + self.state.ledger.stored0
                + grav_work.max(0.0)
                + self.state.ledger.plate_work.max(0.0)
                + 0.5 * mass * 1e-4;
            self.state.ledger.budget = budget;
            if self.last.kinetic_energy > 2.0 * budget {
                return Err(SimError::EnergyRunaway {
                    step: self.state.step,
                    time: self.state.time,
                    kinetic: self.last.kinetic_energy,
                    budget,
                    fraction: self.state.limits.fraction(),
                });
            }
        }
        Ok(())
    }

    fn overlap_error(&self) -> SimError {
        let mut worst = (0.0, 0u32, String::new());
        for k in 0..self.state.pairs.i.len() {
            let (a, b) = (
                self.state.pairs.i[k] as usize,
                self.state.pairs.j[k] as usize,
            );
            let r = self.pair_overlap(k) / self.state.p.radius[a].min(self.state.p.radius[b]);
            if r > worst.0 {
                worst = (r, a as u32, format!("particle {b}"));
            }
        }
        for k in 0..self.state.wall_pairs.i.len() {
            let a = self.state.wall_pairs.i[k] as usize;
            let r = self.state.wall_pairs.out[k].overlap / self.state.p.radius[a];
            if r > worst.0 {
                let body = self.state.wall_pairs.body[k];
                let name = if body == PLATE_BODY {
                    "the plate".to_string()
                } else {
                    format!(
                        "wall {} ({})",
                        body, self.state.scene.walls[body as usize].name
                    )
                };
                worst = (r, a as u32, name);
            }
        }
        let fraction = self.state.limits.fraction();
        // Above 0.9 of the limit the step is the first suspect; below it a
        // plate that presses grains into each other is (the limit already
        // includes local damping and the bond graph).
        let cause = if fraction > 0.9 {
            format!("the time step is {fraction:.2} of the critical step; lower run.dt_fraction (0.2 is usual)")
        } else if worst.2 == "the plate" || self.state.plate.is_some() {
            format!("the plate presses grains into each other harder than the packing can carry (plate force {:.0} N): lower plate.velocity or plate.t_stop, stiffen the material, or weaken the bonds so the soil fails instead; or lower run.dt_fraction ({fraction:.2} now)", self.state.plate.as_ref().map(|p| p.force.norm()).unwrap_or(0.0))
        } else {
            "the particles are too soft for the load, or collide too fast; raise the Young's modulus or lower the speeds".to_string()
        };
        SimError::Overlap {
            step: self.state.step,
            time: self.state.time,
            particle: worst.1,
            partner: worst.2,
            ratio: worst.0,
            limit: self.state.scene.run.overlap_limit,
            cause,
        }
    }
}

//! Synthetic runs with realistic (smooth) data, for tests, benchmarks and
//! checks of the log machinery without the simulation: a packing of
//! particles on a triangular lattice that slowly creeps, its neighbour
//! contacts and bonds, and events at steps between frames.

use super::{pb, RecordError, RunStatus, Sink};
use crate::geom::rng::SplitMix64;

/// The shape of a synthetic run.
#[derive(Debug, Clone)]
pub struct SyntheticRun {
    /// Particles (the paper's slope has 1637).
    pub particles: usize,
    /// Recorded frames.
    pub frames: usize,
    /// Steps between frames.
    pub steps_per_frame: u64,
    /// Time step, s.
    pub dt: f64,
    /// Events per frame interval, at random steps between frames.
    pub events_per_frame: usize,
    /// RNG seed.
    pub seed: u64,
}

impl Default for SyntheticRun {
    fn default() -> Self {
        Self {
            particles: 1637,
            frames: 300,
            steps_per_frame: 500,
            dt: 2e-6,
            events_per_frame: 2,
            seed: 7,
        }
    }
}

/// The static geometry of a synthetic run, from which frames are made.
#[derive(Debug, Clone)]
pub struct Synthetic {
    /// The run shape.
    pub run: SyntheticRun,
    /// Particle radii, m.
    pub radius: Vec<f64>,
    x0: Vec<f64>,
    y0: Vec<f64>,
    /// Neighbour pairs (i < j), sorted: the contacts and bonds.
    pub pairs: Vec<(u32, u32)>,
    phase: Vec<f64>,
}

impl Synthetic {
    /// Lays out the particles (row by row, so ids are spatially ordered as
    /// after the packing step) and finds their neighbour pairs.
    pub fn new(run: SyntheticRun) -> Self {
        let mut rng = SplitMix64::new(run.seed);
        let r = 0.0025;
        let per_row = ((run.particles as f64).sqrt() * 1.6).ceil() as usize;
        let (mut x0, mut y0, mut radius, mut phase) = (vec![], vec![], vec![], vec![]);
        for k in 0..run.particles {
            let (row, col) = (k / per_row, k % per_row);
            let shift = if row % 2 == 1 { r } else { 0.0 };
            x0.push(col as f64 * 2.0 * r + shift + r + 0.02 * r * rng.signed());
            y0.push(row as f64 * 3f64.sqrt() * r + r + 0.02 * r * rng.signed());
            radius.push(r * (0.9 + 0.2 * rng.uniform()));
            phase.push(rng.uniform() * std::f64::consts::TAU);
        }
        // Lattice neighbours: right and above (about 2 per particle, as in
        // a loose packing: ~3000 pairs for 1637 particles).
        let mut pairs = vec![];
        for k in 0..run.particles {
            if (k % per_row) + 1 < per_row && k + 1 < run.particles {
                pairs.push((k as u32, k as u32 + 1));
            }
            if k + per_row < run.particles {
                pairs.push((k as u32, (k + per_row) as u32));
            }
        }
        pairs.sort_unstable();
        Self {
            run,
            radius,
            x0,
            y0,
            pairs,
            phase,
        }
    }

    /// The scene of the run.
    pub fn scene(&self) -> pb::Scene {
        let rho = 2600.0;
        pb::Scene {
            schema_version: super::SCHEMA_VERSION,
            code_version: super::CODE_VERSION.into(),
            name: "synthetic".into(),
            scene_toml: "# synthetic run (no simulation)\n".into(),
            seed: self.run.seed,
            dt: self.run.dt,
            dt_rayleigh: self.run.dt * 4.0,
            dt_bond: self.run.dt * 5.0,
            dt_critical: self.run.dt * 4.0,
            gravity_x: 0.0,
            gravity_y: -9.81,
            duration: self.run.frames as f64 * self.run.steps_per_frame as f64 * self.run.dt,
            frame_interval: self.run.steps_per_frame as f64 * self.run.dt,
            start_step: 0,
            start_time: 0.0,
            mass: self
                .radius
                .iter()
                .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r * rho)
                .collect(),
            material: vec![0; self.radius.len()],
            radius: self.radius.clone(),
            materials: vec![pb::Material {
                name: "rock".into(),
                density: rho,
                youngs_modulus: 1e8,
                poisson_ratio: 0.25,
            }],
            walls: vec![pb::Wall {
                name: "floor".into(),
                x1: 0.3,
                ..Default::default()
            }],
            plate: Some(pb::Plate {
                width: 0.05,
                height: 0.01,
                y_bottom0: 0.2,
                velocity_y: -0.01,
                t_stop: 1.0,
                ..Default::default()
            }),
            regions: vec![pb::Region {
                name: "slope-top".into(),
                x_min: 0.0,
                x_max: 0.1,
                y_min: 0.05,
                y_max: 0.15,
            }],
            monitors: vec![pb::MonitorPoint {
                name: "E".into(),
                x: 0.05,
                y: 0.1,
                radius: 0.01,
            }],
            bonds: Some(pb::BondModel {
                normal_stiffness: 1e12,
                shear_stiffness: 5e11,
                normal_strength: 1e6,
                shear_strength: 1e6,
                bond_radius: 0.001,
                contact_radius_ratio: 1.05,
                t_bond: 0.0,
                damping_ratio: 0.0,
            }),
        }
    }

    /// Step of frame `k`.
    pub fn step(&self, k: usize) -> u64 {
        k as u64 * self.run.steps_per_frame
    }

    /// Time of step `step`, s.
    pub fn time(&self, step: u64) -> f64 {
        step as f64 * self.run.dt
    }

    /// The particles at frame `k`: a slow smooth creep plus a small vibration.
    pub fn particles(&self, k: usize) -> pb::ParticleFrame {
        let step = self.step(k);
        let t = self.time(step);
        let n = self.radius.len();
        let mut f = pb::ParticleFrame {
            step,
            time: t,
            ..Default::default()
        };
        for v in [
            &mut f.x,
            &mut f.y,
            &mut f.vx,
            &mut f.vy,
            &mut f.theta,
            &mut f.omega,
        ] {
            v.reserve(n);
        }
        for i in 0..n {
            let creep = 0.01 * t * self.y0[i];
            let wob = 1e-5 * (200.0 * t + self.phase[i]).sin();
            f.x.push((self.x0[i] + creep + wob) as f32);
            f.y.push((self.y0[i] - 0.1 * creep) as f32);
            f.vx.push((0.01 * self.y0[i] + 2e-3 * (200.0 * t + self.phase[i]).cos()) as f32);
            f.vy.push((-0.001 * self.y0[i]) as f32);
            f.theta.push((0.5 * t + self.phase[i]) as f32);
            f.omega
                .push((0.5 + 0.1 * (50.0 * t + self.phase[i]).sin()) as f32);
        }
        f
    }

    /// Force on pair `p` at time `t`: a smooth field that varies along the chains.
    fn force(&self, p: usize, t: f64) -> f64 {
        let (i, _) = self.pairs[p];
        let depth = 0.2 - self.y0[i as usize];
        (1.0 + 5.0 * depth) * (1.0 + 0.3 * (p as f64 * 0.37 + 30.0 * t).sin())
    }

    /// The contacts at frame `k`: the neighbour pairs, minus a few that open and close.
    pub fn contacts(&self, k: usize) -> pb::ContactFrame {
        let step = self.step(k);
        let t = self.time(step);
        let mut f = pb::ContactFrame {
            step,
            time: t,
            ..Default::default()
        };
        for (p, &(i, j)) in self.pairs.iter().enumerate() {
            if (p + k).is_multiple_of(23) {
                continue;
            }
            let fnn = self.force(p, t);
            f.i.push(i);
            f.j.push(j);
            f.force_n.push(fnn as f32);
            f.force_t
                .push((0.2 * fnn * (p as f64 * 0.11 + t).cos()) as f32);
            f.overlap.push((1e-6 * fnn.powf(2.0 / 3.0)) as f32);
            f.kind.push(pb::PartnerKind::Particle as i32);
        }
        f
    }

    /// The intact bonds at frame `k`: all pairs, minus those broken by then.
    pub fn bonds(&self, k: usize) -> pb::BondFrame {
        let step = self.step(k);
        let t = self.time(step);
        let mut f = pb::BondFrame {
            step,
            time: t,
            ..Default::default()
        };
        for (p, &(i, j)) in self.pairs.iter().enumerate() {
            if p % 97 < k / 20 {
                continue; // broken bonds never re-form
            }
            let fnn = 0.5 * self.force(p, t);
            f.i.push(i);
            f.j.push(j);
            f.force_n.push(fnn as f32);
            f.force_t
                .push((0.1 * fnn * (p as f64 * 0.05 + 20.0 * t).cos()) as f32);
            f.moment
                .push((1e-4 * fnn * (p as f64 * 0.23 + 10.0 * t).sin()) as f32);
        }
        if let Some(model) = &self.scene().bonds {
            super::bond_ratios::fill_bond_ratios(model, &mut f);
        }
        f
    }

    /// The plate at frame `k`.
    pub fn plate(&self, k: usize) -> pb::PlateFrame {
        let step = self.step(k);
        let t = self.time(step);
        pb::PlateFrame {
            step,
            time: t,
            x_center: 0.05,
            y_bottom: 0.2 - 0.01 * t,
            velocity_y: -0.01,
            force_y: 10.0 * t,
            displacement: 0.01 * t,
            ..Default::default()
        }
    }

    /// The stats at frame `k`.
    pub fn stats(&self, k: usize) -> pb::FrameStats {
        let step = self.step(k);
        let t = self.time(step);
        pb::FrameStats {
            step,
            time: t,
            kinetic_energy: 1e-3 * (1.0 + t),
            n_contacts: self.pairs.len() as u32,
            n_bonds_intact: self.pairs.len() as u32,
            max_overlap_ratio: 1e-3,
            mean_force_n: 1.0,
            monitors: vec![super::monitor::from_sum([0.12, -0.012], 12)],
            steps_per_second: 1e4,
            ..Default::default()
        }
    }

    /// The events between frame `k` and frame `k + 1`, at random steps strictly between them.
    pub fn events(&self, k: usize) -> Vec<pb::Event> {
        let mut rng =
            SplitMix64::new(self.run.seed ^ (k as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
        let mut steps: Vec<u64> = (0..self.run.events_per_frame)
            .map(|_| self.step(k) + 1 + rng.next_u64() % (self.run.steps_per_frame - 1).max(1))
            .collect();
        steps.sort_unstable();
        steps
            .into_iter()
            .map(|step| {
                let p = (rng.next_u64() % self.pairs.len().max(1) as u64) as usize;
                let (i, j) = self.pairs.get(p).copied().unwrap_or((0, 1));
                pb::Event {
                    step,
                    time: self.time(step),
                    kind: pb::EventKind::BondBroken as i32,
                    i,
                    j,
                    x: self.x0[i as usize],
                    y: self.y0[i as usize],
                    mode: pb::BondBreakMode::Tension as i32,
                    tensile_stress: 1.1e6,
                    shear_stress: 2e5,
                    force_n: -3.0,
                    ..Default::default()
                }
            })
            .collect()
    }

    /// A checkpoint at frame `k` (positions and velocities in f64, one bond per pair).
    pub fn checkpoint(&self, k: usize) -> pb::Checkpoint {
        let f = self.particles(k);
        let widen = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
        pb::Checkpoint {
            step: f.step,
            time: f.time,
            scene_toml: self.scene().scene_toml,
            x: widen(&f.x),
            y: widen(&f.y),
            vx: widen(&f.vx),
            vy: widen(&f.vy),
            theta: widen(&f.theta),
            omega: widen(&f.omega),
            bonds_created: true,
            bond_i: self.pairs.iter().map(|p| p.0).collect(),
            bond_j: self.pairs.iter().map(|p| p.1).collect(),
            bond_force_n: vec![0.0; self.pairs.len()],
            rng_state: vec![self.run.seed],
            ..Default::default()
        }
    }

    /// Writes the whole run to `sink` (scene, then per frame: particles,
    /// contacts, bonds, plate, stats, then the events before the next frame,
    /// and a checkpoint with the last frame) without finishing it.
    pub fn write_to(&self, sink: &mut dyn Sink) -> Result<(), RecordError> {
        sink.scene(&self.scene())?;
        for k in 0..self.run.frames {
            sink.particles(&self.particles(k))?;
            sink.contacts(&self.contacts(k))?;
            sink.bonds(&self.bonds(k))?;
            sink.plate(&self.plate(k))?;
            sink.stats(&self.stats(k))?;
            if k + 1 == self.run.frames {
                sink.checkpoint(&self.checkpoint(k))?;
            }
            for e in self.events(k) {
                sink.event(&e)?;
            }
        }
        Ok(())
    }

    /// Writes the whole run and finishes the sink as complete.
    pub fn record(&self, sink: &mut dyn Sink) -> Result<(), RecordError> {
        self.write_to(sink)?;
        let steps = self.run.frames as u64 * self.run.steps_per_frame;
        sink.finish(&RunStatus::complete(steps, 1.0))
    }
}

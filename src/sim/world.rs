//! [`World`]: the state of a run and [`World::step`], which *is* the phase
//! list: half kick + drift → plate → neighbour rebuild (Verlet criterion) →
//! pair, wall and plate forces → half kick → watchdog.
//!
//! Determinism: per-contact forces are computed in parallel into a buffer
//! indexed by contact, then summed into particles in contact order on one
//! thread. The bytes are the same for any thread count.

use super::bonds::{critical_step, BondBreak, BondConstants, BondInputs, BondSet, BreakCriterion};
use super::contact::{contact_forces, ContactGeometry, ContactHistory};
use super::geometry::{box_distance, segment_distance};
use super::neighbors::CellGrid;
use super::particles::{particle_kinetic, Particles, KE_BLOCK};
use super::reduce::{add_pairs, Incidence, PairForce};
use super::team::{part, Split, Team};
use super::timestep::{self, TimeStepLimits};
use super::SimError;
use crate::config::{ContactModel, PairTable, RollingLaw, Scene};
use nalgebra::Vector2;

/// Body index of the plate in wall-contact lists.
pub const PLATE_BODY: u32 = u32::MAX;

/// Contact events of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactEventKind {
    /// The pair started to overlap.
    Made,
    /// The pair stopped overlapping.
    Lost,
}

/// A contact event (particle–particle or particle–wall/plate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Made or lost.
    pub kind: ContactEventKind,
    /// Particle.
    pub i: u32,
    /// Partner: particle id, wall index or [`PLATE_BODY`].
    pub j: u32,
    /// True when j is a wall or the plate.
    pub rigid: bool,
    /// Contact point, m.
    pub point: Vector2<f64>,
}

/// Output of one contact evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairOut {
    /// Force on i, N.
    pub force: Vector2<f64>,
    /// Torque on i, N m.
    pub torque_i: f64,
    /// Torque on the partner, N m.
    pub torque_j: f64,
    /// Total normal force, N (compression > 0).
    pub force_n: f64,
    /// Tangential force on i along t, N.
    pub force_t: f64,
    /// Overlap, m (0 = not touching).
    pub overlap: f64,
    /// Contact point, m.
    pub point: Vector2<f64>,
    /// +1 made this step, -1 lost this step, 0 neither.
    pub event: i8,
}

/// Verlet list of particle pairs (i < j, sorted) with their history.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    /// First particle.
    pub i: Vec<u32>,
    /// Second particle.
    pub j: Vec<u32>,
    /// Contact history.
    pub hist: Vec<ContactHistory>,
    /// Last evaluation.
    pub out: Vec<PairOut>,
}

impl PairList {
    /// Index of pair (i, j), i < j.
    pub fn find(&self, i: u32, j: u32) -> Option<usize> {
        let lo = self.i.partition_point(|&x| x < i);
        let hi = self.i.partition_point(|&x| x <= i);
        (lo..hi).find(|&k| self.j[k] == j)
    }
}

/// Verlet list of particle–body pairs (sorted by particle, then body).
#[derive(Debug, Clone, Default)]
pub struct WallPairList {
    /// Particle.
    pub i: Vec<u32>,
    /// Wall index, or [`PLATE_BODY`].
    pub body: Vec<u32>,
    /// History.
    pub hist: Vec<ContactHistory>,
    /// Last evaluation.
    pub out: Vec<PairOut>,
}

impl WallPairList {
    /// Index of the pair (particle i, body).
    pub fn find(&self, i: u32, body: u32) -> Option<usize> {
        let lo = self.i.partition_point(|&x| x < i);
        let hi = self.i.partition_point(|&x| x <= i);
        (lo..hi).find(|&k| self.body[k] == body)
    }
}

/// The plate's kinematic state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateState {
    /// Centre of the bottom face, m.
    pub bottom_center: Vector2<f64>,
    /// Current velocity, m/s.
    pub velocity: Vector2<f64>,
    /// Force of the particles on the plate, N.
    pub force: Vector2<f64>,
    /// Path length travelled, m.
    pub displacement: f64,
}

/// Run-time options that are not part of the scene.
#[derive(Debug, Clone, Copy)]
pub struct WorldOptions {
    /// Threads for the force loops (1 = serial, 0 = all cores).
    pub threads: usize,
    /// Accept a dt above the stability limit.
    pub force_dt: bool,
    /// Collect contact made/lost events.
    pub contact_events: bool,
    /// Bond break test (always [`BreakCriterion::Edem`] outside tests).
    pub break_criterion: BreakCriterion,
}

impl Default for WorldOptions {
    fn default() -> Self {
        WorldOptions {
            threads: 1,
            force_dt: false,
            contact_events: false,
            break_criterion: BreakCriterion::Edem,
        }
    }
}

/// Energy ledger for the runaway check.
#[derive(Debug, Clone, Copy, Default)]
pub struct EnergyLedger {
    /// Kinetic energy at the start, J.
    pub kinetic0: f64,
    /// Work done by the plate on the particles, J.
    pub plate_work: f64,
    /// Elastic energy stored at the start (overlapping placement, a restored state), J.
    pub stored0: f64,
    /// The energy budget as last computed, J (0 = not yet).
    pub budget: f64,
}

/// The state of a run.
pub struct World {
    /// The scene.
    pub scene: Scene,
    /// Particle columns.
    pub p: Particles,
    /// Particle pairs.
    pub pairs: PairList,
    /// Particle–wall and particle–plate pairs.
    pub wall_pairs: WallPairList,
    /// Plate, when the scene has one.
    pub plate: Option<PlateState>,
    /// Steps taken.
    pub step: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Time step and its limits.
    pub limits: TimeStepLimits,
    /// Contact events of the last step.
    pub events: Vec<ContactEvent>,
    /// Intact bonds (None before t_BOND or without a bond model).
    pub bonds: Option<BondSet>,
    /// Bond constants (when the scene has a bond model).
    pub bond_constants: Option<BondConstants>,
    /// Bonds that broke at the last step.
    pub bond_breaks: Vec<BondBreak>,
    /// Bonds created at the last step (0 except at t_BOND).
    pub bonds_created_now: usize,
    /// Largest overlap / smaller radius at the last step.
    pub max_overlap_ratio: f64,
    /// Kinetic energy after the last step, J.
    pub kinetic_energy: f64,
    /// Energy ledger.
    pub ledger: EnergyLedger,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Positions the neighbour list was built from.
    pub neighbor_ref: Vec<Vector2<f64>>,
    plate_ref: Vector2<f64>,
    skin: f64,
    r_max: f64,
    grid: CellGrid,
    scratch_i: Vec<u32>,
    scratch_j: Vec<u32>,
    team: Option<std::sync::Arc<Team>>,
    opts: WorldOptions,
    start_pos: Vec<Vector2<f64>>,
    /// Parallel path: per-particle pair slots and the per-pair forces.
    pair_inc: Incidence,
    pair_force: Vec<PairForce>,
    /// Parallel path: the per-bond forces of this step.
    bond_force: Vec<PairForce>,
    /// Parallel path: per-particle bond slots, for the bond set of this key.
    bond_inc: Incidence,
    bond_inc_key: Option<(usize, u64)>,
    /// Write the contact outputs (`pairs.out`: what frames record) at every
    /// step, or only when asked for the next one.
    outputs_every_step: bool,
    outputs_requested: bool,
    outputs_fresh: bool,
}

/// Read-only data every contact evaluation needs.
struct ForceCtx<'a> {
    p: &'a Particles,
    model: &'a ContactModel,
    pairs: &'a PairTable,
    dt: f64,
}

impl World {
    /// Build a world at t = 0 from a scene.
    pub fn new(scene: Scene, opts: WorldOptions) -> Result<World, SimError> {
        let mut w = World::new_unbonded(scene, opts)?;
        if w.scene.bonds.map(|b| b.t_bond <= 0.0).unwrap_or(false) {
            w.create_bonds()?;
            w.compute_forces();
            w.events.clear();
        }
        Ok(w)
    }

    /// Build a world without creating bonds (restores set them from the checkpoint).
    pub(crate) fn new_unbonded(scene: Scene, opts: WorldOptions) -> Result<World, SimError> {
        let limits = timestep::choose(&scene, f64::INFINITY, opts.force_dt)?;
        let p = Particles::from_scene(&scene);
        let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
        let skin = scene.run.skin_fraction * 2.0 * r_max;
        let plate = scene.plate.as_ref().map(|pl| PlateState {
            bottom_center: Vector2::new(pl.bottom_center[0], pl.bottom_center[1]),
            velocity: Vector2::zeros(),
            force: Vector2::zeros(),
            displacement: 0.0,
        });
        let threads = if opts.threads == 0 {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        } else {
            opts.threads
        };
        let team = if threads > 1 {
            Some(std::sync::Arc::new(Team::new(threads).map_err(|e| {
                SimError::Setup(format!("cannot start {threads} threads: {e}"))
            })?))
        } else {
            None
        };
        let mut w = World {
            start_pos: p.pos.clone(),
            neighbor_ref: p.pos.clone(),
            p,
            pairs: PairList::default(),
            wall_pairs: WallPairList::default(),
            plate,
            step: 0,
            time: 0.0,
            limits,
            events: Vec::new(),
            bonds: None,
            bond_constants: scene.bonds.as_ref().map(BondConstants::new),
            bond_breaks: Vec::new(),
            bonds_created_now: 0,
            max_overlap_ratio: 0.0,
            kinetic_energy: 0.0,
            ledger: EnergyLedger::default(),
            rebuilds: 0,
            plate_ref: Vector2::zeros(),
            skin,
            r_max,
            grid: CellGrid::default(),
            scratch_i: Vec::new(),
            scratch_j: Vec::new(),
            team,
            opts,
            scene,
            pair_inc: Incidence::default(),
            pair_force: Vec::new(),
            bond_force: Vec::new(),
            bond_inc: Incidence::default(),
            bond_inc_key: None,
            outputs_every_step: true,
            outputs_requested: false,
            outputs_fresh: false,
        };
        w.rebuild_neighbors();
        w.compute_forces();
        w.events.clear();
        w.kinetic_energy = w.p.kinetic_energy();
        w.ledger.kinetic0 = w.kinetic_energy;
        w.ledger.stored0 = w.contact_energy();
        Ok(w)
    }

    /// Move the plate to `bottom_center` and let it follow its velocity on [t_start, t_stop).
    pub fn place_plate(&mut self, bottom_center: Vector2<f64>, t_start: f64, t_stop: f64) {
        if let (Some(pl), Some(st)) = (self.scene.plate.as_mut(), self.plate.as_mut()) {
            pl.bottom_center = [bottom_center.x, bottom_center.y];
            pl.t_start = t_start;
            pl.t_stop = t_stop;
            st.bottom_center = bottom_center;
            self.rebuild_neighbors();
        }
    }

    /// Form the bonds now (once): every pair within the bonding distance.
    /// The critical step is recomputed from the bond graph and dt follows it
    /// when it is given as a fraction (or is refused when absolute and too large).
    pub fn create_bonds(&mut self) -> Result<(), SimError> {
        let (Some(params), Some(consts)) = (self.scene.bonds, self.bond_constants) else {
            return Ok(());
        };
        let margin = (params.contact_radius_ratio - 1.0) * 2.0 * self.r_max;
        let candidates =
            super::neighbors::all_pairs_within(&self.p.pos, &self.p.radius, margin, self.r_max);
        let set = BondSet::create(
            &self.p.pos,
            &self.p.radius,
            &candidates,
            params.contact_radius_ratio,
        );
        let dt_bond = critical_step(
            &set,
            &consts,
            &self.p.pos,
            &self.p.radius,
            &self.p.mass,
            &self.p.inertia,
        );
        self.limits = timestep::choose(&self.scene, dt_bond, self.opts.force_dt)?;
        self.bonds_created_now = set.len();
        self.bonds = Some(set);
        Ok(())
    }

    /// Use dt = fraction x the critical step from now on (refused above the limit unless `force`).
    pub fn set_dt_fraction(&mut self, fraction: f64, force: bool) -> Result<(), SimError> {
        if !(fraction.is_finite() && fraction > 0.0) {
            return Err(SimError::Setup(format!(
                "dt fraction {fraction} must be a number > 0"
            )));
        }
        let limits = TimeStepLimits {
            dt: fraction * self.limits.critical,
            ..self.limits
        };
        if !force {
            limits.check()?;
        }
        self.limits = limits;
        self.scene.raw.run.dt = None;
        self.scene.raw.run.dt_fraction = Some(fraction);
        self.scene.run.time_step = crate::config::TimeStep::Fraction(fraction);
        Ok(())
    }

    /// Change Cundall's local damping coefficient (e.g. on a resumed log).
    pub fn set_local_damping(&mut self, alpha: f64) -> Result<(), SimError> {
        if !(alpha.is_finite() && (0.0..1.0).contains(&alpha)) {
            return Err(SimError::Setup(format!(
                "local damping {alpha} must be in [0, 1) (Cundall's alpha; PFC uses 0.7)"
            )));
        }
        if alpha == self.scene.run.local_damping {
            return Ok(());
        }
        self.scene.run.local_damping = alpha;
        self.scene.raw.run.local_damping = alpha;
        // Damping lowers the stability limit: a dt given as a fraction keeps
        // its fraction, an absolute one must still be below the limit.
        let l = &mut self.limits;
        l.damping = timestep::local_damping_factor(alpha);
        l.update_critical();
        match self.scene.run.time_step {
            crate::config::TimeStep::Fraction(f) => l.dt = f * l.critical,
            crate::config::TimeStep::Absolute(_) => {
                if !self.opts.force_dt {
                    l.check()?;
                }
            }
        }
        Ok(())
    }

    /// Change the bond dashpot ratio (e.g. on a resumed log). The bond limit is
    /// recomputed on the current bond graph and dt keeps its fraction of the
    /// critical step; the same ratio as now changes nothing.
    pub fn set_bond_damping(&mut self, zeta: f64) -> Result<(), SimError> {
        if !(zeta.is_finite() && (0.0..1.0).contains(&zeta)) {
            return Err(SimError::Setup(format!(
                "bond damping ratio {zeta} must be in [0, 1) (fraction of critical damping)"
            )));
        }
        let (Some(c), Some(raw)) = (self.bond_constants.as_mut(), self.scene.raw.bonds.as_mut())
        else {
            return Err(SimError::Setup(
                "bond damping needs a bonded scene (this one has no [bonds])".into(),
            ));
        };
        if c.damping_ratio == zeta {
            return Ok(());
        }
        c.damping_ratio = zeta;
        raw.damping_ratio = zeta;
        if let Some(b) = self.scene.bonds.as_mut() {
            b.damping_ratio = zeta;
        }
        if let Some(bonds) = &self.bonds {
            let p = &self.p;
            let l = &mut self.limits;
            let fraction = l.fraction();
            l.bond = critical_step(bonds, c, &p.pos, &p.radius, &p.mass, &p.inertia);
            l.update_critical();
            l.dt = fraction * l.critical;
        }
        Ok(())
    }

    /// Total energy stored in the bonds, J (0 without bonds).
    pub fn bond_energy(&self) -> f64 {
        match (&self.bonds, &self.bond_constants) {
            (Some(b), Some(c)) => b.energy(c),
            _ => 0.0,
        }
    }

    /// Plate position the neighbour list was built from.
    pub fn plate_reference(&self) -> Vector2<f64> {
        self.plate_ref
    }

    /// Positions the gravity work of the energy ledger is measured from.
    pub(crate) fn reset_start_positions(&mut self) {
        self.start_pos.clone_from(&self.p.pos);
    }

    /// Restart the energy ledger from the current state (after editing velocities or positions by hand).
    pub fn reset_energy_ledger(&mut self) {
        self.kinetic_energy = self.p.kinetic_energy();
        self.ledger = EnergyLedger {
            kinetic0: self.kinetic_energy,
            plate_work: 0.0,
            stored0: self.contact_energy() + self.bond_energy(),
            budget: 0.0,
        };
        self.start_pos.clone_from(&self.p.pos);
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.limits.dt
    }

    /// Number of threads used by the force loops.
    pub fn threads(&self) -> usize {
        self.team.as_ref().map(|t| t.size()).unwrap_or(1)
    }

    /// Box of the plate at its current position: (x0, x1, y0, y1).
    pub fn plate_box(&self) -> Option<(f64, f64, f64, f64)> {
        let (pl, st) = (self.scene.plate.as_ref()?, self.plate.as_ref()?);
        let c = st.bottom_center;
        Some((
            c.x - 0.5 * pl.width,
            c.x + 0.5 * pl.width,
            c.y,
            c.y + pl.height,
        ))
    }

    /// Advance one step.
    pub fn step(&mut self) -> Result<(), SimError> {
        let dt = self.limits.dt;
        let g = Vector2::new(self.scene.gravity[0], self.scene.gravity[1]);
        // Half kick + drift; track the largest displacement since the last rebuild.
        let max_disp2 = match self.team.clone() {
            Some(team) => self.kick_drift_team(&team, dt, g),
            None => kick_drift(
                &mut self.p,
                0..self.neighbor_ref.len(),
                &self.neighbor_ref,
                dt,
                g,
            ),
        };
        // Plate: prescribed velocity over this step.
        let mut plate_moved = 0.0;
        if let (Some(pl), Some(st)) = (self.scene.plate.as_ref(), self.plate.as_mut()) {
            let v = pl.velocity_at(self.time);
            st.velocity = Vector2::new(v[0], v[1]);
            st.bottom_center += dt * st.velocity;
            st.displacement += dt * st.velocity.norm();
            plate_moved = (st.bottom_center - self.plate_ref).norm();
        }
        if max_disp2.sqrt() + plate_moved > 0.5 * self.skin {
            self.rebuild_neighbors();
        }
        self.bonds_created_now = 0;
        if self.bonds.is_none() {
            if let Some(b) = self.scene.bonds {
                if self.time + 0.5 * dt >= b.t_bond {
                    self.create_bonds()?;
                }
            }
        }
        // Forces, then the second half kick (fused into the gather on a team).
        self.kinetic_energy = match self.team.clone() {
            Some(team) => self.compute_forces_team(&team, Some((0.5 * dt, g))),
            None => {
                self.compute_forces();
                let p = &mut self.p;
                let mut ke = 0.0;
                for start in (0..p.len()).step_by(KE_BLOCK) {
                    let mut block = 0.0;
                    for k in start..(start + KE_BLOCK).min(p.len()) {
                        block += half_kick(p, k, 0.5 * dt, g);
                    }
                    ke += block;
                }
                ke
            }
        };
        if let Some(st) = &self.plate {
            // Work of the plate on the particles: -F_on_plate . v dt.
            self.ledger.plate_work -= st.force.dot(&st.velocity) * dt;
        }
        self.step += 1;
        self.time += dt;
        self.watchdog()
    }

    /// The first half kick and drift on the team: each member moves its part.
    fn kick_drift_team(&mut self, team: &Team, dt: f64, g: Vector2<f64>) -> f64 {
        let size = team.size();
        let n = self.p.len();
        let p = &mut self.p;
        let (force, inv_mass, torque, inv_inertia) =
            (&p.force, &p.inv_mass, &p.torque, &p.inv_inertia);
        let cut = |len: usize| (0..size).map(move |m| part(len, size, m));
        let vel = Split::new(&mut p.vel, cut(n));
        let pos = Split::new(&mut p.pos, cut(n));
        let omega = Split::new(&mut p.omega, cut(n));
        let theta = Split::new(&mut p.theta, cut(n));
        let reference = &self.neighbor_ref;
        let disp: Vec<std::sync::Mutex<f64>> = (0..size).map(|_| Default::default()).collect();
        team.run(&|m| {
            let (s, v) = vel.take(m);
            let (_, x) = pos.take(m);
            let (_, w) = omega.take(m);
            let (_, th) = theta.take(m);
            let mut d2: f64 = 0.0;
            let h = 0.5 * dt;
            for q in 0..v.len() {
                let k = s + q;
                v[q] += h * (force[k] * inv_mass[k] + g);
                x[q] += dt * v[q];
                d2 = d2.max((x[q] - reference[k]).norm_squared());
                w[q] += h * torque[k] * inv_inertia[k];
                th[q] += dt * w[q];
            }
            *disp[m].lock().unwrap_or_else(|e| e.into_inner()) = d2;
        });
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

    fn watchdog(&mut self) -> Result<(), SimError> {
        if !self.kinetic_energy.is_finite() {
            let p = &self.p;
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
                step: self.step,
                time: self.time,
                particle: k as u32,
                dt: self.limits.dt,
                critical: self.limits.critical,
            });
        }
        if self.max_overlap_ratio > self.scene.run.overlap_limit {
            return Err(self.overlap_error());
        }
        // The budget costs a pass over the particles: refresh it every 64
        // steps, and at once when the kinetic energy passes the last one, so
        // a runaway is stopped at the first step that exceeds the budget.
        if self.step.is_multiple_of(64) || self.kinetic_energy > 2.0 * self.ledger.budget {
            // Energy ledger: KE can grow only by the stored energy, the gravity work and the plate work.
            let g = Vector2::new(self.scene.gravity[0], self.scene.gravity[1]);
            let mut grav_work = 0.0;
            let mut mass = 0.0;
            for k in 0..self.p.len() {
                grav_work += self.p.mass[k] * g.dot(&(self.p.pos[k] - self.start_pos[k]));
                mass += self.p.mass[k];
            }
            // Floor: every particle at 1 cm/s, so settled scenes never trip on round-off.
            let budget = self.ledger.kinetic0
                + self.ledger.stored0
                + grav_work.max(0.0)
                + self.ledger.plate_work.max(0.0)
                + 0.5 * mass * 1e-4;
            self.ledger.budget = budget;
            if self.kinetic_energy > 2.0 * budget {
                return Err(SimError::EnergyRunaway {
                    step: self.step,
                    time: self.time,
                    kinetic: self.kinetic_energy,
                    budget,
                    fraction: self.limits.fraction(),
                });
            }
        }
        Ok(())
    }

    fn overlap_error(&self) -> SimError {
        let mut worst = (0.0, 0u32, String::new());
        for k in 0..self.pairs.i.len() {
            let (a, b) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
            let r = self.pair_overlap(k) / self.p.radius[a].min(self.p.radius[b]);
            if r > worst.0 {
                worst = (r, a as u32, format!("particle {b}"));
            }
        }
        for k in 0..self.wall_pairs.i.len() {
            let a = self.wall_pairs.i[k] as usize;
            let r = self.wall_pairs.out[k].overlap / self.p.radius[a];
            if r > worst.0 {
                let body = self.wall_pairs.body[k];
                let name = if body == PLATE_BODY {
                    "the plate".to_string()
                } else {
                    format!("wall {} ({})", body, self.scene.walls[body as usize].name)
                };
                worst = (r, a as u32, name);
            }
        }
        let fraction = self.limits.fraction();
        // Above 0.9 of the limit the step is the first suspect; below it a
        // plate that presses grains into each other is (the limit already
        // includes local damping and the bond graph).
        let cause = if fraction > 0.9 {
            format!("the time step is {fraction:.2} of the critical step; lower run.dt_fraction (0.2 is usual)")
        } else if worst.2 == "the plate" || self.plate.is_some() {
            format!("the plate presses grains into each other harder than the packing can carry (plate force {:.0} N): lower plate.velocity or plate.t_stop, stiffen the material, or weaken the bonds so the soil fails instead; or lower run.dt_fraction ({fraction:.2} now)", self.plate.as_ref().map(|p| p.force.norm()).unwrap_or(0.0))
        } else {
            "the particles are too soft for the load, or collide too fast; raise the Young's modulus or lower the speeds".to_string()
        };
        SimError::Overlap {
            step: self.step,
            time: self.time,
            particle: worst.1,
            partner: worst.2,
            ratio: worst.0,
            limit: self.scene.run.overlap_limit,
            cause,
        }
    }

    /// Write the per-contact outputs (`pairs.out`, `wall_pairs.out`: what
    /// frames record) at every step (the default), or, with false, only at
    /// the steps asked for by [`World::request_contact_outputs`]: a run that
    /// records a frame every few hundred steps does not pay for the rest.
    pub fn set_contact_outputs_every_step(&mut self, every: bool) {
        self.outputs_every_step = every;
    }

    /// Write the per-contact outputs at the next step.
    pub fn request_contact_outputs(&mut self) {
        self.outputs_requested = true;
    }

    /// True when the per-pair outputs describe the current state (written at
    /// the last force evaluation). Wall and plate outputs are always written.
    pub fn contact_outputs_fresh(&self) -> bool {
        self.outputs_fresh
    }

    /// Overlap of pair slot k at the current positions, m (0 = not touching):
    /// the same arithmetic as the force pass.
    pub fn pair_overlap(&self, k: usize) -> f64 {
        let (a, b) = (self.pairs.i[k] as usize, self.pairs.j[k] as usize);
        let rs = self.p.radius[a] + self.p.radius[b];
        let dist2 = (self.p.pos[b] - self.p.pos[a]).norm_squared();
        if dist2 >= rs * rs {
            0.0
        } else {
            rs - dist2.sqrt()
        }
    }

    /// Particle pairs touching after the last step.
    pub fn touching_pairs(&self) -> usize {
        self.pairs.hist.iter().filter(|h| h.touching).count()
    }

    /// Rebuild the Verlet lists, carrying contact history over by a merge.
    pub fn rebuild_neighbors(&mut self) {
        self.rebuilds += 1;
        let margin = self.skin;
        self.grid.pairs_within(
            &self.p.pos,
            &self.p.radius,
            margin,
            self.r_max,
            &mut self.scratch_i,
            &mut self.scratch_j,
        );
        // Merge old history into the new list (both sorted by (i, j)).
        let mut hist = Vec::with_capacity(self.scratch_i.len());
        let old = &self.pairs;
        let mut o = 0;
        for k in 0..self.scratch_i.len() {
            let key = (self.scratch_i[k], self.scratch_j[k]);
            while o < old.i.len() && (old.i[o], old.j[o]) < key {
                o += 1;
            }
            if o < old.i.len() && (old.i[o], old.j[o]) == key {
                hist.push(old.hist[o]);
            } else {
                hist.push(ContactHistory::default());
            }
        }
        self.pairs.i = std::mem::take(&mut self.scratch_i);
        self.pairs.j = std::mem::take(&mut self.scratch_j);
        self.pairs.hist = hist;
        self.pairs.out.clear();
        self.pairs
            .out
            .resize(self.pairs.i.len(), PairOut::default());
        self.pair_inc = Incidence::default();
        self.scratch_i = Vec::new();
        self.scratch_j = Vec::new();

        // Walls and plate.
        let plate_box = self.plate_box();
        let mut wi = Vec::new();
        let mut wb = Vec::new();
        for k in 0..self.p.len() {
            let q = [self.p.pos[k].x, self.p.pos[k].y];
            let cut = self.p.radius[k] + margin;
            for (w, wall) in self.scene.walls.iter().enumerate() {
                if segment_distance(q, wall.from, wall.to).0 < cut {
                    wi.push(k as u32);
                    wb.push(w as u32);
                }
            }
            if let Some((x0, x1, y0, y1)) = plate_box {
                if box_distance(q, x0, x1, y0, y1).0 < cut {
                    wi.push(k as u32);
                    wb.push(PLATE_BODY);
                }
            }
        }
        let old = &self.wall_pairs;
        let mut hist = Vec::with_capacity(wi.len());
        let mut o = 0;
        for k in 0..wi.len() {
            let key = (wi[k], wb[k]);
            while o < old.i.len() && (old.i[o], old.body[o]) < key {
                o += 1;
            }
            if o < old.i.len() && (old.i[o], old.body[o]) == key {
                hist.push(old.hist[o]);
            } else {
                hist.push(ContactHistory::default());
            }
        }
        self.wall_pairs.out.clear();
        self.wall_pairs.out.resize(wi.len(), PairOut::default());
        self.wall_pairs.i = wi;
        self.wall_pairs.body = wb;
        self.wall_pairs.hist = hist;
        self.neighbor_ref.clone_from(&self.p.pos);
        if let Some(st) = &self.plate {
            self.plate_ref = st.bottom_center;
        }
    }

    /// Evaluate every contact and sum forces and torques into the particles.
    ///
    /// Serial: each contact is added to its particles as soon as it is
    /// evaluated (pairs, then walls and the plate, then bonds). On a team:
    /// pairs and bonds are evaluated in parts into buffers, then each member
    /// sums its own particles through the incidence lists ([`super::reduce`]),
    /// in the same order. Both give the same bytes.
    pub fn compute_forces(&mut self) {
        match self.team.clone() {
            Some(team) => {
                self.compute_forces_team(&team, None);
            }
            None => self.compute_forces_serial(),
        }
    }

    /// Which outputs this force pass writes; resets the one-off request.
    fn begin_force_pass(&mut self) -> bool {
        let want_out = self.outputs_every_step || self.outputs_requested;
        self.outputs_requested = false;
        self.outputs_fresh = want_out;
        self.events.clear();
        self.bond_breaks.clear();
        want_out
    }

    fn compute_forces_serial(&mut self) {
        let want_out = self.begin_force_pass();
        let mut force = std::mem::take(&mut self.p.force);
        let mut torque = std::mem::take(&mut self.p.torque);
        force.iter_mut().for_each(|f| *f = Vector2::zeros());
        torque.iter_mut().for_each(|t| *t = 0.0);
        let want_events = self.opts.contact_events;
        let ctx = ForceCtx {
            p: &self.p,
            model: &self.scene.model,
            pairs: &self.scene.pairs,
            dt: self.limits.dt,
        };
        let mut max_ratio = pair_chunk(
            &ctx,
            &self.pairs.i,
            &self.pairs.j,
            &mut self.pairs.hist,
            PairSink::Particles(&mut force, &mut torque),
            want_out.then_some(&mut self.pairs.out[..]),
            want_events.then_some(&mut self.events),
        );
        let walls = wall_pass(
            &ctx,
            &self.scene,
            self.plate.as_ref(),
            self.plate_box(),
            &mut self.wall_pairs,
            want_events.then_some(&mut self.events),
        );
        for k in 0..self.wall_pairs.i.len() {
            let o = &self.wall_pairs.out[k];
            if o.overlap > 0.0 {
                let a = self.wall_pairs.i[k] as usize;
                force[a] += o.force;
                torque[a] += o.torque_i;
            }
        }
        max_ratio = max_ratio.max(walls.max_ratio);
        if let Some(st) = &mut self.plate {
            st.force = walls.plate_force;
        }
        let g = Vector2::new(self.scene.gravity[0], self.scene.gravity[1]);
        let alpha = self.scene.run.local_damping;
        let p = &self.p;
        let inputs = bond_inputs(&self.p, self.bond_dt());
        if let (Some(bonds), Some(c)) = (self.bonds.as_mut(), self.bond_constants.as_ref()) {
            if !bonds.is_empty() {
                bonds.update(
                    c,
                    self.opts.break_criterion,
                    &inputs,
                    &mut force,
                    &mut torque,
                    &mut self.bond_breaks,
                );
            }
        }
        if alpha > 0.0 {
            for k in 0..p.len() {
                local_damping(
                    &mut force[k],
                    &mut torque[k],
                    p.mass[k] * g,
                    p.vel[k],
                    p.omega[k],
                    alpha,
                );
            }
        }
        self.p.force = force;
        self.p.torque = torque;
        self.max_overlap_ratio = max_ratio;
    }

    /// The step the bonds integrate over: 0 at the step they form, so they
    /// start stress-free where they form (no increment for the motion of the
    /// step that brought the particles there).
    fn bond_dt(&self) -> f64 {
        if self.bonds_created_now > 0 {
            0.0
        } else {
            self.limits.dt
        }
    }

    /// The force pass on a team, in two phases: (1) each member evaluates its
    /// part of the pairs and of the bonds into the buffers (member 0 also the
    /// walls and the plate); (2) each member sums the forces of its part of
    /// the particles, applies local damping and, with `kick = (h, g)`, the
    /// second half kick. Returns the kinetic energy after the kick (0 without).
    fn compute_forces_team(&mut self, team: &Team, kick: Option<(f64, Vector2<f64>)>) -> f64 {
        let want_out = self.begin_force_pass();
        let want_events = self.opts.contact_events;
        let size = team.size();
        let n = self.p.len();
        let np = self.pairs.i.len();
        if self.pair_inc.particles() != n {
            self.pair_inc = Incidence::build(n, &self.pairs.i, &self.pairs.j);
        }
        self.pair_force.resize(np, PairForce::default());
        let nb = match &self.bonds {
            Some(b) if self.bond_constants.is_some() => b.len(),
            _ => 0,
        };
        if let Some(bonds) = self.bonds.as_ref().filter(|_| nb > 0) {
            let key = (bonds.len(), bonds.broken);
            if self.bond_inc_key != Some(key) || self.bond_inc.particles() != n {
                self.bond_inc = Incidence::build(n, &bonds.i, &bonds.j);
                self.bond_inc_key = Some(key);
            }
        }
        self.bond_force.resize(nb, PairForce::default());
        let cut = |len: usize| (0..size).map(move |m| part(len, size, m));

        // Phase 1: contacts and bonds into the buffers.
        let plate_box = self.plate_box();
        let inputs = bond_inputs(&self.p, self.bond_dt());
        let ctx = ForceCtx {
            p: &self.p,
            model: &self.scene.model,
            pairs: &self.scene.pairs,
            dt: self.limits.dt,
        };
        let (pi, pj) = (&self.pairs.i, &self.pairs.j);
        let hist = Split::new(&mut self.pairs.hist, cut(np));
        let pair_force = Split::new(&mut self.pair_force, cut(np));
        let out = want_out.then(|| Split::new(&mut self.pairs.out, cut(np)));
        let bond_force = Split::new(&mut self.bond_force, cut(nb));
        let (bond_cols, bond_state) = match self.bonds.as_mut().filter(|_| nb > 0) {
            Some(b) => (
                Some((&b.i[..], &b.j[..])),
                Some((
                    Split::new(&mut b.force_n, cut(nb)),
                    Split::new(&mut b.force_t, cut(nb)),
                    Split::new(&mut b.moment, cut(nb)),
                )),
            ),
            None => (None, None),
        };
        let (criterion, constants) = (self.opts.break_criterion, self.bond_constants.as_ref());
        let walls = std::sync::Mutex::new(Some(&mut self.wall_pairs));
        let (scene, plate) = (&self.scene, self.plate.as_ref());
        let results: Vec<std::sync::Mutex<PartResult>> =
            (0..size).map(|_| Default::default()).collect();
        team.run(&|m| {
            let mut r = PartResult::default();
            let (s, h) = hist.take(m);
            let (_, f) = pair_force.take(m);
            let o = out.as_ref().map(|o| o.take(m).1);
            let e = h.len();
            r.max_ratio = pair_chunk(
                &ctx,
                &pi[s..s + e],
                &pj[s..s + e],
                h,
                PairSink::Buffer(f),
                o,
                want_events.then_some(&mut r.events),
            );
            if let (Some(cols), Some((f_n, f_t, mom)), Some(c)) =
                (bond_cols, &bond_state, constants)
            {
                let (offset, buf) = bond_force.take(m);
                let state = (f_n.take(m).1, f_t.take(m).1, mom.take(m).1);
                r.broke = BondSet::evaluate_part(c, criterion, &inputs, cols, offset, buf, state);
            }
            if m == 0 {
                let mut guard = walls.lock().unwrap_or_else(|e| e.into_inner());
                let w = guard.take().expect("member 0 runs the walls once");
                r.walls = Some(wall_pass(
                    &ctx,
                    scene,
                    plate,
                    plate_box,
                    w,
                    want_events.then_some(&mut r.wall_events),
                ));
            }
            *results[m].lock().unwrap_or_else(|e| e.into_inner()) = r;
        });
        drop((hist, pair_force, out, bond_force, bond_state));
        // Merge in member order: pair events in slot order, then the walls'.
        let mut max_ratio: f64 = 0.0;
        let mut broke = Vec::new();
        let mut wall_events = Vec::new();
        let mut plate_force = Vector2::zeros();
        for r in results {
            let r = r.into_inner().unwrap_or_else(|e| e.into_inner());
            max_ratio = max_ratio.max(r.max_ratio);
            self.events.extend(r.events);
            broke.extend(r.broke);
            if let Some(w) = r.walls {
                max_ratio = max_ratio.max(w.max_ratio);
                plate_force = w.plate_force;
                wall_events = r.wall_events;
            }
        }
        self.events.extend(wall_events);
        if let Some(st) = &mut self.plate {
            st.force = plate_force;
        }
        self.max_overlap_ratio = max_ratio;

        // Phase 2: each member sums, damps and kicks its particles.
        let g = Vector2::new(self.scene.gravity[0], self.scene.gravity[1]);
        let alpha = self.scene.run.local_damping;
        let blocks = n.div_ceil(KE_BLOCK);
        let mut block_ke = vec![0.0; blocks];
        {
            let p = &mut self.p;
            let (mass, inv_mass, inertia, inv_inertia) =
                (&p.mass, &p.inv_mass, &p.inertia, &p.inv_inertia);
            let force = Split::new(&mut p.force, particle_parts(n, size));
            let torque = Split::new(&mut p.torque, particle_parts(n, size));
            let vel = Split::new(&mut p.vel, particle_parts(n, size));
            let omega = Split::new(&mut p.omega, particle_parts(n, size));
            let ke = Split::new(&mut block_ke, cut(blocks));
            let (pair_inc, pair_force) = (&self.pair_inc, &self.pair_force);
            let (bond_inc, bond_force) = (&self.bond_inc, &self.bond_force);
            let walls = &self.wall_pairs;
            team.run(&|m| {
                let (s, fc) = force.take(m);
                let (_, tc) = torque.take(m);
                let (_, vc) = vel.take(m);
                let (_, wc) = omega.take(m);
                let (_, kc) = ke.take(m);
                let mut w = walls.i.partition_point(|&x| (x as usize) < s);
                for q in 0..fc.len() {
                    let a = s + q;
                    let (mut f, mut t) = (Vector2::zeros(), 0.0);
                    add_pairs(pair_inc, a, pair_force, &mut f, &mut t);
                    while w < walls.i.len() && walls.i[w] as usize == a {
                        let o = &walls.out[w];
                        if o.overlap > 0.0 {
                            f += o.force;
                            t += o.torque_i;
                        }
                        w += 1;
                    }
                    if nb > 0 {
                        add_pairs(bond_inc, a, bond_force, &mut f, &mut t);
                    }
                    if alpha > 0.0 {
                        local_damping(&mut f, &mut t, mass[a] * g, vc[q], wc[q], alpha);
                    }
                    fc[q] = f;
                    tc[q] = t;
                    if let Some((h, g)) = kick {
                        vc[q] += h * (f * inv_mass[a] + g);
                        wc[q] += h * t * inv_inertia[a];
                        kc[(a / KE_BLOCK) - s / KE_BLOCK] +=
                            particle_kinetic(mass[a], vc[q], inertia[a], wc[q]);
                    }
                }
            });
        }
        if !broke.is_empty() {
            let inputs = bond_inputs(&self.p, self.bond_dt());
            if let (Some(bonds), Some(c)) = (self.bonds.as_mut(), self.bond_constants.as_ref()) {
                bonds.finish_parallel(c, &inputs, &broke, &mut self.bond_breaks);
            }
        }
        block_ke.iter().sum()
    }
}

/// What the bonds read this step.
fn bond_inputs(p: &Particles, dt: f64) -> BondInputs<'_> {
    BondInputs {
        pos: &p.pos,
        vel: &p.vel,
        omega: &p.omega,
        radius: &p.radius,
        mass: &p.mass,
        inertia: &p.inertia,
        dt,
    }
}

/// What one member's part of the contact phase found.
#[derive(Default)]
struct PartResult {
    max_ratio: f64,
    events: Vec<ContactEvent>,
    broke: Vec<(usize, super::bonds::BondOut)>,
    walls: Option<WallPass>,
    wall_events: Vec<ContactEvent>,
}

/// What the wall and plate contacts did this step.
struct WallPass {
    max_ratio: f64,
    /// Force of the particles on the plate, N.
    plate_force: Vector2<f64>,
}

/// Evaluate every wall and plate contact (few: serial, after all pairs)
/// into `walls.out`; push made/lost events.
fn wall_pass(
    ctx: &ForceCtx,
    scene: &Scene,
    plate: Option<&PlateState>,
    plate_box: Option<(f64, f64, f64, f64)>,
    walls: &mut WallPairList,
    mut events: Option<&mut Vec<ContactEvent>>,
) -> WallPass {
    let plate_vel = plate.map(|s| s.velocity).unwrap_or_else(Vector2::zeros);
    let plate_mat = scene.plate.as_ref().map(|p| p.material).unwrap_or(0);
    let mut plate_force = Vector2::zeros();
    let mut max_ratio: f64 = 0.0;
    for k in 0..walls.i.len() {
        let body = walls.body[k];
        let a = walls.i[k] as usize;
        let pos = ctx.p.pos[a];
        let (q, mat, vel) = if body == PLATE_BODY {
            let (x0, x1, y0, y1) = plate_box.expect("plate contact without a plate");
            (
                box_distance([pos.x, pos.y], x0, x1, y0, y1),
                plate_mat,
                plate_vel,
            )
        } else {
            let w = &scene.walls[body as usize];
            (
                segment_distance([pos.x, pos.y], w.from, w.to),
                w.material,
                Vector2::zeros(),
            )
        };
        let o = &mut walls.out[k];
        wall_contact(ctx, a, q, mat, vel, &mut walls.hist[k], o);
        if o.overlap > 0.0 {
            max_ratio = max_ratio.max(o.overlap / ctx.p.radius[a]);
            if body == PLATE_BODY {
                plate_force -= o.force;
            }
        }
        if o.event != 0 {
            if let Some(ev) = events.as_mut() {
                ev.push(ContactEvent {
                    kind: if o.event > 0 {
                        ContactEventKind::Made
                    } else {
                        ContactEventKind::Lost
                    },
                    i: a as u32,
                    j: body,
                    rigid: true,
                    point: o.point,
                });
            }
        }
    }
    WallPass {
        max_ratio,
        plate_force,
    }
}

/// The first half kick and the drift of particles `range`; returns the
/// largest squared displacement from `reference`, m^2.
fn kick_drift(
    p: &mut Particles,
    range: std::ops::Range<usize>,
    reference: &[Vector2<f64>],
    dt: f64,
    g: Vector2<f64>,
) -> f64 {
    let h = 0.5 * dt;
    let mut d2: f64 = 0.0;
    for k in range {
        p.vel[k] += h * (p.force[k] * p.inv_mass[k] + g);
        p.pos[k] += dt * p.vel[k];
        d2 = d2.max((p.pos[k] - reference[k]).norm_squared());
        p.omega[k] += h * p.torque[k] * p.inv_inertia[k];
        p.theta[k] += dt * p.omega[k];
    }
    d2
}

/// The second half kick of particle `k`; returns its kinetic energy, J.
#[inline(always)]
fn half_kick(p: &mut Particles, k: usize, h: f64, g: Vector2<f64>) -> f64 {
    p.vel[k] += h * (p.force[k] * p.inv_mass[k] + g);
    p.omega[k] += h * p.torque[k] * p.inv_inertia[k];
    particle_kinetic(p.mass[k], p.vel[k], p.inertia[k], p.omega[k])
}

/// Particle parts of a team, cut at kinetic-energy block boundaries.
fn particle_parts(n: usize, size: usize) -> impl Iterator<Item = std::ops::Range<usize>> {
    let blocks = n.div_ceil(KE_BLOCK);
    (0..size).map(move |m| {
        let b = part(blocks, size, m);
        (b.start * KE_BLOCK).min(n)..(b.end * KE_BLOCK).min(n)
    })
}

/// Pairs per batch of [`pair_chunk`].
const BATCH: usize = 32;

/// The touching pairs of one batch and their geometry (on the stack).
struct Batch {
    n: usize,
    slot: [usize; BATCH],
    d: [Vector2<f64>; BATCH],
    dist2: [f64; BATCH],
    nrm: [Vector2<f64>; BATCH],
    overlap: [f64; BATCH],
    r_eff: [f64; BATCH],
    root: [f64; BATCH],
    lost: usize,
    lost_events: [(usize, Vector2<f64>); BATCH],
}

impl Default for Batch {
    fn default() -> Self {
        Batch {
            n: 0,
            slot: [0; BATCH],
            d: [Vector2::zeros(); BATCH],
            dist2: [0.0; BATCH],
            nrm: [Vector2::zeros(); BATCH],
            overlap: [0.0; BATCH],
            r_eff: [0.0; BATCH],
            root: [0.0; BATCH],
            lost: 0,
            lost_events: [(0, Vector2::zeros()); BATCH],
        }
    }
}

/// Where a pair evaluation goes: straight onto the particles (serial), or
/// into the per-pair buffer the parallel gather reads.
enum PairSink<'a> {
    Particles(&'a mut [Vector2<f64>], &'a mut [f64]),
    Buffer(&'a mut [PairForce]),
}

/// Evaluate a run of pairs into `sink`; with `out`, also write what frames
/// record (every slot, touching or not); with `events`, push made/lost.
/// Returns the largest overlap ratio.
#[inline]
fn pair_chunk(
    ctx: &ForceCtx,
    pi: &[u32],
    pj: &[u32],
    hist: &mut [ContactHistory],
    sink: PairSink,
    out: Option<&mut [PairOut]>,
    mut events: Option<&mut Vec<ContactEvent>>,
) -> f64 {
    let p = ctx.p;
    let epsd = matches!(ctx.model.rolling, RollingLaw::Epsd { .. });
    let mut max_ratio: f64 = 0.0;
    // Every column cut to its length once, so that one check of the two
    // indices (and of k) covers every access in the loop.
    let n = p.pos.len();
    let (pos, vel, omega) = (&p.pos[..n], &p.vel[..n], &p.omega[..n]);
    let (radius, mass, inertia, material) = (
        &p.radius[..n],
        &p.mass[..n],
        &p.inertia[..n],
        &p.material[..n],
    );
    let len = pi.len();
    let (pj, hist) = (&pj[..len], &mut hist[..len]);
    let mut out = out.map(|o| &mut o[..len]);
    let mut sink = match sink {
        PairSink::Particles(f, t) => PairSink::Particles(&mut f[..n], &mut t[..n]),
        PairSink::Buffer(f) => PairSink::Buffer(&mut f[..len]),
    };
    // Batches of pairs in three passes: classify, geometry, law. Each pass
    // has short independent iterations, so the long chain of one contact
    // (sqrt of the distance, then of R* delta, then of the damping) overlaps
    // with the next ones instead of stalling the loop. Contacts are still
    // applied in slot order, events too.
    let mut bt = Batch::default();
    for base in (0..len).step_by(BATCH) {
        let end = (base + BATCH).min(len);
        bt.n = 0;
        bt.lost = 0;
        for k in base..end {
            let (a, b) = (pi[k] as usize, pj[k] as usize);
            assert!(a < n && b < n, "pair {k} ({a}, {b}) beyond {n} particles");
            let d = pos[b] - pos[a];
            let dist2 = d.norm_squared();
            let rs = radius[a] + radius[b];
            if dist2 < rs * rs {
                let t = bt.n;
                bt.slot[t] = k;
                bt.d[t] = d;
                bt.dist2[t] = dist2;
                bt.n += 1;
                continue;
            }
            if let PairSink::Buffer(f) = &mut sink {
                f[k] = PairForce::default();
            }
            let h = &mut hist[k];
            if h.touching {
                *h = ContactHistory::default();
                let point = pos[a] + d * (radius[a] / rs);
                if events.is_some() {
                    bt.lost_events[bt.lost] = (k, point);
                    bt.lost += 1;
                }
                if let Some(out) = out.as_mut() {
                    out[k] = PairOut {
                        event: -1,
                        point,
                        ..PairOut::default()
                    };
                }
            } else if let Some(out) = out.as_mut() {
                let o = &mut out[k];
                if o.overlap != 0.0 || o.event != 0 {
                    *o = PairOut::default();
                }
            }
        }
        for t in 0..bt.n {
            let k = bt.slot[t];
            let (a, b) = (pi[k] as usize, pj[k] as usize);
            let (ra, rb) = (radius[a], radius[b]);
            let rs = ra + rb;
            let dist = bt.dist2[t].sqrt();
            let overlap = rs - dist;
            let r_eff = ra * rb / rs;
            bt.nrm[t] = bt.d[t] * (1.0 / dist);
            bt.overlap[t] = overlap;
            bt.r_eff[t] = r_eff;
            bt.root[t] = (r_eff * overlap).sqrt();
        }
        let mut next_lost = 0;
        for t in 0..bt.n {
            let k = bt.slot[t];
            let (a, b) = (pi[k] as usize, pj[k] as usize);
            let (ra, rb) = (radius[a], radius[b]);
            let nrm = bt.nrm[t];
            let tan = Vector2::new(-nrm.y, nrm.x);
            let dv = vel[a] - vel[b];
            let geo = ContactGeometry {
                overlap: bt.overlap[t],
                sqrt_r_delta: bt.root[t],
                v_n: dv.dot(&nrm),
                v_t: dv.dot(&tan) + omega[a] * ra + omega[b] * rb,
                r_eff: bt.r_eff[t],
                m_eff: mass[a] * mass[b] / (mass[a] + mass[b]),
                omega_i: omega[a],
                omega_j: omega[b],
                arm_i: ra,
                arm_j: rb,
                rolling_inertia: if epsd {
                    let ia = inertia[a] + mass[a] * ra * ra;
                    let ib = inertia[b] + mass[b] * rb * rb;
                    ia * ib / (ia + ib)
                } else {
                    0.0
                },
            };
            let h = &mut hist[k];
            let made = !h.touching;
            let c = ctx.pairs.get(material[a], material[b]);
            let f = contact_forces(ctx.model, c, &geo, h, ctx.dt);
            h.touching = true;
            let pf = PairForce {
                force: -f.force_n * nrm + f.force_t * tan,
                torque_i: f.torque_i,
                torque_j: f.torque_j,
            };
            match &mut sink {
                PairSink::Particles(force, torque) => {
                    force[a] += pf.force;
                    force[b] -= pf.force;
                    torque[a] += pf.torque_i;
                    torque[b] += pf.torque_j;
                }
                PairSink::Buffer(buf) => buf[k] = pf,
            }
            max_ratio = max_ratio.max(geo.overlap / ra.min(rb));
            if made || out.is_some() {
                let point = pos[a] + nrm * (ra - 0.5 * geo.overlap);
                if made {
                    if let Some(ev) = events.as_mut() {
                        // Events in slot order: the lost ones of earlier slots first.
                        while next_lost < bt.lost && bt.lost_events[next_lost].0 < k {
                            let (kl, pl) = bt.lost_events[next_lost];
                            ev.push(pair_event(
                                ContactEventKind::Lost,
                                pi[kl] as usize,
                                pj[kl] as usize,
                                pl,
                            ));
                            next_lost += 1;
                        }
                        ev.push(pair_event(ContactEventKind::Made, a, b, point));
                    }
                }
                if let Some(out) = out.as_mut() {
                    out[k] = PairOut {
                        force: pf.force,
                        torque_i: pf.torque_i,
                        torque_j: pf.torque_j,
                        force_n: f.force_n,
                        force_t: f.force_t,
                        overlap: geo.overlap,
                        point,
                        event: if made { 1 } else { 0 },
                    };
                }
            }
        }
        if let Some(ev) = events.as_mut() {
            for &(kl, pl) in &bt.lost_events[next_lost..bt.lost] {
                ev.push(pair_event(
                    ContactEventKind::Lost,
                    pi[kl] as usize,
                    pj[kl] as usize,
                    pl,
                ));
            }
        }
    }
    max_ratio
}

fn pair_event(kind: ContactEventKind, a: usize, b: usize, point: Vector2<f64>) -> ContactEvent {
    ContactEvent {
        kind,
        i: a as u32,
        j: b as u32,
        rigid: false,
        point,
    }
}

#[inline]
fn wall_contact(
    ctx: &ForceCtx,
    a: usize,
    q: (f64, [f64; 2]),
    mat: u16,
    body_vel: Vector2<f64>,
    h: &mut ContactHistory,
    out: &mut PairOut,
) {
    let p = ctx.p;
    let (signed, c) = q;
    let ra = p.radius[a];
    let cp = Vector2::new(c[0], c[1]);
    if signed >= ra {
        let lost = h.touching;
        *h = ContactHistory::default();
        *out = PairOut {
            event: if lost { -1 } else { 0 },
            point: cp,
            ..PairOut::default()
        };
        return;
    }
    let to_c = cp - p.pos[a];
    let len = to_c.norm();
    // Normal from the particle into the body (flipped when the centre is inside a box).
    let nrm = if len > 0.0 {
        if signed >= 0.0 {
            to_c / len
        } else {
            -to_c / len
        }
    } else {
        Vector2::new(0.0, -1.0)
    };
    let t = Vector2::new(-nrm.y, nrm.x);
    let dv = p.vel[a] - body_vel;
    let geo = ContactGeometry {
        overlap: ra - signed,
        sqrt_r_delta: (ra * (ra - signed)).sqrt(),
        v_n: dv.dot(&nrm),
        v_t: dv.dot(&t) + p.omega[a] * ra,
        r_eff: ra,
        m_eff: p.mass[a],
        omega_i: p.omega[a],
        omega_j: 0.0,
        arm_i: ra,
        arm_j: 0.0,
        rolling_inertia: p.inertia[a] + p.mass[a] * ra * ra,
    };
    let made = !h.touching;
    let coef = ctx.pairs.get(p.material[a], mat);
    let f = contact_forces(ctx.model, coef, &geo, h, ctx.dt);
    h.touching = true;
    *out = PairOut {
        force: -f.force_n * nrm + f.force_t * t,
        torque_i: f.torque_i,
        torque_j: 0.0,
        force_n: f.force_n,
        force_t: f.force_t,
        overlap: geo.overlap,
        point: cp,
        event: if made { 1 } else { 0 },
    };
}

/// Cundall's local damping (PFC; Potyondy & Cundall 2004 use alpha = 0.7):
/// each degree of freedom's unbalanced force (gravity included) is reduced by
/// `alpha |F|` against the direction of its mid-step velocity, so energy is
/// removed where a particle accelerates, not where it moves steadily. It also
/// slows free fall to (1 - alpha) g: meant for quasi-static loading.
#[inline(always)]
fn local_damping(
    force: &mut Vector2<f64>,
    torque: &mut f64,
    weight: Vector2<f64>,
    v: Vector2<f64>,
    omega: f64,
    alpha: f64,
) {
    let net = *force + weight;
    force.x -= alpha * net.x.abs() * signum0(v.x);
    force.y -= alpha * net.y.abs() * signum0(v.y);
    *torque -= alpha * torque.abs() * signum0(omega);
}

/// sign(v) with sign(0) = 0 (a particle at rest is not pushed).
#[inline]
fn signum0(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

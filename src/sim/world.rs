//! [`World`]: the state of a run and [`World::step`], which *is* the phase
//! list: half kick + drift → plate → neighbour rebuild (Verlet criterion) →
//! pair, wall and plate forces → half kick → watchdog.
//!
//! Determinism: per-contact forces are computed in parallel into a buffer
//! indexed by contact, then summed into particles in contact order on one
//! thread. The bytes are the same for any thread count.

use super::bonds::{critical_step, BondBreak, BondConstants, BondInputs, BondSet, BreakCriterion};
use super::contact::{
    contact_forces, contact_law_lanes, ContactGeometry, ContactHistory, ContactLanes,
};
use super::lanes::{self, Lane, LANES};
use super::particles::{particle_kinetic, Particles, KE_BLOCK};
use super::reduce::Scatter;
use super::team::{part, Split, Team};
use super::timestep::{self, TimeStepLimits};
use super::SimError;
use crate::config::{ContactModel, PairCoefficients, PairTable, RollingLaw, Scene};
use crate::geom::grid::CellGrid;
use crate::geom::segment::{box_distance, segment_distance};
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
    /// How the force pass is split among the team, and each member's cross
    /// contacts and bonds.
    partition: Partition,
    cross: Vec<Cross>,
    /// Each member's share of the force-pass weight, learnt from how long
    /// its part took (the results do not depend on it).
    balance: Vec<f64>,
    /// Incremented at every neighbour-list rebuild (unlike `rebuilds`, never
    /// reset by a restore): what the partition is keyed on.
    list_generation: u64,
    /// The team's copy of the velocities after the first half kick (what
    /// the force pass reads), and whether it is current.
    velocity_copy: Vec<Vector2<f64>>,
    spin_copy: Vec<f64>,
    velocity_copy_fresh: bool,
    /// Where the steps' time goes, when asked for (`set_phase_timing`).
    timing: Option<super::PhaseTimes>,
    /// Write the contact outputs (`pairs.out`: what frames record) at every
    /// step, or only when asked for the next one.
    outputs_every_step: bool,
    outputs_requested: bool,
    outputs_fresh: bool,
    /// (particle count it was found for, what all particles share):
    /// particles never change size, mass or material, so this is found once.
    shared: Option<(usize, Shared)>,
}

/// What all particles share, if anything: the pair kernel's fast paths.
#[derive(Debug, Clone, Copy)]
struct Shared {
    alike: Option<Alike>,
    /// The one material of every particle.
    material: Option<u16>,
}

/// What every particle pair shares when all particles have one radius, mass
/// and inertia (monodisperse scenes, such as the paper's): computed once
/// from the same expressions as per pair, so the pair kernel gives the same
/// bits with fewer divisions.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Alike {
    radius: f64,
    r_eff: f64,
    m_eff: f64,
    rolling_inertia: f64,
}

impl Alike {
    fn of(radius: &[f64], mass: &[f64], inertia: &[f64]) -> Option<Alike> {
        let (&r, &m, &i) = (radius.first()?, mass.first()?, inertia.first()?);
        let same = |col: &[f64], x: f64| col.iter().all(|&y| y.to_bits() == x.to_bits());
        if !(same(radius, r) && same(mass, m) && same(inertia, i)) {
            return None;
        }
        let i_roll = i + m * r * r;
        Some(Alike {
            radius: r,
            r_eff: r * r / (r + r),
            m_eff: m * m / (m + m),
            rolling_inertia: i_roll * i_roll / (i_roll + i_roll),
        })
    }
}

/// The particle columns a force evaluation reads. On a team the velocities
/// are a copy taken after the first half kick, so that members can give
/// their own particles the second half kick while others still read them.
#[derive(Clone, Copy)]
struct ParticleView<'a> {
    pos: &'a [Vector2<f64>],
    vel: &'a [Vector2<f64>],
    omega: &'a [f64],
    radius: &'a [f64],
    mass: &'a [f64],
    inertia: &'a [f64],
    material: &'a [u16],
}

/// Read-only data every contact evaluation needs.
struct ForceCtx<'a> {
    p: ParticleView<'a>,
    model: &'a ContactModel,
    pairs: &'a PairTable,
    /// The coefficients of every particle pair when all particles share one
    /// material (then a batch's coefficient lanes are filled once).
    uniform: Option<&'a PairCoefficients>,
    /// What every pair shares when the particles are alike.
    alike: Option<Alike>,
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
            partition: Partition::default(),
            cross: Vec::new(),
            balance: Vec::new(),
            list_generation: 0,
            velocity_copy: Vec::new(),
            spin_copy: Vec::new(),
            velocity_copy_fresh: false,
            timing: None,
            outputs_every_step: true,
            outputs_requested: false,
            outputs_fresh: false,
            shared: None,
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
            crate::geom::grid::all_pairs_within(&self.p.pos, &self.p.radius, margin, self.r_max);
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
        let clock = std::time::Instant::now;
        let t_start = self.timing.is_some().then(clock);
        // Half kick + drift; track the largest displacement since the last rebuild.
        let max_disp2 = match self.team.clone() {
            Some(team) => self.kick_drift_team(&team, dt, g),
            None => {
                let p = &mut self.p;
                kick_drift(
                    (&mut p.vel, &mut p.pos, &mut p.omega, &mut p.theta),
                    (&p.force, &p.torque),
                    (&p.inv_mass, &p.inv_inertia),
                    &self.neighbor_ref,
                    (dt, g),
                )
            }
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
        let t_kick = t_start.map(|_| clock());
        if max_disp2.sqrt() + plate_moved > 0.5 * self.skin {
            self.rebuild_neighbors();
        }
        let t_rebuild = t_start.map(|_| clock());
        self.bonds_created_now = 0;
        if self.bonds.is_none() {
            if let Some(b) = self.scene.bonds {
                if self.time + 0.5 * dt >= b.t_bond {
                    if let Err(e) = self.create_bonds() {
                        self.velocity_copy_fresh = false;
                        return Err(e);
                    }
                }
            }
        }
        // Forces, then the second half kick.
        self.kinetic_energy = self.force_pass(Some((0.5 * dt, g)));
        let t_force = t_start.map(|_| clock());
        if let Some(st) = &self.plate {
            // Work of the plate on the particles: -F_on_plate . v dt.
            self.ledger.plate_work -= st.force.dot(&st.velocity) * dt;
        }
        self.step += 1;
        self.time += dt;
        let verdict = self.watchdog();
        if let (Some(t), Some(t0), Some(t1), Some(t2), Some(t3)) =
            (self.timing.as_mut(), t_start, t_kick, t_rebuild, t_force)
        {
            t.add_step([t0, t1, t2, t3, clock()]);
        }
        verdict
    }

    /// Time the parts of each step from now on (`on`, starting from zero),
    /// or stop. Results do not depend on it.
    pub fn set_phase_timing(&mut self, on: bool) {
        self.timing = on.then(super::PhaseTimes::default);
    }

    /// Where the steps' time went since [`World::set_phase_timing`].
    pub fn phase_times(&self) -> Option<&super::PhaseTimes> {
        self.timing.as_ref()
    }

    /// The first half kick and drift on the team: each member moves its part.
    fn kick_drift_team(&mut self, team: &Team, dt: f64, g: Vector2<f64>) -> f64 {
        let size = team.size();
        let n = self.p.len();
        let p = &mut self.p;
        let (force, inv_mass, torque, inv_inertia) =
            (&p.force, &p.inv_mass, &p.torque, &p.inv_inertia);
        // Each member kicks the particles whose forces it computed (and
        // will compute next, unless the partition changes), so that their
        // columns stay in its core's cache: a column that changes cores costs
        // about 10 ns per cache line here (a team with all the work on one
        // member spent 74-88 us on a 58 us force phase while the other
        // member kicked half the particles, 65-77 us when it kicked none).
        let owned = &self.partition.particles;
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
        self.velocity_copy.resize(n, Vector2::zeros());
        self.spin_copy.resize(n, 0.0);
        let vel_copy = Split::new(&mut self.velocity_copy, ranges());
        let spin_copy = Split::new(&mut self.spin_copy, ranges());
        let reference = &self.neighbor_ref;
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
        self.velocity_copy_fresh = true;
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
        self.list_generation += 1;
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
    /// evaluated (pairs, then walls and the plate, then bonds). On a team
    /// each member sums its own particles in the same order ([`super::reduce`]).
    /// Both give the same bytes.
    pub fn compute_forces(&mut self) {
        self.force_pass(None);
    }

    /// The force pass: (1) every member evaluates the contacts and bonds of
    /// its particles (cross ones first, see [`super::reduce`]), sums them
    /// into its particles and applies local damping; (2) with
    /// `kick = (h, g)`, every member gives its particles the second half
    /// kick. Returns the kinetic energy after the kick (0 without).
    fn force_pass(&mut self, kick: Option<(f64, Vector2<f64>)>) -> f64 {
        let want_out = self.outputs_every_step || self.outputs_requested;
        self.outputs_requested = false;
        self.outputs_fresh = want_out;
        self.events.clear();
        self.bond_breaks.clear();
        let want_events = self.opts.contact_events;
        let team = self.team.clone();
        let size = team.as_ref().map(|t| t.size()).unwrap_or(1);
        let run = |job: &(dyn Fn(usize) + Sync)| match &team {
            Some(t) => t.run(job),
            None => job(0),
        };
        if let (Some(b), Some(c)) = (self.bonds.as_mut(), self.bond_constants.as_ref()) {
            b.ensure_dashpots(c, &bond_inputs(ParticleView::of(&self.p), 0.0, None));
        }
        self.update_partition(size);
        let n = self.p.len();
        let shared = match self.shared {
            Some((count, s)) if count == n => s,
            _ => {
                let p = &self.p;
                let material = p.material.first().copied();
                let s = Shared {
                    alike: Alike::of(&p.radius, &p.mass, &p.inertia),
                    material: material.filter(|&m| p.material.iter().all(|&x| x == m)),
                };
                self.shared = Some((n, s));
                s
            }
        };
        let alike = shared.alike;
        let nb = self.bonds.as_ref().map(|b| b.len()).unwrap_or(0);
        let bonded = nb > 0 && self.bond_constants.is_some();

        // Phase 1: contacts, walls, bonds and damping, per member; on a team
        // also the second half kick (members read the velocity copy).
        if size > 1 && !self.velocity_copy_fresh {
            self.velocity_copy.clone_from(&self.p.vel);
            self.spin_copy.clone_from(&self.p.omega);
        }
        self.velocity_copy_fresh = false;
        let fused = size > 1 && kick.is_some();
        let mut force = std::mem::take(&mut self.p.force);
        let mut torque = std::mem::take(&mut self.p.torque);
        let (mut vel_live, mut omega_live) = if fused {
            (
                std::mem::take(&mut self.p.vel),
                std::mem::take(&mut self.p.omega),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let blocks = n.div_ceil(KE_BLOCK);
        let mut block_ke = vec![0.0; blocks];
        let results: Vec<std::sync::Mutex<PartResult>> =
            (0..size).map(|_| Default::default()).collect();
        {
            let part = &self.partition;
            let p = &self.p;
            let (vel, omega) = if size > 1 {
                (&self.velocity_copy[..], &self.spin_copy[..])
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
            let uniform = shared.material.map(|m| self.scene.pairs.get(m, m));
            let ctx = ForceCtx {
                p: view,
                model: &self.scene.model,
                pairs: &self.scene.pairs,
                uniform,
                alike,
                dt: self.limits.dt,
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
            let (scene, plate) = (&self.scene, self.plate.as_ref());
            let g = Vector2::new(scene.gravity[0], scene.gravity[1]);
            let alpha = scene.run.local_damping;
            let force = Split::new(&mut force, part.particles.iter().cloned());
            let torque = Split::new(&mut torque, part.particles.iter().cloned());
            let cross = Split::new(&mut self.cross, (0..size).map(|m| m..m + 1));
            let (pi, pj) = (&self.pairs.i, &self.pairs.j);
            let hist = Split::new(&mut self.pairs.hist, part.rows.iter().cloned());
            let out = want_out.then(|| Split::new(&mut self.pairs.out, part.rows.iter().cloned()));
            let wp = &mut self.wall_pairs;
            let (wi, wb) = (&wp.i, &wp.body);
            let wall_hist = Split::new(&mut wp.hist, part.walls.iter().cloned());
            let wall_out = Split::new(&mut wp.out, part.walls.iter().cloned());
            let (criterion, constants) = (self.opts.break_criterion, self.bond_constants.as_ref());
            let (bond_cols, bond_state) = match self.bonds.as_mut().filter(|_| bonded) {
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
                let ratio = wall_pass(&ctx, scene, plate, plate_box, (wi, wb), wh, wo, ev);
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
        self.p.force = force;
        self.p.torque = torque;
        if fused {
            self.p.vel = vel_live;
            self.p.omega = omega_live;
        }
        // Merge in member order: the pairs' events in slot order, then the walls'.
        let mut max_ratio: f64 = 0.0;
        let mut broke = Vec::new();
        let mut wall_events = Vec::new();
        let mut seconds = Vec::with_capacity(size);
        for r in results {
            let r = r.into_inner().unwrap_or_else(|e| e.into_inner());
            seconds.push(r.seconds);
            max_ratio = max_ratio.max(r.max_ratio);
            self.events.extend(r.events);
            wall_events.extend(r.wall_events);
            broke.extend(r.broke);
        }
        self.events.extend(wall_events);
        self.max_overlap_ratio = max_ratio;
        self.learn_balance(&seconds);
        // Only the passes of steps (not `compute_forces`), so the parts
        // stay per step.
        if let (Some(t), true) = (self.timing.as_mut(), kick.is_some()) {
            t.add_members(&seconds);
        }
        if let Some(st) = &mut self.plate {
            // Force of the particles on the plate, summed in contact order.
            let wp = &self.wall_pairs;
            let mut f = Vector2::zeros();
            for k in 0..wp.i.len() {
                if wp.body[k] == PLATE_BODY && wp.out[k].overlap > 0.0 {
                    f -= wp.out[k].force;
                }
            }
            st.force = f;
        }
        if !broke.is_empty() {
            // Break events read only positions and radii.
            let inputs = bond_inputs(ParticleView::of(&self.p), self.bond_dt(), None);
            if let (Some(bonds), Some(c)) = (self.bonds.as_mut(), self.bond_constants.as_ref()) {
                bonds.finish(c, &inputs, &broke, &mut self.bond_breaks);
            }
        }
        let Some((h, g)) = kick else {
            return 0.0;
        };

        if fused {
            return block_ke.iter().sum();
        }
        // One member: the second half kick after the pass.
        let p = &mut self.p;
        second_half_kick(
            (&mut p.vel, &mut p.omega),
            (&p.force, &p.torque),
            (&p.mass, &p.inv_mass, &p.inertia, &p.inv_inertia),
            (h, g),
            &mut block_ke,
        );
        block_ke.iter().sum()
    }

    /// Move each member's share of the weight towards what would have made
    /// this pass's parts take equally long (slowly: one slow pass of a
    /// shared machine should not swing it).
    fn learn_balance(&mut self, seconds: &[f64]) {
        let size = seconds.len();
        if size < 2 || self.partition.weight.len() != size {
            return;
        }
        // Seconds per unit of weight of each member, and the shares that equalise them.
        let speed: Vec<f64> = (0..size)
            .map(|m| self.partition.weight[m].max(1) as f64 / seconds[m].max(1e-9))
            .collect();
        let total: f64 = speed.iter().sum();
        for (b, v) in self.balance.iter_mut().zip(&speed) {
            let ideal = (v / total).clamp(0.25 / size as f64, 1.75 / size as f64);
            *b = 0.9 * *b + 0.1 * ideal;
        }
        let sum: f64 = self.balance.iter().sum();
        self.balance.iter_mut().for_each(|b| *b /= sum);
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

    /// Split the particles, contacts and bonds among `size` members (again
    /// when the lists or the team changed), and copy the state of the cross
    /// contacts and bonds for the members that evaluate them a second time.
    fn update_partition(&mut self, size: usize) {
        let n = self.p.len();
        let bonds = self
            .bonds
            .as_ref()
            .filter(|_| self.bond_constants.is_some());
        let key = (
            self.list_generation,
            bonds.map(|b| (b.len(), b.broken)).unwrap_or((0, 0)),
            n,
            size,
        );
        if self.balance.len() != size {
            self.balance = vec![1.0 / size as f64; size];
        }
        self.partition.age += 1;
        let drifted = self.partition.age >= 64
            && self
                .balance
                .iter()
                .zip(&self.partition.shares)
                .any(|(a, b)| (a - b).abs() > 0.01);
        if self.partition.key != Some(key) || drifted {
            self.partition = Partition::build(
                n,
                &self.balance,
                (&self.pairs.i, &self.pairs.hist),
                &self.wall_pairs.i,
                bonds.map(|b| (&b.i[..], &b.j[..])),
            );
            self.partition.key = Some(key);
            self.cross = self
                .partition
                .cross_lists(&self.pairs.i, &self.pairs.j, bonds);
        }
        for x in &mut self.cross {
            for (q, &k) in x.slots.iter().enumerate() {
                x.hist[q] = self.pairs.hist[k];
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

/// How a team splits the force pass: each member's particles (whole blocks
/// of [`KE_BLOCK`], balanced by the contacts and bonds of their rows) and
/// the contact, wall and bond rows of those particles.
#[derive(Debug, Default)]
struct Partition {
    /// (neighbour-list generation, (bonds, broken), particles, members) it was built for.
    key: Option<(u64, (usize, u64), usize, usize)>,
    /// The shares it was cut to, the weight each member got, force passes since.
    shares: Vec<f64>,
    weight: Vec<u64>,
    age: u32,
    particles: Vec<std::ops::Range<usize>>,
    rows: Vec<std::ops::Range<usize>>,
    walls: Vec<std::ops::Range<usize>>,
    bond_rows: Vec<std::ops::Range<usize>>,
}

/// The contacts and bonds a member evaluates a second time (their first
/// particle belongs to an earlier member), with copies of their state.
#[derive(Debug, Default)]
struct Cross {
    slots: Vec<usize>,
    i: Vec<u32>,
    j: Vec<u32>,
    hist: Vec<ContactHistory>,
    bond_slots: Vec<usize>,
    bi: Vec<u32>,
    bj: Vec<u32>,
    dashpot: Vec<[f64; 3]>,
    f_n: Vec<f64>,
    f_t: Vec<f64>,
    moment: Vec<f64>,
}

impl Partition {
    fn build(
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
    fn cross_lists(&self, pi: &[u32], pj: &[u32], bonds: Option<&BondSet>) -> Vec<Cross> {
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

impl<'a> ParticleView<'a> {
    fn of(p: &'a Particles) -> Self {
        ParticleView {
            pos: &p.pos,
            vel: &p.vel,
            omega: &p.omega,
            radius: &p.radius,
            mass: &p.mass,
            inertia: &p.inertia,
            material: &p.material,
        }
    }
}

/// What the bonds read this step.
fn bond_inputs(p: ParticleView<'_>, dt: f64, same_radius: Option<f64>) -> BondInputs<'_> {
    BondInputs {
        pos: p.pos,
        vel: p.vel,
        omega: p.omega,
        radius: p.radius,
        mass: p.mass,
        inertia: p.inertia,
        dt,
        same_radius,
    }
}

/// What one member's part of the force pass found.
#[derive(Default)]
struct PartResult {
    seconds: f64,
    max_ratio: f64,
    events: Vec<ContactEvent>,
    wall_events: Vec<ContactEvent>,
    broke: Vec<(usize, super::bonds::BondOut)>,
}

/// Evaluate the wall and plate contacts `(particle, body)` into `hist` and
/// `out`; push made/lost events. Returns the largest overlap ratio.
#[allow(clippy::too_many_arguments)] // one part of each wall column
fn wall_pass(
    ctx: &ForceCtx,
    scene: &Scene,
    plate: Option<&PlateState>,
    plate_box: Option<(f64, f64, f64, f64)>,
    (wi, wb): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    out: &mut [PairOut],
    mut events: Option<&mut Vec<ContactEvent>>,
) -> f64 {
    let plate_vel = plate.map(|s| s.velocity).unwrap_or_else(Vector2::zeros);
    let plate_mat = scene.plate.as_ref().map(|p| p.material).unwrap_or(0);
    let mut max_ratio: f64 = 0.0;
    for k in 0..wi.len() {
        let body = wb[k];
        let a = wi[k] as usize;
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
        let o = &mut out[k];
        wall_contact(ctx, a, q, mat, vel, &mut hist[k], o);
        if o.overlap > 0.0 {
            max_ratio = max_ratio.max(o.overlap / ctx.p.radius[a]);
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
    max_ratio
}

/// What the integrator writes for a run of particles: velocity, position,
/// spin, rotation.
type Motion<'a> = (
    &'a mut [Vector2<f64>],
    &'a mut [Vector2<f64>],
    &'a mut [f64],
    &'a mut [f64],
);

lanes::dispatch! {
    /// The first half kick and the drift of a run of particles (every column
    /// starts at the same particle); returns the largest squared displacement
    /// from `reference`, m^2. The one place of this arithmetic, for one thread
    /// and for a team.
    fn kick_drift => kick_drift_body(
        motion: Motion,
        loads: (&[Vector2<f64>], &[f64]),
        inverse: (&[f64], &[f64]),
        reference: &[Vector2<f64>],
        step: (f64, Vector2<f64>),
    ) -> f64
}

#[inline(always)]
fn kick_drift_body(
    (vel, pos, omega, theta): Motion,
    (force, torque): (&[Vector2<f64>], &[f64]),
    (inv_mass, inv_inertia): (&[f64], &[f64]),
    reference: &[Vector2<f64>],
    (dt, g): (f64, Vector2<f64>),
) -> f64 {
    let h = 0.5 * dt;
    let n = vel.len();
    let (pos, omega, theta) = (&mut pos[..n], &mut omega[..n], &mut theta[..n]);
    let (force, torque, reference) = (&force[..n], &torque[..n], &reference[..n]);
    let (inv_mass, inv_inertia) = (&inv_mass[..n], &inv_inertia[..n]);
    for q in 0..n {
        vel[q] += h * (force[q] * inv_mass[q] + g);
        pos[q] += dt * vel[q];
        omega[q] += h * torque[q] * inv_inertia[q];
        theta[q] += dt * omega[q];
    }
    // The largest displacement over four running maxima (the maximum does
    // not depend on the order; one running maximum would be a chain).
    let mut d2 = [0.0f64; 4];
    let (whole, rest) = (n / 4 * 4, n % 4);
    for c in (0..whole).step_by(4) {
        for j in 0..4 {
            let d = (pos[c + j] - reference[c + j]).norm_squared();
            d2[j] = if d > d2[j] { d } else { d2[j] };
        }
    }
    for j in 0..rest {
        let d = (pos[whole + j] - reference[whole + j]).norm_squared();
        d2[j] = if d > d2[j] { d } else { d2[j] };
    }
    d2.into_iter().fold(0.0, f64::max)
}

lanes::dispatch! {
    /// The second half kick of a run of particles that starts at a block of
    /// [`KE_BLOCK`] (every column starts there), adding each particle's kinetic
    /// energy to its block's entry of `ke`. The one place of this arithmetic.
    fn second_half_kick => second_half_kick_body(
        motion: (&mut [Vector2<f64>], &mut [f64]),
        loads: (&[Vector2<f64>], &[f64]),
        inertia: (&[f64], &[f64], &[f64], &[f64]),
        kick: (f64, Vector2<f64>),
        ke: &mut [f64],
    )
}

#[inline(always)]
fn second_half_kick_body(
    (vel, omega): (&mut [Vector2<f64>], &mut [f64]),
    (force, torque): (&[Vector2<f64>], &[f64]),
    (mass, inv_mass, inertia, inv_inertia): (&[f64], &[f64], &[f64], &[f64]),
    (h, g): (f64, Vector2<f64>),
    ke: &mut [f64],
) {
    let n = vel.len();
    let (omega, force, torque) = (&mut omega[..n], &force[..n], &torque[..n]);
    let (mass, inv_mass) = (&mass[..n], &inv_mass[..n]);
    let (inertia, inv_inertia) = (&inertia[..n], &inv_inertia[..n]);
    for q in 0..n {
        vel[q] += h * (force[q] * inv_mass[q] + g);
        omega[q] += h * torque[q] * inv_inertia[q];
    }
    // Each block sums its particles in order, four blocks side by side in
    // registers: their additions overlap instead of forming one chain, and
    // each entry of `ke` is written once (the entries next to another
    // member's share its cache line).
    let blocks = n.div_ceil(KE_BLOCK);
    for first in (0..blocks).step_by(4) {
        let group = (blocks - first).min(4);
        let mut e = [0.0f64; 4];
        e[..group].copy_from_slice(&ke[first..first + group]);
        for j in 0..KE_BLOCK {
            for (i, e) in e.iter_mut().enumerate().take(group) {
                let q = (first + i) * KE_BLOCK + j;
                if q < n {
                    *e += particle_kinetic(mass[q], vel[q], inertia[q], omega[q]);
                }
            }
        }
        ke[first..first + group].copy_from_slice(&e[..group]);
    }
}

#[derive(Clone)]
/// The touching pairs of one batch (on the stack): their slots and what the
/// pair geometry reads, then the law's lanes.
struct Batch {
    n: usize,
    slot: [usize; LANES],
    made: [bool; LANES],
    /// Centre offset b - a, its square, velocity difference a - b.
    dx: Lane,
    dy: Lane,
    dist2: Lane,
    dvx: Lane,
    dvy: Lane,
    ra: Lane,
    rb: Lane,
    ma: Lane,
    mb: Lane,
    /// Rolling inertias about the contact point (EPSD only).
    ia: Lane,
    ib: Lane,
    /// Unit normal a -> b.
    nx: Lane,
    ny: Lane,
    /// Force on a.
    fx: Lane,
    fy: Lane,
    /// Overlap / min(ra, rb) of each touching lane, then (in lane 0) the largest.
    ratio: Lane,
    /// Set when all particles are alike (then r_eff, m_eff and the rolling
    /// inertia lanes hold its values throughout).
    alike: Option<Alike>,
    law: ContactLanes,
}

impl Default for Batch {
    fn default() -> Self {
        // Lanes past `n` run on these values and are never read.
        let one = [1.0; LANES];
        Batch {
            n: 0,
            slot: [0; LANES],
            made: [false; LANES],
            dx: one,
            dy: [0.0; LANES],
            dist2: one,
            dvx: [0.0; LANES],
            dvy: [0.0; LANES],
            ra: one,
            rb: one,
            ma: one,
            mb: one,
            ia: one,
            ib: one,
            nx: one,
            ny: [0.0; LANES],
            fx: [0.0; LANES],
            fy: [0.0; LANES],
            ratio: [0.0; LANES],
            alike: None,
            law: ContactLanes::default(),
        }
    }
}

lanes::dispatch! {
    /// Pair geometry, the contact law and the force on a, on every lane.
    fn pair_lanes => pair_lanes_body(model: &ContactModel, dt: f64, bt: &mut Batch)
}

#[inline(always)]
fn pair_lanes_body(model: &ContactModel, dt: f64, bt: &mut Batch) {
    match bt.alike {
        Some(a) => pair_lanes_of::<true>(model, dt, bt, a.radius),
        None => pair_lanes_of::<false>(model, dt, bt, 0.0),
    }
}

/// The pair kernel; with `ALIKE` (all particles alike, of `radius`) the
/// lanes of R*, m* and the rolling inertia already hold the shared values.
#[inline(always)]
fn pair_lanes_of<const ALIKE: bool>(model: &ContactModel, dt: f64, bt: &mut Batch, radius: f64) {
    let epsd = matches!(model.rolling, RollingLaw::Epsd { .. });
    let l = &mut bt.law;
    for q in 0..LANES {
        let (ra, rb) = (bt.ra[q], bt.rb[q]);
        let rs = ra + rb;
        let dist = bt.dist2[q].sqrt();
        let overlap = rs - dist;
        if !ALIKE {
            l.r_eff[q] = ra * rb / rs;
        }
        let inv = 1.0 / dist;
        let (nx, ny) = (bt.dx[q] * inv, bt.dy[q] * inv);
        let (dvx, dvy) = (bt.dvx[q], bt.dvy[q]);
        (bt.nx[q], bt.ny[q]) = (nx, ny);
        l.overlap[q] = overlap;
        l.sqrt_r_delta[q] = (l.r_eff[q] * overlap).sqrt();
        l.v_n[q] = dvx * nx + dvy * ny;
        l.v_t[q] = (dvx * -ny + dvy * nx) + l.omega_i[q] * ra + l.omega_j[q] * rb;
        (l.arm_i[q], l.arm_j[q]) = (ra, rb);
        if !ALIKE {
            let (ma, mb) = (bt.ma[q], bt.mb[q]);
            l.m_eff[q] = ma * mb / (ma + mb);
            if epsd {
                let ia = bt.ia[q] + ma * ra * ra;
                let ib = bt.ib[q] + mb * rb * rb;
                l.rolling_inertia[q] = ia * ib / (ia + ib);
            }
        }
    }
    contact_law_lanes(model, dt, l);
    for q in 0..LANES {
        let (f_n, f_t) = (l.force_n[q], l.force_t[q]);
        let (nx, ny) = (bt.nx[q], bt.ny[q]);
        bt.fx[q] = -f_n * nx + f_t * -ny;
        bt.fy[q] = -f_n * ny + f_t * nx;
        // Alike: the overlaps (dividing by one radius keeps their order, so
        // the largest quotient is the quotient of the largest overlap).
        let ratio = if ALIKE {
            l.overlap[q]
        } else {
            l.overlap[q] / bt.ra[q].min(bt.rb[q])
        };
        bt.ratio[q] = if q < bt.n { ratio } else { 0.0 };
    }
    // The largest ratio by halving (the maximum is the same in any order);
    // a running maximum over the contacts would be one long dependency chain.
    let r = &mut bt.ratio;
    let mut width = LANES / 2;
    while width > 0 {
        for q in 0..width {
            r[q] = if r[q + width] > r[q] {
                r[q + width]
            } else {
                r[q]
            };
        }
        width /= 2;
    }
    if ALIKE {
        r[0] /= radius;
    }
}

/// Classify the pairs from `k` on until [`LANES`] of them touch or the run
/// ends, writing the slots of the touching ones; returns (the next pair,
/// how many touch). A pair that stops touching gets its history reset, its
/// lost event and its output; on a recorded step a pair apart gets a blank
/// output. Separate from the rest of `pair_chunk` so that its few values
/// stay in registers.
#[inline(never)]
fn classify(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    mut out: Option<&mut [PairOut]>,
    mut k: usize,
    slot: &mut [usize; LANES],
    mut lost: Option<&mut Vec<(usize, Vector2<f64>)>>,
) -> (usize, usize) {
    let p = ctx.p;
    let n = p.pos.len();
    let (pos, radius) = (&p.pos[..n], &p.radius[..n]);
    let len = pi.len();
    let (pj, hist) = (&pj[..len], &mut hist[..len]);
    let recording = out.is_some();
    let same_rs = ctx.alike.map(|a| a.radius + a.radius);
    let mut nt = 0;
    while k < len && nt < LANES {
        let (a, b) = (pi[k] as usize, pj[k] as usize);
        assert!(a < n && b < n, "pair {k} ({a}, {b}) beyond {n} particles");
        let d = pos[b] - pos[a];
        let dist2 = d.norm_squared();
        let rs = match same_rs {
            Some(rs) => rs,
            None => radius[a] + radius[b],
        };
        let h = &mut hist[k];
        // Only the pair's slot is written, and the count moves on if it
        // touches: touching and not are about equally common and mixed,
        // so branching on it would be mispredicted half the time.
        let touches = dist2 < rs * rs;
        slot[nt] = k;
        nt += usize::from(touches);
        // A pair that stops touching, or any pair apart on a recorded
        // step, has more to do. Compared as integers (it was touching or
        // this step records, and it touches no more) this is one rarely
        // taken branch; written `!touches & (h.touching | recording)` it
        // was compiled into a branch on `h.touching` alone, as mixed as
        // `touches`, and classifying took twice as long.
        let was = u8::from(h.touching) | u8::from(recording);
        if was > u8::from(touches) {
            if h.touching {
                *h = ContactHistory::default();
                let point = pos[a] + d * (radius[a] / rs);
                if let Some(lost) = lost.as_mut() {
                    lost.push((k, point));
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
        k += 1;
    }
    (k, nt)
}

/// Gather the first `nt` slots of `bt` into its lanes.
#[inline(never)]
fn gather(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &[ContactHistory],
    nt: usize,
    bt: &mut Batch,
) {
    let p = ctx.p;
    let epsd = matches!(ctx.model.rolling, RollingLaw::Epsd { .. });
    let n = p.pos.len();
    let (pos, vel, omega) = (&p.pos[..n], &p.vel[..n], &p.omega[..n]);
    let (radius, mass, inertia, material) = (
        &p.radius[..n],
        &p.mass[..n],
        &p.inertia[..n],
        &p.material[..n],
    );
    bt.n = nt;
    for t in 0..nt {
        let k = bt.slot[t];
        let (a, b) = (pi[k] as usize, pj[k] as usize);
        assert!(a < n && b < n, "pair {k} ({a}, {b}) beyond {n} particles");
        let h = &hist[k];
        bt.made[t] = !h.touching;
        let d = pos[b] - pos[a];
        let dv = vel[a] - vel[b];
        (bt.dx[t], bt.dy[t], bt.dist2[t]) = (d.x, d.y, d.norm_squared());
        (bt.dvx[t], bt.dvy[t]) = (dv.x, dv.y);
        if ctx.alike.is_none() {
            (bt.ra[t], bt.rb[t]) = (radius[a], radius[b]);
            (bt.ma[t], bt.mb[t]) = (mass[a], mass[b]);
            if epsd {
                (bt.ia[t], bt.ib[t]) = (inertia[a], inertia[b]);
            }
        }
        let l = &mut bt.law;
        (l.omega_i[t], l.omega_j[t]) = (omega[a], omega[b]);
        if ctx.uniform.is_none() {
            l.set_coefficients(t, ctx.pairs.get(material[a], material[b]));
        }
        l.set_history(t, h);
    }
}

/// Evaluate a run of pairs into `sink`; with `out`, also write what frames
/// record (every slot, touching or not); with `events`, push made/lost.
/// Returns the largest overlap ratio.
#[inline]
fn pair_chunk(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    sink: &mut Scatter,
    out: Option<&mut [PairOut]>,
    mut events: Option<&mut Vec<ContactEvent>>,
) -> f64 {
    let mut max_ratio: f64 = 0.0;
    let pos = ctx.p.pos;
    // Columns cut to the list's length once, so that one check of k covers them.
    let len = pi.len();
    let (pj, hist) = (&pj[..len], &mut hist[..len]);
    let mut out = out.map(|o| &mut o[..len]);
    // Batches of LANES touching pairs in three passes: classify pairs and
    // gather the touching ones into lanes until the batch is full, run the
    // law on all lanes at once (vector code, see `lanes`), then apply the
    // contacts in slot order, events too. The pairs that do not touch in
    // between add nothing to any particle, so the sums keep slot order.
    let mut bt = Batch::default();
    if let Some(c) = ctx.uniform {
        for t in 0..LANES {
            bt.law.set_coefficients(t, c);
        }
    }
    if let Some(a) = ctx.alike {
        bt.alike = Some(a);
        (bt.ra, bt.rb) = ([a.radius; LANES], [a.radius; LANES]);
        bt.law.r_eff = [a.r_eff; LANES];
        bt.law.m_eff = [a.m_eff; LANES];
        bt.law.rolling_inertia = [a.rolling_inertia; LANES];
    }
    let mut lost_events: Vec<(usize, Vector2<f64>)> = Vec::new();
    let want_lost = events.is_some();
    let mut k = 0;
    while k < len {
        lost_events.clear();
        let (next, nt) = classify(
            ctx,
            (pi, pj),
            hist,
            out.as_deref_mut(),
            k,
            &mut bt.slot,
            want_lost.then_some(&mut lost_events),
        );
        k = next;
        gather(ctx, (pi, pj), hist, nt, &mut bt);
        if bt.n > 0 {
            pair_lanes(ctx.model, ctx.dt, &mut bt);
            max_ratio = max_ratio.max(bt.ratio[0]);
        }
        let mut next_lost = 0;
        for t in 0..bt.n {
            let k = bt.slot[t];
            let (a, b) = (pi[k] as usize, pj[k] as usize);
            let l = &bt.law;
            hist[k] = l.history(t);
            let f = l.forces(t);
            let pf_force = Vector2::new(bt.fx[t], bt.fy[t]);
            sink.add_pair(a, b, pf_force, f.torque_i, f.torque_j);
            let (ra, overlap) = (bt.ra[t], l.overlap[t]);
            let made = bt.made[t];
            if made || out.is_some() {
                let nrm = Vector2::new(bt.nx[t], bt.ny[t]);
                let point = pos[a] + nrm * (ra - 0.5 * overlap);
                if made {
                    if let Some(ev) = events.as_mut() {
                        // Events in slot order: the lost ones of earlier slots first.
                        while next_lost < lost_events.len() && lost_events[next_lost].0 < k {
                            let (kl, pl) = lost_events[next_lost];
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
                        force: pf_force,
                        torque_i: f.torque_i,
                        torque_j: f.torque_j,
                        force_n: f.force_n,
                        force_t: f.force_t,
                        overlap,
                        point,
                        event: if made { 1 } else { 0 },
                    };
                }
            }
        }
        if let Some(ev) = events.as_mut() {
            for &(kl, pl) in &lost_events[next_lost..] {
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

lanes::dispatch! {
    /// [`local_damping`] on a run of particles (force, torque) with their
    /// (mass, mid-step velocity, spin).
    fn local_damping_part => local_damping_part_body(
        columns: (&mut [Vector2<f64>], &mut [f64]),
        state: (&[f64], &[Vector2<f64>], &[f64]),
        g: Vector2<f64>,
        alpha: f64,
    )
}

#[inline(always)]
fn local_damping_part_body(
    (force, torque): (&mut [Vector2<f64>], &mut [f64]),
    (mass, vel, omega): (&[f64], &[Vector2<f64>], &[f64]),
    g: Vector2<f64>,
    alpha: f64,
) {
    let n = force.len();
    let (torque, mass, vel, omega) = (&mut torque[..n], &mass[..n], &vel[..n], &omega[..n]);
    for q in 0..n {
        local_damping(
            &mut force[q],
            &mut torque[q],
            mass[q] * g,
            vel[q],
            omega[q],
            alpha,
        );
    }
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

/// sign(v) with sign(0) = 0 (a particle at rest is not pushed). Without
/// branches: velocity signs are random, a branch would miss half the time.
#[inline]
fn signum0(v: f64) -> f64 {
    f64::from(u8::from(v > 0.0)) - f64::from(u8::from(v < 0.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::raw::CoulombBasis;
    use crate::config::NormalLaw;
    use crate::geom::rng::Rng;

    fn model(rolling: RollingLaw) -> ContactModel {
        ContactModel {
            normal: NormalLaw::Hertz,
            damping: true,
            tangential: true,
            coulomb: CoulombBasis::Elastic,
            rolling,
        }
    }

    /// A batch of `n` touching pairs with random geometry and spins; `pick`
    /// gives each lane's (ra, rb, ma, mb, ia, ib).
    fn random_batch(rng: &mut Rng, n: usize, mut pick: impl FnMut(&mut Rng) -> [f64; 6]) -> Batch {
        let u = |rng: &mut Rng, lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let mut bt = Batch {
            n,
            ..Batch::default()
        };
        for t in 0..LANES {
            let [ra, rb, ma, mb, ia, ib] = pick(rng);
            let angle = u(rng, 0.0, std::f64::consts::TAU);
            let dist = (ra + rb) * u(rng, 0.99, 1.0);
            (bt.dx[t], bt.dy[t]) = (dist * angle.cos(), dist * angle.sin());
            bt.dist2[t] = bt.dx[t] * bt.dx[t] + bt.dy[t] * bt.dy[t];
            (bt.dvx[t], bt.dvy[t]) = (u(rng, -0.3, 0.3), u(rng, -0.3, 0.3));
            (bt.ra[t], bt.rb[t], bt.ma[t], bt.mb[t]) = (ra, rb, ma, mb);
            (bt.ia[t], bt.ib[t]) = (ia, ib);
            let l = &mut bt.law;
            (l.omega_i[t], l.omega_j[t]) = (u(rng, -30.0, 30.0), u(rng, -30.0, 30.0));
            let c = PairCoefficients {
                e_star: 1e8,
                g_star: 4e7,
                restitution: 0.5,
                beta: -0.2,
                friction: 0.5,
                rolling_friction: 0.1,
            };
            l.set_coefficients(t, &c);
            let h = ContactHistory {
                tangential: u(rng, -1e-6, 1e-6),
                rolling: u(rng, -1e-6, 1e-6),
                touching: true,
            };
            l.set_history(t, &h);
        }
        bt
    }

    /// The bits of what lane `t` gives the particles.
    fn lane_bits(b: &Batch, t: usize) -> [u64; 8] {
        let f = b.law.forces(t);
        let h = b.law.history(t);
        [
            b.fx[t],
            b.fy[t],
            f.torque_i,
            f.torque_j,
            f.force_n,
            f.force_t,
            h.tangential,
            h.rolling,
        ]
        .map(f64::to_bits)
    }

    #[test]
    fn the_dispatched_pair_kernel_gives_the_bits_of_the_baseline_copy() {
        let mut rng = Rng::new(5);
        for rolling in [RollingLaw::Cdt, RollingLaw::Epsd { damping: 0.3 }] {
            for n in [1, 7, LANES] {
                let mut bt = random_batch(&mut rng, n, |rng| {
                    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
                    [
                        1.5e-3,
                        u(1.4e-3, 1.6e-3),
                        u(3e-5, 4e-5),
                        u(3e-5, 4e-5),
                        u(2e-11, 3e-11),
                        u(2e-11, 3e-11),
                    ]
                });
                let mut baseline = bt.clone();
                pair_lanes(&model(rolling), 1e-6, &mut bt);
                pair_lanes_body(&model(rolling), 1e-6, &mut baseline);
                for t in 0..n {
                    assert_eq!(
                        lane_bits(&bt, t),
                        lane_bits(&baseline, t),
                        "lane {t} of {n}, {rolling:?}"
                    );
                }
                // The batch's largest overlap ratio is that of its touching lanes only.
                let want = (0..n)
                    .map(|t| bt.law.overlap[t] / bt.ra[t].min(bt.rb[t]))
                    .fold(0.0, f64::max);
                assert_eq!(bt.ratio[0], want);
                assert_eq!(baseline.ratio[0], want);
            }
        }
    }

    #[test]
    fn the_alike_path_gives_the_bits_of_the_general_one() {
        let (r, m, i) = (1.5e-3, 3.5e-5, 3.15e-11);
        let alike = Alike::of(&[r; 3], &[m; 3], &[i; 3]).expect("alike");
        assert_eq!(Alike::of(&[r, r * 1.01], &[m, m], &[i, i]), None);
        let mut rng = Rng::new(9);
        for rolling in [RollingLaw::Cdt, RollingLaw::Epsd { damping: 0.3 }] {
            let mut general = random_batch(&mut rng, 13, |_| [r, r, m, m, i, i]);
            let mut same = general.clone();
            same.alike = Some(alike);
            same.law.r_eff = [alike.r_eff; LANES];
            same.law.m_eff = [alike.m_eff; LANES];
            same.law.rolling_inertia = [alike.rolling_inertia; LANES];
            pair_lanes(&model(rolling), 1e-6, &mut general);
            pair_lanes(&model(rolling), 1e-6, &mut same);
            for t in 0..general.n {
                assert_eq!(
                    lane_bits(&general, t),
                    lane_bits(&same, t),
                    "lane {t}, {rolling:?}"
                );
            }
            assert_eq!(general.ratio[0].to_bits(), same.ratio[0].to_bits());
        }
    }
}

//! [`World`]: a run, and [`World::step`], which *is* the phase list: half
//! kick + drift → plate → neighbour rebuild (Verlet criterion) → pair, wall
//! and plate forces → half kick → watchdog.
//!
//! A world is its [`RunState`] (what a checkpoint saves), a [`StepReport`]
//! (what the last step produced), its output flags and a workspace of
//! buffers the steps reuse; only the state carries a run from one step to
//! the next.
//!
//! Determinism: on a team each member sums the contacts of its own
//! particles in the serial order ([`crate::sim::reduce`], docs/design.md
//! "Determinism"). The bytes are the same for any thread count.
//!
//! This module holds these parts and their small accessors; the rest of the
//! `impl World` is in `setup` (building a world, changing dt and damping),
//! `step` (the phase list and the first half kick on a team), `rebuild`
//! (the Verlet lists), `force_pass` (contacts, walls, bonds, damping and the
//! second half kick) and `watchdog` (the checks after a step).

mod force_pass;
mod rebuild;
mod setup;
mod step;
mod watchdog;

use super::bonds::{BondBreak, BondConstants, BondSet, BreakCriterion};
use super::force_inputs::Alike;
use super::neighbor_list::{ContactEvent, PairList, WallPairList};
use super::particles::Particles;
use super::partition::{Cross, Partition};
use super::team::Team;
use super::timestep::TimeStepLimits;
use crate::config::Scene;
use crate::geom::grid::CellGrid;
use nalgebra::Vector2;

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

/// A run: its [`RunState`], what the last step produced ([`StepReport`]),
/// which outputs to write (`OutputFlags`), the buffers a step reuses
/// (`Workspace`), and what is fixed when the world is built (bond
/// constants, skin, threads, options).
///
/// The state's fields read directly on a world (`world.p`, `world.time`):
/// `World` dereferences to its [`RunState`].
pub struct World {
    /// What a checkpoint saves.
    pub state: RunState,
    /// What the last step produced.
    pub last: StepReport,
    /// Bond constants (when the scene has a bond model).
    pub bond_constants: Option<BondConstants>,
    output: OutputFlags,
    scratch: Workspace,
    skin: f64,
    r_max: f64,
    team: Option<std::sync::Arc<Team>>,
    opts: WorldOptions,
    /// Positions the gravity work of the energy ledger is measured from.
    start_pos: Vec<Vector2<f64>>,
}

/// The state of a run: what [`RunState::checkpoint`] saves and
/// [`World::restore`] puts back, and the scene it belongs to.
pub struct RunState {
    /// The scene.
    pub scene: Scene,
    /// Particle columns.
    pub p: Particles,
    /// Particle pairs (their contact histories are state; their `out`
    /// columns are the last force evaluation's outputs).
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
    /// Intact bonds (None before t_BOND or without a bond model).
    pub bonds: Option<BondSet>,
    /// Energy ledger.
    pub ledger: EnergyLedger,
    /// Neighbour-list rebuilds so far.
    pub rebuilds: u64,
    /// Positions the neighbour list was built from.
    pub neighbor_ref: Vec<Vector2<f64>>,
    /// Plate position the neighbour list was built from.
    pub(crate) plate_ref: Vector2<f64>,
}

/// What the last step produced, beside the state it left.
#[derive(Debug, Default)]
pub struct StepReport {
    /// Contact events of the last step.
    pub events: Vec<ContactEvent>,
    /// Bonds that broke at the last step.
    pub bond_breaks: Vec<BondBreak>,
    /// Bonds created at the last step (0 except at t_BOND).
    pub bonds_created_now: usize,
    /// Largest overlap / smaller radius at the last step.
    pub max_overlap_ratio: f64,
    /// Kinetic energy after the last step, J.
    pub kinetic_energy: f64,
}

/// Which outputs a step writes beyond the state.
#[derive(Debug)]
struct OutputFlags {
    /// Where the steps' time goes, when asked for (`set_phase_timing`).
    timing: Option<crate::sim::PhaseTimes>,
    /// Write the contact outputs (`pairs.out`: what frames record) at every
    /// step, or only when asked for the next one.
    every_step: bool,
    requested: bool,
    /// The per-pair outputs describe the current state.
    fresh: bool,
}

impl Default for OutputFlags {
    fn default() -> Self {
        OutputFlags {
            timing: None,
            every_step: true,
            requested: false,
            fresh: false,
        }
    }
}

/// Buffers and caches a step reuses: none of it is state, and the results
/// do not depend on what it held before.
#[derive(Default)]
struct Workspace {
    grid: CellGrid,
    scratch_i: Vec<u32>,
    scratch_j: Vec<u32>,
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
    /// (particle count it was found for, what all particles share):
    /// particles never change size, mass or material, so this is found once.
    shared: Option<(usize, Shared)>,
}

impl std::ops::Deref for World {
    type Target = RunState;
    fn deref(&self) -> &RunState {
        &self.state
    }
}

impl std::ops::DerefMut for World {
    fn deref_mut(&mut self) -> &mut RunState {
        &mut self.state
    }
}

/// What all particles share, if anything: the pair kernel's fast paths.
#[derive(Debug, Clone, Copy)]
struct Shared {
    alike: Option<Alike>,
    /// The one material of every particle.
    material: Option<u16>,
}

impl World {
    /// Total energy stored in the bonds, J (0 without bonds).
    pub fn bond_energy(&self) -> f64 {
        match (&self.state.bonds, &self.bond_constants) {
            (Some(b), Some(c)) => b.energy(c),
            _ => 0.0,
        }
    }

    /// Plate position the neighbour list was built from.
    pub fn plate_reference(&self) -> Vector2<f64> {
        self.state.plate_ref
    }

    /// Positions the gravity work of the energy ledger is measured from.
    pub(crate) fn reset_start_positions(&mut self) {
        self.start_pos.clone_from(&self.state.p.pos);
    }

    /// Restart the energy ledger from the current state (after editing velocities or positions by hand).
    pub fn reset_energy_ledger(&mut self) {
        self.last.kinetic_energy = self.state.p.kinetic_energy();
        self.state.ledger = EnergyLedger {
            kinetic0: self.last.kinetic_energy,
            plate_work: 0.0,
            stored0: self.contact_energy() + self.bond_energy(),
            budget: 0.0,
        };
        self.start_pos.clone_from(&self.state.p.pos);
    }

    /// Time step, s.
    pub fn dt(&self) -> f64 {
        self.state.limits.dt
    }

    /// Number of threads used by the force loops.
    pub fn threads(&self) -> usize {
        self.team.as_ref().map(|t| t.size()).unwrap_or(1)
    }

    /// Box of the plate at its current position: (x0, x1, y0, y1).
    pub fn plate_box(&self) -> Option<(f64, f64, f64, f64)> {
        let (pl, st) = (self.state.scene.plate.as_ref()?, self.state.plate.as_ref()?);
        let c = st.bottom_center;
        Some((
            c.x - 0.5 * pl.width,
            c.x + 0.5 * pl.width,
            c.y,
            c.y + pl.height,
        ))
    }

    /// Time the parts of each step from now on (`on`, starting from zero),
    /// or stop. Results do not depend on it.
    pub fn set_phase_timing(&mut self, on: bool) {
        self.output.timing = on.then(crate::sim::PhaseTimes::default);
    }

    /// Where the steps' time went since [`World::set_phase_timing`].
    pub fn phase_times(&self) -> Option<&crate::sim::PhaseTimes> {
        self.output.timing.as_ref()
    }

    /// Write the per-contact outputs (`pairs.out`, `wall_pairs.out`: what
    /// frames record) at every step (the default), or, with false, only at
    /// the steps asked for by [`World::request_contact_outputs`]: a run that
    /// records a frame every few hundred steps does not pay for the rest.
    pub fn set_contact_outputs_every_step(&mut self, every: bool) {
        self.output.every_step = every;
    }

    /// Write the per-contact outputs at the next step.
    pub fn request_contact_outputs(&mut self) {
        self.output.requested = true;
    }

    /// True when the per-pair outputs describe the current state (written at
    /// the last force evaluation). Wall and plate outputs are always written.
    pub fn contact_outputs_fresh(&self) -> bool {
        self.output.fresh
    }

    /// Overlap of pair slot k at the current positions, m (0 = not touching):
    /// the same arithmetic as the force pass.
    pub fn pair_overlap(&self, k: usize) -> f64 {
        let (a, b) = (
            self.state.pairs.i[k] as usize,
            self.state.pairs.j[k] as usize,
        );
        let rs = self.state.p.radius[a] + self.state.p.radius[b];
        let dist2 = (self.state.p.pos[b] - self.state.p.pos[a]).norm_squared();
        if dist2 >= rs * rs {
            0.0
        } else {
            rs - dist2.sqrt()
        }
    }

    /// Particle pairs touching after the last step.
    pub fn touching_pairs(&self) -> usize {
        self.state.pairs.hist.iter().filter(|h| h.touching).count()
    }
}

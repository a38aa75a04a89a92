//! Building a world (particles, lists, the first force evaluation, the
//! bonds at t_BOND) and the time-step limits of a restored one.

use super::{
    EnergyLedger, OutputFlags, PlateState, RunState, StepReport, Workspace, World, WorldOptions,
};
use crate::config::Scene;
use crate::record::pb;
use crate::sim::bonds::{critical_step, BondConstants, BondSet};
use crate::sim::error::SimError;
use crate::sim::neighbor_list::{PairList, WallPairList};
use crate::sim::particles::Particles;
use crate::sim::team::Team;
use crate::sim::timestep::{self, LimitInputs, LoggedLimits, TimeStepLimits};
use nalgebra::Vector2;

impl World {
    /// Build a world at t = 0 from a scene.
    pub fn new(scene: Scene, opts: WorldOptions) -> Result<World, SimError> {
        let mut w = World::new_unbonded(scene, opts)?;
        if w.state
            .scene
            .bonds
            .map(|b| b.t_bond <= 0.0)
            .unwrap_or(false)
        {
            w.create_bonds()?;
            w.compute_forces();
            w.last.events.clear();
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
        let bond_constants = scene.bonds.as_ref().map(BondConstants::new);
        let mut w = World {
            start_pos: p.pos.clone(),
            state: RunState {
                neighbor_ref: p.pos.clone(),
                p,
                pairs: PairList::default(),
                wall_pairs: WallPairList::default(),
                plate,
                step: 0,
                time: 0.0,
                limits,
                bonds: None,
                ledger: EnergyLedger::default(),
                rebuilds: 0,
                plate_ref: Vector2::zeros(),
                scene,
            },
            last: StepReport::default(),
            bond_constants,
            output: OutputFlags::default(),
            scratch: Workspace::default(),
            skin,
            r_max,
            team,
            opts,
        };
        w.rebuild_neighbors();
        w.compute_forces();
        w.last.events.clear();
        w.last.kinetic_energy = w.state.p.kinetic_energy();
        w.state.ledger.kinetic0 = w.last.kinetic_energy;
        w.state.ledger.stored0 = w.contact_energy();
        Ok(w)
    }

    /// Move the plate to `bottom_center` and let it follow its velocity on [t_start, t_stop).
    pub fn place_plate(&mut self, bottom_center: Vector2<f64>, t_start: f64, t_stop: f64) {
        if let (Some(pl), Some(st)) = (self.state.scene.plate.as_mut(), self.state.plate.as_mut()) {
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
        let (Some(params), Some(consts)) = (self.state.scene.bonds, self.bond_constants) else {
            return Ok(());
        };
        let margin = (params.contact_radius_ratio - 1.0) * 2.0 * self.r_max;
        let candidates = crate::geom::grid::all_pairs_within(
            &self.state.p.pos,
            &self.state.p.radius,
            margin,
            self.r_max,
        );
        let set = BondSet::create(
            &self.state.p.pos,
            &self.state.p.radius,
            &candidates,
            params.contact_radius_ratio,
        );
        let dt_bond = critical_step(
            &set,
            &consts,
            &self.state.p.pos,
            &self.state.p.radius,
            &self.state.p.mass,
            &self.state.p.inertia,
        );
        self.state.limits = timestep::choose(&self.state.scene, dt_bond, self.opts.force_dt)?;
        self.last.bonds_created_now = set.len();
        self.state.bonds = Some(set);
        Ok(())
    }

    /// The bond graph's stability limit for the current bonds and positions
    /// (infinite without bonds).
    pub fn bond_limit(&self) -> f64 {
        match (&self.state.bonds, &self.bond_constants) {
            (Some(b), Some(c)) => {
                let p = &self.state.p;
                critical_step(b, c, &p.pos, &p.radius, &p.mass, &p.inertia)
            }
            _ => f64::INFINITY,
        }
    }

    /// The limits of a world restored from `c`, computed from its own scene
    /// and restored bonds. A checkpoint of a scene with the same limit inputs
    /// ([`LimitInputs`]) is this run going on: it keeps the step it logged,
    /// so a resumed run is bit-identical to one that never stopped, and that
    /// step must be stable for the restored state. Any other scene (a
    /// condition, damping or step applied to a packing) takes its own limits;
    /// the checkpoint's serve only as the check.
    pub(crate) fn restored_limits(&self, c: &pb::Checkpoint) -> Result<TimeStepLimits, SimError> {
        let fresh = timestep::choose(&self.state.scene, self.bond_limit(), true)?;
        let own_scene = crate::config::parse_toml(&c.scene_toml, "checkpoint scene")
            .ok()
            .and_then(|raw| Scene::resolve(raw).ok());
        let continues = c.dt > 0.0
            && own_scene
                .is_some_and(|own| LimitInputs::of(&own) == LimitInputs::of(&self.state.scene));
        let limits = if continues {
            fresh.continued(LoggedLimits {
                dt: c.dt,
                rayleigh: c.dt_rayleigh,
                bond: c.dt_bond,
                critical: c.dt_critical,
            })
        } else {
            fresh
        };
        if !self.opts.force_dt {
            // The step taken against the limits of the state it now steps.
            TimeStepLimits {
                dt: limits.dt,
                ..fresh
            }
            .check()?;
        }
        Ok(limits)
    }
}

//! Building a world (particles, lists, the first force evaluation, the
//! bonds at t_BOND) and changing its time step and damping on the way.

use super::{EnergyLedger, PlateState, World, WorldOptions};
use crate::config::Scene;
use crate::geom::grid::CellGrid;
use crate::sim::bonds::{critical_step, BondConstants, BondSet};
use crate::sim::neighbor_list::{PairList, WallPairList};
use crate::sim::particles::Particles;
use crate::sim::partition::Partition;
use crate::sim::team::Team;
use crate::sim::timestep::{self, TimeStepLimits};
use crate::sim::SimError;
use nalgebra::Vector2;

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
}

//! A world as the log's `/dem/scene` message: the scene's resolved values,
//! the time-step limits and the per-particle constants, written once per run
//! (and rebuilt by `slope-topo recover` from a checkpoint). Beside
//! [`super::snapshot`], which writes the checkpoints.

use super::World;
use crate::record::{pb, CODE_VERSION, SCHEMA_VERSION};

/// The `/dem/scene` message of a world whose run ends at `end_time_s` with
/// frames every `frame_interval_s`.
pub fn scene_message(w: &World, end_time_s: f64, frame_interval_s: f64) -> pb::Scene {
    let s = &w.state.scene;
    let logged = w.state.limits.logged();
    pb::Scene {
        schema_version: SCHEMA_VERSION,
        code_version: CODE_VERSION.to_string(),
        name: s.name.clone(),
        scene_toml: s.to_toml(),
        seed: s.run.seed,
        dt: logged.dt,
        dt_rayleigh: logged.rayleigh,
        dt_bond: logged.bond,
        dt_critical: logged.critical,
        gravity_x: s.gravity[0],
        gravity_y: s.gravity[1],
        duration: end_time_s,
        frame_interval: frame_interval_s,
        start_step: w.state.step,
        start_time: w.state.time,
        radius: w.state.p.radius.clone(),
        mass: w.state.p.mass.clone(),
        material: w.state.p.material.iter().map(|m| *m as u32).collect(),
        materials: s
            .materials
            .iter()
            .map(|m| pb::Material {
                name: m.name.clone(),
                density: m.density,
                youngs_modulus: m.youngs_modulus,
                poisson_ratio: m.poisson_ratio,
            })
            .collect(),
        walls: s
            .walls
            .iter()
            .map(|wl| pb::Wall {
                name: wl.name.clone(),
                x0: wl.from[0],
                y0: wl.from[1],
                x1: wl.to[0],
                y1: wl.to[1],
                material: wl.material as u32,
            })
            .collect(),
        plate: s.plate.as_ref().map(|p| pb::Plate {
            width: p.width,
            height: p.height,
            x_center0: p.bottom_center[0],
            y_bottom0: p.bottom_center[1],
            velocity_x: p.velocity[0],
            velocity_y: p.velocity[1],
            t_start: p.t_start,
            t_stop: p.t_stop,
            material: p.material as u32,
        }),
        regions: s
            .regions
            .iter()
            .map(|r| pb::Region {
                name: r.name.clone(),
                x_min: r.x[0],
                x_max: r.x[1],
                y_min: r.y[0],
                y_max: r.y[1],
            })
            .collect(),
        monitors: s
            .monitors
            .iter()
            .map(|m| pb::MonitorPoint {
                name: m.name.clone(),
                x: m.position[0],
                y: m.position[1],
                radius: m.radius,
            })
            .collect(),
        bonds: s.bonds.map(|b| pb::BondModel {
            normal_stiffness: b.normal_stiffness,
            shear_stiffness: b.shear_stiffness,
            normal_strength: b.normal_strength,
            shear_strength: b.shear_strength,
            bond_radius: b.bond_radius,
            contact_radius_ratio: b.contact_radius_ratio,
            t_bond: b.t_bond,
            damping_ratio: b.damping_ratio,
        }),
    }
}

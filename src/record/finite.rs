//! The last guard against NaN and infinity reaching the log: every float
//! field of a message is checked before it is written (and by `verify`).

use super::{pb, RecordError, Topic};

/// Checks float fields of one message, stopping at the first bad value.
struct Check {
    topic: Topic,
    step: u64,
    allow_inf: bool,
}

impl Check {
    fn bad(&self, v: f64) -> bool {
        if self.allow_inf {
            v.is_nan()
        } else {
            !v.is_finite()
        }
    }

    fn err(&self, field: &'static str, index: Option<usize>, value: f64) -> RecordError {
        RecordError::NonFinite {
            topic: self.topic,
            field,
            index,
            value,
            step: self.step,
        }
    }

    fn scalar(&self, field: &'static str, v: f64) -> Result<(), RecordError> {
        if self.bad(v) {
            return Err(self.err(field, None, v));
        }
        Ok(())
    }

    fn f32s(&self, field: &'static str, vs: &[f32]) -> Result<(), RecordError> {
        // The fast path is a branch-free reduction; the position is looked up only on failure.
        if vs.iter().all(|v| v.is_finite()) {
            return Ok(());
        }
        let i = vs.iter().position(|v| !v.is_finite()).unwrap_or(0);
        Err(self.err(field, Some(i), vs[i] as f64))
    }

    fn f64s(&self, field: &'static str, vs: &[f64]) -> Result<(), RecordError> {
        match vs.iter().position(|v| self.bad(*v)) {
            None => Ok(()),
            Some(i) => Err(self.err(field, Some(i), vs[i])),
        }
    }
}

/// Every float of a particle frame is finite.
pub fn particles(f: &pb::ParticleFrame) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Particles,
        step: f.step,
        allow_inf: false,
    };
    c.scalar("time", f.time)?;
    c.f32s("x", &f.x)?;
    c.f32s("y", &f.y)?;
    c.f32s("vx", &f.vx)?;
    c.f32s("vy", &f.vy)?;
    c.f32s("theta", &f.theta)?;
    c.f32s("omega", &f.omega)
}

/// Every float of a contact frame is finite.
pub fn contacts(f: &pb::ContactFrame) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Contacts,
        step: f.step,
        allow_inf: false,
    };
    c.scalar("time", f.time)?;
    c.f32s("force_n", &f.force_n)?;
    c.f32s("force_t", &f.force_t)?;
    c.f32s("overlap", &f.overlap)
}

/// Every float of a bond frame is finite.
pub fn bonds(f: &pb::BondFrame) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Bonds,
        step: f.step,
        allow_inf: false,
    };
    c.scalar("time", f.time)?;
    c.f32s("force_n", &f.force_n)?;
    c.f32s("force_t", &f.force_t)?;
    c.f32s("moment", &f.moment)?;
    c.f32s("tensile_ratio", &f.tensile_ratio)?;
    c.f32s("shear_ratio", &f.shear_ratio)
}

/// Every float of a plate frame is finite.
pub fn plate(f: &pb::PlateFrame) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Plate,
        step: f.step,
        allow_inf: false,
    };
    c.scalar("time", f.time)?;
    c.scalar("x_center", f.x_center)?;
    c.scalar("y_bottom", f.y_bottom)?;
    c.scalar("velocity_x", f.velocity_x)?;
    c.scalar("velocity_y", f.velocity_y)?;
    c.scalar("force_x", f.force_x)?;
    c.scalar("force_y", f.force_y)?;
    c.scalar("displacement", f.displacement)
}

/// Every float of the frame statistics is finite.
pub fn stats(f: &pb::FrameStats) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Stats,
        step: f.step,
        allow_inf: false,
    };
    c.scalar("time", f.time)?;
    c.scalar("kinetic_energy", f.kinetic_energy)?;
    c.scalar("max_overlap_ratio", f.max_overlap_ratio)?;
    c.scalar("mean_force_n", f.mean_force_n)?;
    c.f64s("monitor_vx", &f.monitor_vx)?;
    c.f64s("monitor_vy", &f.monitor_vy)?;
    for (k, m) in f.monitors.iter().enumerate() {
        for (field, v) in [("monitors.vx", m.vx), ("monitors.vy", m.vy)] {
            if let Some(v) = v.filter(|v| c.bad(*v)) {
                return Err(c.err(field, Some(k), v));
            }
        }
    }
    c.scalar("steps_per_second", f.steps_per_second)
}

/// Every float of an event is finite.
pub fn event(e: &pb::Event) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Events,
        step: e.step,
        allow_inf: false,
    };
    c.scalar("time", e.time)?;
    c.scalar("x", e.x)?;
    c.scalar("y", e.y)?;
    c.scalar("tensile_stress", e.tensile_stress)?;
    c.scalar("shear_stress", e.shear_stress)?;
    c.scalar("force_n", e.force_n)
}

/// Every float of a checkpoint is finite.
pub fn checkpoint(k: &pb::Checkpoint) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Checkpoint,
        step: k.step,
        allow_inf: false,
    };
    c.scalar("time", k.time)?;
    for (name, v) in [
        ("x", &k.x),
        ("y", &k.y),
        ("vx", &k.vx),
        ("vy", &k.vy),
        ("theta", &k.theta),
        ("omega", &k.omega),
        ("force_x", &k.force_x),
        ("force_y", &k.force_y),
        ("torque", &k.torque),
        ("neighbor_ref_x", &k.neighbor_ref_x),
        ("neighbor_ref_y", &k.neighbor_ref_y),
        ("hist_tangential", &k.hist_tangential),
        ("hist_rolling", &k.hist_rolling),
        ("bond_force_n", &k.bond_force_n),
        ("bond_force_t", &k.bond_force_t),
        ("bond_moment", &k.bond_moment),
    ] {
        c.f64s(name, v)?;
    }
    c.scalar("plate_x", k.plate_x)?;
    c.scalar("plate_y", k.plate_y)?;
    c.scalar("plate_displacement", k.plate_displacement)?;
    c.scalar("energy_in", k.energy_in)
}

/// No float of the scene is NaN. Infinity is allowed: a rigid material has
/// `youngs_modulus = inf`.
pub fn scene(s: &pb::Scene) -> Result<(), RecordError> {
    let c = Check {
        topic: Topic::Scene,
        step: s.start_step,
        allow_inf: true,
    };
    for (name, v) in [
        ("dt", s.dt),
        ("dt_rayleigh", s.dt_rayleigh),
        ("dt_bond", s.dt_bond),
        ("dt_critical", s.dt_critical),
        ("gravity_x", s.gravity_x),
        ("gravity_y", s.gravity_y),
        ("duration", s.duration),
        ("frame_interval", s.frame_interval),
        ("start_time", s.start_time),
    ] {
        c.scalar(name, v)?;
    }
    c.f64s("radius", &s.radius)?;
    c.f64s("mass", &s.mass)?;
    for m in &s.materials {
        c.scalar("materials.density", m.density)?;
        c.scalar("materials.youngs_modulus", m.youngs_modulus)?;
        c.scalar("materials.poisson_ratio", m.poisson_ratio)?;
    }
    for w in &s.walls {
        for v in [w.x0, w.y0, w.x1, w.y1] {
            c.scalar("walls", v)?;
        }
    }
    if let Some(p) = &s.plate {
        for v in [
            p.width,
            p.height,
            p.x_center0,
            p.y_bottom0,
            p.velocity_x,
            p.velocity_y,
            p.t_start,
            p.t_stop,
        ] {
            c.scalar("plate", v)?;
        }
    }
    for r in &s.regions {
        for v in [r.x_min, r.x_max, r.y_min, r.y_max] {
            c.scalar("regions", v)?;
        }
    }
    for m in &s.monitors {
        for v in [m.x, m.y, m.radius] {
            c.scalar("monitors", v)?;
        }
    }
    if let Some(b) = &s.bonds {
        for v in [
            b.normal_stiffness,
            b.shear_stiffness,
            b.normal_strength,
            b.shear_strength,
            b.bond_radius,
            b.contact_radius_ratio,
            b.t_bond,
        ] {
            c.scalar("bonds", v)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nan_is_named_with_field_and_index() {
        let f = pb::ParticleFrame {
            step: 7,
            x: vec![0.0, 1.0],
            vx: vec![0.0, f32::NAN],
            ..Default::default()
        };
        let e = particles(&f).unwrap_err();
        match &e {
            RecordError::NonFinite {
                topic,
                field,
                index,
                step,
                ..
            } => {
                assert_eq!(
                    (*topic, *field, *index, *step),
                    (Topic::Particles, "vx", Some(1), 7)
                );
            }
            other => panic!("{other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("vx[1]") && msg.contains("step 7") && msg.contains("NaN"),
            "{msg}"
        );
    }

    #[test]
    fn scene_allows_rigid_walls_but_not_nan() {
        let mut s = pb::Scene::default();
        s.materials.push(pb::Material {
            youngs_modulus: f64::INFINITY,
            ..Default::default()
        });
        scene(&s).unwrap();
        s.dt = f64::NAN;
        assert!(scene(&s).is_err());
        let p = pb::PlateFrame {
            force_y: f64::INFINITY,
            ..Default::default()
        };
        assert!(plate(&p).is_err());
    }
}

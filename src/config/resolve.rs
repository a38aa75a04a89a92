//! Validation and resolution of a [`RawScene`] into a [`Scene`]: names become
//! indices, generators become particles (`config::generate`), per-pair
//! coefficients are mixed once.

use super::check::{
    check_finite2, check_initial_overlaps, check_nonneg, check_particles_caught, check_pos,
    check_unit,
};
use super::generate::add_group;
use super::model::*;
use super::raw::{
    CoulombBasis, RawBonds, RawContact, RawDamping, RawMaterial, RawMonitor, RawNormal,
    RawParticles, RawPlate, RawRegion, RawRolling, RawRun, RawScene, RawTangential, RawWall,
};
use super::ConfigError;
use crate::geom::rng::Rng;

/// Looks up a material's index by name; `key` names the field in errors.
type MatId<'a> = dyn Fn(&str, &str) -> Result<u16, ConfigError> + 'a;

impl Scene {
    /// Validate and resolve, section by section in the file's order.
    pub fn resolve(raw: RawScene) -> Result<Scene, ConfigError> {
        check_finite2("gravity", raw.gravity)?;
        let run = resolve_run(&raw.run)?;
        let materials = resolve_materials(&raw.materials)?;
        let mat_id = |key: &str, name: &str| -> Result<u16, ConfigError> {
            materials
                .iter()
                .position(|m| m.name == name)
                .map(|i| i as u16)
                .ok_or_else(|| {
                    let known: Vec<_> = materials.iter().map(|m| m.name.as_str()).collect();
                    ConfigError::invalid(
                        key,
                        format!("\"{name}\""),
                        format!("unknown material; known: {known:?}"),
                    )
                })
        };
        let model = resolve_model(&raw.contact)?;
        let pairs = resolve_pairs(&raw, &materials, &mat_id)?;
        let particles = resolve_particles(&raw.particles, run.seed, &materials, &mat_id)?;
        let walls = resolve_walls(&raw.walls, &mat_id)?;
        check_particles_caught(&particles, &walls, raw.gravity)?;
        let plate = raw
            .plate
            .as_ref()
            .map(|p| resolve_plate(p, &mat_id))
            .transpose()?;
        let bonds = raw.bonds.as_ref().map(resolve_bonds).transpose()?;
        let regions = resolve_regions(&raw.regions)?;
        let monitors = resolve_monitors(&raw.monitors)?;
        let scene = Scene {
            name: raw.name.clone(),
            gravity: raw.gravity,
            run,
            materials,
            model,
            pairs,
            particles,
            walls,
            plate,
            bonds,
            regions,
            monitors,
            raw,
        };
        check_initial_overlaps(&scene)?;
        Ok(scene)
    }
}

/// Every particle group, generated in order from one stream seeded by `seed`;
/// a particle's material must be deformable.
fn resolve_particles(
    groups: &[RawParticles],
    seed: u64,
    materials: &[Material],
    mat_id: &MatId,
) -> Result<ParticleSpec, ConfigError> {
    let mut particles = ParticleSpec::default();
    let mut rng = Rng::new(seed);
    for (g, group) in groups.iter().enumerate() {
        add_group(&mut particles, group, g, mat_id, &mut rng)?;
    }
    for (k, m) in particles.material.iter().enumerate() {
        if materials[*m as usize].youngs_modulus.is_infinite() {
            return Err(ConfigError::invalid(
                format!("particle {k}.material"),
                format!("\"{}\"", materials[*m as usize].name),
                "a particle material must have a finite Young's modulus (inf is for walls)",
            ));
        }
    }
    Ok(particles)
}

fn resolve_walls(raw: &[RawWall], mat_id: &MatId) -> Result<Vec<Wall>, ConfigError> {
    let mut walls = Vec::new();
    for (w, rw) in raw.iter().enumerate() {
        let key = format!("walls[{w}]");
        check_finite2(&format!("{key}.from"), rw.from)?;
        check_finite2(&format!("{key}.to"), rw.to)?;
        if rw.from == rw.to {
            return Err(ConfigError::invalid(
                format!("{key}.to"),
                format!("{:?}", rw.to),
                "must differ from `from` (a wall is a segment)",
            ));
        }
        walls.push(Wall {
            name: if rw.name.is_empty() {
                format!("wall{w}")
            } else {
                rw.name.clone()
            },
            from: rw.from,
            to: rw.to,
            material: mat_id(&format!("{key}.material"), &rw.material)?,
        });
    }
    Ok(walls)
}

fn resolve_plate(p: &RawPlate, mat_id: &MatId) -> Result<Plate, ConfigError> {
    check_pos("plate.width", p.width, "m")?;
    check_pos("plate.height", p.height, "m")?;
    check_finite2("plate.bottom_center", p.bottom_center)?;
    check_finite2("plate.velocity", p.velocity)?;
    check_nonneg("plate.t_start", p.t_start, "s")?;
    if !(p.t_stop.is_finite() && p.t_stop >= p.t_start) {
        return Err(ConfigError::invalid(
            "plate.t_stop",
            p.t_stop,
            "must be finite and ≥ plate.t_start (s)",
        ));
    }
    Ok(Plate {
        material: mat_id("plate.material", &p.material)?,
        width: p.width,
        height: p.height,
        bottom_center: p.bottom_center,
        velocity: p.velocity,
        t_start: p.t_start,
        t_stop: p.t_stop,
    })
}

fn resolve_bonds(b: &RawBonds) -> Result<BondParams, ConfigError> {
    check_pos("bonds.normal_stiffness", b.normal_stiffness, "N/m^3")?;
    check_pos("bonds.shear_stiffness", b.shear_stiffness, "N/m^3")?;
    check_pos("bonds.normal_strength", b.normal_strength, "Pa")?;
    check_pos("bonds.shear_strength", b.shear_strength, "Pa")?;
    check_pos("bonds.bond_radius", b.bond_radius, "m")?;
    check_nonneg("bonds.t_bond", b.t_bond, "s")?;
    if !(b.contact_radius_ratio.is_finite() && b.contact_radius_ratio >= 1.0) {
        return Err(ConfigError::invalid(
            "bonds.contact_radius_ratio",
            b.contact_radius_ratio,
            "must be ≥ 1 (bonding distance / (r_i + r_j))",
        ));
    }
    if !(b.damping_ratio.is_finite() && (0.0..1.0).contains(&b.damping_ratio)) {
        return Err(ConfigError::invalid(
            "bonds.damping_ratio",
            b.damping_ratio,
            "must be in [0, 1) (fraction of critical damping; 0 = none, as in EDEM)",
        ));
    }
    Ok(*b)
}

fn resolve_regions(raw: &[RawRegion]) -> Result<Vec<Region>, ConfigError> {
    let mut regions = Vec::new();
    for (k, r) in raw.iter().enumerate() {
        if !(r.x[0] < r.x[1] && r.y[0] < r.y[1] && r.x.iter().chain(&r.y).all(|v| v.is_finite())) {
            return Err(ConfigError::invalid(
                format!("regions[{k}]"),
                format!("x = {:?}, y = {:?}", r.x, r.y),
                "needs finite [min, max] with min < max",
            ));
        }
        if regions.iter().any(|q: &Region| q.name == r.name) {
            return Err(ConfigError::invalid(
                format!("regions[{k}].name"),
                &r.name,
                "region names must be unique",
            ));
        }
        regions.push(Region {
            name: r.name.clone(),
            x: r.x,
            y: r.y,
        });
    }
    Ok(regions)
}

fn resolve_monitors(raw: &[RawMonitor]) -> Result<Vec<Monitor>, ConfigError> {
    let mut monitors = Vec::new();
    for (k, m) in raw.iter().enumerate() {
        check_finite2(&format!("monitors[{k}].position"), m.position)?;
        check_pos(&format!("monitors[{k}].radius"), m.radius, "m")?;
        monitors.push(Monitor {
            name: m.name.clone(),
            position: m.position,
            radius: m.radius,
        });
    }
    Ok(monitors)
}

fn resolve_run(r: &RawRun) -> Result<RunSettings, ConfigError> {
    check_pos("run.duration", r.duration, "s")?;
    let time_step = match (r.dt, r.dt_fraction) {
        (Some(_), Some(_)) => {
            return Err(ConfigError::invalid(
                "run.dt",
                "(both dt and dt_fraction given)",
                "give either `dt` (s) or `dt_fraction` (of the critical step), not both",
            ))
        }
        (Some(dt), None) => {
            check_pos("run.dt", dt, "s")?;
            TimeStep::Absolute(dt)
        }
        (None, Some(f)) => {
            check_pos("run.dt_fraction", f, "fraction of the critical step")?;
            TimeStep::Fraction(f)
        }
        (None, None) => TimeStep::Fraction(0.2),
    };
    check_nonneg("run.frame_interval", r.frame_interval, "s")?;
    check_pos(
        "run.skin_fraction",
        r.skin_fraction,
        "fraction of the largest diameter",
    )?;
    check_pos(
        "run.overlap_limit",
        r.overlap_limit,
        "fraction of the radius",
    )?;
    check_nonneg(
        "run.initial_overlap_limit",
        r.initial_overlap_limit,
        "fraction of the radius",
    )?;
    if !(r.local_damping.is_finite() && (0.0..1.0).contains(&r.local_damping)) {
        return Err(ConfigError::invalid(
            "run.local_damping",
            r.local_damping,
            "must be in [0, 1) (Cundall's alpha; 0 = none, PFC uses 0.7)",
        ));
    }
    Ok(RunSettings {
        duration: r.duration,
        time_step,
        seed: r.seed,
        frame_interval: r.frame_interval,
        skin_fraction: r.skin_fraction,
        overlap_limit: r.overlap_limit,
        local_damping: r.local_damping,
    })
}

impl RawScene {
    /// The scene's materials resolved (moduli completed, checked), without
    /// resolving the rest of the scene.
    pub fn resolved_materials(&self) -> Result<Vec<Material>, ConfigError> {
        resolve_materials(&self.materials)
    }
}

fn resolve_materials(raw: &[RawMaterial]) -> Result<Vec<Material>, ConfigError> {
    let mut out: Vec<Material> = Vec::new();
    for (k, m) in raw.iter().enumerate() {
        let key = format!("material[{k}]");
        if out.iter().any(|o| o.name == m.name) {
            return Err(ConfigError::invalid(
                format!("{key}.name"),
                &m.name,
                "material names must be unique",
            ));
        }
        check_pos(&format!("{key}.density"), m.density, "kg/m^3")?;
        let nu = m.poisson_ratio;
        if !(0.0..0.5).contains(&nu) {
            return Err(ConfigError::invalid(
                format!("{key}.poisson_ratio"),
                nu,
                "must lie in [0, 0.5)",
            ));
        }
        let (e, g) = match (m.youngs_modulus, m.shear_modulus) {
            (Some(e), None) => (e, e / (2.0 * (1.0 + nu))),
            (None, Some(g)) => (2.0 * g * (1.0 + nu), g),
            _ => {
                return Err(ConfigError::invalid(
                    key.to_string(),
                    &m.name,
                    "give exactly one of `youngs_modulus` or `shear_modulus` (Pa)",
                ))
            }
        };
        if e <= 0.0 || e.is_nan() {
            return Err(ConfigError::invalid(
                format!("{key}.youngs_modulus"),
                e,
                "must be > 0 (Pa); `inf` makes a rigid wall",
            ));
        }
        out.push(Material {
            name: m.name.clone(),
            density: m.density,
            youngs_modulus: e,
            shear_modulus: g,
            poisson_ratio: nu,
        });
    }
    Ok(out)
}

fn resolve_model(c: &RawContact) -> Result<ContactModel, ConfigError> {
    let normal = match c.normal {
        RawNormal::Hertz => NormalLaw::Hertz,
        RawNormal::Hooke { stiffness } => {
            check_pos("contact.normal.stiffness", stiffness, "N/m")?;
            NormalLaw::Hooke { stiffness }
        }
    };
    let damping = match c.damping {
        RawDamping::None => false,
        RawDamping::Tsuji { restitution } => {
            check_unit("contact.damping.restitution", restitution)?;
            true
        }
    };
    let (tangential, coulomb) = match c.tangential {
        RawTangential::None => (false, CoulombBasis::Elastic),
        RawTangential::Mindlin { friction, coulomb } => {
            check_nonneg("contact.tangential.friction", friction, "")?;
            (true, coulomb)
        }
    };
    let rolling = match c.rolling {
        RawRolling::None => RollingLaw::None,
        RawRolling::Cdt { friction } => {
            check_nonneg("contact.rolling.friction", friction, "")?;
            RollingLaw::Cdt
        }
        RawRolling::Epsd { friction, damping } => {
            check_nonneg("contact.rolling.friction", friction, "")?;
            check_nonneg("contact.rolling.damping", damping, "")?;
            RollingLaw::Epsd { damping }
        }
    };
    Ok(ContactModel {
        normal,
        damping,
        tangential,
        coulomb,
        rolling,
    })
}

fn resolve_pairs(
    raw: &RawScene,
    materials: &[Material],
    mat_id: &MatId,
) -> Result<PairTable, ConfigError> {
    let e_def = match raw.contact.damping {
        RawDamping::None => 1.0,
        RawDamping::Tsuji { restitution } => restitution,
    };
    let mu_def = match raw.contact.tangential {
        RawTangential::None => 0.0,
        RawTangential::Mindlin { friction, .. } => friction,
    };
    let mur_def = match raw.contact.rolling {
        RawRolling::None => 0.0,
        RawRolling::Cdt { friction } | RawRolling::Epsd { friction, .. } => friction,
    };
    let n = materials.len();
    let mut entries = Vec::with_capacity(n * n);
    for a in 0..n {
        for b in 0..n {
            let (ma, mb) = (&materials[a], &materials[b]);
            // Rigid walls (E = inf) contribute nothing to the compliances.
            let gcomp = |m: &Material| {
                if m.shear_modulus.is_infinite() {
                    0.0
                } else {
                    (2.0 - m.poisson_ratio) / m.shear_modulus
                }
            };
            let e_star = ma.e_star_with(mb);
            let g_star = 1.0 / (gcomp(ma) + gcomp(mb));
            entries.push(PairCoefficients {
                e_star,
                g_star,
                restitution: e_def,
                beta: damping_beta(e_def),
                friction: mu_def,
                rolling_friction: mur_def,
            });
        }
    }
    for (k, it) in raw.interactions.iter().enumerate() {
        let key = format!("interaction[{k}]");
        let a = mat_id(&format!("{key}.materials[0]"), &it.materials[0])? as usize;
        let b = mat_id(&format!("{key}.materials[1]"), &it.materials[1])? as usize;
        if let Some(e) = it.restitution {
            check_unit(&format!("{key}.restitution"), e)?;
        }
        if let Some(f) = it.friction {
            check_nonneg(&format!("{key}.friction"), f, "")?;
        }
        if let Some(f) = it.rolling_friction {
            check_nonneg(&format!("{key}.rolling_friction"), f, "")?;
        }
        for (x, y) in [(a, b), (b, a)] {
            let p = &mut entries[x * n + y];
            if let Some(e) = it.restitution {
                p.restitution = e;
                p.beta = damping_beta(e);
            }
            if let Some(f) = it.friction {
                p.friction = f;
            }
            if let Some(f) = it.rolling_friction {
                p.rolling_friction = f;
            }
        }
    }
    if materials.iter().all(|m| m.youngs_modulus.is_infinite()) && !materials.is_empty() {
        return Err(ConfigError::invalid(
            "material",
            "all rigid",
            "at least one material needs a finite Young's modulus",
        ));
    }
    Ok(PairTable { n, entries })
}

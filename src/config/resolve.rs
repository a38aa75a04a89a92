//! Validation and resolution of a [`RawScene`] into a [`Scene`]: names become
//! indices, generators become particles, per-pair coefficients are mixed once.

use super::raw::*;
use super::ConfigError;
use crate::geom::rng::Rng;

/// A resolved material.
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    /// Name.
    pub name: String,
    /// kg/m^3
    pub density: f64,
    /// Pa (infinite = rigid).
    pub youngs_modulus: f64,
    /// Pa
    pub shear_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
}

/// Normal elastic law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum NormalLaw {
    /// Hertz, `F = 4/3 E* sqrt(R*) delta^1.5`.
    Hertz,
    /// Linear spring, N/m.
    Hooke {
        /// N/m
        stiffness: f64,
    },
}

/// Rolling resistance law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RollingLaw {
    /// No rolling resistance.
    None,
    /// EDEM type A (constant directional torque).
    Cdt,
    /// Type C elastic-plastic spring-dashpot.
    Epsd {
        /// Viscous damping ratio of the rolling dashpot.
        damping: f64,
    },
}

/// The contact model: which slots are active. Inactive slots cost nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactModel {
    /// Normal law.
    pub normal: NormalLaw,
    /// Damping on (restitution form).
    pub damping: bool,
    /// Mindlin tangential spring on.
    pub tangential: bool,
    /// Normal force of the Coulomb cap.
    pub coulomb: CoulombBasis,
    /// Rolling law.
    pub rolling: RollingLaw,
}

/// Coefficients of one material pair, mixed once at resolution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairCoefficients {
    /// Effective Young's modulus E*, Pa.
    pub e_star: f64,
    /// Effective shear modulus G*, Pa.
    pub g_star: f64,
    /// Restitution.
    pub restitution: f64,
    /// Damping ratio beta = ln e / sqrt(ln^2 e + pi^2) (≤ 0).
    pub beta: f64,
    /// Sliding friction coefficient.
    pub friction: f64,
    /// Rolling friction coefficient.
    pub rolling_friction: f64,
}

/// Symmetric table of [`PairCoefficients`], indexed by material ids.
#[derive(Debug, Clone, PartialEq)]
pub struct PairTable {
    n: usize,
    entries: Vec<PairCoefficients>,
}

impl PairTable {
    /// Coefficients of materials a and b.
    #[inline]
    pub fn get(&self, a: u16, b: u16) -> &PairCoefficients {
        &self.entries[a as usize * self.n + b as usize]
    }
}

/// Damping ratio of the restitution form.
pub fn damping_beta(restitution: f64) -> f64 {
    if restitution <= 0.0 {
        return -1.0;
    }
    if restitution >= 1.0 {
        return 0.0;
    }
    let l = restitution.ln();
    l / (l * l + std::f64::consts::PI * std::f64::consts::PI).sqrt()
}

/// Resolved particles as columns, index = particle id.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParticleSpec {
    /// Centres, m.
    pub position: Vec<[f64; 2]>,
    /// m/s
    pub velocity: Vec<[f64; 2]>,
    /// rad/s
    pub omega: Vec<f64>,
    /// m
    pub radius: Vec<f64>,
    /// Material id.
    pub material: Vec<u16>,
}

impl ParticleSpec {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radius.len()
    }
    /// True when there are none.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }
}

/// A fixed wall segment.
#[derive(Debug, Clone, PartialEq)]
pub struct Wall {
    /// Name.
    pub name: String,
    /// m
    pub from: [f64; 2],
    /// m
    pub to: [f64; 2],
    /// Material id.
    pub material: u16,
}

/// The loading plate.
#[derive(Debug, Clone, PartialEq)]
pub struct Plate {
    /// Material id.
    pub material: u16,
    /// m
    pub width: f64,
    /// m
    pub height: f64,
    /// Bottom-centre at t = 0, m.
    pub bottom_center: [f64; 2],
    /// m/s
    pub velocity: [f64; 2],
    /// s
    pub t_start: f64,
    /// s
    pub t_stop: f64,
}

impl Plate {
    /// Velocity at time t (moves on [t_start, t_stop)).
    pub fn velocity_at(&self, t: f64) -> [f64; 2] {
        if t >= self.t_start && t < self.t_stop {
            self.velocity
        } else {
            [0.0, 0.0]
        }
    }
}

/// Bonded-particle model parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BondParams {
    /// Sn, N/m^3
    pub normal_stiffness: f64,
    /// St, N/m^3
    pub shear_stiffness: f64,
    /// sigma_c, Pa
    pub normal_strength: f64,
    /// tau_c, Pa
    pub shear_strength: f64,
    /// R_B, m
    pub bond_radius: f64,
    /// Bonding distance / (r_i + r_j).
    pub contact_radius_ratio: f64,
    /// s
    pub t_bond: f64,
    /// Bond dashpot as a fraction of critical damping (0 = EDEM, none).
    pub damping_ratio: f64,
}

impl BondParams {
    /// Cross-section area A = pi R_B^2.
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.bond_radius.powi(2)
    }
    /// Polar moment J = pi R_B^4 / 2.
    pub fn polar_moment(&self) -> f64 {
        0.5 * std::f64::consts::PI * self.bond_radius.powi(4)
    }
}

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// Absolute, s.
    Absolute(f64),
    /// Fraction of the critical step.
    Fraction(f64),
}

/// Run settings.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// s
    pub duration: f64,
    /// Time step choice.
    pub time_step: TimeStep,
    /// Generator seed.
    pub seed: u64,
    /// s between frames (0 = every step).
    pub frame_interval: f64,
    /// Skin as a fraction of the largest diameter.
    pub skin_fraction: f64,
    /// Watchdog overlap limit, fraction of the smaller radius.
    pub overlap_limit: f64,
    /// Cundall local damping alpha (0 = none).
    pub local_damping: f64,
}

/// A named axis-aligned region, m.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// Name.
    pub name: String,
    /// [min, max]
    pub x: [f64; 2],
    /// [min, max]
    pub y: [f64; 2],
}

/// A monitoring point.
#[derive(Debug, Clone, PartialEq)]
pub struct Monitor {
    /// Name.
    pub name: String,
    /// m
    pub position: [f64; 2],
    /// m
    pub radius: f64,
}

/// A resolved, validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The scene as parsed (recorded as TOML in the log).
    pub raw: RawScene,
    /// Name.
    pub name: String,
    /// m/s^2
    pub gravity: [f64; 2],
    /// Run settings.
    pub run: RunSettings,
    /// Materials.
    pub materials: Vec<Material>,
    /// Active slots.
    pub model: ContactModel,
    /// Mixed coefficients.
    pub pairs: PairTable,
    /// Particles.
    pub particles: ParticleSpec,
    /// Walls.
    pub walls: Vec<Wall>,
    /// Plate.
    pub plate: Option<Plate>,
    /// Bonds.
    pub bonds: Option<BondParams>,
    /// Regions.
    pub regions: Vec<Region>,
    /// Monitors.
    pub monitors: Vec<Monitor>,
}

/// Whether a wall lies ahead of a disc of radius `r` at `p` moving along the
/// unit direction `d`: some part of the wall within `r` of the line through
/// `p` along `d`, not behind the disc.
fn wall_ahead(p: [f64; 2], r: f64, d: [f64; 2], w: &Wall) -> bool {
    let n = [-d[1], d[0]];
    let rel = |q: [f64; 2]| [q[0] - p[0], q[1] - p[1]];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let (a, b) = (rel(w.from), rel(w.to));
    let (ua, ub) = (dot(a, n), dot(b, n));
    let (sa, sb) = (dot(a, d), dot(b, d));
    // The part of the segment (t in [0, 1]) with |u| <= r.
    let du = ub - ua;
    let (lo, hi) = if du.abs() < 1e-300 {
        if ua.abs() > r {
            return false;
        }
        (0.0, 1.0)
    } else {
        let (t1, t2) = ((-r - ua) / du, (r - ua) / du);
        (t1.min(t2).max(0.0), t1.max(t2).min(1.0))
    };
    lo <= hi && (sa + lo * (sb - sa)).max(sa + hi * (sb - sa)) >= -r
}

/// With gravity and walls, every particle must have a wall ahead of it
/// along gravity: one that has none falls past every wall for ever.
fn check_particles_caught(
    particles: &ParticleSpec,
    walls: &[Wall],
    gravity: [f64; 2],
) -> Result<(), ConfigError> {
    let g = gravity[0].hypot(gravity[1]);
    if walls.is_empty() || g == 0.0 {
        return Ok(());
    }
    let d = [gravity[0] / g, gravity[1] / g];
    let lost: Vec<usize> = (0..particles.position.len())
        .filter(|&k| {
            let (p, r) = (particles.position[k], particles.radius[k]);
            !walls.iter().any(|w| wall_ahead(p, r, d, w))
        })
        .collect();
    let Some(&first) = lost.first() else {
        return Ok(());
    };
    let p = particles.position[first];
    Err(ConfigError::invalid(
        "particles",
        format!("{} of {} particles", lost.len(), particles.position.len()),
        format!(
            "no wall lies below them along gravity, so they would fall past every wall (the first at x = {:.2} mm, y = {:.2} mm); move them inside the walls or extend a wall under them",
            p[0] * 1e3,
            p[1] * 1e3
        ),
    ))
}

fn check_pos(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            v,
            format!("must be a finite number > 0 ({unit})"),
        ))
    }
}

fn check_nonneg(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            v,
            format!("must be a finite number ≥ 0 ({unit})"),
        ))
    }
}

fn check_finite2(key: &str, v: [f64; 2]) -> Result<(), ConfigError> {
    if v[0].is_finite() && v[1].is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            format!("[{}, {}]", v[0], v[1]),
            "both components must be finite",
        ))
    }
}

fn check_unit(key: &str, v: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::invalid(key, v, "must lie in [0, 1]"))
    }
}

impl Scene {
    /// Validate and resolve.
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

        let mut particles = ParticleSpec::default();
        let mut rng = Rng::new(run.seed);
        for (g, group) in raw.particles.iter().enumerate() {
            add_group(&mut particles, group, g, &mat_id, &mut rng)?;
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
        let mut walls = Vec::new();
        for (w, rw) in raw.walls.iter().enumerate() {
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
        check_particles_caught(&particles, &walls, raw.gravity)?;
        let plate = match &raw.plate {
            None => None,
            Some(p) => {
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
                Some(Plate {
                    material: mat_id("plate.material", &p.material)?,
                    width: p.width,
                    height: p.height,
                    bottom_center: p.bottom_center,
                    velocity: p.velocity,
                    t_start: p.t_start,
                    t_stop: p.t_stop,
                })
            }
        };
        let bonds = match &raw.bonds {
            None => None,
            Some(b) => {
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
                Some(BondParams {
                    normal_stiffness: b.normal_stiffness,
                    shear_stiffness: b.shear_stiffness,
                    normal_strength: b.normal_strength,
                    shear_strength: b.shear_strength,
                    bond_radius: b.bond_radius,
                    contact_radius_ratio: b.contact_radius_ratio,
                    t_bond: b.t_bond,
                    damping_ratio: b.damping_ratio,
                })
            }
        };
        let mut regions = Vec::new();
        for (k, r) in raw.regions.iter().enumerate() {
            if !(r.x[0] < r.x[1]
                && r.y[0] < r.y[1]
                && r.x.iter().chain(&r.y).all(|v| v.is_finite()))
            {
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
        let mut monitors = Vec::new();
        for (k, m) in raw.monitors.iter().enumerate() {
            check_finite2(&format!("monitors[{k}].position"), m.position)?;
            check_pos(&format!("monitors[{k}].radius"), m.radius, "m")?;
            monitors.push(Monitor {
                name: m.name.clone(),
                position: m.position,
                radius: m.radius,
            });
        }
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

    /// The resolved scene as TOML (what the log records).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.raw).unwrap_or_default()
    }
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
    mat_id: &dyn Fn(&str, &str) -> Result<u16, ConfigError>,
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
            let comp = |m: &Material| {
                if m.youngs_modulus.is_infinite() {
                    0.0
                } else {
                    (1.0 - m.poisson_ratio.powi(2)) / m.youngs_modulus
                }
            };
            let gcomp = |m: &Material| {
                if m.shear_modulus.is_infinite() {
                    0.0
                } else {
                    (2.0 - m.poisson_ratio) / m.shear_modulus
                }
            };
            let e_star = 1.0 / (comp(ma) + comp(mb));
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

/// Most particles a scene may hold: 100 times the largest benchmark scene
/// (100 000). A larger count in a scene file is a typo, and generating it
/// would exhaust memory before any error could be shown.
pub const MAX_PARTICLES: usize = 10_000_000;

fn check_count(
    key: String,
    value: String,
    n: Option<usize>,
    before: usize,
) -> Result<(), ConfigError> {
    match n.and_then(|n| n.checked_add(before)) {
        Some(total) if total <= MAX_PARTICLES => Ok(()),
        _ => Err(ConfigError::invalid(
            key,
            value,
            format!("a scene holds at most {MAX_PARTICLES} particles ({before} in the groups before this one)"),
        )),
    }
}

fn add_group(
    out: &mut ParticleSpec,
    group: &RawParticles,
    g: usize,
    mat_id: &dyn Fn(&str, &str) -> Result<u16, ConfigError>,
    rng: &mut Rng,
) -> Result<(), ConfigError> {
    let key = format!("particles[{g}]");
    match group {
        RawParticles::List {
            material,
            radius,
            radii,
            positions,
            velocities,
            omegas,
        } => {
            let m = mat_id(&format!("{key}.material"), material)?;
            let n = positions.len();
            let rs: Vec<f64> = match (radius, radii) {
                (Some(r), None) => vec![*r; n],
                (None, Some(rs)) if rs.len() == n => rs.clone(),
                (None, Some(rs)) => {
                    return Err(ConfigError::invalid(
                        format!("{key}.radii"),
                        format!("{} values", rs.len()),
                        format!("needs one radius per position ({n})"),
                    ))
                }
                _ => {
                    return Err(ConfigError::invalid(
                        key.to_string(),
                        "radius",
                        "give exactly one of `radius` or `radii` (m)",
                    ))
                }
            };
            for (k, r) in rs.iter().enumerate() {
                check_pos(&format!("{key}.radius[{k}]"), *r, "m")?;
            }
            for (k, p) in positions.iter().enumerate() {
                check_finite2(&format!("{key}.positions[{k}]"), *p)?;
            }
            let vs = match velocities {
                None => vec![[0.0; 2]; n],
                Some(v) if v.len() == n => v.clone(),
                Some(v) => {
                    return Err(ConfigError::invalid(
                        format!("{key}.velocities"),
                        format!("{} values", v.len()),
                        format!("needs one per position ({n})"),
                    ))
                }
            };
            for (k, v) in vs.iter().enumerate() {
                check_finite2(&format!("{key}.velocities[{k}]"), *v)?;
            }
            let ws = match omegas {
                None => vec![0.0; n],
                Some(w) if w.len() == n => w.clone(),
                Some(w) => {
                    return Err(ConfigError::invalid(
                        format!("{key}.omegas"),
                        format!("{} values", w.len()),
                        format!("needs one per position ({n})"),
                    ))
                }
            };
            for (k, w) in ws.iter().enumerate() {
                if !w.is_finite() {
                    return Err(ConfigError::invalid(
                        format!("{key}.omegas[{k}]"),
                        w,
                        "must be finite (rad/s)",
                    ));
                }
            }
            for k in 0..n {
                out.position.push(positions[k]);
                out.velocity.push(vs[k]);
                out.omega.push(ws[k]);
                out.radius.push(rs[k]);
                out.material.push(m);
            }
        }
        RawParticles::HexLattice {
            material,
            radius,
            spacing,
            origin,
            columns,
            rows,
        } => {
            let m = mat_id(&format!("{key}.material"), material)?;
            check_count(
                format!("{key}.columns x rows"),
                format!("{columns} x {rows}"),
                columns.checked_mul(*rows),
                out.len(),
            )?;
            check_pos(&format!("{key}.radius"), *radius, "m")?;
            check_pos(&format!("{key}.spacing"), *spacing, "m")?;
            check_finite2(&format!("{key}.origin"), *origin)?;
            let dy = spacing * 3f64.sqrt() / 2.0;
            for row in 0..*rows {
                let x0 = origin[0] + if row % 2 == 1 { 0.5 * spacing } else { 0.0 };
                for col in 0..*columns {
                    out.position
                        .push([x0 + col as f64 * spacing, origin[1] + row as f64 * dy]);
                    out.velocity.push([0.0; 2]);
                    out.omega.push(0.0);
                    out.radius.push(*radius);
                    out.material.push(m);
                }
            }
        }
        RawParticles::RandomFill {
            material,
            radius,
            radius_max,
            region,
            count,
        } => {
            let m = mat_id(&format!("{key}.material"), material)?;
            check_count(
                format!("{key}.count"),
                count.to_string(),
                Some(*count),
                out.len(),
            )?;
            check_pos(&format!("{key}.radius"), *radius, "m")?;
            let rmax = radius_max.unwrap_or(*radius);
            if !(rmax.is_finite() && rmax >= *radius) {
                return Err(ConfigError::invalid(
                    format!("{key}.radius_max"),
                    rmax,
                    "must be ≥ radius (m)",
                ));
            }
            let [x0, y0, x1, y1] = *region;
            if !(region.iter().all(|v| v.is_finite())
                && x1 - x0 > 2.0 * rmax
                && y1 - y0 > 2.0 * rmax)
            {
                return Err(ConfigError::invalid(
                    format!("{key}.region"),
                    format!("{region:?}"),
                    "needs [x_min, y_min, x_max, y_max] larger than one particle",
                ));
            }
            random_fill(out, m, *radius, rmax, *region, *count, rng)
                .map_err(|placed| ConfigError::invalid(format!("{key}.count"), count, format!("only {placed} particles fit in the region by random placement; enlarge `region` or lower `count`")))?;
        }
    }
    Ok(())
}

/// Random sequential addition on a grid; `Err(placed)` when it cannot fit all.
fn random_fill(
    out: &mut ParticleSpec,
    m: u16,
    rmin: f64,
    rmax: f64,
    region: [f64; 4],
    count: usize,
    rng: &mut Rng,
) -> Result<(), usize> {
    let [x0, y0, x1, y1] = region;
    // Cells of at least one diameter (the 3 x 3 scan needs that), and no more
    // cells than ~4 per particle: a huge region would not fit in memory.
    let mut cell = 2.0 * rmax;
    let max_cells = (4 * count).max(16) as f64;
    while ((x1 - x0) / cell).ceil() * ((y1 - y0) / cell).ceil() > max_cells {
        cell *= 2.0;
    }
    let nx = ((x1 - x0) / cell).ceil().max(1.0) as usize;
    let ny = ((y1 - y0) / cell).ceil().max(1.0) as usize;
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
    let start = out.len();
    let mut placed = 0;
    let max_tries = 1000 * count.max(1);
    let mut tries = 0;
    while placed < count {
        tries += 1;
        if tries > max_tries {
            return Err(placed);
        }
        let r = if rmax > rmin {
            rmin + (rmax - rmin) * rng.uniform()
        } else {
            rmin
        };
        let x = x0 + r + (x1 - x0 - 2.0 * r) * rng.uniform();
        let y = y0 + r + (y1 - y0 - 2.0 * r) * rng.uniform();
        let cx = (((x - x0) / cell) as usize).min(nx - 1);
        let cy = (((y - y0) / cell) as usize).min(ny - 1);
        let mut ok = true;
        'scan: for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for &k in &grid[gy * nx + gx] {
                    let p = out.position[k];
                    let d2 = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                    if d2 < (r + out.radius[k]).powi(2) {
                        ok = false;
                        break 'scan;
                    }
                }
            }
        }
        if ok {
            grid[cy * nx + cx].push(out.len());
            out.position.push([x, y]);
            out.velocity.push([0.0; 2]);
            out.omega.push(0.0);
            out.radius.push(r);
            out.material.push(m);
            placed += 1;
        }
    }
    let _ = start;
    Ok(())
}

/// Refuse particles placed overlapping each other or a wall by more than the allowed fraction.
fn check_initial_overlaps(scene: &Scene) -> Result<(), ConfigError> {
    let p = &scene.particles;
    let limit = scene.raw.run.initial_overlap_limit;
    if p.is_empty() {
        return Ok(());
    }
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let pos: Vec<nalgebra::Vector2<f64>> = p
        .position
        .iter()
        .map(|q| nalgebra::Vector2::new(q[0], q[1]))
        .collect();
    let pairs = crate::geom::grid::all_pairs_within(&pos, &p.radius, 0.0, rmax);
    for (i, j) in pairs {
        let (a, b) = (p.position[i as usize], p.position[j as usize]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
        let overlap = ri + rj - d;
        if overlap > limit * ri.min(rj) {
            return Err(ConfigError::invalid(
                format!("particles {i} and {j}"),
                format!("overlap {:.3e} m ({:.1} % of the smaller radius) at [{:.6}, {:.6}] and [{:.6}, {:.6}]", overlap, 100.0 * overlap / ri.min(rj), a[0], a[1], b[0], b[1]),
                format!("particles may start overlapping by at most {:.1} % of the smaller radius (run.initial_overlap_limit); move them apart", 100.0 * limit),
            ));
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        for k in 0..p.len() {
            let (d, _) = crate::geom::segment::segment_distance(p.position[k], wall.from, wall.to);
            let overlap = p.radius[k] - d;
            if overlap > limit * p.radius[k] {
                return Err(ConfigError::invalid(
                    format!("particle {k} and wall {w} ({})", wall.name),
                    format!("overlap {:.3e} m at [{:.6}, {:.6}]", overlap, p.position[k][0], p.position[k][1]),
                    format!("particles may start overlapping a wall by at most {:.1} % of the radius; move the particle or the wall", 100.0 * limit),
                ));
            }
        }
    }
    Ok(())
}

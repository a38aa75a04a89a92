//! The resolved scene: the validated SI model the engine runs ([`Scene`] and
//! its parts), built from a [`RawScene`] by `config::resolve`.

use super::raw::{CoulombBasis, RawScene};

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

impl Material {
    /// Hertz compliance `(1 − ν²) / E`, 1/Pa; 0 for a rigid body (E = ∞).
    pub fn hertz_compliance(&self) -> f64 {
        if self.youngs_modulus.is_infinite() {
            0.0
        } else {
            (1.0 - self.poisson_ratio.powi(2)) / self.youngs_modulus
        }
    }

    /// The effective modulus E* of a contact with `other`, Pa:
    /// `1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂`, the E* of the Hertz law in
    /// `sim::contact::kernels`. The engine's pair table and every E* outside
    /// the engine come from here.
    pub fn e_star_with(&self, other: &Material) -> f64 {
        1.0 / (self.hertz_compliance() + other.hertz_compliance())
    }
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
    pub(super) n: usize,
    pub(super) entries: Vec<PairCoefficients>,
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

/// Bonded-particle model parameters: the scene file's `[bonds]` as written,
/// once `Scene::resolve` has checked them (they need no conversion).
pub type BondParams = super::raw::RawBonds;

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

impl Scene {
    /// The resolved scene as TOML (what the log records).
    pub fn to_toml(&self) -> String {
        toml::to_string(&self.raw).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::Material;

    fn material(youngs_modulus: f64, poisson_ratio: f64) -> Material {
        Material {
            name: "m".into(),
            density: 2600.0,
            youngs_modulus,
            shear_modulus: youngs_modulus / (2.0 * (1.0 + poisson_ratio)),
            poisson_ratio,
        }
    }

    #[test]
    fn e_star_mixes_compliances_and_a_rigid_body_adds_none() {
        let (e, nu) = (1.0e8, 0.3);
        let soil = material(e, nu);
        let rigid = material(f64::INFINITY, 0.25);
        let same = soil.e_star_with(&soil);
        assert!((same / (e / (2.0 * (1.0 - nu * nu))) - 1.0).abs() < 1e-15);
        let wall = soil.e_star_with(&rigid);
        assert!((wall / (e / (1.0 - nu * nu)) - 1.0).abs() < 1e-15);
        let other = material(3.0e8, 0.2);
        let mixed = 1.0 / ((1.0 - nu * nu) / e + (1.0 - 0.04) / 3.0e8);
        assert!((soil.e_star_with(&other) / mixed - 1.0).abs() < 1e-15);
        assert_eq!(soil.e_star_with(&other), other.e_star_with(&soil));
    }
}

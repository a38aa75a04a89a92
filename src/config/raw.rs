//! The serde mirror of a scene file. Every table rejects unknown keys, so a
//! typo is an error that names the key. Values are SI (m, s, kg, Pa).

use serde::{Deserialize, Serialize};

/// A scene file as written by the user.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Scene name, recorded in the log.
    #[serde(default = "default_name")]
    pub name: String,
    /// Gravity vector, m/s^2.
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 2],
    /// Run settings.
    #[serde(default)]
    pub run: RawRun,
    /// Materials, referenced by name.
    #[serde(default, rename = "material")]
    pub materials: Vec<RawMaterial>,
    /// The contact model, as slots.
    #[serde(default)]
    pub contact: RawContact,
    /// Per material pair overrides of the slot coefficients.
    #[serde(default, rename = "interaction")]
    pub interactions: Vec<RawInteraction>,
    /// Particle groups.
    #[serde(default)]
    pub particles: Vec<RawParticles>,
    /// Fixed line-segment walls.
    #[serde(default)]
    pub walls: Vec<RawWall>,
    /// The kinematic loading plate.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plate: Option<RawPlate>,
    /// Bonded-particle model (none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bonds: Option<RawBonds>,
    /// Named regions (analysis windows such as `slope-top`).
    #[serde(default)]
    pub regions: Vec<RawRegion>,
    /// Monitoring points.
    #[serde(default)]
    pub monitors: Vec<RawMonitor>,
}

fn default_name() -> String {
    "scene".into()
}
fn default_gravity() -> [f64; 2] {
    [0.0, -9.81]
}

/// Run settings.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawRun {
    /// Simulated time, s.
    #[serde(default = "default_duration")]
    pub duration: f64,
    /// Absolute time step, s (exclusive with `dt_fraction`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// Time step as a fraction of the critical step (default 0.2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_fraction: Option<f64>,
    /// Seed of the generators (random fills).
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Simulated time between recorded frames, s (0 = every step).
    #[serde(default = "default_frame_interval")]
    pub frame_interval: f64,
    /// Verlet skin as a fraction of the largest particle diameter.
    #[serde(default = "default_skin")]
    pub skin_fraction: f64,
    /// Watchdog: the largest overlap allowed, as a fraction of the smaller radius.
    #[serde(default = "default_overlap_limit")]
    pub overlap_limit: f64,
    /// Overlap allowed between particles as placed, as a fraction of the smaller radius.
    #[serde(default = "default_initial_overlap")]
    pub initial_overlap_limit: f64,
    /// Cundall's local (non-viscous) damping coefficient alpha (0 = none, as in
    /// EDEM). A deviation from EDEM used by PFC's bonded-particle model; see
    /// `sim::local_damping`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub local_damping: f64,
}

fn default_duration() -> f64 {
    0.1
}
fn default_seed() -> u64 {
    1
}
fn default_frame_interval() -> f64 {
    1e-3
}
fn default_skin() -> f64 {
    0.1
}
fn default_overlap_limit() -> f64 {
    0.2
}
fn default_initial_overlap() -> f64 {
    0.01
}

impl Default for RawRun {
    fn default() -> Self {
        RawRun {
            duration: default_duration(),
            dt: None,
            dt_fraction: None,
            seed: default_seed(),
            frame_interval: default_frame_interval(),
            skin_fraction: default_skin(),
            overlap_limit: default_overlap_limit(),
            initial_overlap_limit: default_initial_overlap(),
            local_damping: 0.0,
        }
    }
}

/// A material. Give either `youngs_modulus` or `shear_modulus` (with `poisson_ratio`).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    /// Name used by particles and walls.
    pub name: String,
    /// kg/m^3 (walls: any positive value).
    pub density: f64,
    /// Pa; `inf` for a rigid wall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub youngs_modulus: Option<f64>,
    /// Pa (alternative to `youngs_modulus`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shear_modulus: Option<f64>,
    /// Poisson's ratio, 0 ≤ ν < 0.5.
    pub poisson_ratio: f64,
}

/// The contact model slots.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// Normal elastic law.
    #[serde(default)]
    pub normal: RawNormal,
    /// Normal and tangential damping.
    #[serde(default)]
    pub damping: RawDamping,
    /// Tangential law.
    #[serde(default)]
    pub tangential: RawTangential,
    /// Rolling resistance.
    #[serde(default)]
    pub rolling: RawRolling,
}

impl Default for RawContact {
    fn default() -> Self {
        RawContact {
            normal: RawNormal::Hertz,
            damping: RawDamping::default(),
            tangential: RawTangential::default(),
            rolling: RawRolling::None,
        }
    }
}

/// Normal law slot.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawNormal {
    /// Hertz from the materials' E and ν.
    #[default]
    Hertz,
    /// Linear spring of the given stiffness (N/m).
    Hooke {
        /// N/m
        stiffness: f64,
    },
}

/// Damping slot.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawDamping {
    /// No damping (elastic).
    None,
    /// EDEM / Tsuji restitution form, `2 sqrt(5/6) beta sqrt(S m*)`, unclamped.
    Tsuji {
        /// Coefficient of restitution, 0 ≤ e ≤ 1.
        restitution: f64,
    },
}

impl Default for RawDamping {
    fn default() -> Self {
        RawDamping::Tsuji { restitution: 0.5 }
    }
}

/// Tangential slot.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawTangential {
    /// No tangential force.
    None,
    /// Mindlin no-slip spring with history, Coulomb limit on the total normal force.
    Mindlin {
        /// Static friction coefficient.
        friction: f64,
        /// Which normal force caps the tangential force (default `elastic`).
        #[serde(default)]
        coulomb: CoulombBasis,
    },
}

/// The normal force of the Coulomb cap `|F_t| <= mu F`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq, Eq, Default)]
#[serde(rename_all = "snake_case")]
pub enum CoulombBasis {
    /// The elastic normal force (never attractive). The damping impulse of a
    /// whole contact integrates to zero, so the friction impulse in gross
    /// sliding is exactly mu times the normal impulse (rigid-body limit).
    #[default]
    Elastic,
    /// |total normal force| including damping (LIGGGHTS `tangential history`):
    /// the attractive tail of an unclamped damped contact adds friction.
    Total,
}

impl Default for RawTangential {
    fn default() -> Self {
        RawTangential::Mindlin {
            friction: 0.5,
            coulomb: CoulombBasis::Elastic,
        }
    }
}

/// Rolling slot.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq, Default)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawRolling {
    /// No rolling resistance.
    #[default]
    None,
    /// EDEM type A, constant directional torque `-mu_r F_n R omega_hat`.
    Cdt {
        /// Rolling friction coefficient.
        friction: f64,
    },
    /// Type C, elastic-plastic spring-dashpot (Ai et al. 2011).
    Epsd {
        /// Rolling friction coefficient.
        friction: f64,
        /// Viscous damping ratio of the rolling dashpot (Ai et al. use 0.3).
        #[serde(default = "default_rolling_damping")]
        damping: f64,
    },
}

fn default_rolling_damping() -> f64 {
    0.3
}

/// Coefficients for one pair of materials, overriding the slot defaults.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawInteraction {
    /// The two material names (order does not matter).
    pub materials: [String; 2],
    /// Restitution for this pair.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restitution: Option<f64>,
    /// Friction for this pair.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<f64>,
    /// Rolling friction for this pair.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rolling_friction: Option<f64>,
}

/// A group of particles.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawParticles {
    /// Explicit positions.
    List {
        /// Material name.
        material: String,
        /// Radius of every particle, m (or use `radii`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radius: Option<f64>,
        /// One radius per particle, m.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radii: Option<Vec<f64>>,
        /// Centres, m.
        positions: Vec<[f64; 2]>,
        /// Initial velocities, m/s (default zero).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocities: Option<Vec<[f64; 2]>>,
        /// Initial angular velocities about z, rad/s (default zero).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        omegas: Option<Vec<f64>>,
    },
    /// A hexagonal (triangular) lattice, rows along x.
    HexLattice {
        /// Material name.
        material: String,
        /// m
        radius: f64,
        /// Centre-to-centre spacing, m (≥ 2 radius).
        spacing: f64,
        /// Centre of the first particle, m.
        origin: [f64; 2],
        /// Particles per row.
        columns: usize,
        /// Rows.
        rows: usize,
    },
    /// Random sequential addition of non-overlapping discs in a box.
    RandomFill {
        /// Material name.
        material: String,
        /// Smallest radius, m.
        radius: f64,
        /// Largest radius, m (default = radius: monodisperse).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        radius_max: Option<f64>,
        /// Box [x_min, y_min, x_max, y_max] that holds the whole discs, m.
        region: [f64; 4],
        /// Number of particles.
        count: usize,
    },
}

/// A fixed wall segment.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawWall {
    /// Name.
    #[serde(default)]
    pub name: String,
    /// Start point, m.
    pub from: [f64; 2],
    /// End point, m.
    pub to: [f64; 2],
    /// Material name.
    pub material: String,
}

/// The plate: a kinematic rigid box moving at `velocity` on [t_start, t_stop), then holding.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawPlate {
    /// Material name.
    pub material: String,
    /// Width along x, m.
    pub width: f64,
    /// Height along y, m.
    pub height: f64,
    /// Centre of the bottom face at t = 0, m.
    pub bottom_center: [f64; 2],
    /// m/s
    pub velocity: [f64; 2],
    /// s
    #[serde(default)]
    pub t_start: f64,
    /// s
    pub t_stop: f64,
}

/// The bonded-particle model (EDEM "Hertz-Mindlin with bonding").
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawBonds {
    /// Sn, N/m^3.
    pub normal_stiffness: f64,
    /// St, N/m^3.
    pub shear_stiffness: f64,
    /// sigma_c, Pa.
    pub normal_strength: f64,
    /// tau_c, Pa.
    pub shear_strength: f64,
    /// R_B, m.
    pub bond_radius: f64,
    /// Bonding distance as a multiple of r_i + r_j.
    pub contact_radius_ratio: f64,
    /// Time the bonds form, s.
    pub t_bond: f64,
    /// Viscous damping of the bond springs as a fraction of critical (0 = none,
    /// as in EDEM). A deviation from EDEM; see `sim::bonds`.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub damping_ratio: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// An axis-aligned region, m.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawRegion {
    /// Name (e.g. `slope-top`).
    pub name: String,
    /// [x_min, x_max], m.
    pub x: [f64; 2],
    /// [y_min, y_max], m.
    pub y: [f64; 2],
}

/// A monitoring point.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RawMonitor {
    /// Name (e.g. `E`).
    pub name: String,
    /// m
    pub position: [f64; 2],
    /// Particles within this distance are averaged, m.
    pub radius: f64,
}

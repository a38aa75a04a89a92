//! The planar DEM engine: spheres in a quasi-2D slot (x, y, rotation about z),
//! contact laws as slots, fixed walls, a kinematic plate.
//!
//! Modules: [`particles`] (state columns), [`contact`] (force laws),
//! [`timestep`] (critical step), [`world`] (the state of a run and the
//! step), [`neighbor_list`] (the Verlet lists and contact events),
//! [`bonds`] (the bonded-particle model), [`team`] (the threads of a step),
//! [`reduce`] (deterministic per-particle sums on a team), [`lanes`]
//! (batches laid out for vector code, and the vector unit they run on),
//! [`phase_times`] (where a step's time goes, for the benchmark),
//! [`snapshot`]. The parts of the force pass are private: `force_inputs`
//! (what an evaluation reads), `pair_kernel` (particle pairs in batches),
//! `walls` (wall and plate contacts), `local_damping`, `integrate` (the
//! half kicks and the drift) and `partition` (how a team splits the pass).
//! The cell grid, the wall and plate geometry and the generators are in
//! [`crate::geom`].

pub mod bonds;
pub mod contact;
mod force_inputs;
mod integrate;
pub mod lanes;
mod local_damping;
pub mod neighbor_list;
mod pair_kernel;
pub mod particles;
mod partition;
pub mod phase_times;
pub mod reduce;
pub mod scene_message;
pub mod snapshot;
pub mod team;
pub mod timestep;
mod walls;
pub mod world;

pub use phase_times::PhaseTimes;
pub use timestep::{TimeStepLimits, UnstableTimeStep};
pub use world::{World, WorldOptions};

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The time step is above the stability limit.
    #[error(transparent)]
    TimeStep(#[from] UnstableTimeStep),
    /// A value became NaN or infinite.
    #[error("step {step} (t = {time:.6} s): particle {particle} has a non-finite position or velocity; the integration is unstable (dt = {dt:.3e} s, critical {critical:.3e} s): lower run.dt_fraction")]
    NonFinite {
        /// Step.
        step: u64,
        /// s
        time: f64,
        /// The first bad particle.
        particle: u32,
        /// s
        dt: f64,
        /// s
        critical: f64,
    },
    /// An overlap beyond the watchdog limit.
    #[error("step {step} (t = {time:.6} s): particle {particle} overlaps {partner} by {:.1} % of its radius (limit {:.1} %, run.overlap_limit); likely cause: {cause}", 100.0 * ratio, 100.0 * limit)]
    Overlap {
        /// Step.
        step: u64,
        /// s
        time: f64,
        /// Particle.
        particle: u32,
        /// Partner description.
        partner: String,
        /// overlap / radius
        ratio: f64,
        /// Allowed ratio.
        limit: f64,
        /// Likely cause and fix.
        cause: String,
    },
    /// Kinetic energy beyond what gravity and the plate put in.
    #[error("step {step} (t = {time:.6} s): kinetic energy {kinetic:.3e} J exceeds twice the energy put in ({budget:.3e} J): the integration is unstable at dt = {fraction:.3} of the critical step; lower run.dt_fraction")]
    EnergyRunaway {
        /// Step.
        step: u64,
        /// s
        time: f64,
        /// J
        kinetic: f64,
        /// J
        budget: f64,
        /// dt / critical
        fraction: f64,
    },
    /// Could not set up the run.
    #[error("{0}")]
    Setup(String),
}

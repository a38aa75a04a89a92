//! Why a run stopped: the errors of setting up and stepping a [`World`](super::World).

use super::timestep::UnstableTimeStep;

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

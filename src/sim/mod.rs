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
//! [`snapshot`]; [`SimError`] (why a run stopped) is in `error`. The parts
//! of the force pass are private: `force_inputs` (what an evaluation reads),
//! `pair_kernel` (particle pairs in batches), `walls` (wall and plate
//! contacts), `local_damping`, `integrate` (the half kicks and the drift)
//! and `partition` (how a team splits the pass).
//! The cell grid, the wall and plate geometry and the generators are in
//! [`crate::geom`].

pub mod bonds;
pub mod contact;
mod error;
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

pub use error::SimError;
pub use phase_times::PhaseTimes;
pub use timestep::{TimeStepLimits, UnstableTimeStep};
pub use world::{World, WorldOptions};

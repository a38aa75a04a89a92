//! Kinematics of a replayed run (`slope-topo kinematics`): what the paper's
//! §3 shows, computed from the log.
//!
//! - [`velocity`]: per-frame velocity fields and the y-velocity of a
//!   monitoring point (the paper's E) averaged over nearby particles, with its
//!   upward and downward peaks (Fig. 2, 3, 4).
//! - [`plate`]: the plate's force against its displacement.
//! - [`bonds`]: broken bonds over time, by mode, and where they broke.
//! - [`slip`]: the slip surface, its angle and the time it forms, or "no slip
//!   surface" (the paper's 63°/40°/31°/none at A/B/C/D).
//! - [`series`]: one pass over a log collecting all of the above.
//! - [`figures`]: the SVG figures; [`cli`]: the subcommand.

pub mod bonds;
pub mod cli;
mod error;
pub mod figures;
pub mod plate;
pub mod series;
pub mod slip;
pub mod velocity;

pub use error::KinematicsError;

//! Kinematics of a replayed run (`slope-topo kinematics`): what the paper's
//! §3 shows, computed from the log.
//!
//! - [`velocity`]: per-frame velocity fields, the mean over a monitor's
//!   fixed disc, and the upward and downward peaks of a series (Fig. 2, 3, 4).
//! - [`tagged`]: the monitoring point E on the grains in its disc at the
//!   start of loading (never empty; grains that leave the slope counted).
//! - [`formation`]: the mechanism at every frame, when the face slip forms,
//!   and the reading at the developed instant (the plate pushed 10 mm).
//! - [`plate`]: the plate's force against its displacement.
//! - [`bonds`]: broken bonds over time, by mode, and where they broke.
//! - [`mechanism`]: the failure mechanism from the displacement field (the
//!   paper's reading of its velocity contours): face slip, plateau side,
//!   punching or none, and the slip surface's angle (63°/40°/31°/none at A–D).
//! - [`boundary`]: where the mechanism's block leaves the slope (exit point,
//!   kind and depth), its traced surface and angles, the jump across it.
//! - [`reference`](mod@reference): the first frame as the reading needs it: grains, neighbours, profile.
//! - [`profile`]: the slope's free surface, plateau, face side, crest and toe.
//! - `synthetic_field` (feature `testkit`): fields with a known mechanism, to
//!   validate the reading (their boundary curves and known answers in
//!   `synthetic_shape`).
//! - [`slip`]: the second, separately labelled reading: a line through the
//!   broken bonds and separated pairs.
//! - [`series`]: one pass over a log collecting all of the above.
//! - [`pipeline`]: all of it for one log, into a directory.
//! - [`figures`]: the SVG figures (the subcommand's arguments are in `crate::cli::kinematics`).

pub mod bonds;
pub mod boundary;
mod error;
pub mod figures;
pub mod formation;
pub mod mechanism;
pub mod pipeline;
pub mod plate;
pub mod profile;
pub mod reference;
pub mod series;
pub mod slip;
#[cfg(any(test, feature = "testkit"))]
pub mod synthetic_field;
#[cfg(any(test, feature = "testkit"))]
mod synthetic_shape;
pub mod tagged;
pub mod velocity;

pub use error::KinematicsError;

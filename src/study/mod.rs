//! The paper's study (`slope-sim study paper`, issue 7): the plate at the
//! load positions A–D of Zhang et al. §3.3, each recorded from the same
//! packed slope, analysed, and gathered into one report.
//!
//! One concept per module:
//! - [`run`]: the orchestration (prepare or reuse a packed log, record every
//!   position, kinematics and analysis in-process, one progress bar).
//! - [`table`]: one row per position, with the paper's angles; CSV and Markdown.
//! - [`html`]: `index.html` with the table and every figure, linked relative
//!   to the study directory.
//! - [`figures`]: E's y-velocity at every position on one plot (Fig. 4).
//! - [`soil_rule`]: the `soil` condition's calibration (unloaded standing runs).
//! - [`cli`]: the subcommand's arguments.

pub mod cli;
mod error;
pub mod figures;
pub mod html;
pub mod run;
pub mod soil_rule;
pub mod table;

pub use error::{Cause, StudyError};

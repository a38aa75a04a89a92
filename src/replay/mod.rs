//! Replay: reading slope logs back.
//!
//! - [`Log`]: open a log (integrity checks and summary), read messages or joined [`Frame`]s by time window.
//! - [`mod@integrity`]: the section CRCs and per-chunk checks behind every open; `--allow-damaged`.
//! - [`mod@verify`]: a CRC-validated linear pass and index checks (`slope-topo verify`).
//! - [`mod@recover`]: rebuild a cut or damaged log from its intact chunks (`slope-topo recover`;
//!   a lost scene is rebuilt by the caller's [`SceneRebuild`]).
//! - [`window`]: the frames a `--window a..b` and `--every N` select.
//!
//! The `info`, `verify` and `recover` subcommands are in `crate::cli::replay`.

mod error;
pub mod integrity;
mod lengths;
mod log;
pub mod recover;
mod scan;
pub mod verify;
pub mod window;

pub use crate::record::Record;
pub use error::ReplayError;
pub use integrity::{allow_damaged, set_allow_damaged, DamagedPart};
pub use log::{Frame, Frames, Log, Messages, OpenOptions, TopicInfo, Window};
pub use recover::{recover, LostPart, RecoverReport, SceneRebuild, DAMAGE_METADATA};
pub use verify::{verify, VerifyReport};
pub use window::WindowSpec;

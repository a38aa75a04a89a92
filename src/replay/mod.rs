//! Replay: reading slope logs back.
//!
//! - [`Log`]: open a log (summary only), read messages or joined [`Frame`]s by time window.
//! - [`mod@verify`]: a CRC-validated linear pass and index checks (`slope-topo verify`).
//! - [`mod@recover`]: rebuild a truncated log from its complete chunks (`slope-topo recover`).
//! - [`window`]: the frames a `--window a..b` and `--every N` select.
//! - [`cli`]: the `info`, `verify` and `recover` subcommands.

pub mod cli;
mod error;
mod lengths;
mod log;
pub mod recover;
mod scan;
pub mod verify;
pub mod window;

pub use crate::record::Record;
pub use error::ReplayError;
pub use log::{Frame, Frames, Log, Messages, TopicInfo, Window};
pub use recover::{recover, RecoverReport};
pub use verify::{verify, VerifyReport};
pub use window::WindowSpec;

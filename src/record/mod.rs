//! Recording: the protobuf types of the log (`schemas/`) and the sinks the
//! simulation writes its frames and events to.
//!
//! - [`Topic`] / [`TopicSet`]: the topics of a slope log and a `--topics` selection.
//! - [`Sink`]: what the simulation calls; [`McapSink`] writes the MCAP log,
//!   [`MemorySink`] keeps the messages for tests.
//! - [`finite`]: the last guard against NaN/inf reaching the log.
//! - [`monitor`]: the monitoring points of `/dem/stats`, of any schema version.

pub mod bond_ratios;
pub mod bond_set;
mod error;
pub mod finite;
mod mcap_sink;
mod memory;
mod message;
pub mod monitor;
pub mod shuffle;
mod sink;
pub mod synthetic;
mod topic;

pub use error::RecordError;
pub use mcap_sink::{copy_write_options, McapOptions, McapSink};
pub use memory::MemorySink;
pub use message::{DecodeError, Record};
pub use sink::{RunOutcome, RunStatus, Sink};
pub use topic::{Topic, TopicParseError, TopicSet};

/// Generated protobuf types of `schemas/slope/v1/*.proto`.
#[allow(missing_docs, clippy::all)]
pub mod pb {
    include!(concat!(env!("OUT_DIR"), "/slope.v1.rs"));
}

/// The FileDescriptorSet of all slope schemas, embedded as each MCAP schema's data.
pub const SLOPE_FDS: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/slope_descriptor.bin"));

/// Version of the log contract written in `Scene.schema_version`. Readers refuse
/// logs with a newer version. Bump it when a change would mislead old readers
/// (a field changes meaning), not for added fields.
///
/// - 1: every bond frame lists its pairs; shuffled blocks have a fixed layout.
/// - 2: bond frames carry the pairs only in key frames ([`bond_set`]);
///   shuffled blocks name their fields (`shuffled_fields`); `theta` and
///   `overlap` are recorded only with `full_frames`.
/// - 3: `/dem/stats` holds the monitors in `monitors`, a count and a mean
///   that is absent for an empty disc ([`monitor`]); `monitor_vx`,
///   `monitor_vy` and `monitor_count` (0 for an empty disc) stay empty.
///
/// This build reads all three.
pub const SCHEMA_VERSION: u32 = 3;

/// Name of the MCAP metadata record holding the run status.
pub const RUN_METADATA: &str = "slope.run";

/// Version of this build of slope, as written in the logs.
pub const CODE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Simulated time in seconds → MCAP log time in ns (rounded to the nearest ns).
/// `None` for negative, non-finite or out-of-range times.
pub fn time_to_ns(time_s: f64) -> Option<u64> {
    let ns = (time_s * 1e9).round();
    (ns.is_finite() && ns >= 0.0 && ns < u64::MAX as f64).then_some(ns as u64)
}

/// MCAP log time in ns → seconds.
pub fn ns_to_time(ns: u64) -> f64 {
    ns as f64 * 1e-9
}

//! Replay: reading slope logs back.
pub use crate::record::Record;

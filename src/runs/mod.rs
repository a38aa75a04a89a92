//! Making logs: where a run starts, from a scene file, a preset or a log's
//! checkpoint, and what it changes in its scene ([`start`]); the one entry
//! point that records a run ([`recording`]); the recording loop that streams
//! a run into a log ([`record`]); the paper slope's preparation into a
//! packed log ([`prepare`]) and that log written ([`packed`]); and a damaged log's recovery with its scene
//! rebuilt from a checkpoint ([`mod@recover`]).

pub mod packed;
pub mod prepare;
pub mod record;
pub mod recording;
pub mod recover;
pub mod start;

pub use recover::recover;

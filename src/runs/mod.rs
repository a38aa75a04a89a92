//! Making logs: the recording loop that streams a run into a log
//! ([`record`]), and the paper slope's preparation into a packed log
//! ([`prepare`]). Where a run starts is [`crate::start`], above the replay of
//! logs (it resumes from their checkpoints).

pub mod prepare;
pub mod record;

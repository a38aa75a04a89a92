//! Errors of the kinematics stage; each names the values and the fix.

use crate::replay::ReplayError;

/// An error of `slope-topo kinematics`.
#[derive(Debug, thiserror::Error)]
pub enum KinematicsError {
    /// Reading the log failed.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The requested monitoring point is not in the scene.
    #[error("{path} has no monitoring point `{name}` (the scene defines: {available}); pick one with --monitor")]
    UnknownMonitor {
        /// The log path.
        path: String,
        /// The requested name.
        name: String,
        /// The monitors of the scene.
        available: String,
    },
    /// A particle frame whose arrays do not match the scene.
    #[error("{path}: the particle frame at t = {time} s has {found} particles but the scene has {expected}; the log is inconsistent")]
    ParticleCount {
        /// The log path.
        path: String,
        /// The frame time, s.
        time: f64,
        /// Particles in the frame.
        found: usize,
        /// Particles in the scene.
        expected: usize,
    },
    /// An output file could not be written.
    #[error(transparent)]
    File(#[from] crate::files::FileError),
}

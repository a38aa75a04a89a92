//! The Verlet neighbour lists of a world: particle pairs and particle–body
//! (wall, plate) pairs within the skin, each with its contact history and
//! last evaluation, and the contact events the force pass reports on them.

use super::contact::ContactHistory;
use nalgebra::Vector2;

/// Body index of the plate in wall-contact lists.
pub const PLATE_BODY: u32 = u32::MAX;

/// Contact events of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ContactEventKind {
    /// The pair started to overlap.
    Made,
    /// The pair stopped overlapping.
    Lost,
}

/// A contact event (particle–particle or particle–wall/plate).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactEvent {
    /// Made or lost.
    pub kind: ContactEventKind,
    /// Particle.
    pub i: u32,
    /// Partner: particle id, wall index or [`PLATE_BODY`].
    pub j: u32,
    /// True when j is a wall or the plate.
    pub rigid: bool,
    /// Contact point, m.
    pub point: Vector2<f64>,
}

/// Output of one contact evaluation.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairOut {
    /// Force on i, N.
    pub force: Vector2<f64>,
    /// Torque on i, N m.
    pub torque_i: f64,
    /// Torque on the partner, N m.
    pub torque_j: f64,
    /// Total normal force, N (compression > 0).
    pub force_n: f64,
    /// Tangential force on i along t, N.
    pub force_t: f64,
    /// Overlap, m (0 = not touching).
    pub overlap: f64,
    /// Contact point, m.
    pub point: Vector2<f64>,
    /// +1 made this step, -1 lost this step, 0 neither.
    pub event: i8,
}

/// Verlet list of particle pairs (i < j, sorted) with their history.
#[derive(Debug, Clone, Default)]
pub struct PairList {
    /// First particle.
    pub i: Vec<u32>,
    /// Second particle.
    pub j: Vec<u32>,
    /// Contact history.
    pub hist: Vec<ContactHistory>,
    /// Last evaluation.
    pub out: Vec<PairOut>,
}

impl PairList {
    /// Index of pair (i, j), i < j.
    pub fn find(&self, i: u32, j: u32) -> Option<usize> {
        let lo = self.i.partition_point(|&x| x < i);
        let hi = self.i.partition_point(|&x| x <= i);
        (lo..hi).find(|&k| self.j[k] == j)
    }
}

/// Verlet list of particle–body pairs (sorted by particle, then body).
#[derive(Debug, Clone, Default)]
pub struct WallPairList {
    /// Particle.
    pub i: Vec<u32>,
    /// Wall index, or [`PLATE_BODY`].
    pub body: Vec<u32>,
    /// History.
    pub hist: Vec<ContactHistory>,
    /// Last evaluation.
    pub out: Vec<PairOut>,
}

impl WallPairList {
    /// Index of the pair (particle i, body).
    pub fn find(&self, i: u32, body: u32) -> Option<usize> {
        let lo = self.i.partition_point(|&x| x < i);
        let hi = self.i.partition_point(|&x| x <= i);
        (lo..hi).find(|&k| self.body[k] == body)
    }
}

//! The window's first frame as the mechanism reading needs it
//! ([`super::mechanism`], [`super::boundary`]): the grains, their
//! neighbours and the slope's profile, computed once per run.

use super::profile::SlopeProfile;
use super::slip::neighbour_pairs;

/// Grains are neighbours when their centres were within this many
/// (rᵢ + rⱼ) in the first frame: every grain of the first shell of a hexagonal
/// packing (1.0) and the loosely packed surface grains a contact test (1.1)
/// misses, but not the second shell (√3 ≈ 1.73).
pub const NEIGHBOUR_FACTOR: f64 = 1.35;

/// What the reading needs of the window's first frame, computed once per
/// run: the neighbours and the slope's profile.
#[derive(Debug, Clone)]
pub struct Reference {
    /// Particle centres in the first frame, m.
    pub pos: Vec<[f64; 2]>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Neighbours of each grain in the first frame.
    pub adj: Vec<Vec<u32>>,
    /// The free surface.
    pub profile: SlopeProfile,
}

impl Reference {
    /// The reference of `pos` (m), `radius` (m); `None` without particles.
    pub fn new(pos: &[[f64; 2]], radius: &[f64]) -> Option<Reference> {
        let n = pos.len().min(radius.len());
        let profile = SlopeProfile::new(&pos[..n], &radius[..n])?;
        let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
        for (i, j) in neighbour_pairs(&pos[..n], &radius[..n], NEIGHBOUR_FACTOR) {
            adj[i].push(j as u32);
            adj[j].push(i as u32);
        }
        Some(Reference {
            pos: pos[..n].to_vec(),
            radius: radius[..n].to_vec(),
            adj,
            profile,
        })
    }

    /// Number of grains.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// Whether there are no grains.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
}

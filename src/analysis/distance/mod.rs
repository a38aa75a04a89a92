//! Exact distances between persistence diagrams with the L∞ ground metric:
//! the bottleneck distance and the 1-Wasserstein distance (W1).
//!
//! Both work on the *finite* bars; bars with persistence < [`MIN_PERSISTENCE`]
//! are cut first. A point `(b, d)` is at distance `(d − b)/2` from the diagonal.
//!
//! - Bottleneck: binary search for the smallest δ at which the diagrams can be
//!   matched (every point to a point within δ or to the diagonal within δ).
//!   The answer is a candidate value (a half-persistence or a pair distance,
//!   computed with the feasibility test's own expressions). It is bracketed
//!   from below: `max_p min(pers_p/2, distance to p's nearest partner)` is a
//!   lower bound and itself a candidate; doubling from it finds an upper
//!   bracket (tests below the answer are cheap: they fail at the first forced
//!   point without a partner). Off a line, the candidates inside the
//!   bracket are then listed, with every pair within the bracket sorted by
//!   distance per point, so each test of the binary search takes prefixes of
//!   those lists; on a line (cheap tests, crowded deaths) or when there are
//!   too many, the search runs over the ordered doubles of the bracket
//!   instead (feasibility only changes at a candidate, so the
//!   smallest feasible double *is* the candidate). Feasibility: the points
//!   with `(d − b)/2 > δ` on each side must be matched to the other side; by
//!   the Mendelsohn–Dulmage theorem it suffices to saturate each side's
//!   forced set separately (Kuhn's augmenting paths on the δ-neighbour graph,
//!   whose neighbours come from a uniform grid over the plane; on a line,
//!   when all births agree, a greedy sweep is exact and O(n)).
//! - W1 ([`wasserstein1`]): points present in both diagrams are paired off
//!   first. When every remaining point has the same birth (H0 of Rips: all
//!   born at 0), the problem lives on a line and a convex sweep ("slope
//!   trick") solves it exactly in O(n log n). Otherwise it is an
//!   uncapacitated min-cost flow (each point of A to a point of B or to the
//!   diagonal) solved exactly by the network simplex
//!   (`analysis::network_simplex`) on a growing set of arcs: each point's
//!   nearest partners first, from a greedy matching as the starting tree;
//!   then the potentials are checked on *all* n·m pairs at once, in
//!   O(n log n), since the L∞ metric is the L1 metric in the rotated
//!   coordinates `((b + d)/2, (d − b)/2)` and the most negative reduced cost
//!   around a point is a dominance maximum per quadrant (four sweeps with a
//!   Fenwick tree). Violating pairs enter and the simplex continues from its
//!   tree until none is left. The dense Hungarian per connected component
//!   is the test oracle (`oracle`, built for tests only); GUDHI's
//!   optimal-transport W1 and hera's are the external checks
//!   (`tools/analyze_check.py`).
//!
//! Files: `bottleneck` and `wasserstein` hold the two distances,
//! `plane_grid` the (birth, death) range queries both use (an adapter over
//! the one cell grid, `geom::grid::Bins`); this file the points both read.

mod bottleneck;
#[cfg(test)]
mod oracle;
mod plane_grid;
#[cfg(test)]
mod tests;
mod wasserstein;

pub use bottleneck::bottleneck;
pub use wasserstein::wasserstein1;

use crate::topo::Bar;

/// Bars shorter than this are cut before any distance.
pub const MIN_PERSISTENCE: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Pt {
    b: f64,
    d: f64,
    /// The sort and range-search key: the birth, or the death when all births agree.
    k: f64,
}

impl Pt {
    fn half(&self) -> f64 {
        (self.d - self.b) / 2.0
    }
    fn dist(&self, o: &Pt) -> f64 {
        (self.b - o.b).abs().max((self.d - o.d).abs())
    }
}

/// The finite points of a diagram, persistence ≥ [`MIN_PERSISTENCE`], sorted by birth
/// (or by death when `by_death`).
fn points_by(bars: &[Bar], by_death: bool) -> Vec<Pt> {
    let mut v: Vec<Pt> = bars
        .iter()
        .filter(|x| {
            x.death.is_finite() && x.birth.is_finite() && x.death - x.birth >= MIN_PERSISTENCE
        })
        .map(|x| Pt {
            b: x.birth,
            d: x.death,
            k: if by_death { x.death } else { x.birth },
        })
        .collect();
    v.sort_by(|x, y| x.k.total_cmp(&y.k));
    v
}

fn points(bars: &[Bar]) -> Vec<Pt> {
    points_by(bars, false)
}

/// Marks a free slot (no partner, no tree entry).
const UNSET: u32 = u32::MAX;

//! The geometric nulls of the v2 claims table (docs/paper-study.md,
//! "Geometric nulls"): what the chord angle of a slip would be with no
//! mechanics. N1 keeps each run's exit and moves only the plate edge; N2
//! draws the exit uniformly along the run's own support. All lengths in mm,
//! angles in degrees to the horizontal.

use super::hypothesis::{mc_p, TEST_DRAWS};
use crate::geom::rng::SplitMix64;

/// Where a run's slip leaves the slope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum ExitKind {
    /// On the face.
    Face,
    /// At the face's toe.
    Toe,
    /// On the floor layer.
    Floor,
}

impl ExitKind {
    /// Every kind, in table order.
    pub const ALL: [ExitKind; 3] = [ExitKind::Face, ExitKind::Toe, ExitKind::Floor];

    /// Parses the row's `exit_kind`.
    pub fn parse(text: &str) -> Option<ExitKind> {
        match text {
            "face" => Some(ExitKind::Face),
            "toe" => Some(ExitKind::Toe),
            "floor" => Some(ExitKind::Floor),
            _ => None,
        }
    }

    /// Its name in rows and tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ExitKind::Face => "face",
            ExitKind::Toe => "toe",
            ExitKind::Floor => "floor",
        }
    }
}

/// A face-slip run's geometry, mm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipGeometry {
    /// The plate's crest-side bottom edge.
    pub edge: [f64; 2],
    /// The exit point.
    pub exit: [f64; 2],
    /// Its kind.
    pub kind: ExitKind,
    /// The face's top (the crest corner), first frame.
    pub crest: [f64; 2],
    /// The face's toe, first frame.
    pub toe: [f64; 2],
}

impl SlipGeometry {
    /// The side the face looks to: +1 when it falls toward +x.
    pub fn side(&self) -> f64 {
        if self.toe[0] >= self.crest[0] {
            1.0
        } else {
            -1.0
        }
    }

    /// A point of N2's support at `u` in [0, 1]: along the face from the
    /// crest to the toe for face and toe exits; for floor exits, along the
    /// floor (at the exit's height) from below the plate edge to the toe.
    pub fn support_point(&self, u: f64) -> [f64; 2] {
        match self.kind {
            ExitKind::Face | ExitKind::Toe => [
                self.crest[0] + u * (self.toe[0] - self.crest[0]),
                self.crest[1] + u * (self.toe[1] - self.crest[1]),
            ],
            ExitKind::Floor => [
                self.edge[0] + u * (self.toe[0] - self.edge[0]),
                self.exit[1],
            ],
        }
    }
}

/// The chord's angle from `edge` to `exit` on a face looking to `side`,
/// to the horizontal, degrees (above 90 when the exit lies behind the edge);
/// the slip reading's angle (`kinematics::mechanism`).
pub fn chord_deg(edge: [f64; 2], exit: [f64; 2], side: f64) -> f64 {
    (edge[1] - exit[1])
        .atan2(side * (exit[0] - edge[0]))
        .to_degrees()
        .abs()
}

/// N1's geometric part of the paired difference X − Y of two runs of one
/// packing: the mean of the two differences with one exit held,
/// chord(pX → eX) − chord(pY → eX) and chord(pX → eY) − chord(pY → eY).
pub fn exit_held_difference(x: &SlipGeometry, y: &SlipGeometry) -> f64 {
    let s = x.side();
    let held_x = chord_deg(x.edge, x.exit, s) - chord_deg(y.edge, x.exit, s);
    let held_y = chord_deg(x.edge, y.exit, s) - chord_deg(y.edge, y.exit, s);
    0.5 * (held_x + held_y)
}

/// N2 of the mean chord over `runs`: each run's exit drawn uniformly on its
/// own support, [`TEST_DRAWS`] times (`seed`). Returns the null's mean and
/// the two-sided Monte Carlo p of a mean at least as far from it as
/// `observed_mean`. `None` for no runs.
pub fn uniform_exit_null(
    runs: &[SlipGeometry],
    observed_mean: f64,
    seed: u64,
) -> Option<(f64, f64)> {
    if runs.is_empty() {
        return None;
    }
    let mut rng = SplitMix64::new(seed);
    let n = runs.len() as f64;
    let means: Vec<f64> = (0..TEST_DRAWS)
        .map(|_| {
            runs.iter()
                .map(|r| chord_deg(r.edge, r.support_point(rng.uniform()), r.side()))
                .sum::<f64>()
                / n
        })
        .collect();
    let centre = means.iter().sum::<f64>() / means.len() as f64;
    let far = (observed_mean - centre).abs() - 1e-12;
    let hits = means.iter().filter(|m| (*m - centre).abs() >= far).count();
    Some((centre, mc_p(hits, TEST_DRAWS)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper scene's face, roughly: crest at (-45, 90) mm, 55° down to
    /// the floor at y = 0, plate edge 2.5 mm behind the crest.
    fn slope(kind: ExitKind, exit: [f64; 2]) -> SlipGeometry {
        let toe_x = -45.0 + 90.0 / 55f64.to_radians().tan();
        SlipGeometry {
            edge: [-47.5, 90.0],
            exit,
            kind,
            crest: [-45.0, 90.0],
            toe: [toe_x, 0.0],
        }
    }

    #[test]
    fn chords_by_hand() {
        assert!((chord_deg([0.0, 0.0], [1.0, -1.0], 1.0) - 45.0).abs() < 1e-12);
        assert!((chord_deg([0.0, 0.0], [-1.0, -1.0], -1.0) - 45.0).abs() < 1e-12);
        // behind the edge: beyond 90
        assert!((chord_deg([0.0, 0.0], [-1.0, -1.0], 1.0) - 135.0).abs() < 1e-12);
    }

    #[test]
    fn a_face_exit_from_near_the_crest_is_bounded_by_the_face() {
        // From 2.5 mm behind the crest no face exit is steeper than the
        // chord to the toe (the "about 54 deg").
        let g = slope(ExitKind::Face, [0.0, 0.0]);
        let steepest = (0..=1000)
            .map(|k| chord_deg(g.edge, g.support_point(k as f64 / 1000.0), 1.0))
            .fold(0.0, f64::max);
        assert!(steepest < 55.0 && steepest > 50.0, "{steepest}");
    }

    #[test]
    fn holding_the_exit_gives_the_geometry_of_moving_the_plate() {
        // Two runs with the same exit: all of the difference is geometry.
        let e = [-20.0, 40.0];
        let a = slope(ExitKind::Face, e);
        let mut c = a;
        c.edge = [-67.5, 90.0];
        let observed = chord_deg(a.edge, a.exit, 1.0) - chord_deg(c.edge, c.exit, 1.0);
        assert!((exit_held_difference(&a, &c) - observed).abs() < 1e-12);
        assert!(observed > 5.0);
    }

    #[test]
    fn n2_is_the_mean_chord_over_the_face_and_rejects_a_fixed_exit() {
        let g = slope(ExitKind::Face, [0.0, 0.0]);
        // The null's mean is the integral of the chord over the face
        // (midpoint rule, 10^4 points), to its Monte Carlo error.
        let integral = (0..10_000)
            .map(|k| chord_deg(g.edge, g.support_point((k as f64 + 0.5) / 1e4), 1.0))
            .sum::<f64>()
            / 1e4;
        let near_crest = g.support_point(0.02);
        let runs: Vec<SlipGeometry> = (0..10).map(|_| slope(ExitKind::Face, near_crest)).collect();
        let observed = chord_deg(g.edge, near_crest, 1.0);
        let (centre, p) = uniform_exit_null(&runs, observed, 5).unwrap();
        assert!((centre - integral).abs() < 0.1, "{centre} vs {integral}");
        assert!(p < 1e-3, "{p}");
        // Near the crest the chord is shallow; most of the face gives 45-54
        // deg from an edge 2.5 mm behind it, so even exits all at the toe
        // are hard to tell from the null (the bound by geometry).
        assert!(observed < 30.0 && integral > 40.0, "{observed}, {integral}");
        // The null's own mean is not rejected.
        let (_, p) = uniform_exit_null(&runs, centre, 5).unwrap();
        assert!(p > 0.9, "{p}");
    }
}

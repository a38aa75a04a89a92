//! Rule 7b of the v2 claims table: whether a run's H1 bars dying beyond
//! ε = 1.5 are born nearer the traced slip boundary than as many edges of
//! the same network drawn at random. Distances are from an edge's midpoint
//! to the boundary's polyline, in grain diameters d.

use super::hypothesis::shuffle;
use crate::geom::rng::SplitMix64;

/// Random draws of as many network edges as there are bars.
pub const RANDOM_DRAWS: usize = 1000;

/// The distance from `p` to the polyline `line` (mm in, mm out; infinite
/// for an empty line).
pub fn distance_to_polyline(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
    let seg = |a: [f64; 2], b: [f64; 2]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p[0] - a[0] - t * dx).hypot(p[1] - a[1] - t * dy)
    };
    match line {
        [] => f64::INFINITY,
        [only] => seg(*only, *only),
        _ => line
            .windows(2)
            .map(|w| seg(w[0], w[1]))
            .fold(f64::INFINITY, f64::min),
    }
}

/// The mean distance of the bars' birth-edge midpoints to the boundary, and
/// the mean over [`RANDOM_DRAWS`] draws (`seed`) of the mean distance of as
/// many of the network's edge midpoints drawn without replacement, both in
/// d (`d_mm` the grain diameter). `None` without bars, boundary or enough
/// edges.
pub fn bars_against_random(
    bar_midpoints_mm: &[[f64; 2]],
    edge_midpoints_mm: &[[f64; 2]],
    boundary_mm: &[[f64; 2]],
    d_mm: f64,
    seed: u64,
) -> Option<(f64, f64)> {
    let k = bar_midpoints_mm.len();
    if k == 0 || boundary_mm.is_empty() || edge_midpoints_mm.len() < k || d_mm <= 0.0 {
        return None;
    }
    let dist = |p: &[f64; 2]| distance_to_polyline(*p, boundary_mm) / d_mm;
    let bars = bar_midpoints_mm.iter().map(dist).sum::<f64>() / k as f64;
    let all: Vec<f64> = edge_midpoints_mm.iter().map(dist).collect();
    let mut order: Vec<usize> = (0..all.len()).collect();
    let mut rng = SplitMix64::new(seed);
    let mut total = 0.0;
    for _ in 0..RANDOM_DRAWS {
        shuffle(&mut order, &mut rng);
        total += order[..k].iter().map(|&i| all[i]).sum::<f64>() / k as f64;
    }
    Some((bars, total / RANDOM_DRAWS as f64))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distances_to_a_polyline_by_hand() {
        let line = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]];
        assert_eq!(distance_to_polyline([5.0, 3.0], &line), 3.0);
        assert_eq!(distance_to_polyline([13.0, 5.0], &line), 3.0);
        assert_eq!(distance_to_polyline([-3.0, -4.0], &line), 5.0);
        assert_eq!(distance_to_polyline([1.0, 1.0], &[]), f64::INFINITY);
    }

    #[test]
    fn bars_on_the_boundary_are_nearer_than_random_edges() {
        // A 20 x 20 mm grid of edge midpoints, the boundary the line y = 10.
        let edges: Vec<[f64; 2]> = (0..21)
            .flat_map(|i| (0..21).map(move |j| [i as f64, j as f64]))
            .collect();
        let boundary = [[0.0, 10.0], [20.0, 10.0]];
        let on: Vec<[f64; 2]> = (0..5).map(|i| [4.0 * i as f64, 10.0]).collect();
        let (bars, random) = bars_against_random(&on, &edges, &boundary, 3.0, 1).unwrap();
        assert_eq!(bars, 0.0);
        // Uniform on 0..=10 mm away, mean 5.24 mm: 1.75 d.
        let expected = (0..21).map(|j| (j as f64 - 10.0).abs()).sum::<f64>() / 21.0 / 3.0;
        assert!((random - expected).abs() < 0.05, "{random} vs {expected}");
        // Bars drawn from the network itself are not nearer than random.
        let (bars, random) = bars_against_random(&edges, &edges, &boundary, 3.0, 1).unwrap();
        assert!((bars - random).abs() < 1e-12);
        assert_eq!(bars_against_random(&[], &edges, &boundary, 3.0, 1), None);
    }
}

//! The block's boundary against the resting soil (module doc of
//! [`super::mechanism`], rules 3, 4 and 6): where it leaves the slope (the
//! walk along the free surface, the exit point and its kind), the traced
//! surface between the plate edge and the exit with its angles, and the jump
//! across the boundary.

use super::profile::SlopeProfile;
use super::reference::Reference;
use super::slip::principal_axis;
use serde::Serialize;
use std::collections::VecDeque;

/// Where a face slip leaves the slope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ExitOn {
    /// Through the free surface (the face).
    #[serde(rename = "face")]
    Face,
    /// Through the floor (the whole face moves).
    #[serde(rename = "floor")]
    Floor,
}

/// The kind of exit: where on the slope's outline the slip surface comes
/// out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ExitKind {
    /// Through the face, more than the toe radius from the toe point.
    #[serde(rename = "face")]
    Face,
    /// Within the toe radius of the toe point (the face–floor corner at the
    /// grains' centres, [`SlopeProfile::toe`]), from the face or the floor.
    #[serde(rename = "toe")]
    Toe,
    /// Through the floor layer, inside the slope, more than the toe radius
    /// from the toe point.
    #[serde(rename = "floor")]
    Floor,
}

impl ExitKind {
    /// The name used in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            ExitKind::Face => "face",
            ExitKind::Toe => "toe",
            ExitKind::Floor => "floor",
        }
    }
}

/// The kind of an exit point `exit` found `on` the face or the floor: the
/// toe when it lies within `toe_radius_d` diameters of the toe point.
pub fn exit_kind(p: &SlopeProfile, exit: [f64; 2], on: ExitOn, toe_radius_d: f64) -> ExitKind {
    if (exit[0] - p.toe[0]).hypot(exit[1] - p.toe[1]) <= toe_radius_d * p.d {
        ExitKind::Toe
    } else if on == ExitOn::Floor {
        ExitKind::Floor
    } else {
        ExitKind::Face
    }
}

/// How far the exit point lies below the crest, d: both read at the grains'
/// centres (the crest on the line through the top layer's centres, a radius
/// below the plateau), so an exit in the top layer is at 0.
pub fn exit_depth_d(p: &SlopeProfile, exit: [f64; 2]) -> f64 {
    (p.crest[1] - 0.5 * p.d - exit[1]) / p.d
}

/// The inclination of the least-squares line through `trace` (total least
/// squares: the points' principal axis), to the horizontal, dipping toward
/// `side`, degrees in [0, 180]: above 90 it leans back under the plate.
/// `None` for fewer than two distinct points.
pub fn fit_angle(trace: &[[f64; 2]], side: f64) -> Option<f64> {
    if trace.len() < 2 {
        return None;
    }
    let (_, t) = principal_axis(trace.iter().map(|&p| (p, 1.0)))?;
    // the direction pointing down (toward the face when level)
    let down = t[1] < 0.0 || (t[1] == 0.0 && side * t[0] > 0.0);
    let t = if down { t } else { [-t[0], -t[1]] };
    Some((-t[1]).atan2(side * t[0]).to_degrees())
}

/// The median of `v` (reordered in place); NaN when empty.
pub(super) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let m = v.len() / 2;
    let odd = v.len() % 2 == 1;
    let (lower, mid, _) = v.select_nth_unstable_by(m, f64::total_cmp);
    if odd {
        *mid
    } else {
        0.5 * (lower.iter().copied().fold(f64::NEG_INFINITY, f64::max) + *mid)
    }
}

/// How a walk along the free surface ended.
#[derive(Debug, Clone, Copy)]
pub(super) enum WalkEnd {
    /// At a resting surface grain, after the last moving one.
    Rest { last: usize, rest: usize },
    /// The surface ran out (the toe): the whole surface beyond moved
    /// (`rest` is `last`).
    Toe { last: usize, rest: usize },
}

/// A walk from a plate edge along the surface while the block holds it.
pub(super) struct Walk {
    /// The plate edge the walk starts from, on the line through the top layer's centres, m.
    pub edge: [f64; 2],
    /// The direction walked: +1 toward +x.
    pub side: f64,
    /// Surface columns from the edge to the block's farthest surface grain.
    pub run: usize,
    end: Option<WalkEnd>,
}

/// The walk from `x_edge` toward `side` along the free surface.
pub(super) fn walk(r: &Reference, block: &[bool], x_edge: f64, side: f64) -> Walk {
    let p = &r.profile;
    let edge = edge_point(r, x_edge);
    // The farthest surface grain of the block, and the surface grain after
    // it. The block is connected through the slope's interior, so a resting
    // surface grain between the plate and that grain (the thin tip of a
    // shallow wedge) does not end the block.
    let cols = p.columns_beyond(x_edge, side);
    let mut run = 0;
    let mut end = None;
    let mut last: Option<usize> = None;
    for (i, &c) in cols.iter().enumerate() {
        let Some(k) = p.top_grain[c] else { break };
        if block[k] {
            run = i + 1;
            last = Some(k);
            end = Some(WalkEnd::Toe { last: k, rest: k });
        } else if let Some(l) = last {
            if matches!(end, Some(WalkEnd::Toe { .. })) {
                end = Some(WalkEnd::Rest { last: l, rest: k });
            }
        }
    }
    Walk {
        edge,
        side,
        run,
        end,
    }
}

fn centre(r: &Reference, k: usize) -> [f64; 2] {
    r.pos[k]
}

/// The exit of a walk: the middle of [`exit_segment`]. The two grains lie a
/// grain or more apart on a steep face; the validation on known fields
/// measures what that costs the angle. `floor_walk` off (a mutant only)
/// takes the end of the surface walk even when the block reaches the floor.
pub(super) fn exit_of(
    r: &Reference,
    block: &[bool],
    w: &Walk,
    floor_walk: bool,
) -> Option<([f64; 2], ExitOn)> {
    exit_segment(r, block, w, floor_walk)
        .map(|(a, b, on)| ([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])], on))
}

/// Where a walk leaves the slope: between two grain centres, the last of the
/// block and the first at rest, on the surface or, when the whole surface
/// moved, on the floor layer.
fn exit_segment(
    r: &Reference,
    block: &[bool],
    w: &Walk,
    floor_walk: bool,
) -> Option<([f64; 2], [f64; 2], ExitOn)> {
    let on_floor = |k: usize| r.profile.on_floor(r.pos[k], r.radius[k]);
    match w.end? {
        // A block that comes down to the floor layer has reached the toe.
        WalkEnd::Rest { last, rest } if !on_floor(rest) || !floor_walk => {
            Some((centre(r, last), centre(r, rest), ExitOn::Face))
        }
        WalkEnd::Toe { last, .. } if !floor_walk => {
            let c = centre(r, last);
            Some((c, c, ExitOn::Face))
        }
        WalkEnd::Rest { last, rest } | WalkEnd::Toe { last, rest } => {
            // Along the floor layer from the toe inward while the block holds
            // it (one resting grain is noise).
            let beyond = |k: usize| w.side * (r.pos[k][0] - w.edge[0]);
            let mut floor: Vec<usize> = (0..r.len())
                .filter(|&k| on_floor(k) && beyond(k) > 0.0)
                .collect();
            floor.sort_by(|&a, &b| beyond(b).total_cmp(&beyond(a)));
            let mut inner: Option<usize> = None;
            let mut gap: Option<usize> = None;
            let mut resting: Option<usize> = None;
            for &k in &floor {
                if block[k] {
                    inner = Some(k);
                    gap = None;
                } else if inner.is_none() {
                    continue;
                } else if gap.is_none() {
                    gap = Some(k);
                } else {
                    resting = gap;
                    break;
                }
            }
            let resting = resting.or(gap);
            let Some(inner) = inner else {
                // the block stops short of the floor layer: on the surface,
                // toward the grain after it (the last one where the surface
                // ran out)
                return Some((centre(r, last), centre(r, rest), ExitOn::Face));
            };
            let a = centre(r, inner);
            let b = resting.map_or([w.edge[0], a[1]], |k| [r.pos[k][0], a[1]]);
            Some((a, b, ExitOn::Floor))
        }
    }
}

/// The grains within `hops` neighbour hops of the boundary of `block`, on
/// either side: the bands the jump compares.
pub(super) struct Bands {
    /// Hops from the boundary (0: a grain with a neighbour on the other
    /// side), `usize::MAX` beyond the bands.
    dist: Vec<usize>,
}

impl Bands {
    /// The bands of `block`, `hops` deep on each side.
    pub fn new(r: &Reference, block: &[bool], hops: usize) -> Bands {
        let n = r.len();
        let mut dist = vec![usize::MAX; n];
        let mut q = VecDeque::new();
        for k in 0..n {
            if r.adj[k].iter().any(|&j| block[j as usize] != block[k]) {
                dist[k] = 0;
                q.push_back(k);
            }
        }
        while let Some(k) = q.pop_front() {
            if dist[k] + 1 >= hops {
                continue;
            }
            for &j in &r.adj[k] {
                let j = j as usize;
                if block[j] == block[k] && dist[j] == usize::MAX {
                    dist[j] = dist[k] + 1;
                    q.push_back(j);
                }
            }
        }
        Bands { dist }
    }

    /// The jump across the boundary among the grains `keep` allows:
    /// (block side − rest side) / block side, of the median neighbourhood
    /// displacements `s` in the bands.
    pub fn jump(&self, s: &[f64], block: &[bool], keep: &dyn Fn(usize) -> bool) -> f64 {
        let (mut inner, mut outer) = (Vec::new(), Vec::new());
        for (k, &d) in self.dist.iter().enumerate() {
            if d != usize::MAX && keep(k) {
                if block[k] {
                    inner.push(s[k]);
                } else {
                    outer.push(s[k]);
                }
            }
        }
        if inner.is_empty() {
            return 0.0;
        }
        let mi = median(&mut inner);
        let mo = if outer.is_empty() {
            0.0
        } else {
            median(&mut outer)
        };
        if mi > 0.0 {
            (mi - mo) / mi
        } else {
            0.0
        }
    }
}

/// A plate edge on the line through the top layer's centres (a radius
/// below the top surface), where every point of the reading lies: surface
/// and floor grains are read at their centres, so a line keeps the angle it
/// has on the surface.
pub(super) fn edge_point(r: &Reference, x_edge: f64) -> [f64; 2] {
    [x_edge, r.profile.top_at(x_edge) - 0.5 * r.profile.d]
}

/// Midpoints of the block–rest neighbour pairs on the `side` of `edge`.
pub(super) fn boundary_points(
    r: &Reference,
    block: &[bool],
    edge: [f64; 2],
    side: f64,
) -> Vec<[f64; 2]> {
    let d = r.profile.d;
    let mut out = Vec::new();
    for i in 0..r.len() {
        if !block[i] {
            continue;
        }
        for &j in &r.adj[i] {
            let j = j as usize;
            if block[j] {
                continue;
            }
            let m = [
                0.5 * (r.pos[i][0] + r.pos[j][0]),
                0.5 * (r.pos[i][1] + r.pos[j][1]),
            ];
            if side * (m[0] - edge[0]) >= -0.5 * d {
                out.push(m);
            }
        }
    }
    out
}

/// The block's lower boundary between `edge` and `exit`: the boundary
/// points binned by 1 d along the chord, each bin's median offset.
pub(super) fn trace(
    r: &Reference,
    boundary: &[[f64; 2]],
    edge: [f64; 2],
    exit: [f64; 2],
) -> Vec<[f64; 2]> {
    let (dx, dy) = (exit[0] - edge[0], exit[1] - edge[1]);
    let len = dx.hypot(dy);
    if len <= 0.0 {
        return vec![edge, exit];
    }
    let (tx, ty) = (dx / len, dy / len);
    let d = r.profile.d;
    let bins = (len / d).ceil().max(1.0) as usize;
    let mut offsets: Vec<Vec<f64>> = vec![Vec::new(); bins];
    for m in boundary {
        let (px, py) = (m[0] - edge[0], m[1] - edge[1]);
        let t = px * tx + py * ty;
        if (0.0..len).contains(&t) {
            offsets[((t / d) as usize).min(bins - 1)].push(-px * ty + py * tx);
        }
    }
    let mut out = vec![edge];
    for (b, o) in offsets.iter_mut().enumerate() {
        if o.is_empty() {
            continue;
        }
        let t = (b as f64 + 0.5) * d;
        let off = median(o);
        out.push([edge[0] + t * tx - off * ty, edge[1] + t * ty + off * tx]);
    }
    out.push(exit);
    out
}

/// The angle to the horizontal of the line from `edge` to where `trace`
/// first crosses `depth` below the edge, degrees (> 90 when it leans back).
pub(super) fn angle_at_depth(
    trace: &[[f64; 2]],
    edge: [f64; 2],
    depth: f64,
    side: f64,
) -> Option<f64> {
    let y = edge[1] - depth;
    trace.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        if (a[1] - y) * (b[1] - y) > 0.0 || a[1] == b[1] {
            return None;
        }
        let f = (a[1] - y) / (a[1] - b[1]);
        let x = a[0] + f * (b[0] - a[0]);
        Some(depth.atan2(side * (x - edge[0])).to_degrees())
    })
}

/// The angle to the horizontal of the line from `edge` to `exit`, dipping
/// toward `side`, degrees.
pub(super) fn chord_angle(edge: [f64; 2], exit: [f64; 2], side: f64) -> f64 {
    (edge[1] - exit[1])
        .atan2(side * (exit[0] - edge[0]))
        .to_degrees()
}

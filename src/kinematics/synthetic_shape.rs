//! The boundary curves of the synthetic fields ([`super::synthetic_field`])
//! and their known answers: where a curve from the plate's crest-side edge
//! comes out of the slope, the block above it, and its angles, each by the
//! reading's own definitions ([`super::boundary`]) so that the reading is
//! compared with the field's geometry, not with another convention.

use super::boundary::{chord_angle, edge_point, fit_angle, ExitOn};
use super::reference::Reference;
use super::slip::principal_axis;

/// A face-side boundary from the plate's crest-side edge.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Curve {
    /// A plane dipping toward the face at `angle_deg`.
    Plane { angle_deg: f64 },
    /// A circular arc to the face point `exit_depth_d` below the crest,
    /// sagging below its chord by `sag` of its length.
    Arc { exit_depth_d: f64, sag: f64 },
    /// A vertical drop of `vertical_d`, then an arc of `radius_d` turning
    /// toward the face, then level.
    VerticalThenArc { vertical_d: f64, radius_d: f64 },
    /// Down to the base of a slab of `thickness_d` along the face, along it,
    /// and out to the face `exit_depth_d` below the crest.
    Slab { thickness_d: f64, exit_depth_d: f64 },
}

/// Sample spacing of a curve, d.
const STEP_D: f64 = 0.05;
/// How far a curve runs before it is cut, d (far beyond any slope).
const REACH_D: f64 = 200.0;

/// Where a curve comes out of the slope.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Exit {
    /// The curve from the edge to the exit, m.
    pub boundary: Vec<[f64; 2]>,
    /// The exit point, m.
    pub exit: [f64; 2],
    /// Through the face or along the floor.
    pub on: ExitOn,
}

/// The line through the surface grains' centres from the edge at `x_edge`
/// toward the face: the edge point, then the top grain of each column, as
/// the reading walks the surface.
fn surface_line(r: &Reference, x_edge: f64) -> Vec<[f64; 2]> {
    let p = &r.profile;
    let mut out = vec![edge_point(r, x_edge)];
    for c in p.columns_beyond(x_edge, p.face_side) {
        let Some(k) = p.top_grain[c] else { break };
        out.push(r.pos[k]);
    }
    out
}

/// The surface line's height at `x`; `None` beyond its end (past the toe).
fn surface_at(line: &[[f64; 2]], x: f64, side: f64) -> Option<f64> {
    let i = line.partition_point(|q| side * (q[0] - x) < 0.0);
    match i {
        0 => Some(line[0][1]),
        i if i == line.len() => None,
        i => {
            let (a, b) = (line[i - 1], line[i]);
            let f = (x - a[0]) / (b[0] - a[0]);
            Some(a[1] + f * (b[1] - a[1]))
        }
    }
}

/// The first point of the surface line beyond the crest at height `y`.
fn face_point(r: &Reference, line: &[[f64; 2]], y: f64) -> Option<[f64; 2]> {
    let s = r.profile.face_side;
    line.windows(2)
        .filter(|w| s * (w[1][0] - r.profile.crest[0]) > -r.profile.d)
        .find_map(|w| {
            let (a, b) = (w[0], w[1]);
            ((a[1] - y) * (b[1] - y) <= 0.0 && a[1] != b[1]).then(|| {
                let f = (a[1] - y) / (a[1] - b[1]);
                [a[0] + f * (b[0] - a[0]), y]
            })
        })
}

/// The points from `a` to `b` at the sample spacing, without `a`.
fn segment(a: [f64; 2], b: [f64; 2], step: f64) -> impl Iterator<Item = [f64; 2]> {
    let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / step).ceil().max(1.0) as usize;
    (1..=n).map(move |i| {
        let f = i as f64 / n as f64;
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    })
}

/// `p` moved by `s` along the unit vector `t`.
fn along(p: [f64; 2], t: [f64; 2], s: f64) -> [f64; 2] {
    [p[0] + s * t[0], p[1] + s * t[1]]
}

/// The curve `c` from the plate edge at `x_edge`, sampled densely, m. Empty
/// when its exit point is not on the face.
pub(super) fn curve(r: &Reference, c: Curve, x_edge: f64) -> Vec<[f64; 2]> {
    let p = &r.profile;
    let (d, side) = (p.d, p.face_side);
    let step = STEP_D * d;
    let e = edge_point(r, x_edge);
    let line = surface_line(r, x_edge);
    let crest_y = p.crest[1] - 0.5 * d;
    let mut pts = vec![e];
    match c {
        Curve::Plane { angle_deg } => {
            let a = angle_deg.to_radians();
            pts.extend(segment(
                e,
                along(e, [side * a.cos(), -a.sin()], REACH_D * d),
                step,
            ));
        }
        Curve::Arc { exit_depth_d, sag } => {
            // the face point at that depth, or the toe point at its depth
            let y = crest_y - exit_depth_d * d;
            let toe = (y <= p.toe[1] + 1e-9 * d).then_some(p.toe);
            let Some(x) = face_point(r, &line, y).or(toe) else {
                return vec![];
            };
            let l = (x[0] - e[0]).hypot(x[1] - e[1]);
            let t = [(x[0] - e[0]) / l, (x[1] - e[1]) / l];
            // the normal on the bulge's side (below the chord)
            let n = if t[0] > 0.0 {
                [t[1], -t[0]]
            } else {
                [-t[1], t[0]]
            };
            let s = sag * l;
            let rad = (0.25 * l * l + s * s) / (2.0 * s);
            let m = [0.5 * (e[0] + x[0]), 0.5 * (e[1] + x[1])];
            let o = along(m, n, s - rad);
            let ang = |q: [f64; 2]| (q[1] - o[1]).atan2(q[0] - o[0]);
            let (a0, b) = (ang(e), ang(along(m, n, s)));
            // from the edge through the bulge to the exit
            let wrap = |v: f64| {
                (v + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI
            };
            let (db, dx) = (wrap(b - a0), wrap(ang(x) - a0));
            let sweep = if db * dx > 0.0 && db.abs() < dx.abs() {
                dx
            } else {
                dx - dx.signum() * std::f64::consts::TAU
            };
            let n_s = (sweep.abs() * rad / step).ceil().max(1.0) as usize;
            pts.extend((1..=n_s).map(|i| {
                let v = a0 + sweep * i as f64 / n_s as f64;
                [o[0] + rad * v.cos(), o[1] + rad * v.sin()]
            }));
            // on past the exit along the tangent, so the exit is crossed
            let k = pts.len();
            let (a, b) = (pts[k - 2], pts[k - 1]);
            let tl = (b[0] - a[0]).hypot(b[1] - a[1]);
            let tan = [(b[0] - a[0]) / tl, (b[1] - a[1]) / tl];
            pts.extend(segment(b, along(b, tan, 3.0 * d), step));
        }
        Curve::VerticalThenArc {
            vertical_d,
            radius_d,
        } => {
            let v = [e[0], e[1] - vertical_d * d];
            pts.extend(segment(e, v, step));
            let rad = radius_d * d;
            let o = [v[0] + side * rad, v[1]];
            let n_s = (0.5 * std::f64::consts::PI * rad / step).ceil().max(1.0) as usize;
            pts.extend((1..=n_s).map(|i| {
                let th = 0.5 * std::f64::consts::PI * i as f64 / n_s as f64;
                [o[0] - side * rad * th.cos(), o[1] - rad * th.sin()]
            }));
            let b = [o[0], o[1] - rad];
            pts.extend(segment(b, [b[0] + side * REACH_D * d, b[1]], step));
        }
        Curve::Slab {
            thickness_d,
            exit_depth_d,
        } => {
            // the face line through the surface grains between 3 d below the
            // crest and 3 d above the floor
            let height = crest_y - (p.floor_y + 0.5 * d);
            let face = line.iter().filter(|q| {
                let depth = crest_y - q[1];
                depth >= 3.0 * d && depth <= height - 3.0 * d && side * (q[0] - p.crest[0]) > 0.0
            });
            let Some((c0, t)) = principal_axis(face.map(|&q| (q, 1.0))) else {
                return vec![];
            };
            let down = if t[1] < 0.0 { t } else { [-t[0], -t[1]] };
            // the outward normal: toward the face side, up
            let n = if side * down[1] < 0.0 {
                [-down[1], down[0]]
            } else {
                [down[1], -down[0]]
            };
            let inside = (c0[0] - e[0]) * n[0] + (c0[1] - e[1]) * n[1];
            let thick = (thickness_d * d).max(inside);
            let base = along(c0, n, -thick);
            // down from the edge to the base
            let z = ((e[0] - base[0]) * n[0] + (e[1] - base[1]) * n[1]) / n[1];
            let drop = [e[0], e[1] - z.max(0.0)];
            pts.extend(segment(e, drop, step));
            // along the base to below the exit depth, and out to the face
            let y_exit = crest_y - exit_depth_d * d;
            let s = ((y_exit - drop[1] - n[1] * thick) / down[1]).max(0.0);
            let low = along(drop, down, s);
            pts.extend(segment(drop, low, step));
            pts.extend(segment(low, along(low, n, thick + 3.0 * d), step));
        }
    }
    pts
}

/// Where `pts` (a curve from the edge) comes out of the slope: the first
/// crossing of the surface line after the curve has been half a grain
/// inside, or of the floor layer's centres, whichever comes first.
pub(super) fn exit_along(r: &Reference, pts: &[[f64; 2]]) -> Option<Exit> {
    let p = &r.profile;
    let (d, side) = (p.d, p.face_side);
    let line = surface_line(r, *pts.first()?.first()?);
    let y_floor = p.floor_y + 0.5 * d;
    // depth inside the slope (> 0), or None outside beyond the toe
    let depth = |q: [f64; 2]| surface_at(&line, q[0], side).map(|y| y - q[1]);
    // a crossing on the plateau counts only after the curve has been half a
    // grain inside (the top grains' centres scatter about the edge's line)
    let past_crest = |q: [f64; 2]| side * (q[0] - p.crest[0]) > -0.5 * d;
    let mut deep = false;
    for (i, w) in pts.windows(2).enumerate() {
        let (a, b) = (w[0], w[1]);
        let mut boundary = pts[..=i].to_vec();
        if b[1] <= y_floor {
            let f = (a[1] - y_floor) / (a[1] - b[1]);
            let x = [a[0] + f * (b[0] - a[0]), y_floor];
            boundary.push(x);
            return Some(Exit {
                boundary,
                exit: x,
                on: ExitOn::Floor,
            });
        }
        match depth(b) {
            Some(h) if h > 0.0 => deep |= h >= 0.5 * d,
            _ if !deep && !past_crest(b) => {}
            _ => {
                // bisect for the crossing on a → b
                let (mut lo, mut hi) = (0.0, 1.0);
                for _ in 0..50 {
                    let mid = 0.5 * (lo + hi);
                    let q = [a[0] + mid * (b[0] - a[0]), a[1] + mid * (b[1] - a[1])];
                    if depth(q).is_some_and(|h| h > 0.0) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let x = [a[0] + lo * (b[0] - a[0]), a[1] + lo * (b[1] - a[1])];
                boundary.push(x);
                return Some(Exit {
                    boundary,
                    exit: x,
                    on: ExitOn::Face,
                });
            }
        }
    }
    None
}

/// A polygon, tested by ray casting.
pub(super) struct Polygon(Vec<[f64; 2]>);

impl Polygon {
    /// Whether `q` lies inside.
    pub fn contains(&self, q: [f64; 2]) -> bool {
        let v = &self.0;
        let mut inside = false;
        let mut j = v.len() - 1;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[j]);
            if (a[1] > q[1]) != (b[1] > q[1])
                && q[0] < a[0] + (q[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0])
            {
                inside = !inside;
            }
            j = i;
        }
        inside
    }
}

/// The block above `boundary`: between it and the free surface, closed
/// outside the slope (beyond the face exit, or along below the floor to
/// past the toe for a floor exit).
pub(super) fn region(r: &Reference, boundary: &[[f64; 2]], exit: [f64; 2], on: ExitOn) -> Polygon {
    let p = &r.profile;
    let (d, side) = (p.d, p.face_side);
    let e = boundary[0];
    let high = p.plateau_y + 5.0 * d;
    let mut v = boundary.to_vec();
    let out_x = match on {
        ExitOn::Face => exit[0] + side * 3.0 * d,
        ExitOn::Floor => {
            v.push([exit[0], p.floor_y - d]);
            p.toe[0] + side * 5.0 * d
        }
    };
    let low = v.last().map_or(exit[1], |q| q[1]);
    v.extend([[out_x, low], [out_x, high], [e[0], high]]);
    Polygon(v)
}

/// How thick the block above `boundary` is where a grain-scale reading could
/// lose it, d: the smallest distance from the boundary to the crest corner
/// (on the line through the top layer's centres) and to the centres of the
/// surface grains from the crest to 3 d before the exit, where every block
/// tapers to its exit.
pub(super) fn thinnest_d(r: &Reference, boundary: &[[f64; 2]], exit: [f64; 2]) -> f64 {
    let p = &r.profile;
    let (d, side) = (p.d, p.face_side);
    let e = boundary[0];
    let dist = |q: [f64; 2]| {
        boundary
            .windows(2)
            .map(|w| crate::geom::segment::segment_distance(q, w[0], w[1]).0)
            .fold(f64::INFINITY, f64::min)
    };
    let line = surface_line(r, e[0]);
    let before_exit = |q: &[f64; 2]| {
        side * (q[0] - exit[0]) < 0.0 && (q[0] - exit[0]).hypot(q[1] - exit[1]) >= 3.0 * d
    };
    line.iter()
        .filter(|q| side * (q[0] - p.crest[0]) >= -0.5 * d && before_exit(q))
        .map(|&q| dist(q))
        .fold(dist([p.crest[0], e[1]]), f64::min)
        / d
}

/// The known chord angle and least-squares angle of `boundary` from its
/// first point to `exit`, degrees: the trace sampled as the reading samples
/// its own (the curve's offset from the chord at the middle of each 1 d bin
/// along it, between the edge and the exit).
pub(super) fn known_trace(r: &Reference, boundary: &[[f64; 2]], exit: [f64; 2]) -> (f64, f64) {
    let (d, side) = (r.profile.d, r.profile.face_side);
    let e = boundary[0];
    let chord = chord_angle(e, exit, side).abs();
    let len = (exit[0] - e[0]).hypot(exit[1] - e[1]);
    let t = [(exit[0] - e[0]) / len, (exit[1] - e[1]) / len];
    let coords = |q: [f64; 2]| {
        let (px, py) = (q[0] - e[0], q[1] - e[1]);
        (px * t[0] + py * t[1], -px * t[1] + py * t[0])
    };
    let bins = (len / d).ceil().max(1.0) as usize;
    let mut trace = vec![e];
    for b in 0..bins {
        let tb = ((b as f64 + 0.5) * d).min(0.5 * (b as f64 * d + len));
        let hit = boundary.windows(2).find_map(|w| {
            let ((s0, o0), (s1, o1)) = (coords(w[0]), coords(w[1]));
            ((s0 - tb) * (s1 - tb) <= 0.0 && s0 != s1)
                .then(|| o0 + (tb - s0) / (s1 - s0) * (o1 - o0))
        });
        if let Some(off) = hit {
            trace.push([e[0] + tb * t[0] - off * t[1], e[1] + tb * t[1] + off * t[0]]);
        }
    }
    trace.push(exit);
    (chord, fit_angle(&trace, side).unwrap_or(chord))
}

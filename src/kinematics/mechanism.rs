//! The failure mechanism read from the displacement field, as the paper reads
//! its slip surface from the velocity contour (Fig. 3): the boundary between
//! the soil that moves with the plate's push and the soil at rest.
//!
//! # Rule
//!
//! Lengths are in mean particle diameters d; `u_k` is grain k's displacement
//! over the window (from its first frame to its last), `U` the plate's
//! displacement over the same window.
//!
//! 1. **Moving.** Each grain's displacement magnitude is replaced by the
//!    median over the grain and its neighbours (grains whose centres were
//!    within [`NEIGHBOUR_FACTOR`] (rᵢ + rⱼ) in the first frame), so one noisy
//!    grain does not move a boundary. A grain *moves* when that median is at least
//!    [`MechanismOptions::moving_fraction`] × U (half the plate's push).
//! 2. **The block.** The moving grains connected, through neighbours, to
//!    the grains within 1.5 d of the plate's bottom face ("the soil moving
//!    with the plate's push"), and one layer more: the grains at its rim that
//!    moved at least `moving_fraction` × U themselves (a block's tip where it
//!    meets the surface has few moving neighbours).
//!    A grain that moves on its own elsewhere (a grain rolling down the face)
//!    is not part of it.
//! 3. **Where it comes out.** From each edge of the plate, walk along the
//!    free surface (the highest grain of each 1 d column) away from the
//!    plate, to the farthest surface grain that belongs to the block (the
//!    block is connected through the slope, so a resting surface grain over
//!    the thin tip of a shallow wedge does not end it). The face-side exit is
//!    midway between that grain and the next surface grain or, when the
//!    block reaches the floor layer, midway between the innermost floor grain
//!    of the block and the next resting one (one resting grain between
//!    moving ones along the floor is taken as noise). Points are read at the
//!    grains' centres and the plate edge on the line through the top layer's
//!    centres, so a line keeps the angle it has on the surface.
//! 4. **Localised.** A mechanism is a discontinuity, not a smooth decay: the
//!    median neighbourhood displacement of the block's grains within 2
//!    neighbour hops of the boundary must exceed that of the resting grains
//!    within 2 hops by at least [`MechanismOptions::min_jump`] (half) of the
//!    block's.
//! 5. **Class** (first that holds):
//!    - `face slip`: the face-side walk leaves the free surface at least 1 d
//!      below the top, i.e. the surface runs from the plate's crest-side edge
//!      and **dips toward the face** ("cracks and shear slip failure appear
//!      along the slope direction"), and its boundary is localised;
//!    - `plateau side`: the block reaches at least 2 d along the surface on
//!      the side away from the face and its boundary is localised (the
//!      "soil on the left side tends to uplift"), with no face slip;
//!    - `punching`: a localised block that reaches neither: only the grains
//!      under the plate move, or a crack runs down to the floor ("the slope
//!      soil is only squeezed directly below the loading plate");
//!    - `none`: nothing moves with the plate, or its boundary is not
//!      localised (an elastic field).
//! 6. **Angle.** For a face slip, the angle to the horizontal of the line from
//!    the plate's crest-side edge at the top surface to the exit point (the
//!    paper's reading), and of the lines from the edge to where the traced
//!    surface crosses 1 d and 3 d below the top. The traced surface is the
//!    block's lower boundary between the edge and the exit: midpoints of the
//!    block–rest neighbour pairs, binned by 1 d along the chord, the median
//!    offset of each bin.
//!
//! The detector is validated on fields with a known answer
//! ([`super::synthetic_field`], `tests/mechanism_validation.rs`), never on the
//! run it measures.

use super::profile::SlopeProfile;
use super::slip::neighbour_pairs;
use serde::Serialize;
use std::collections::VecDeque;

/// Grains are neighbours when their centres were within this many
/// (rᵢ + rⱼ) in the first frame: every grain of the first shell of a hexagonal
/// packing (1.0) and the loosely packed surface grains a contact test (1.1)
/// misses, but not the second shell (√3 ≈ 1.73).
pub const NEIGHBOUR_FACTOR: f64 = 1.35;

/// Thresholds of the reading, in units of d or of the plate's push.
#[derive(Debug, Clone, PartialEq)]
pub struct MechanismOptions {
    /// A grain moves when its displacement is at least this fraction of the
    /// plate's, and its neighbourhood's at least half that.
    pub moving_fraction: f64,
    /// Localisation: the jump across the boundary as a fraction of the
    /// block's displacement.
    pub min_jump: f64,
    /// Neighbour hops on each side of the boundary that the jump compares.
    pub band_hops: usize,
    /// How far below the top the face-side exit must lie to count as on the
    /// face, d.
    pub face_depth: f64,
    /// How far along the plateau surface a plateau-side block must reach, d.
    pub side_reach: f64,
    /// Depths below the top of the two near-surface angle readings, d.
    pub depths: [f64; 2],
    /// The face slip must dip toward the face. Only the mutant test turns it
    /// off, to show the validation depends on it.
    pub dip_toward_face: bool,
}

impl Default for MechanismOptions {
    fn default() -> Self {
        MechanismOptions {
            moving_fraction: 0.5,
            min_jump: 0.5,
            band_hops: 2,
            face_depth: 1.0,
            side_reach: 2.0,
            depths: [1.0, 3.0],
            dip_toward_face: true,
        }
    }
}

/// The plate over the window: its footprint at the window's start and how
/// far it moved down over the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlateWindow {
    /// Left end of the bottom face, m.
    pub x_min: f64,
    /// Right end of the bottom face, m.
    pub x_max: f64,
    /// Downward displacement over the window, m (≥ 0).
    pub displacement: f64,
}

/// The class of a mechanism (module doc, rule 5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, PartialOrd, Ord)]
pub enum MechanismClass {
    /// A surface from the plate's crest-side edge out through the face.
    #[serde(rename = "face slip")]
    FaceSlip,
    /// A block on the plateau side, away from the face.
    #[serde(rename = "plateau side")]
    PlateauSide,
    /// Only the grains under the plate move, or a crack runs to the floor.
    #[serde(rename = "punching")]
    Punching,
    /// Nothing moves with the plate, or nothing is localised.
    #[serde(rename = "none")]
    None,
}

impl MechanismClass {
    /// Every class, in the order of the rule.
    pub const ALL: [MechanismClass; 4] = [
        MechanismClass::FaceSlip,
        MechanismClass::PlateauSide,
        MechanismClass::Punching,
        MechanismClass::None,
    ];

    /// The name used in tables and files.
    pub fn as_str(self) -> &'static str {
        match self {
            MechanismClass::FaceSlip => "face slip",
            MechanismClass::PlateauSide => "plateau side",
            MechanismClass::Punching => "punching",
            MechanismClass::None => "none",
        }
    }

    /// Parses [`as_str`](Self::as_str)'s names.
    pub fn parse(text: &str) -> Option<MechanismClass> {
        Self::ALL.into_iter().find(|c| c.as_str() == text)
    }
}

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

/// The reading of one window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mechanism {
    /// The class.
    pub class: MechanismClass,
    /// Face slip: the angle to the horizontal of the line from the plate's
    /// crest-side edge to the exit point, degrees.
    pub angle_deg: Option<f64>,
    /// Face slip: the angle of the line from the edge to where the surface
    /// crosses the first of [`MechanismOptions::depths`] (1 d), degrees.
    pub angle_shallow_deg: Option<f64>,
    /// The same at the second depth (3 d), degrees.
    pub angle_deep_deg: Option<f64>,
    /// The plate's crest-side edge at the top surface, m.
    pub edge: [f64; 2],
    /// The exit point, m.
    pub exit: Option<[f64; 2]>,
    /// Where the surface leaves the slope.
    pub exit_on: Option<ExitOn>,
    /// The traced surface from the edge to the exit, m.
    pub trace: Vec<[f64; 2]>,
    /// Grains in the block.
    pub block_grains: usize,
    /// The jump across the reported boundary, fraction of the block's displacement.
    pub jump: f64,
    /// The displacement a grain needed to move, m.
    pub threshold_m: f64,
    /// Why this class, with the numbers.
    pub reason: String,
    /// Which grains are in the block.
    #[serde(skip)]
    pub block: Vec<bool>,
}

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

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// How a walk along the free surface ended.
#[derive(Debug, Clone, Copy)]
enum WalkEnd {
    /// At a resting surface grain, after the last moving one.
    Rest { last: usize, rest: usize },
    /// The surface ran out (the toe): the whole surface beyond moved.
    Toe { last: usize },
}

/// A walk from a plate edge along the surface while the block holds it.
struct Walk {
    edge: [f64; 2],
    side: f64,
    run: usize,
    end: Option<WalkEnd>,
}

fn walk(r: &Reference, block: &[bool], x_edge: f64, side: f64) -> Walk {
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
            end = Some(WalkEnd::Toe { last: k });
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
/// measures what that costs the angle.
fn exit_of(r: &Reference, block: &[bool], w: &Walk) -> Option<([f64; 2], ExitOn)> {
    exit_segment(r, block, w).map(|(a, b, on)| ([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])], on))
}

/// Where a walk leaves the slope: between two grain centres, the last of the
/// block and the first at rest, on the surface or, when the whole surface
/// moved, on the floor layer.
fn exit_segment(r: &Reference, block: &[bool], w: &Walk) -> Option<([f64; 2], [f64; 2], ExitOn)> {
    let on_floor = |k: usize| r.pos[k][1] - r.radius[k] < r.profile.floor_y + 0.5 * r.profile.d;
    match w.end? {
        // A block that comes down to the floor layer has reached the toe.
        WalkEnd::Rest { last, rest } if !on_floor(rest) => {
            Some((centre(r, last), centre(r, rest), ExitOn::Face))
        }
        WalkEnd::Rest { last, .. } | WalkEnd::Toe { last } => {
            // Along the floor layer from the toe inward while the block holds
            // it (one resting grain is noise).
            let beyond = |k: usize| w.side * (r.pos[k][0] - w.edge[0]);
            let mut floor: Vec<usize> = (0..r.len())
                .filter(|&k| on_floor(k) && beyond(k) > 0.0)
                .collect();
            floor.sort_by(|&a, &b| beyond(b).total_cmp(&beyond(a)));
            let mut inner: Option<usize> = None;
            let mut gap: Option<usize> = None;
            let mut rest: Option<usize> = None;
            for &k in &floor {
                if block[k] {
                    inner = Some(k);
                    gap = None;
                } else if inner.is_none() {
                    continue;
                } else if gap.is_none() {
                    gap = Some(k);
                } else {
                    rest = gap;
                    break;
                }
            }
            let rest = rest.or(gap);
            let Some(inner) = inner else {
                let c = centre(r, last);
                return Some((c, c, ExitOn::Face));
            };
            let a = centre(r, inner);
            let b = rest.map_or([w.edge[0], a[1]], |k| [r.pos[k][0], a[1]]);
            Some((a, b, ExitOn::Floor))
        }
    }
}

/// Grains within `hops` of the boundary of `block`, on each side, among
/// those `keep` allows.
fn bands(
    r: &Reference,
    block: &[bool],
    hops: usize,
    keep: &dyn Fn(usize) -> bool,
) -> (Vec<usize>, Vec<usize>) {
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
    let (mut inner, mut outer) = (Vec::new(), Vec::new());
    for k in 0..n {
        if dist[k] != usize::MAX && keep(k) {
            if block[k] {
                inner.push(k);
            } else {
                outer.push(k);
            }
        }
    }
    (inner, outer)
}

/// The jump across the boundary: (block side − rest side) / block side, of
/// the median neighbourhood displacements in the bands.
fn jump(
    r: &Reference,
    s: &[f64],
    block: &[bool],
    hops: usize,
    keep: &dyn Fn(usize) -> bool,
) -> f64 {
    let (inner, outer) = bands(r, block, hops, keep);
    if inner.is_empty() {
        return 0.0;
    }
    let mi = median(&mut inner.iter().map(|&k| s[k]).collect::<Vec<_>>());
    let mo = if outer.is_empty() {
        0.0
    } else {
        median(&mut outer.iter().map(|&k| s[k]).collect::<Vec<_>>())
    };
    if mi > 0.0 {
        (mi - mo) / mi
    } else {
        0.0
    }
}

/// A plate edge on the line through the top layer's centres (a radius
/// below the top surface), where every point of the reading lies: surface
/// and floor grains are read at their centres, so a line keeps the angle it
/// has on the surface.
fn edge_point(r: &Reference, x_edge: f64) -> [f64; 2] {
    [x_edge, r.profile.top_at(x_edge) - 0.5 * r.profile.d]
}

/// Midpoints of the block–rest neighbour pairs on the `side` of `edge`.
fn boundary_points(r: &Reference, block: &[bool], edge: [f64; 2], side: f64) -> Vec<[f64; 2]> {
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
fn trace(r: &Reference, boundary: &[[f64; 2]], edge: [f64; 2], exit: [f64; 2]) -> Vec<[f64; 2]> {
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
fn angle_at_depth(trace: &[[f64; 2]], edge: [f64; 2], depth: f64, side: f64) -> Option<f64> {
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

fn chord_angle(edge: [f64; 2], exit: [f64; 2], side: f64) -> f64 {
    (edge[1] - exit[1])
        .atan2(side * (exit[0] - edge[0]))
        .to_degrees()
}

/// Reads the mechanism of the window from `reference` to `current` (m).
pub fn detect(
    r: &Reference,
    current: &[[f64; 2]],
    plate: PlateWindow,
    o: &MechanismOptions,
) -> Mechanism {
    let n = r.len().min(current.len());
    let d = r.profile.d;
    let sigma = r.profile.face_side;
    let (x_face, x_plateau) = if sigma > 0.0 {
        (plate.x_max, plate.x_min)
    } else {
        (plate.x_min, plate.x_max)
    };
    let edge = edge_point(r, x_face);
    let mut out = Mechanism {
        class: MechanismClass::None,
        angle_deg: None,
        angle_shallow_deg: None,
        angle_deep_deg: None,
        edge,
        exit: None,
        exit_on: None,
        trace: vec![],
        block_grains: 0,
        jump: 0.0,
        threshold_m: 0.0,
        reason: String::new(),
        block: vec![false; r.len()],
    };
    let disp: Vec<[f64; 2]> = (0..r.len())
        .map(|k| {
            let v = if k < n {
                [current[k][0] - r.pos[k][0], current[k][1] - r.pos[k][1]]
            } else {
                [0.0, 0.0]
            };
            if v[0].is_finite() && v[1].is_finite() {
                v
            } else {
                [0.0, 0.0]
            }
        })
        .collect();
    let u: Vec<f64> = disp.iter().map(|v| v[0].hypot(v[1])).collect();
    // The neighbourhood's displacement: the component-wise median over the
    // grain and its neighbours. A block moves together, so its grains keep
    // their displacement; independent noise on resting grains averages out.
    let smoothed: Vec<f64> = (0..r.len())
        .map(|k| {
            let around = || std::iter::once(k).chain(r.adj[k].iter().map(|&j| j as usize));
            let mut x: Vec<f64> = around().map(|j| disp[j][0]).collect();
            let mut y: Vec<f64> = around().map(|j| disp[j][1]).collect();
            median(&mut x).hypot(median(&mut y))
        })
        .collect();
    let scale = if plate.displacement > 0.0 {
        plate.displacement
    } else {
        let mut v = smoothed.clone();
        v.sort_by(f64::total_cmp);
        v.get(v.len() * 95 / 100).copied().unwrap_or(0.0)
    };
    if scale.partial_cmp(&(1e-9 * d)) != Some(std::cmp::Ordering::Greater) {
        out.reason = "nothing moved over the window".into();
        return out;
    }
    let tau = o.moving_fraction * scale;
    // A grain moves when it moved at least tau and its neighbourhood at least
    // half that: a thin tip of a block keeps its grains, a resting grain
    // thrown by noise does not join.
    let moves = |k: usize| u[k] >= tau && smoothed[k] >= 0.5 * tau;
    out.threshold_m = tau;
    // The grains the plate pushes: those within 1.5 d of its bottom face (at
    // the highest top under the footprint), which includes the grains right
    // beside its corners that a sliding block drags along.
    let top_under = (0..r.len())
        .filter(|&k| {
            let x = r.pos[k][0];
            x >= plate.x_min - r.radius[k] && x <= plate.x_max + r.radius[k]
        })
        .map(|k| r.pos[k][1] + r.radius[k])
        .fold(f64::NEG_INFINITY, f64::max);
    let near_plate = |k: usize| {
        let [x, y] = r.pos[k];
        let dx = (plate.x_min - x).max(0.0).max(x - plate.x_max);
        dx.hypot(y - top_under) <= 1.5 * d
    };
    let mut block = vec![false; r.len()];
    let mut q: VecDeque<usize> = (0..r.len())
        .filter(|&k| near_plate(k) && moves(k))
        .collect();
    for &k in &q {
        block[k] = true;
    }
    while let Some(k) = q.pop_front() {
        for &j in &r.adj[k] {
            let j = j as usize;
            if !block[j] && moves(j) {
                block[j] = true;
                q.push_back(j);
            }
        }
    }
    // One layer more: the block's own grains at its rim (the tip where it
    // meets the surface) moved with it but have few moving neighbours.
    let rim: Vec<usize> = (0..r.len())
        .filter(|&k| !block[k] && u[k] >= tau && r.adj[k].iter().any(|&j| block[j as usize]))
        .collect();
    for k in rim {
        block[k] = true;
    }
    out.block_grains = block.iter().filter(|&&b| b).count();
    if out.block_grains == 0 {
        out.reason = format!(
            "no grain under the plate moved {:.3} mm (half the plate's {:.3} mm)",
            tau * 1e3,
            scale * 1e3
        );
        out.block = block;
        return out;
    }
    let face = walk(r, &block, x_face, sigma);
    let plat = walk(r, &block, x_plateau, -sigma);
    let beyond = |side: f64, x0: f64| move |k: usize| side * (r.pos[k][0] - x0) > -0.5 * d;
    let jump_face = jump(r, &smoothed, &block, o.band_hops, &beyond(sigma, x_face));
    let jump_plat = jump(
        r,
        &smoothed,
        &block,
        o.band_hops,
        &beyond(-sigma, x_plateau),
    );
    let jump_all = jump(r, &smoothed, &block, o.band_hops, &|_| true);

    // The candidate a face slip is read from: the face side's walk, or
    // (mutant only) whichever walk runs farther.
    let candidate = if o.dip_toward_face || face.run >= plat.run {
        (&face, jump_face)
    } else {
        (&plat, jump_plat)
    };
    let (w, jw) = candidate;
    if w.run > 0 {
        if let Some((exit, on)) = exit_of(r, &block, w) {
            let boundary = boundary_points(r, &block, w.edge, w.side);
            let dips =
                exit[1] <= w.edge[1] - o.face_depth * d && w.side * (exit[0] - w.edge[0]) > 0.0;
            if (dips || !o.dip_toward_face) && jw >= o.min_jump {
                out.class = MechanismClass::FaceSlip;
                out.edge = w.edge;
                out.exit = Some(exit);
                out.exit_on = Some(on);
                out.angle_deg = Some(chord_angle(w.edge, exit, w.side).abs());
                out.trace = trace(r, &boundary, w.edge, exit);
                out.angle_shallow_deg = angle_at_depth(&out.trace, w.edge, o.depths[0] * d, w.side);
                out.angle_deep_deg = angle_at_depth(&out.trace, w.edge, o.depths[1] * d, w.side);
                out.jump = jw;
                out.reason = format!(
                    "the block ({} grains) leaves the slope through the {} at ({:.1}, {:.1}) mm, {:.1} d below the top; jump {:.2}",
                    out.block_grains,
                    if on == ExitOn::Face { "face" } else { "floor" },
                    exit[0] * 1e3,
                    exit[1] * 1e3,
                    (w.edge[1] - exit[1]) / d,
                    jw
                );
                out.block = block;
                return out;
            }
        }
    }
    let face_note = match exit_of(r, &block, &face) {
        Some((e, _)) if face.run > 0 => format!(
            "on the face side it comes out {:.1} d below the top ({:.1} d needed)",
            (face.edge[1] - e[1]) / d,
            o.face_depth
        ),
        _ => "nothing beside the plate on the face side moves with it".to_string(),
    };
    if plat.run as f64 >= o.side_reach && jump_plat >= o.min_jump {
        out.class = MechanismClass::PlateauSide;
        out.jump = jump_plat;
        out.reason = format!(
            "the block reaches {} d along the plateau away from the face; {face_note}; jump {:.2}",
            plat.run, jump_plat
        );
    } else if jump_all >= o.min_jump {
        out.class = MechanismClass::Punching;
        out.jump = jump_all;
        out.reason = format!(
            "a localised block of {} grains under the plate; {face_note}; jump {:.2}",
            out.block_grains, jump_all
        );
    } else {
        out.jump = jump_all;
        out.reason = format!(
            "the displacement decays without a discontinuity (jump {:.2} < {})",
            jump_all, o.min_jump
        );
    }
    out.block = block;
    out
}

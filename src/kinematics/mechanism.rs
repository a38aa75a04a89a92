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
//! 1. **Moving, at two levels.** A grain *moves at level τ* when it moved at
//!    least τ and the component-wise median of its own and its neighbours'
//!    displacements (grains whose centres were within
//!    [`NEIGHBOUR_FACTOR`](super::reference::NEIGHBOUR_FACTOR)
//!    (rᵢ + rⱼ) in the first frame) is at least τ/2, so one noisy grain does
//!    not move a boundary. The first level is τ₁ = U/2
//!    ([`MechanismOptions::moving_fraction`]). When it reads no face slip, a
//!    second level τ₂ = max(U/8, 4 s) is read (a slower block beside a
//!    faster one), s the field's grain-scale scatter (the standard deviation
//!    that the median absolute difference of neighbours' displacement
//!    components gives for independent Gaussian noise); none when τ₂ ≥ τ₁.
//!    Its reading replaces the first only when it is a face slip.
//! 2. **The block.** The grains that move, connected, through neighbours, to
//!    the grains within 1.5 d of the plate's bottom face ("the soil moving
//!    with the plate's push"), and one layer more: the grains at its rim that
//!    moved at least τ themselves (a block's tip where it meets the surface
//!    has few moving neighbours). A grain that moves on its own elsewhere (a
//!    grain rolling down the face) is not part of it.
//! 3. **Where it comes out** ([`super::boundary`]). From each edge of the
//!    plate, walk along the free surface (the highest grain of each 1 d
//!    column) away from the plate, to the farthest surface grain that belongs
//!    to the block (the block is connected through the slope, so a resting
//!    surface grain over the thin tip of a shallow wedge does not end it).
//!    The face-side exit is midway between that grain and the next surface
//!    grain or, when the block reaches the floor layer, midway between the
//!    innermost floor grain of the block and the next resting one (one
//!    resting grain between moving ones along the floor is taken as noise).
//!    Points are read at the grains' centres and the plate edge on the line
//!    through the top layer's centres, so a line keeps the angle it has on
//!    the surface. The exit's *kind* is `toe` within
//!    [`MechanismOptions::toe_radius`] (2 d) of the toe point (the centre of
//!    the floor layer's outermost grain), else `face` or `floor` as the walk
//!    left the slope; its *depth* is its height below the crest, both at the
//!    grains' centres.
//! 4. **Localised.** A mechanism is a discontinuity, not a smooth decay: the
//!    median neighbourhood displacement of the block's grains within 2
//!    neighbour hops of the boundary must exceed that of the resting grains
//!    within 2 hops by at least [`MechanismOptions::min_jump`] (half) of the
//!    block's, on the face side of the plate for a face slip, and at the
//!    second level on the whole boundary as well.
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
//! 6. **Angles.** For a face slip, the angle to the horizontal of the line
//!    from the plate's crest-side edge to the exit point (the chord, the
//!    paper's reading); the inclination of the least-squares line through the
//!    traced surface; and the lines from the edge to where the traced surface
//!    crosses 1 d and 3 d below the top. The traced surface is the block's
//!    lower boundary between the edge and the exit: the edge, the midpoints
//!    of the block–rest neighbour pairs binned by 1 d along the chord (the
//!    median offset of each bin), and the exit.
//!
//! The detector is validated on fields with a known answer
//! (`synthetic_field`, `tests/mechanism_validation.rs`), never on the
//! run it measures.

use super::boundary::{
    angle_at_depth, boundary_points, chord_angle, edge_point, exit_depth_d, exit_kind, exit_of,
    fit_angle, median, trace, walk, Bands,
};
pub use super::boundary::{ExitKind, ExitOn};
use super::reference::Reference;
use serde::Serialize;
use std::collections::VecDeque;

/// A rule of the reading changed or left out. Only the validation's mutant
/// tests set one (`tests/mechanism_validation.rs`), to show that each rule
/// decides at least one case with a known answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mutant {
    /// Rule 1 without the neighbourhood: a grain moves on its own
    /// displacement alone.
    NoNeighbourhood,
    /// Rule 2 without the rim layer.
    NoRim,
    /// Rule 3 without the floor walk: a block that reaches the floor leaves
    /// where the surface walk ends.
    NoFloorWalk,
    /// Rule 4 left out: every block is localised.
    NoJump,
    /// Rule 5 without the dip toward the face: whichever walk runs farther
    /// along the surface is read as the slip.
    NoDip,
    /// Rule 1 at the first level only.
    OneLevel,
    /// Rule 1's second level read whatever the grain-scale scatter.
    NoScatterGuard,
    /// Rule 4 at the second level on the face side's boundary only.
    FaceSideOnly,
}

/// Thresholds of the reading, in units of d or of the plate's push.
#[derive(Debug, Clone, PartialEq)]
pub struct MechanismOptions {
    /// A grain moves when its displacement is at least this fraction of the
    /// plate's, and its neighbourhood's at least half that: the first level.
    pub moving_fraction: f64,
    /// The second level, a fraction of the plate's push, read when the first
    /// finds no face slip: a slower block beside a faster one.
    pub slow_fraction: f64,
    /// The second level is at least this multiple of the field's grain-scale
    /// scatter.
    pub scatter_ratio: f64,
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
    /// An exit within this distance of the toe point is a toe exit, d.
    pub toe_radius: f64,
    /// A rule changed, for the mutant tests only.
    pub mutant: Option<Mutant>,
}

impl Default for MechanismOptions {
    fn default() -> Self {
        MechanismOptions {
            moving_fraction: 0.5,
            slow_fraction: 0.125,
            scatter_ratio: 4.0,
            min_jump: 0.5,
            band_hops: 2,
            face_depth: 1.0,
            side_reach: 2.0,
            depths: [1.0, 3.0],
            toe_radius: 2.0,
            mutant: None,
        }
    }
}

impl MechanismOptions {
    fn keeps(&self, m: Mutant) -> bool {
        self.mutant != Some(m)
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

/// The reading of one window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Mechanism {
    /// The class.
    pub class: MechanismClass,
    /// Face slip: the angle to the horizontal of the line from the plate's
    /// crest-side edge to the exit point (the chord), degrees.
    pub angle_deg: Option<f64>,
    /// Face slip: the inclination of the least-squares line through the
    /// traced surface ([`fit_angle`]), degrees.
    pub fit_angle_deg: Option<f64>,
    /// Face slip: the angle of the line from the edge to where the surface
    /// crosses the first of [`MechanismOptions::depths`] (1 d), degrees.
    pub angle_shallow_deg: Option<f64>,
    /// The same at the second depth (3 d), degrees.
    pub angle_deep_deg: Option<f64>,
    /// The plate's crest-side edge on the line through the top layer's
    /// centres, m: where the chord starts (the same at every frame).
    pub edge: [f64; 2],
    /// The exit point, m.
    pub exit: Option<[f64; 2]>,
    /// Where the walk left the slope: through the face or along the floor.
    pub exit_on: Option<ExitOn>,
    /// The exit's kind: face, toe (within [`MechanismOptions::toe_radius`]
    /// of the toe point) or floor.
    pub exit_kind: Option<ExitKind>,
    /// The exit's depth below the crest, d ([`exit_depth_d`]).
    pub exit_depth_d: Option<f64>,
    /// The mean particle diameter the depths are in, m.
    pub d_m: f64,
    /// The traced surface from the edge to the exit, m.
    pub trace: Vec<[f64; 2]>,
    /// Grains in the block.
    pub block_grains: usize,
    /// The jump across the reported boundary, fraction of the block's displacement.
    pub jump: f64,
    /// The displacement a grain needed to move, m: the level the block was
    /// read at.
    pub threshold_m: f64,
    /// The field's grain-scale scatter, m (rule 1's guard on the second
    /// level), when the first level read no face slip.
    pub scatter_m: Option<f64>,
    /// Why this class, with the numbers.
    pub reason: String,
    /// Which grains are in the block.
    #[serde(skip)]
    pub block: Vec<bool>,
}

/// Each grain's displacement over the window and its neighbourhood's.
struct Displacements {
    /// The displacement magnitude, m.
    u: Vec<f64>,
    /// The magnitude of the component-wise median over the grain and its
    /// neighbours, m.
    smoothed: Vec<f64>,
    /// The displacement, m.
    disp: Vec<[f64; 2]>,
}

impl Displacements {
    fn new(r: &Reference, current: &[[f64; 2]]) -> Displacements {
        let n = r.len().min(current.len());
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
        Displacements { u, smoothed, disp }
    }

    /// The grain-scale scatter, m: 1.4826 × the median absolute difference
    /// of neighbours' displacement components, over √2 (the standard
    /// deviation of independent Gaussian noise on each grain; a block that
    /// moves together adds only the pairs across its boundary).
    fn scatter(&self, r: &Reference) -> f64 {
        let disp = &self.disp;
        let mut differences: Vec<f64> = Vec::with_capacity(6 * r.len());
        for i in 0..r.len() {
            for j in r.adj[i].iter().map(|&j| j as usize).filter(|&j| j > i) {
                differences.push((disp[i][0] - disp[j][0]).abs());
                differences.push((disp[i][1] - disp[j][1]).abs());
            }
        }
        let s = 1.4826 * median(&mut differences) / std::f64::consts::SQRT_2;
        if s.is_finite() {
            s
        } else {
            0.0
        }
    }
}

/// The plate's two edges: (crest side, plateau side), m.
fn plate_edges(r: &Reference, plate: PlateWindow) -> (f64, f64) {
    if r.profile.face_side > 0.0 {
        (plate.x_max, plate.x_min)
    } else {
        (plate.x_min, plate.x_max)
    }
}

/// A reading with no mechanism yet, at the plate's crest-side edge.
fn empty(r: &Reference, plate: PlateWindow) -> Mechanism {
    Mechanism {
        class: MechanismClass::None,
        angle_deg: None,
        fit_angle_deg: None,
        angle_shallow_deg: None,
        angle_deep_deg: None,
        edge: edge_point(r, plate_edges(r, plate).0),
        exit: None,
        exit_on: None,
        exit_kind: None,
        exit_depth_d: None,
        d_m: r.profile.d,
        trace: vec![],
        block_grains: 0,
        jump: 0.0,
        threshold_m: 0.0,
        scatter_m: None,
        reason: String::new(),
        block: vec![false; r.len()],
    }
}

/// Reads the mechanism of the window from `reference` to `current` (m).
pub fn detect(
    r: &Reference,
    current: &[[f64; 2]],
    plate: PlateWindow,
    o: &MechanismOptions,
) -> Mechanism {
    let f = Displacements::new(r, current);
    let scale = if plate.displacement > 0.0 {
        plate.displacement
    } else {
        let mut v = f.smoothed.clone();
        v.sort_by(f64::total_cmp);
        v.get(v.len() * 95 / 100).copied().unwrap_or(0.0)
    };
    if scale.partial_cmp(&(1e-9 * r.profile.d)) != Some(std::cmp::Ordering::Greater) {
        let mut out = empty(r, plate);
        out.reason = "nothing moved over the window".into();
        return out;
    }
    let first = read_at(r, &f, plate, o.moving_fraction * scale, scale, false, o);
    if first.class == MechanismClass::FaceSlip || !o.keeps(Mutant::OneLevel) {
        return first;
    }
    // A slower block beside a faster one: the second level, clear of the
    // grain-scale scatter, and below the first.
    let scatter = f.scatter(r);
    let guard = if o.keeps(Mutant::NoScatterGuard) {
        o.scatter_ratio * scatter
    } else {
        0.0
    };
    let tau = (o.slow_fraction * scale).max(guard);
    let mut out = if tau < o.moving_fraction * scale {
        let second = read_at(r, &f, plate, tau, scale, true, o);
        if second.class == MechanismClass::FaceSlip {
            second
        } else {
            first
        }
    } else {
        first
    };
    out.scatter_m = Some(scatter);
    out
}

/// The block of the grains that moved at least `tau` (rules 1 and 2).
fn block_at(
    r: &Reference,
    f: &Displacements,
    plate: PlateWindow,
    tau: f64,
    o: &MechanismOptions,
) -> Vec<bool> {
    let d = r.profile.d;
    let (u, smoothed) = (&f.u, &f.smoothed);
    // A grain moves when it moved at least tau and its neighbourhood at least
    // half that: a thin tip of a block keeps its grains, a resting grain
    // thrown by noise does not join.
    let neighbourhood = o.keeps(Mutant::NoNeighbourhood);
    let moves = |k: usize| u[k] >= tau && (!neighbourhood || smoothed[k] >= 0.5 * tau);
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
    if o.keeps(Mutant::NoRim) {
        // One layer more: the block's own grains at its rim (the tip where it
        // meets the surface) moved with it but have few moving neighbours.
        let rim: Vec<usize> = (0..r.len())
            .filter(|&k| !block[k] && u[k] >= tau && r.adj[k].iter().any(|&j| block[j as usize]))
            .collect();
        for k in rim {
            block[k] = true;
        }
    }
    block
}

/// The reading at one displacement level `tau` (m) of the plate's push
/// `scale` (m): rules 2–6; at the `second` level a face slip's whole
/// boundary must be localised, not only its face side.
#[allow(clippy::too_many_arguments)]
fn read_at(
    r: &Reference,
    f: &Displacements,
    plate: PlateWindow,
    tau: f64,
    scale: f64,
    second: bool,
    o: &MechanismOptions,
) -> Mechanism {
    let d = r.profile.d;
    let sigma = r.profile.face_side;
    let (x_face, x_plateau) = plate_edges(r, plate);
    let mut out = empty(r, plate);
    out.threshold_m = tau;
    let block = block_at(r, f, plate, tau, o);
    out.block_grains = block.iter().filter(|&&b| b).count();
    if out.block_grains == 0 {
        out.reason = format!(
            "no grain under the plate moved {:.3} mm ({:.2} of the plate's {:.3} mm)",
            tau * 1e3,
            tau / scale,
            scale * 1e3
        );
        out.block = block;
        return out;
    }
    let smoothed = &f.smoothed;
    let floor_walk = o.keeps(Mutant::NoFloorWalk);
    let face = walk(r, &block, x_face, sigma);
    let plat = walk(r, &block, x_plateau, -sigma);
    let beyond = |side: f64, x0: f64| move |k: usize| side * (r.pos[k][0] - x0) > -0.5 * d;
    let localised = |j: f64| j >= o.min_jump || !o.keeps(Mutant::NoJump);
    let bands = Bands::new(r, &block, o.band_hops);
    let jump_face = bands.jump(smoothed, &block, &beyond(sigma, x_face));
    let jump_plat = bands.jump(smoothed, &block, &beyond(-sigma, x_plateau));
    let jump_all = bands.jump(smoothed, &block, &|_| true);

    // The candidate a face slip is read from: the face side's walk, or
    // (mutant only) whichever walk runs farther.
    let dip_rule = o.keeps(Mutant::NoDip);
    let (w, jw) = if dip_rule || face.run >= plat.run {
        (&face, jump_face)
    } else {
        (&plat, jump_plat)
    };
    if w.run > 0 {
        if let Some((exit, on)) = exit_of(r, &block, w, floor_walk) {
            let dips =
                exit[1] <= w.edge[1] - o.face_depth * d && w.side * (exit[0] - w.edge[0]) > 0.0;
            let whole = !second || !o.keeps(Mutant::FaceSideOnly) || localised(jump_all);
            if (dips || !dip_rule) && localised(jw) && whole {
                let boundary = boundary_points(r, &block, w.edge, w.side);
                let kind = exit_kind(&r.profile, exit, on, o.toe_radius);
                let depth = exit_depth_d(&r.profile, exit);
                out.class = MechanismClass::FaceSlip;
                out.edge = w.edge;
                out.exit = Some(exit);
                out.exit_on = Some(on);
                out.exit_kind = Some(kind);
                out.exit_depth_d = Some(depth);
                out.angle_deg = Some(chord_angle(w.edge, exit, w.side).abs());
                out.trace = trace(r, &boundary, w.edge, exit);
                out.fit_angle_deg = fit_angle(&out.trace, w.side);
                out.angle_shallow_deg = angle_at_depth(&out.trace, w.edge, o.depths[0] * d, w.side);
                out.angle_deep_deg = angle_at_depth(&out.trace, w.edge, o.depths[1] * d, w.side);
                out.jump = jw;
                out.reason = format!(
                    "the block ({} grains moving at least {:.2} of the plate's push) leaves the slope through the {} at ({:.1}, {:.1}) mm, {depth:.1} d below the crest; jump {jw:.2}",
                    out.block_grains,
                    tau / scale,
                    kind.as_str(),
                    exit[0] * 1e3,
                    exit[1] * 1e3,
                );
                out.block = block;
                return out;
            }
        }
    }
    let face_note = match exit_of(r, &block, &face, floor_walk) {
        Some((e, _)) if face.run > 0 => format!(
            "on the face side it comes out {:.1} d below the top ({:.1} d needed)",
            (face.edge[1] - e[1]) / d,
            o.face_depth
        ),
        _ => "nothing beside the plate on the face side moves with it".to_string(),
    };
    if plat.run as f64 >= o.side_reach && localised(jump_plat) {
        out.class = MechanismClass::PlateauSide;
        out.jump = jump_plat;
        out.reason = format!(
            "the block reaches {} d along the plateau away from the face; {face_note}; jump {:.2}",
            plat.run, jump_plat
        );
    } else if localised(jump_all) {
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

//! Displacement fields with a known answer, prescribed on a real packing, to
//! validate the mechanism reading ([`super::mechanism`]).
//!
//! A face-side mechanism is a block above a boundary curve from the plate's
//! crest-side edge (`synthetic_shape`): a plane, a circular arc, a
//! vertical drop that curves toward the face, a thin slab along the face;
//! the block's grains slide along the curve. The grains under the plate go
//! down with it. Mechanisms without a face-side boundary: a punch under the
//! plate, a smooth elastic field, a block heaving on the plateau side.
//! Mixed fields combine them: a bearing failure with a face slip, and a slow
//! block beside a fast punch.
//!
//! Each field moves its grains by `U` (the plate's push; a slow block by a
//! stated fraction of it), 0 elsewhere, then adds independent Gaussian noise
//! of standard deviation `noise · U` to both components of every grain's
//! displacement, block and rest alike. A field with a face-side boundary
//! carries its known answer ([`Known`]): the exit point, its kind, its depth
//! and both angles, computed from the curve by the reading's own
//! definitions.

use super::boundary::{exit_depth_d, exit_kind, ExitKind, ExitOn};
use super::mechanism::{MechanismOptions, PlateWindow};
use super::reference::Reference;
use super::synthetic_shape::{
    curve, exit_along, known_trace, region, thinnest_d, Curve, Exit, Polygon,
};
use crate::geom::rng::SplitMix64;

/// A prescribed field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldKind {
    /// Grains above a plane through the plate's crest-side edge, dipping
    /// toward the face at `angle_deg`, slide down it; the grains under the
    /// plate (and within a grain of its crest-side corner) down to 3 d go down
    /// with the plate. A plane steeper than the line from the edge to the toe
    /// comes out through the floor.
    Block {
        /// Angle of the plane to the horizontal, degrees.
        angle_deg: f64,
    },
    /// A circular arc from the edge to the face point `exit_depth_d` below
    /// the crest, sagging below its chord by `sag` of the chord's length.
    Arc {
        /// Depth of the exit below the crest, d.
        exit_depth_d: f64,
        /// Sagitta over chord length.
        sag: f64,
    },
    /// Straight down from the edge for `vertical_d`, then a circular arc of
    /// radius `radius_d` tangent to the drop, turning toward the face, then
    /// level, until it comes out.
    VerticalThenArc {
        /// Length of the vertical drop, d.
        vertical_d: f64,
        /// Radius of the arc, d.
        radius_d: f64,
    },
    /// A slab of `thickness_d` along the face: down from the edge to the
    /// slab's base (the face line moved in by the thickness), along it, and
    /// out to the face at `exit_depth_d` below the crest (through the floor
    /// when the base reaches the floor first).
    Slab {
        /// Thickness normal to the face, d.
        thickness_d: f64,
        /// Depth below the crest at which the slab's lower end comes out, d.
        exit_depth_d: f64,
    },
    /// A bearing failure and a face slip at once: the grains under the plate
    /// down to 3 d go down, a passive wedge heaves on the plateau side at
    /// `heave_deg` ([`FieldKind::PlateauHeave`]), and a block slides on the
    /// face side along a plane at `angle_deg` ([`FieldKind::Block`]).
    BearingAndFace {
        /// The face-side plane, degrees.
        angle_deg: f64,
        /// The plateau-side plane, degrees.
        heave_deg: f64,
    },
    /// A fast punch (the grains under the plate down to `punch_depth_d` go
    /// down by U) beside a slow block above a plane at `angle_deg` from the
    /// edge, sliding down it by `speed` × U.
    SlowBlock {
        /// The plane, degrees.
        angle_deg: f64,
        /// The block's displacement as a fraction of the plate's.
        speed: f64,
        /// Depth of the punched column, d.
        punch_depth_d: f64,
    },
    /// Only the grains under the plate, down to `depth_d` diameters, move down.
    Punch {
        /// Depth of the punched column, d.
        depth_d: f64,
    },
    /// A smooth field: every grain moves down by U·exp(−r/L), r its distance
    /// from the middle of the plate's footprint.
    Elastic {
        /// Decay length L, d.
        decay_d: f64,
    },
    /// A passive wedge on the plateau side: the grains under the plate down
    /// to 3 d go down with it, and the grains beyond its plateau-side edge
    /// above a plane that rises at `angle_deg` from the bottom of that zone
    /// toward the plateau heave up along it.
    PlateauHeave {
        /// Angle of the plane to the horizontal, degrees.
        angle_deg: f64,
    },
}

impl FieldKind {
    /// The face-side boundary curve of the kind, if it has one.
    fn curve(self) -> Option<Curve> {
        Some(match self {
            FieldKind::Block { angle_deg }
            | FieldKind::BearingAndFace { angle_deg, .. }
            | FieldKind::SlowBlock { angle_deg, .. } => Curve::Plane { angle_deg },
            FieldKind::Arc { exit_depth_d, sag } => Curve::Arc { exit_depth_d, sag },
            FieldKind::VerticalThenArc {
                vertical_d,
                radius_d,
            } => Curve::VerticalThenArc {
                vertical_d,
                radius_d,
            },
            FieldKind::Slab {
                thickness_d,
                exit_depth_d,
            } => Curve::Slab {
                thickness_d,
                exit_depth_d,
            },
            FieldKind::Punch { .. }
            | FieldKind::Elastic { .. }
            | FieldKind::PlateauHeave { .. } => return None,
        })
    }
}

/// Where the plate sits and how far it pushed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldPlate {
    /// Distance from the crest corner to the plate's crest-side edge, m.
    pub setback: f64,
    /// Plate width, m.
    pub width: f64,
    /// The push U, m.
    pub push: f64,
}

impl FieldPlate {
    /// The footprint on `r`'s slope, as the mechanism reading takes it.
    pub fn window(&self, r: &Reference) -> PlateWindow {
        let p = &r.profile;
        let edge = p.crest[0] - p.face_side * self.setback;
        let far = edge - p.face_side * self.width;
        PlateWindow {
            x_min: edge.min(far),
            x_max: edge.max(far),
            displacement: self.push,
        }
    }
}

/// Gaussian sample (Box–Muller).
fn gauss(rng: &mut SplitMix64) -> f64 {
    let u1 = rng.uniform().max(1e-300);
    let u2 = rng.uniform();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The known answer of a field with a face-side boundary.
#[derive(Debug, Clone, PartialEq)]
pub struct Known {
    /// The plate's crest-side edge, where the boundary starts, m.
    pub edge: [f64; 2],
    /// Where the boundary comes out, m: on the line through the surface
    /// grains' centres, or on the floor layer's centres.
    pub exit: [f64; 2],
    /// Through the face or along the floor.
    pub exit_on: ExitOn,
    /// The exit's kind under the reading's toe radius.
    pub exit_kind: ExitKind,
    /// The exit's depth below the crest, d.
    pub exit_depth_d: f64,
    /// The chord from the edge to the exit, degrees.
    pub angle_deg: f64,
    /// The least-squares line through the curve's trace (sampled as the
    /// reading samples its traced surface), degrees.
    pub fit_angle_deg: f64,
    /// The boundary from the edge to the exit, m.
    pub boundary: Vec<[f64; 2]>,
    /// How thick the block is at its thinnest short of its exit, d
    /// ([`Known::resolvable`]).
    pub thinnest_d: f64,
}

impl Known {
    /// Whether 3 mm grains can show this block: the centre of every surface
    /// grain from the crest to 3 d before the exit, and the crest corner,
    /// lie at least 1 d above the boundary (a thinner layer leaves a grain in
    /// its middle with fewer than half its neighbours in the block, so the
    /// neighbourhood median cannot hold it), and the exit lies at least half
    /// a grain beyond the face rule's 1 d below the crest.
    pub fn resolvable(&self) -> bool {
        self.thinnest_d >= 1.0 && self.exit_depth_d >= 1.5
    }
}

/// A prescribed field on a packing.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The grains' positions after the displacement (and the noise), m.
    pub current: Vec<[f64; 2]>,
    /// Which grains the field moves by at least half the push, before the noise.
    pub moving: Vec<bool>,
    /// The answer, for a field with a face-side boundary that comes out.
    pub known: Option<Known>,
}

/// The answer a field with the face-side boundary `e` must be read as.
fn known_answer(r: &Reference, e: &Exit) -> Known {
    let p = &r.profile;
    let (angle_deg, fit_angle_deg) = known_trace(r, &e.boundary, e.exit);
    Known {
        edge: e.boundary[0],
        exit: e.exit,
        exit_on: e.on,
        exit_kind: exit_kind(p, e.exit, e.on, MechanismOptions::default().toe_radius),
        exit_depth_d: exit_depth_d(p, e.exit),
        angle_deg,
        fit_angle_deg,
        boundary: e.boundary.clone(),
        thinnest_d: thinnest_d(r, &e.boundary, e.exit),
    }
}

/// The block slides along the boundary `pts`: at `q` inside the block
/// `inside`, the unit direction of the curve at its nearest sample.
fn slide_direction(q: [f64; 2], pts: &[[f64; 2]], inside: &Polygon) -> Option<[f64; 2]> {
    if !inside.contains(q) {
        return None;
    }
    let near = (0..pts.len() - 1).min_by(|&a, &b| {
        let da = (pts[a][0] - q[0]).hypot(pts[a][1] - q[1]);
        let db = (pts[b][0] - q[0]).hypot(pts[b][1] - q[1]);
        da.total_cmp(&db)
    })?;
    let (a, b) = (pts[near], pts[near + 1]);
    let l = (b[0] - a[0]).hypot(b[1] - a[1]);
    (l > 0.0).then(|| [(b[0] - a[0]) / l, (b[1] - a[1]) / l])
}

/// The field of `kind` on `r`'s grains.
pub fn field(r: &Reference, kind: FieldKind, plate: FieldPlate, noise: f64, seed: u64) -> Field {
    let p = &r.profile;
    let (d, sigma, push) = (p.d, p.face_side, plate.push);
    let w = plate.window(r);
    let (x_face, x_plateau) = if sigma > 0.0 {
        (w.x_max, w.x_min)
    } else {
        (w.x_min, w.x_max)
    };
    // the face-side boundary, the block above it, and the answer
    let face = kind.curve().map(|c| {
        let pts = curve(r, c, x_face);
        let exit = exit_along(r, &pts);
        let inside = exit.as_ref().map(|e| region(r, &e.boundary, e.exit, e.on));
        (pts, exit, inside)
    });
    let known = face
        .as_ref()
        .and_then(|(_, e, _)| e.as_ref())
        .map(|e| known_answer(r, e));
    let slide = |k: usize| -> Option<[f64; 2]> {
        let (pts, _, inside) = face.as_ref()?;
        slide_direction(r.pos[k], pts, inside.as_ref()?)
    };
    // the grains under the plate, and those within a grain of its corner on
    // `side` (the side the block moves to), which a block that starts at the
    // corner drags along
    let under = |k: usize, side: f64, depth_d: f64| {
        let x = r.pos[k][0];
        let (lo, hi) = if side > 0.0 {
            (w.x_min, w.x_max + d)
        } else {
            (w.x_min - d, w.x_max)
        };
        x >= lo && x <= hi && r.pos[k][1] >= p.top_at(x) - depth_d * d
    };
    let heave = |k: usize, angle_deg: f64| {
        let a = angle_deg.to_radians();
        let (x0, y0) = (x_plateau, p.top_at(x_plateau) - 3.0 * d);
        // distance away from the plate, and height above the zone's bottom
        let (away, up) = (-sigma * (r.pos[k][0] - x0), r.pos[k][1] - y0);
        (away > 0.0 && up > away * a.tan()).then(|| [-sigma * a.cos() * push, a.sin() * push])
    };
    let column = |k: usize, depth_d: f64| {
        let x = r.pos[k][0];
        x >= w.x_min && x <= w.x_max && r.pos[k][1] >= p.top_at(x) - depth_d * d
    };
    let mut rng = SplitMix64::new(seed);
    let mut moving = vec![false; r.len()];
    let down = [0.0, -push];
    let current = (0..r.len())
        .map(|k| {
            let scaled = |t: [f64; 2], s: f64| [t[0] * s * push, t[1] * s * push];
            let u: [f64; 2] = match kind {
                FieldKind::Block { .. }
                | FieldKind::Arc { .. }
                | FieldKind::VerticalThenArc { .. }
                | FieldKind::Slab { .. } => match slide(k) {
                    Some(t) => scaled(t, 1.0),
                    None if under(k, sigma, 3.0) => down,
                    None => [0.0, 0.0],
                },
                FieldKind::BearingAndFace { heave_deg, .. } => {
                    match (slide(k), heave(k, heave_deg)) {
                        (Some(t), _) => scaled(t, 1.0),
                        (None, Some(h)) => h,
                        _ if under(k, sigma, 3.0) => down,
                        _ => [0.0, 0.0],
                    }
                }
                FieldKind::SlowBlock {
                    speed,
                    punch_depth_d,
                    ..
                } => {
                    if column(k, punch_depth_d) {
                        down
                    } else {
                        slide(k).map_or([0.0, 0.0], |t| scaled(t, speed))
                    }
                }
                FieldKind::PlateauHeave { angle_deg } => match heave(k, angle_deg) {
                    Some(h) => h,
                    None if under(k, -sigma, 3.0) => down,
                    None => [0.0, 0.0],
                },
                FieldKind::Punch { depth_d } => {
                    if column(k, depth_d) {
                        down
                    } else {
                        [0.0, 0.0]
                    }
                }
                FieldKind::Elastic { decay_d } => {
                    let c = [
                        0.5 * (w.x_min + w.x_max),
                        p.top_at(0.5 * (w.x_min + w.x_max)),
                    ];
                    let dist = (r.pos[k][0] - c[0]).hypot(r.pos[k][1] - c[1]);
                    [0.0, -push * (-dist / (decay_d * d)).exp()]
                }
            };
            moving[k] = u[0].hypot(u[1]) >= 0.5 * push;
            let (nx, ny) = if noise > 0.0 {
                (
                    noise * push * gauss(&mut rng),
                    noise * push * gauss(&mut rng),
                )
            } else {
                (0.0, 0.0)
            };
            [r.pos[k][0] + u[0] + nx, r.pos[k][1] + u[1] + ny]
        })
        .collect();
    Field {
        current,
        moving,
        known,
    }
}
/// A small hexagonal slope of 3 mm grains, a 55° face below a 60 mm
/// crest at x = 0, and its reference: the scene of the readings' own tests
/// (formation, the viewer's readings), where the plate of
/// [`small_slope_plate`] pushes a block through the face.
pub fn small_slope() -> Reference {
    let r = 1.5e-3;
    let mut pos = Vec::new();
    for row in 0..20 {
        for col in 0..50 {
            let x = -0.09 + col as f64 * 2.0 * r + if row % 2 == 1 { r } else { 0.0 };
            let y = r + row as f64 * r * 3f64.sqrt();
            if x <= 0.0 || y <= 0.06 - x * 55f64.to_radians().tan() {
                pos.push([x, y]);
            }
        }
    }
    Reference::new(&pos, &vec![r; pos.len()]).expect("the slope has grains")
}

/// The plate of [`small_slope`]'s tests: 20 mm behind the crest, 10 mm
/// wide, pushed 5 mm.
pub fn small_slope_plate() -> FieldPlate {
    FieldPlate {
        setback: 0.02,
        width: 0.01,
        push: 0.005,
    }
}

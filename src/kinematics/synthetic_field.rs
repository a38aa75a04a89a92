//! Displacement fields with a known answer, prescribed on a real packing, to
//! validate the mechanism reading ([`super::mechanism`]): a rigid block
//! sliding along a plane at a known angle, a punch under the plate, a smooth
//! elastic field, and a block heaving on the plateau side.
//!
//! Each field moves the grains by `U` (the plate's push) in the block, 0
//! elsewhere, then adds independent Gaussian noise of standard deviation
//! `noise · U` to both components of every grain's displacement, block and
//! rest alike.

use super::mechanism::{PlateWindow, Reference};
use crate::geom::rng::SplitMix64;

/// A prescribed field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FieldKind {
    /// Grains above a plane through the plate's crest-side edge, dipping
    /// toward the face at `angle_deg`, slide down it; the grains under the
    /// plate (and within a grain of its crest-side corner) down to 3 d go down
    /// with the plate.
    Block {
        /// Angle of the plane to the horizontal, degrees.
        angle_deg: f64,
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

/// A prescribed field on a packing.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    /// The grains' positions after the displacement (and the noise), m.
    pub current: Vec<[f64; 2]>,
    /// Which grains the field moves by at least half the push, before the noise.
    pub moving: Vec<bool>,
}

impl Field {
    /// How far below the top at the plate's crest-side edge the lowest
    /// moving surface grain's top lies, m: how deep the prescribed block
    /// reaches the free surface (0 when no surface grain moves).
    pub fn surface_depth(&self, r: &Reference, plate: FieldPlate) -> f64 {
        let p = &r.profile;
        let w = plate.window(r);
        let edge = if p.face_side > 0.0 { w.x_max } else { w.x_min };
        let top = p.top_at(edge);
        p.columns_beyond(edge, p.face_side)
            .into_iter()
            .filter_map(|c| p.top_grain[c])
            .filter(|&k| self.moving[k])
            .map(|k| top - (r.pos[k][1] + r.radius[k]))
            .fold(0.0, f64::max)
    }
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
    // the grains under the plate, and those within a grain of its corner on
    // `side` (the side the block moves to), which a block that starts at the
    // corner drags along
    let under = |k: usize, side: f64| {
        let x = r.pos[k][0];
        let (lo, hi) = if side > 0.0 {
            (w.x_min, w.x_max + d)
        } else {
            (w.x_min - d, w.x_max)
        };
        x >= lo && x <= hi && r.pos[k][1] >= p.top_at(x) - 3.0 * d
    };
    // Above the plane through the top layer's centres at x0 (a grain radius
    // below the top), dipping at `angle` toward `side`. Read on the grains'
    // tops, as the reading does, it is the plane through the top at x0.
    let above = |k: usize, x0: f64, side: f64, angle: f64| {
        let y0 = p.top_at(x0) - 0.5 * d;
        let a = angle.to_radians();
        let (tx, ty) = (side * a.cos(), -a.sin());
        let (dx, dy) = (r.pos[k][0] - x0, r.pos[k][1] - y0);
        // the normal pointing up
        side * (tx * dy - ty * dx) > 0.0 && side * dx > 0.0
    };
    let mut rng = SplitMix64::new(seed);
    let mut moving = vec![false; r.len()];
    let current = (0..r.len())
        .map(|k| {
            let u: [f64; 2] = match kind {
                FieldKind::Block { angle_deg } => {
                    let a = angle_deg.to_radians();
                    if above(k, x_face, sigma, angle_deg) {
                        [sigma * a.cos() * push, -a.sin() * push]
                    } else if under(k, sigma) {
                        [0.0, -push]
                    } else {
                        [0.0, 0.0]
                    }
                }
                FieldKind::PlateauHeave { angle_deg } => {
                    let a = angle_deg.to_radians();
                    let (x0, y0) = (x_plateau, p.top_at(x_plateau) - 3.0 * d);
                    // distance away from the plate, and height above the zone's bottom
                    let (away, up) = (-sigma * (r.pos[k][0] - x0), r.pos[k][1] - y0);
                    if away > 0.0 && up > away * a.tan() {
                        [-sigma * a.cos() * push, a.sin() * push]
                    } else if under(k, -sigma) {
                        [0.0, -push]
                    } else {
                        [0.0, 0.0]
                    }
                }
                FieldKind::Punch { depth_d } => {
                    let x = r.pos[k][0];
                    if x >= w.x_min && x <= w.x_max && r.pos[k][1] >= p.top_at(x) - depth_d * d {
                        [0.0, -push]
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
    Field { current, moving }
}

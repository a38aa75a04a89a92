//! The scene entities of one frame: particles, force chains, broken bonds and
//! the plate. Pure functions of the recorded frame (SI units: the viewer gets
//! meters), so a frame drawn while simulating and one exported later from the
//! log give the same bytes.

use super::primitives::{entity, point, pose_at, quantized_viridis, rgb};
use super::topic::VizTopic;
use crate::analysis::network::Network;
use crate::plot::Color as Rgb;
use crate::record::pb;
use foxglove::messages::line_primitive::Type as LineType;
use foxglove::messages::{
    Color, CubePrimitive, LinePrimitive, SceneEntity, SpherePrimitive, Timestamp, Vector3,
};

/// Colour steps of the speed map (quantized so that frames compress well).
pub const SPEED_LEVELS: u32 = 32;

/// Force classes of the chains: a link of force `f` belongs to the first
/// class whose upper bound (in multiples of the reference force) exceeds
/// `f / reference`. Each class is one LINE_LIST with its own width and colour.
pub const FORCE_CLASSES: [f64; 4] = [2.0, 4.0, 8.0, f64::INFINITY];

/// Line width of each force class, in mean particle diameters.
const CLASS_WIDTH: [f64; 4] = [0.12, 0.22, 0.34, 0.5];

/// Colour of each force class: dark red to light yellow.
const CLASS_COLOR: [Rgb; 4] = [
    Rgb(0x8c, 0x1c, 0x13),
    Rgb(0xd6, 0x3a, 0x1e),
    Rgb(0xf5, 0x8b, 0x27),
    Rgb(0xfc, 0xe8, 0x8a),
];

/// One sphere per particle at `(x, y, 0)`, diameter `2 r`, coloured by speed
/// (viridis from 0 to `speed_max`, m/s). Particles without a radius in the
/// scene are skipped.
pub fn particles(
    p: &pb::ParticleFrame,
    radius: &[f64],
    speed_max: f64,
    ts: Timestamp,
) -> SceneEntity {
    let mut e = entity(VizTopic::Particles, ts);
    e.spheres =
        p.x.iter()
            .zip(&p.y)
            .zip(radius)
            .enumerate()
            .map(|(k, ((&x, &y), &r))| {
                let vx = p.vx.get(k).copied().unwrap_or(0.0) as f64;
                let vy = p.vy.get(k).copied().unwrap_or(0.0) as f64;
                let d = 2.0 * r;
                SpherePrimitive {
                    pose: Some(pose_at(x as f64, y as f64, 0.0)),
                    size: Some(Vector3 { x: d, y: d, z: d }),
                    color: Some(quantized_viridis(vx.hypot(vy), speed_max, SPEED_LEVELS)),
                }
            })
            .collect();
    e
}

/// The force chains of `net` as LINE_LISTs at height `z` (above the
/// spheres), one per force class of [`FORCE_CLASSES`] relative to
/// `reference` N (the network's cut, e.g. the mean force of the strong
/// network). Empty classes are left out; every list has 2 points per link.
pub fn force_chains(net: &Network, reference: f64, z: f64, ts: Timestamp) -> SceneEntity {
    let mut e = entity(VizTopic::ForceChains, ts);
    let d = net.mean_diameter();
    let mut classes: Vec<Vec<_>> = vec![Vec::new(); FORCE_CLASSES.len()];
    for &(u, v, f) in &net.edges {
        let ratio = if reference > 0.0 { f / reference } else { 1.0 };
        let c = FORCE_CLASSES
            .iter()
            .position(|&hi| ratio < hi)
            .unwrap_or(FORCE_CLASSES.len() - 1);
        let (a, b) = (net.pos[u as usize], net.pos[v as usize]);
        classes[c].push(point(a[0], a[1], z));
        classes[c].push(point(b[0], b[1], z));
    }
    for (c, points) in classes.into_iter().enumerate() {
        if points.is_empty() {
            continue;
        }
        e.lines.push(LinePrimitive {
            r#type: LineType::LineList as i32,
            pose: Some(pose_at(0.0, 0.0, 0.0)),
            thickness: CLASS_WIDTH[c] * d,
            scale_invariant: false,
            points,
            color: Some(rgb(CLASS_COLOR[c])),
            colors: Vec::new(),
            indices: Vec::new(),
        });
    }
    e
}

/// A bond broken so far: where, and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrokenBond {
    /// Midpoint of the bond at the break, m.
    pub x: f64,
    /// Midpoint of the bond at the break, m.
    pub y: f64,
    /// `pb::BondBreakMode` as recorded.
    pub mode: i32,
}

/// One marker (a small sphere of `size` m at height `z`) per broken bond:
/// magenta for tension, cyan for shear.
pub fn broken_bonds(breaks: &[BrokenBond], size: f64, z: f64, ts: Timestamp) -> SceneEntity {
    let mut e = entity(VizTopic::BrokenBonds, ts);
    let tension = rgb(Rgb(0xff, 0x2d, 0xd4));
    let shear = rgb(Rgb(0x2d, 0xe1, 0xff));
    e.spheres = breaks
        .iter()
        .map(|b| SpherePrimitive {
            pose: Some(pose_at(b.x, b.y, z)),
            size: Some(Vector3 {
                x: size,
                y: size,
                z: size,
            }),
            color: Some(if b.mode == pb::BondBreakMode::Shear as i32 {
                shear
            } else {
                tension
            }),
        })
        .collect();
    e
}

/// The plate as a grey box: bottom face centred at the frame's position,
/// the scene's width and height, `depth` m thick along z from `z0` up (above
/// every other primitive, [`super::primitives::Heights::plate_bottom`]).
pub fn plate(
    f: &pb::PlateFrame,
    geometry: &pb::Plate,
    depth: f64,
    z0: f64,
    ts: Timestamp,
) -> SceneEntity {
    let mut e = entity(VizTopic::Plate, ts);
    e.cubes.push(CubePrimitive {
        pose: Some(pose_at(
            f.x_center,
            f.y_bottom + 0.5 * geometry.height,
            z0 + 0.5 * depth,
        )),
        size: Some(Vector3 {
            x: geometry.width,
            y: geometry.height,
            z: depth,
        }),
        color: Some(Color {
            r: 0.62,
            g: 0.65,
            b: 0.70,
            a: 0.9,
        }),
    });
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::viz::primitives::timestamp;

    #[test]
    fn chains_split_by_force_class_with_two_points_per_link() {
        let net = Network {
            ids: vec![0, 1, 2],
            pos: vec![[0.0, 0.0], [0.003, 0.0], [0.006, 0.0]],
            radius: vec![0.0015; 3],
            strongest: vec![1.0; 3],
            edges: vec![(0, 1, 1.0), (1, 2, 5.0), (0, 2, 1.5)],
            cut: 1.0,
            region_particles: 3,
        };
        let e = force_chains(&net, 1.0, 0.002, timestamp(5).unwrap());
        assert_eq!(e.lines.len(), 2, "classes [1,2) and [4,8)");
        assert_eq!(e.lines[0].points.len(), 4);
        assert_eq!(e.lines[1].points.len(), 2);
        assert!(e.lines[1].thickness > e.lines[0].thickness);
        assert!(e
            .lines
            .iter()
            .all(|l| l.r#type == LineType::LineList as i32));
        assert!(e.lines[0].points.iter().all(|p| p.z == 0.002));
    }

    #[test]
    fn spheres_have_diameter_and_speed_colour() {
        let p = pb::ParticleFrame {
            x: vec![0.1, 0.2],
            y: vec![0.0, 0.01],
            vx: vec![0.0, 3.0],
            vy: vec![0.0, 4.0],
            ..Default::default()
        };
        let e = particles(&p, &[0.001, 0.002], 5.0, timestamp(0).unwrap());
        assert_eq!(e.spheres.len(), 2);
        assert_eq!(e.spheres[1].size.unwrap().x, 0.004);
        assert_eq!(e.spheres[1].color, Some(quantized_viridis(1.0, 1.0, 2)));
        assert_ne!(e.spheres[0].color, e.spheres[1].color);
    }
}

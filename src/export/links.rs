//! The links of a frame, contacts then intact bonds, checked against the
//! scene, with the point where a wall or plate contact touches its partner.

use crate::record::pb;
use crate::replay::Frame;

/// What a link joins particle `i` to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkKind {
    /// A contact with particle `j`.
    Particle,
    /// A contact with wall `j` of the scene.
    Wall,
    /// A contact with the plate.
    Plate,
    /// An intact bond with particle `j`.
    Bond,
}

impl LinkKind {
    /// The name in `links.csv`: the partner kind of a contact (as the
    /// schema's `PartnerKind`), or `bond`.
    pub fn name(self) -> &'static str {
        match self {
            LinkKind::Particle => "particle",
            LinkKind::Wall => "wall",
            LinkKind::Plate => "plate",
            LinkKind::Bond => "bond",
        }
    }

    /// The code in the VTK `partner` array: `PartnerKind` for contacts, −1 for bonds.
    pub fn partner_code(self) -> i32 {
        match self {
            LinkKind::Particle => pb::PartnerKind::Particle as i32,
            LinkKind::Wall => pb::PartnerKind::Wall as i32,
            LinkKind::Plate => pb::PartnerKind::Plate as i32,
            LinkKind::Bond => -1,
        }
    }
}

/// A contact or an intact bond of a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// The particle.
    pub i: u32,
    /// The partner: a particle id, a wall index, or 0 for the plate.
    pub j: u32,
    /// What `j` is.
    pub kind: LinkKind,
    /// Normal force, N, compression > 0.
    pub force_n: f32,
    /// Tangential (shear) force on `i`, N.
    pub force_t: f32,
    /// Where a wall or plate contact touches the partner (the partner's
    /// point nearest the centre of `i`), m; `None` for particle partners.
    pub partner_at: Option<[f64; 2]>,
}

/// The frame's contacts (in the log's order) and then its intact bonds,
/// each checked against `scene`; `Err` says what does not fit.
pub fn links(scene: &pb::Scene, frame: &Frame) -> Result<Vec<Link>, String> {
    let n = scene.radius.len();
    let p = &frame.particles;
    for (name, len) in [
        ("x", p.x.len()),
        ("y", p.y.len()),
        ("vx", p.vx.len()),
        ("vy", p.vy.len()),
        ("omega", p.omega.len()),
    ] {
        if len != n {
            return Err(format!(
                "has {len} values of `{name}` for the scene's {n} particles"
            ));
        }
    }
    let particle = |k: u32, what: &str| {
        if (k as usize) < n {
            Ok(k)
        } else {
            Err(format!(
                "has a {what} with particle {k}, but the scene has {n} particles"
            ))
        }
    };
    let mut out = Vec::new();
    if let Some(c) = &frame.contacts {
        let m = c.i.len();
        if [c.j.len(), c.kind.len(), c.force_n.len(), c.force_t.len()] != [m; 4] {
            return Err(format!(
                "has contact arrays of unequal length (i {}, j {}, kind {}, force_n {}, force_t {})",
                m,
                c.j.len(),
                c.kind.len(),
                c.force_n.len(),
                c.force_t.len()
            ));
        }
        for k in 0..m {
            let i = particle(c.i[k], "contact")?;
            let (kind, partner_at) = match pb::PartnerKind::try_from(c.kind[k]) {
                Ok(pb::PartnerKind::Particle) => (LinkKind::Particle, None),
                Ok(pb::PartnerKind::Wall) => {
                    let w = scene.walls.get(c.j[k] as usize).ok_or_else(|| {
                        format!(
                            "has a contact with wall {}, but the scene has {} walls",
                            c.j[k],
                            scene.walls.len()
                        )
                    })?;
                    (LinkKind::Wall, Some(nearest_on_wall(w, centre(p, i))))
                }
                Ok(pb::PartnerKind::Plate) => {
                    let plate = scene.plate.as_ref().ok_or_else(|| {
                        "has a plate contact, but the scene has no plate".to_string()
                    })?;
                    let at = nearest_on_plate(plate, frame, centre(p, i));
                    (LinkKind::Plate, Some(at))
                }
                Err(_) => return Err(format!("has a contact of unknown kind {}", c.kind[k])),
            };
            if kind == LinkKind::Particle {
                particle(c.j[k], "contact")?;
            }
            out.push(Link {
                i,
                j: c.j[k],
                kind,
                force_n: c.force_n[k],
                force_t: c.force_t[k],
                partner_at,
            });
        }
    }
    if let Some(b) = &frame.bonds {
        let m = b.i.len();
        if [b.j.len(), b.force_n.len(), b.force_t.len()] != [m; 3] {
            return Err(format!(
                "has bond arrays of unequal length (i {}, j {}, force_n {}, force_t {})",
                m,
                b.j.len(),
                b.force_n.len(),
                b.force_t.len()
            ));
        }
        for k in 0..m {
            out.push(Link {
                i: particle(b.i[k], "bond")?,
                j: particle(b.j[k], "bond")?,
                kind: LinkKind::Bond,
                force_n: b.force_n[k],
                force_t: b.force_t[k],
                partner_at: None,
            });
        }
    }
    Ok(out)
}

fn centre(p: &pb::ParticleFrame, i: u32) -> [f64; 2] {
    [p.x[i as usize] as f64, p.y[i as usize] as f64]
}

/// The point of the wall segment nearest `c`.
fn nearest_on_wall(w: &pb::Wall, c: [f64; 2]) -> [f64; 2] {
    let (dx, dy) = (w.x1 - w.x0, w.y1 - w.y0);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((c[0] - w.x0) * dx + (c[1] - w.y0) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    [w.x0 + s * dx, w.y0 + s * dy]
}

/// The point of the plate box nearest `c`, with the plate where the frame
/// has it (or, without a plate frame, where its motion puts it).
fn nearest_on_plate(plate: &pb::Plate, frame: &Frame, c: [f64; 2]) -> [f64; 2] {
    let (xc, yb) = match &frame.plate {
        Some(f) => (f.x_center, f.y_bottom),
        None => {
            let moved = frame
                .time
                .clamp(plate.t_start, plate.t_stop.max(plate.t_start))
                - plate.t_start;
            (
                plate.x_center0 + plate.velocity_x * moved,
                plate.y_bottom0 + plate.velocity_y * moved,
            )
        }
    };
    let half = 0.5 * plate.width;
    [
        c[0].clamp(xc - half, xc + half),
        c[1].clamp(yb, yb + plate.height),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partner_points_lie_on_the_wall_and_the_plate() {
        let w = pb::Wall {
            x0: 0.0,
            y0: 0.0,
            x1: 2.0,
            y1: 0.0,
            ..Default::default()
        };
        assert_eq!(nearest_on_wall(&w, [0.5, 0.3]), [0.5, 0.0]);
        assert_eq!(nearest_on_wall(&w, [-1.0, 0.3]), [0.0, 0.0]);
        assert_eq!(nearest_on_wall(&w, [3.0, -0.3]), [2.0, 0.0]);
        let plate = pb::Plate {
            width: 0.01,
            height: 0.005,
            x_center0: 0.0,
            y_bottom0: 0.1,
            velocity_y: -0.05,
            t_start: 0.0,
            t_stop: 0.5,
            ..Default::default()
        };
        let frame = Frame {
            step: 0,
            time: 1.0,
            particles: pb::ParticleFrame::default(),
            contacts: None,
            bonds: None,
            plate: None,
            stats: None,
        };
        // Held at 0.1 - 0.05 * 0.5 after t_stop; a grain below the middle touches the bottom face.
        let at = nearest_on_plate(&plate, &frame, [0.001, 0.07]);
        assert!(
            (at[0] - 0.001).abs() < 1e-15 && (at[1] - 0.075).abs() < 1e-15,
            "{at:?}"
        );
        let with_frame = Frame {
            plate: Some(pb::PlateFrame {
                x_center: 0.02,
                y_bottom: 0.08,
                ..Default::default()
            }),
            ..frame
        };
        assert_eq!(
            nearest_on_plate(&plate, &with_frame, [0.0, 0.07]),
            [0.015, 0.08]
        );
    }

    #[test]
    fn links_refuse_what_the_scene_does_not_have() {
        let scene = pb::Scene {
            radius: vec![1e-3; 2],
            ..Default::default()
        };
        let particles = pb::ParticleFrame {
            x: vec![0.0; 2],
            y: vec![0.0; 2],
            vx: vec![0.0; 2],
            vy: vec![0.0; 2],
            omega: vec![0.0; 2],
            ..Default::default()
        };
        let frame = |c: pb::ContactFrame| Frame {
            step: 0,
            time: 0.0,
            particles: particles.clone(),
            contacts: Some(c),
            bonds: None,
            plate: None,
            stats: None,
        };
        let contact = |j: u32, kind: pb::PartnerKind| pb::ContactFrame {
            i: vec![0],
            j: vec![j],
            kind: vec![kind as i32],
            force_n: vec![1.0],
            force_t: vec![0.5],
            ..Default::default()
        };
        let ok = links(&scene, &frame(contact(1, pb::PartnerKind::Particle))).unwrap();
        assert_eq!(ok.len(), 1);
        assert_eq!(
            (ok[0].kind, ok[0].force_n, ok[0].force_t),
            (LinkKind::Particle, 1.0, 0.5)
        );
        for (c, want) in [
            (
                contact(2, pb::PartnerKind::Particle),
                "particle 2, but the scene has 2",
            ),
            (
                contact(0, pb::PartnerKind::Wall),
                "wall 0, but the scene has 0 walls",
            ),
            (contact(0, pb::PartnerKind::Plate), "the scene has no plate"),
        ] {
            let e = links(&scene, &frame(c)).unwrap_err();
            assert!(e.contains(want), "{e}");
        }
        let short = Frame {
            particles: pb::ParticleFrame {
                omega: vec![],
                ..particles.clone()
            },
            ..frame(contact(1, pb::PartnerKind::Particle))
        };
        let e = links(&scene, &short).unwrap_err();
        assert!(
            e.contains("0 values of `omega` for the scene's 2 particles"),
            "{e}"
        );
    }
}

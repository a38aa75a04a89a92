//! The particle–wall and particle–plate contacts of the force pass: the
//! distance to a segment or to the plate's box, then the contact law with
//! the body as the partner.

use super::contact::{contact_forces, ContactGeometry, ContactHistory};
use super::force_inputs::ForceCtx;
use super::neighbor_list::{ContactEvent, ContactEventKind, PairOut, PLATE_BODY};
use crate::config::Scene;
use crate::geom::segment::{box_distance, segment_distance};
use nalgebra::Vector2;

/// Evaluate the wall and plate contacts `(particle, body)` into `hist` and
/// `out`; push made/lost events. Returns the largest overlap ratio.
#[allow(clippy::too_many_arguments)] // one part of each wall column
pub(super) fn wall_pass(
    ctx: &ForceCtx,
    scene: &Scene,
    plate_vel: Vector2<f64>,
    plate_box: Option<(f64, f64, f64, f64)>,
    (wi, wb): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    out: &mut [PairOut],
    mut events: Option<&mut Vec<ContactEvent>>,
) -> f64 {
    let plate_mat = scene.plate.as_ref().map(|p| p.material).unwrap_or(0);
    let mut max_ratio: f64 = 0.0;
    for k in 0..wi.len() {
        let body = wb[k];
        let a = wi[k] as usize;
        let pos = ctx.p.pos[a];
        let (q, mat, vel) = if body == PLATE_BODY {
            let (x0, x1, y0, y1) = plate_box.expect("plate contact without a plate");
            (
                box_distance([pos.x, pos.y], x0, x1, y0, y1),
                plate_mat,
                plate_vel,
            )
        } else {
            let w = &scene.walls[body as usize];
            (
                segment_distance([pos.x, pos.y], w.from, w.to),
                w.material,
                Vector2::zeros(),
            )
        };
        let o = &mut out[k];
        wall_contact(ctx, a, q, mat, vel, &mut hist[k], o);
        if o.overlap > 0.0 {
            max_ratio = max_ratio.max(o.overlap / ctx.p.radius[a]);
        }
        if o.event != 0 {
            if let Some(ev) = events.as_mut() {
                ev.push(ContactEvent {
                    kind: if o.event > 0 {
                        ContactEventKind::Made
                    } else {
                        ContactEventKind::Lost
                    },
                    i: a as u32,
                    j: body,
                    rigid: true,
                    point: o.point,
                });
            }
        }
    }
    max_ratio
}

#[inline]
fn wall_contact(
    ctx: &ForceCtx,
    a: usize,
    q: (f64, [f64; 2]),
    mat: u16,
    body_vel: Vector2<f64>,
    h: &mut ContactHistory,
    out: &mut PairOut,
) {
    let p = ctx.p;
    let (signed, c) = q;
    let ra = p.radius[a];
    let cp = Vector2::new(c[0], c[1]);
    if signed >= ra {
        let lost = h.touching;
        *h = ContactHistory::default();
        *out = PairOut {
            event: if lost { -1 } else { 0 },
            point: cp,
            ..PairOut::default()
        };
        return;
    }
    let to_c = cp - p.pos[a];
    let len = to_c.norm();
    // Normal from the particle into the body (flipped when the centre is inside a box).
    let nrm = if len > 0.0 {
        if signed >= 0.0 {
            to_c / len
        } else {
            -to_c / len
        }
    } else {
        Vector2::new(0.0, -1.0)
    };
    let t = Vector2::new(-nrm.y, nrm.x);
    let dv = p.vel[a] - body_vel;
    let geo = ContactGeometry {
        overlap: ra - signed,
        sqrt_r_delta: (ra * (ra - signed)).sqrt(),
        v_n: dv.dot(&nrm),
        v_t: dv.dot(&t) + p.omega[a] * ra,
        r_eff: ra,
        m_eff: p.mass[a],
        omega_i: p.omega[a],
        omega_j: 0.0,
        arm_i: ra,
        arm_j: 0.0,
        rolling_inertia: p.inertia[a] + p.mass[a] * ra * ra,
    };
    let made = !h.touching;
    let coef = ctx.pairs.get(p.material[a], mat);
    let f = contact_forces(ctx.model, coef, &geo, h, ctx.dt);
    h.touching = true;
    *out = PairOut {
        force: -f.force_n * nrm + f.force_t * t,
        torque_i: f.torque_i,
        torque_j: 0.0,
        force_n: f.force_n,
        force_t: f.force_t,
        overlap: geo.overlap,
        point: cp,
        event: if made { 1 } else { 0 },
    };
}

//! The particle-pair part of the force pass: a run of Verlet-list pairs
//! classified, gathered into batches of [`LANES`] touching pairs, put
//! through the contact law in vector code ([`super::lanes`]) and applied in
//! slot order, with made/lost events and the outputs frames record.

use super::contact::{contact_law_lanes, ContactHistory, ContactLanes};
use super::force_inputs::{Alike, ForceCtx};
use super::lanes::{self, Lane, LANES};
use super::neighbor_list::{ContactEvent, ContactEventKind, PairOut};
use super::reduce::Scatter;
use crate::config::{ContactModel, RollingLaw};
use nalgebra::Vector2;

#[derive(Clone)]
/// The touching pairs of one batch (on the stack): their slots and what the
/// pair geometry reads, then the law's lanes.
struct Batch {
    n: usize,
    slot: [usize; LANES],
    made: [bool; LANES],
    /// Centre offset b - a, its square, velocity difference a - b.
    dx: Lane,
    dy: Lane,
    dist2: Lane,
    dvx: Lane,
    dvy: Lane,
    ra: Lane,
    rb: Lane,
    ma: Lane,
    mb: Lane,
    /// Rolling inertias about the contact point (EPSD only).
    ia: Lane,
    ib: Lane,
    /// Unit normal a -> b.
    nx: Lane,
    ny: Lane,
    /// Force on a.
    fx: Lane,
    fy: Lane,
    /// Overlap / min(ra, rb) of each touching lane, then (in lane 0) the largest.
    ratio: Lane,
    /// Set when all particles are alike (then r_eff, m_eff and the rolling
    /// inertia lanes hold its values throughout).
    alike: Option<Alike>,
    law: ContactLanes,
}

impl Default for Batch {
    fn default() -> Self {
        // Lanes past `n` run on these values and are never read.
        let one = [1.0; LANES];
        Batch {
            n: 0,
            slot: [0; LANES],
            made: [false; LANES],
            dx: one,
            dy: [0.0; LANES],
            dist2: one,
            dvx: [0.0; LANES],
            dvy: [0.0; LANES],
            ra: one,
            rb: one,
            ma: one,
            mb: one,
            ia: one,
            ib: one,
            nx: one,
            ny: [0.0; LANES],
            fx: [0.0; LANES],
            fy: [0.0; LANES],
            ratio: [0.0; LANES],
            alike: None,
            law: ContactLanes::default(),
        }
    }
}

lanes::dispatch! {
    /// Pair geometry, the contact law and the force on a, on every lane.
    fn pair_lanes => pair_lanes_body(model: &ContactModel, dt: f64, bt: &mut Batch)
}

#[inline(always)]
fn pair_lanes_body(model: &ContactModel, dt: f64, bt: &mut Batch) {
    match bt.alike {
        Some(a) => pair_lanes_of::<true>(model, dt, bt, a.radius),
        None => pair_lanes_of::<false>(model, dt, bt, 0.0),
    }
}

/// The pair kernel; with `ALIKE` (all particles alike, of `radius`) the
/// lanes of R*, m* and the rolling inertia already hold the shared values.
#[inline(always)]
fn pair_lanes_of<const ALIKE: bool>(model: &ContactModel, dt: f64, bt: &mut Batch, radius: f64) {
    let epsd = matches!(model.rolling, RollingLaw::Epsd { .. });
    let l = &mut bt.law;
    for q in 0..LANES {
        let (ra, rb) = (bt.ra[q], bt.rb[q]);
        let rs = ra + rb;
        let dist = bt.dist2[q].sqrt();
        let overlap = rs - dist;
        if !ALIKE {
            l.r_eff[q] = ra * rb / rs;
        }
        let inv = 1.0 / dist;
        let (nx, ny) = (bt.dx[q] * inv, bt.dy[q] * inv);
        let (dvx, dvy) = (bt.dvx[q], bt.dvy[q]);
        (bt.nx[q], bt.ny[q]) = (nx, ny);
        l.overlap[q] = overlap;
        l.sqrt_r_delta[q] = (l.r_eff[q] * overlap).sqrt();
        l.v_n[q] = dvx * nx + dvy * ny;
        l.v_t[q] = (dvx * -ny + dvy * nx) + l.omega_i[q] * ra + l.omega_j[q] * rb;
        (l.arm_i[q], l.arm_j[q]) = (ra, rb);
        if !ALIKE {
            let (ma, mb) = (bt.ma[q], bt.mb[q]);
            l.m_eff[q] = ma * mb / (ma + mb);
            if epsd {
                let ia = bt.ia[q] + ma * ra * ra;
                let ib = bt.ib[q] + mb * rb * rb;
                l.rolling_inertia[q] = ia * ib / (ia + ib);
            }
        }
    }
    contact_law_lanes(model, dt, l);
    for q in 0..LANES {
        let (f_n, f_t) = (l.force_n[q], l.force_t[q]);
        let (nx, ny) = (bt.nx[q], bt.ny[q]);
        bt.fx[q] = -f_n * nx + f_t * -ny;
        bt.fy[q] = -f_n * ny + f_t * nx;
        // Alike: the overlaps (dividing by one radius keeps their order, so
        // the largest quotient is the quotient of the largest overlap).
        let ratio = if ALIKE {
            l.overlap[q]
        } else {
            l.overlap[q] / bt.ra[q].min(bt.rb[q])
        };
        bt.ratio[q] = if q < bt.n { ratio } else { 0.0 };
    }
    // The largest ratio by halving (the maximum is the same in any order);
    // a running maximum over the contacts would be one long dependency chain.
    let r = &mut bt.ratio;
    let mut width = LANES / 2;
    while width > 0 {
        for q in 0..width {
            r[q] = if r[q + width] > r[q] {
                r[q + width]
            } else {
                r[q]
            };
        }
        width /= 2;
    }
    if ALIKE {
        r[0] /= radius;
    }
}

/// Classify the pairs from `k` on until [`LANES`] of them touch or the run
/// ends, writing the slots of the touching ones; returns (the next pair,
/// how many touch). A pair that stops touching gets its history reset, its
/// lost event and its output; on a recorded step a pair apart gets a blank
/// output. Separate from the rest of `pair_chunk` so that its few values
/// stay in registers.
#[inline(never)]
fn classify(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    mut out: Option<&mut [PairOut]>,
    mut k: usize,
    slot: &mut [usize; LANES],
    mut lost: Option<&mut Vec<(usize, Vector2<f64>)>>,
) -> (usize, usize) {
    let p = ctx.p;
    let n = p.pos.len();
    let (pos, radius) = (&p.pos[..n], &p.radius[..n]);
    let len = pi.len();
    let (pj, hist) = (&pj[..len], &mut hist[..len]);
    let recording = out.is_some();
    let same_rs = ctx.alike.map(|a| a.radius + a.radius);
    let mut nt = 0;
    while k < len && nt < LANES {
        let (a, b) = (pi[k] as usize, pj[k] as usize);
        assert!(a < n && b < n, "pair {k} ({a}, {b}) beyond {n} particles");
        let d = pos[b] - pos[a];
        let dist2 = d.norm_squared();
        let rs = match same_rs {
            Some(rs) => rs,
            None => radius[a] + radius[b],
        };
        let h = &mut hist[k];
        // Only the pair's slot is written, and the count moves on if it
        // touches: touching and not are about equally common and mixed,
        // so branching on it would be mispredicted half the time.
        let touches = dist2 < rs * rs;
        slot[nt] = k;
        nt += usize::from(touches);
        // A pair that stops touching, or any pair apart on a recorded
        // step, has more to do. Compared as integers (it was touching or
        // this step records, and it touches no more) this is one rarely
        // taken branch; written `!touches & (h.touching | recording)` it
        // was compiled into a branch on `h.touching` alone, as mixed as
        // `touches`, and classifying took twice as long.
        let was = u8::from(h.touching) | u8::from(recording);
        if was > u8::from(touches) {
            if h.touching {
                *h = ContactHistory::default();
                let point = pos[a] + d * (radius[a] / rs);
                if let Some(lost) = lost.as_mut() {
                    lost.push((k, point));
                }
                if let Some(out) = out.as_mut() {
                    out[k] = PairOut {
                        event: -1,
                        point,
                        ..PairOut::default()
                    };
                }
            } else if let Some(out) = out.as_mut() {
                let o = &mut out[k];
                if o.overlap != 0.0 || o.event != 0 {
                    *o = PairOut::default();
                }
            }
        }
        k += 1;
    }
    (k, nt)
}

/// Gather the first `nt` slots of `bt` into its lanes.
#[inline(never)]
fn gather(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &[ContactHistory],
    nt: usize,
    bt: &mut Batch,
) {
    let p = ctx.p;
    let epsd = matches!(ctx.model.rolling, RollingLaw::Epsd { .. });
    let n = p.pos.len();
    let (pos, vel, omega) = (&p.pos[..n], &p.vel[..n], &p.omega[..n]);
    let (radius, mass, inertia, material) = (
        &p.radius[..n],
        &p.mass[..n],
        &p.inertia[..n],
        &p.material[..n],
    );
    bt.n = nt;
    for t in 0..nt {
        let k = bt.slot[t];
        let (a, b) = (pi[k] as usize, pj[k] as usize);
        assert!(a < n && b < n, "pair {k} ({a}, {b}) beyond {n} particles");
        let h = &hist[k];
        bt.made[t] = !h.touching;
        let d = pos[b] - pos[a];
        let dv = vel[a] - vel[b];
        (bt.dx[t], bt.dy[t], bt.dist2[t]) = (d.x, d.y, d.norm_squared());
        (bt.dvx[t], bt.dvy[t]) = (dv.x, dv.y);
        if ctx.alike.is_none() {
            (bt.ra[t], bt.rb[t]) = (radius[a], radius[b]);
            (bt.ma[t], bt.mb[t]) = (mass[a], mass[b]);
            if epsd {
                (bt.ia[t], bt.ib[t]) = (inertia[a], inertia[b]);
            }
        }
        let l = &mut bt.law;
        (l.omega_i[t], l.omega_j[t]) = (omega[a], omega[b]);
        if ctx.uniform.is_none() {
            l.set_coefficients(t, ctx.pairs.get(material[a], material[b]));
        }
        l.set_history(t, h);
    }
}

/// Evaluate a run of pairs into `sink`; with `out`, also write what frames
/// record (every slot, touching or not); with `events`, push made/lost.
/// Returns the largest overlap ratio.
#[inline]
pub(super) fn pair_chunk(
    ctx: &ForceCtx,
    (pi, pj): (&[u32], &[u32]),
    hist: &mut [ContactHistory],
    sink: &mut Scatter,
    out: Option<&mut [PairOut]>,
    mut events: Option<&mut Vec<ContactEvent>>,
) -> f64 {
    let mut max_ratio: f64 = 0.0;
    let pos = ctx.p.pos;
    // Columns cut to the list's length once, so that one check of k covers them.
    let len = pi.len();
    let (pj, hist) = (&pj[..len], &mut hist[..len]);
    let mut out = out.map(|o| &mut o[..len]);
    // Batches of LANES touching pairs in three passes: classify pairs and
    // gather the touching ones into lanes until the batch is full, run the
    // law on all lanes at once (vector code, see `lanes`), then apply the
    // contacts in slot order, events too. The pairs that do not touch in
    // between add nothing to any particle, so the sums keep slot order.
    let mut bt = Batch::default();
    if let Some(c) = ctx.uniform {
        for t in 0..LANES {
            bt.law.set_coefficients(t, c);
        }
    }
    if let Some(a) = ctx.alike {
        bt.alike = Some(a);
        (bt.ra, bt.rb) = ([a.radius; LANES], [a.radius; LANES]);
        bt.law.r_eff = [a.r_eff; LANES];
        bt.law.m_eff = [a.m_eff; LANES];
        bt.law.rolling_inertia = [a.rolling_inertia; LANES];
    }
    let mut lost_events: Vec<(usize, Vector2<f64>)> = Vec::new();
    let want_lost = events.is_some();
    let mut k = 0;
    while k < len {
        lost_events.clear();
        let (next, nt) = classify(
            ctx,
            (pi, pj),
            hist,
            out.as_deref_mut(),
            k,
            &mut bt.slot,
            want_lost.then_some(&mut lost_events),
        );
        k = next;
        gather(ctx, (pi, pj), hist, nt, &mut bt);
        if bt.n > 0 {
            pair_lanes(ctx.model, ctx.dt, &mut bt);
            max_ratio = max_ratio.max(bt.ratio[0]);
        }
        let mut next_lost = 0;
        for t in 0..bt.n {
            let k = bt.slot[t];
            let (a, b) = (pi[k] as usize, pj[k] as usize);
            let l = &bt.law;
            hist[k] = l.history(t);
            let f = l.forces(t);
            let pf_force = Vector2::new(bt.fx[t], bt.fy[t]);
            sink.add_pair(a, b, pf_force, f.torque_i, f.torque_j);
            let (ra, overlap) = (bt.ra[t], l.overlap[t]);
            let made = bt.made[t];
            if made || out.is_some() {
                let nrm = Vector2::new(bt.nx[t], bt.ny[t]);
                let point = pos[a] + nrm * (ra - 0.5 * overlap);
                if made {
                    if let Some(ev) = events.as_mut() {
                        // Events in slot order: the lost ones of earlier slots first.
                        while next_lost < lost_events.len() && lost_events[next_lost].0 < k {
                            let (kl, pl) = lost_events[next_lost];
                            ev.push(pair_event(
                                ContactEventKind::Lost,
                                pi[kl] as usize,
                                pj[kl] as usize,
                                pl,
                            ));
                            next_lost += 1;
                        }
                        ev.push(pair_event(ContactEventKind::Made, a, b, point));
                    }
                }
                if let Some(out) = out.as_mut() {
                    out[k] = PairOut {
                        force: pf_force,
                        torque_i: f.torque_i,
                        torque_j: f.torque_j,
                        force_n: f.force_n,
                        force_t: f.force_t,
                        overlap,
                        point,
                        event: if made { 1 } else { 0 },
                    };
                }
            }
        }
        if let Some(ev) = events.as_mut() {
            for &(kl, pl) in &lost_events[next_lost..] {
                ev.push(pair_event(
                    ContactEventKind::Lost,
                    pi[kl] as usize,
                    pj[kl] as usize,
                    pl,
                ));
            }
        }
    }
    max_ratio
}

fn pair_event(kind: ContactEventKind, a: usize, b: usize, point: Vector2<f64>) -> ContactEvent {
    ContactEvent {
        kind,
        i: a as u32,
        j: b as u32,
        rigid: false,
        point,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::raw::CoulombBasis;
    use crate::config::{NormalLaw, PairCoefficients};
    use crate::geom::rng::Rng;

    fn model(rolling: RollingLaw) -> ContactModel {
        ContactModel {
            normal: NormalLaw::Hertz,
            damping: true,
            tangential: true,
            coulomb: CoulombBasis::Elastic,
            rolling,
        }
    }

    /// A batch of `n` touching pairs with random geometry and spins; `pick`
    /// gives each lane's (ra, rb, ma, mb, ia, ib).
    fn random_batch(rng: &mut Rng, n: usize, mut pick: impl FnMut(&mut Rng) -> [f64; 6]) -> Batch {
        let u = |rng: &mut Rng, lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
        let mut bt = Batch {
            n,
            ..Batch::default()
        };
        for t in 0..LANES {
            let [ra, rb, ma, mb, ia, ib] = pick(rng);
            let angle = u(rng, 0.0, std::f64::consts::TAU);
            let dist = (ra + rb) * u(rng, 0.99, 1.0);
            (bt.dx[t], bt.dy[t]) = (dist * angle.cos(), dist * angle.sin());
            bt.dist2[t] = bt.dx[t] * bt.dx[t] + bt.dy[t] * bt.dy[t];
            (bt.dvx[t], bt.dvy[t]) = (u(rng, -0.3, 0.3), u(rng, -0.3, 0.3));
            (bt.ra[t], bt.rb[t], bt.ma[t], bt.mb[t]) = (ra, rb, ma, mb);
            (bt.ia[t], bt.ib[t]) = (ia, ib);
            let l = &mut bt.law;
            (l.omega_i[t], l.omega_j[t]) = (u(rng, -30.0, 30.0), u(rng, -30.0, 30.0));
            let c = PairCoefficients {
                e_star: 1e8,
                g_star: 4e7,
                restitution: 0.5,
                beta: -0.2,
                friction: 0.5,
                rolling_friction: 0.1,
            };
            l.set_coefficients(t, &c);
            let h = ContactHistory {
                tangential: u(rng, -1e-6, 1e-6),
                rolling: u(rng, -1e-6, 1e-6),
                touching: true,
            };
            l.set_history(t, &h);
        }
        bt
    }

    /// The bits of what lane `t` gives the particles.
    fn lane_bits(b: &Batch, t: usize) -> [u64; 8] {
        let f = b.law.forces(t);
        let h = b.law.history(t);
        [
            b.fx[t],
            b.fy[t],
            f.torque_i,
            f.torque_j,
            f.force_n,
            f.force_t,
            h.tangential,
            h.rolling,
        ]
        .map(f64::to_bits)
    }

    #[test]
    fn the_dispatched_pair_kernel_gives_the_bits_of_the_baseline_copy() {
        let mut rng = Rng::new(5);
        for rolling in [RollingLaw::Cdt, RollingLaw::Epsd { damping: 0.3 }] {
            for n in [1, 7, LANES] {
                let mut bt = random_batch(&mut rng, n, |rng| {
                    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.uniform();
                    [
                        1.5e-3,
                        u(1.4e-3, 1.6e-3),
                        u(3e-5, 4e-5),
                        u(3e-5, 4e-5),
                        u(2e-11, 3e-11),
                        u(2e-11, 3e-11),
                    ]
                });
                let mut baseline = bt.clone();
                pair_lanes(&model(rolling), 1e-6, &mut bt);
                pair_lanes_body(&model(rolling), 1e-6, &mut baseline);
                for t in 0..n {
                    assert_eq!(
                        lane_bits(&bt, t),
                        lane_bits(&baseline, t),
                        "lane {t} of {n}, {rolling:?}"
                    );
                }
                // The batch's largest overlap ratio is that of its touching lanes only.
                let want = (0..n)
                    .map(|t| bt.law.overlap[t] / bt.ra[t].min(bt.rb[t]))
                    .fold(0.0, f64::max);
                assert_eq!(bt.ratio[0], want);
                assert_eq!(baseline.ratio[0], want);
            }
        }
    }

    #[test]
    fn the_alike_path_gives_the_bits_of_the_general_one() {
        let (r, m, i) = (1.5e-3, 3.5e-5, 3.15e-11);
        let alike = Alike::of(&[r; 3], &[m; 3], &[i; 3]).expect("alike");
        assert_eq!(Alike::of(&[r, r * 1.01], &[m, m], &[i, i]), None);
        let mut rng = Rng::new(9);
        for rolling in [RollingLaw::Cdt, RollingLaw::Epsd { damping: 0.3 }] {
            let mut general = random_batch(&mut rng, 13, |_| [r, r, m, m, i, i]);
            let mut same = general.clone();
            same.alike = Some(alike);
            same.law.r_eff = [alike.r_eff; LANES];
            same.law.m_eff = [alike.m_eff; LANES];
            same.law.rolling_inertia = [alike.rolling_inertia; LANES];
            pair_lanes(&model(rolling), 1e-6, &mut general);
            pair_lanes(&model(rolling), 1e-6, &mut same);
            for t in 0..general.n {
                assert_eq!(
                    lane_bits(&general, t),
                    lane_bits(&same, t),
                    "lane {t}, {rolling:?}"
                );
            }
            assert_eq!(general.ratio[0].to_bits(), same.ratio[0].to_bits());
        }
    }
}

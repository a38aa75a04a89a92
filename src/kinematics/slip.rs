//! Slip-surface detection from broken bonds and the displacement field.
//!
//! # Method
//!
//! Lengths are in units of the mean particle diameter `d`; displacements are
//! `u_k = p_k(t) − p_k(t₀)` since the first frame.
//!
//! 1. **Candidates.** Every bond broken by `t` (at its event midpoint), and
//!    every *kinematic pair*: two particles that touched in the first frame
//!    (centre distance ≤ 1.1 (rᵢ + rⱼ)) whose relative displacement at `t`
//!    is at least [`SlipOptions::pair_jump`] (at their first-frame midpoint;
//!    this finds surfaces where no bonds exist). A candidate's weight is its
//!    displacement jump `|uᵢ − uⱼ| / d` capped at 4, plus 1 for a broken bond
//!    (a break is evidence by itself, the jump says how much the two sides
//!    moved apart).
//! 2. **Robust line.** RANSAC: lines through random candidate pairs (fixed
//!    seed, so results are reproducible); the inliers of a line are the
//!    candidates within [`SlipOptions::band`] of it, restricted to the
//!    heaviest contiguous run along the line (gaps over 3 d split it), and its
//!    score is their total weight. The best distinct hypotheses are refined
//!    by weighted total least squares (principal axis of the inliers,
//!    re-selecting inliers three times).
//! 3. **Acceptance.** A refined line is a slip surface when all hold:
//!    - at least [`SlipOptions::min_support`] inlier candidates;
//!    - the inliers span at least [`SlipOptions::min_span`];
//!    - a *displacement jump* across it: particles between 1 d and 4 d on
//!      either side (first-frame positions, within the span) have mean
//!      displacements whose difference along the line is at least
//!      [`SlipOptions::min_jump`], each side holding at least 5 particles;
//!    - that jump exists away from the plate: particles whose first-frame
//!      x lies under the plate's initial footprint are left out of the
//!      jump, so the shear a plate punching into the soil causes at its own
//!      edges is not mistaken for a slope failure (the paper's position D).
//!
//!    The first hypothesis (by score) that passes is reported; when none
//!    does, the result is "no slip surface" with the best hypothesis' values
//!    and the criterion it failed.
//! 4. **Angle and uncertainty.** The acute angle of the line to the
//!    horizontal, 0–90°; the uncertainty is the standard deviation of the
//!    angle over [`SlipOptions::bootstrap`] weighted-TLS fits of inliers
//!    resampled with replacement.
//! 5. **Formation time.** The first frame time at which the reported
//!    surface (the final line and its inliers) is supported by at least
//!    `min_support` candidates present at that time (bonds broken by then,
//!    pairs whose jump has reached `pair_jump`) *and* carries the
//!    displacement jump `min_jump` (see [`formation_time`]).
//!
//! The thresholds are the defaults of [`SlipOptions`], chosen from the
//! particle size alone (a surface is "supported" when it runs several grains
//! long and its sides moved apart by half a grain), not fitted to any case.

use super::bonds::BrokenBond;
use crate::geom::rng::SplitMix64;
use serde::Serialize;

/// Thresholds of the detection, lengths in mean particle diameters.
#[derive(Debug, Clone, PartialEq)]
pub struct SlipOptions {
    /// Inlier half-width around the line, d.
    pub band: f64,
    /// Inlier candidates needed.
    pub min_support: usize,
    /// Length the inliers must span, d.
    pub min_span: f64,
    /// Tangential displacement jump across the surface needed, d.
    pub min_jump: f64,
    /// Relative displacement that makes a touching pair a candidate, d.
    pub pair_jump: f64,
    /// RANSAC hypotheses.
    pub iterations: usize,
    /// Bootstrap resamples of the angle.
    pub bootstrap: usize,
    /// RNG seed (RANSAC and bootstrap).
    pub seed: u64,
}

impl Default for SlipOptions {
    fn default() -> Self {
        SlipOptions {
            band: 1.5,
            min_support: 8,
            min_span: 8.0,
            min_jump: 0.5,
            pair_jump: 0.5,
            iterations: 3000,
            bootstrap: 200,
            seed: 1,
        }
    }
}

/// What the detection looks at.
#[derive(Debug, Clone, Copy)]
pub struct SlipInput<'a> {
    /// Particle centres in the first frame, m.
    pub reference: &'a [[f64; 2]],
    /// Particle centres at the evaluation time, m.
    pub current: &'a [[f64; 2]],
    /// Particle radii, m.
    pub radius: &'a [f64],
    /// Bonds broken by the evaluation time.
    pub bonds: &'a [BrokenBond],
    /// The plate's initial footprint `[x_min, x_max]`, m, if there is a plate.
    pub footprint: Option<(f64, f64)>,
}

/// A detected slip surface.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SlipSurface {
    /// Acute angle to the horizontal, degrees.
    pub angle_deg: f64,
    /// Bootstrap standard deviation of the angle, degrees.
    pub angle_uncertainty_deg: f64,
    /// First time the surface is supported (see the module doc), s.
    pub formed_at_s: Option<f64>,
    /// Broken bonds among the inliers.
    pub n_broken_bonds_used: usize,
    /// Kinematic pairs among the inliers.
    pub n_pairs_used: usize,
    /// Length spanned by the inliers, m.
    pub span_m: f64,
    /// Displacement jump along the surface, m.
    pub jump_m: f64,
    /// Displacement jump across the surface (opening > 0), m.
    pub opening_m: f64,
    /// The side that moves down: `+x` when the surface dips toward +x.
    pub dips_toward: &'static str,
    /// Ends of the inlier span on the fitted line, m.
    pub ends: [[f64; 2]; 2],
    /// Indexes of the inlier broken bonds into the input bonds.
    #[serde(skip)]
    pub bond_inliers: Vec<usize>,
    /// Inlier kinematic pairs (particle ids).
    #[serde(skip)]
    pub pair_inliers: Vec<(usize, usize)>,
    /// How it was found.
    pub method: String,
}

/// The outcome of the detection.
#[derive(Debug, Clone, PartialEq)]
pub enum Slip {
    /// A slip surface.
    Surface(SlipSurface),
    /// No slip surface: the evidence is below the thresholds.
    None {
        /// Which criterion failed, with the values.
        reason: String,
    },
}

#[derive(Debug, Clone, Copy)]
enum Source {
    Bond(usize),
    Pair(usize, usize),
}

#[derive(Debug, Clone, Copy)]
struct Candidate {
    p: [f64; 2],
    w: f64,
    src: Source,
}

/// A line through `c` with unit direction `t` (t.x ≥ 0).
#[derive(Debug, Clone, Copy)]
struct Line {
    c: [f64; 2],
    t: [f64; 2],
}

impl Line {
    fn through(a: [f64; 2], b: [f64; 2]) -> Option<Line> {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let n = dx.hypot(dy);
        (n > 0.0).then(|| Line::oriented(a, [dx / n, dy / n]))
    }
    fn oriented(c: [f64; 2], t: [f64; 2]) -> Line {
        let t = if t[0] < 0.0 || (t[0] == 0.0 && t[1] < 0.0) {
            [-t[0], -t[1]]
        } else {
            t
        };
        Line { c, t }
    }
    /// Along-line coordinate and signed normal distance (> 0 on the upper-left side).
    fn coords(&self, p: [f64; 2]) -> (f64, f64) {
        let (dx, dy) = (p[0] - self.c[0], p[1] - self.c[1]);
        (
            dx * self.t[0] + dy * self.t[1],
            -dx * self.t[1] + dy * self.t[0],
        )
    }
    fn at(&self, s: f64) -> [f64; 2] {
        [self.c[0] + s * self.t[0], self.c[1] + s * self.t[1]]
    }
    fn angle_deg(&self) -> f64 {
        self.t[1].atan2(self.t[0]).to_degrees()
    }
}

/// Mean particle diameter, m (0 without particles).
pub fn mean_diameter(radius: &[f64]) -> f64 {
    if radius.is_empty() {
        0.0
    } else {
        2.0 * radius.iter().sum::<f64>() / radius.len() as f64
    }
}

/// Pairs of particles touching in `pos` (centre distance ≤ 1.1 (rᵢ + rⱼ)), i < j.
pub fn touching_pairs(pos: &[[f64; 2]], radius: &[f64]) -> Vec<(usize, usize)> {
    neighbour_pairs(pos, radius, 1.1)
}

/// Pairs of particles with centre distance ≤ `factor` (rᵢ + rⱼ), i < j.
pub fn neighbour_pairs(pos: &[[f64; 2]], radius: &[f64], factor: f64) -> Vec<(usize, usize)> {
    let n = pos.len().min(radius.len());
    let rmax = radius[..n].iter().copied().fold(0.0, f64::max);
    if n == 0 || rmax <= 0.0 {
        return vec![];
    }
    let cell = factor.max(1.0) * 2.0 * rmax;
    let key = |p: [f64; 2]| ((p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64);
    let mut grid: std::collections::HashMap<(i64, i64), Vec<usize>> = Default::default();
    for (k, p) in pos[..n].iter().enumerate() {
        grid.entry(key(*p)).or_default().push(k);
    }
    let mut out = Vec::new();
    for i in 0..n {
        let (cx, cy) = key(pos[i]);
        for gx in cx - 1..=cx + 1 {
            for gy in cy - 1..=cy + 1 {
                for &j in grid.get(&(gx, gy)).map(Vec::as_slice).unwrap_or(&[]) {
                    if j <= i {
                        continue;
                    }
                    let d = (pos[i][0] - pos[j][0]).hypot(pos[i][1] - pos[j][1]);
                    if d <= factor * (radius[i] + radius[j]) {
                        out.push((i, j));
                    }
                }
            }
        }
    }
    out
}

fn disp(inp: &SlipInput, k: usize) -> [f64; 2] {
    match (inp.current.get(k), inp.reference.get(k)) {
        (Some(c), Some(r)) => [c[0] - r[0], c[1] - r[1]],
        _ => [0.0, 0.0],
    }
}

fn jump_of(inp: &SlipInput, i: usize, j: usize) -> f64 {
    let (a, b) = (disp(inp, i), disp(inp, j));
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn candidates(
    inp: &SlipInput,
    pairs: &[(usize, usize)],
    d: f64,
    o: &SlipOptions,
) -> Vec<Candidate> {
    let mut out = Vec::new();
    for (k, b) in inp.bonds.iter().enumerate() {
        let jump = jump_of(inp, b.i as usize, b.j as usize) / d;
        out.push(Candidate {
            p: [b.x, b.y],
            w: 1.0 + jump.min(4.0),
            src: Source::Bond(k),
        });
    }
    let bonded: std::collections::HashSet<(usize, usize)> = inp
        .bonds
        .iter()
        .map(|b| {
            let (i, j) = (b.i as usize, b.j as usize);
            (i.min(j), i.max(j))
        })
        .collect();
    for &(i, j) in pairs {
        let jump = jump_of(inp, i, j) / d;
        if jump >= o.pair_jump && !bonded.contains(&(i, j)) {
            let (a, b) = (inp.reference[i], inp.reference[j]);
            out.push(Candidate {
                p: [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])],
                w: jump.min(4.0),
                src: Source::Pair(i, j),
            });
        }
    }
    out
}

/// The inliers of `line`: within `band`, the heaviest contiguous run
/// (gaps > `gap` split runs). Returns (indexes, weight, s_min, s_max).
fn inliers(line: &Line, cands: &[Candidate], band: f64, gap: f64) -> (Vec<usize>, f64, f64, f64) {
    let mut near: Vec<(f64, usize)> = cands
        .iter()
        .enumerate()
        .filter_map(|(k, c)| {
            let (s, n) = line.coords(c.p);
            (n.abs() <= band).then_some((s, k))
        })
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut best, mut best_w) = ((0, 0), -1.0);
    let mut start = 0;
    let mut w = 0.0;
    for k in 0..near.len() {
        if k > start && near[k].0 - near[k - 1].0 > gap {
            start = k;
            w = 0.0;
        }
        w += cands[near[k].1].w;
        if w > best_w {
            best_w = w;
            best = (start, k + 1);
        }
    }
    if near.is_empty() {
        return (vec![], 0.0, 0.0, 0.0);
    }
    let run = &near[best.0..best.1];
    (
        run.iter().map(|x| x.1).collect(),
        best_w,
        run[0].0,
        run[run.len() - 1].0,
    )
}

/// Weighted total least squares: the principal axis of the points.
fn tls(points: impl Iterator<Item = ([f64; 2], f64)> + Clone) -> Option<Line> {
    principal_axis(points).map(|(c, t)| Line::oriented(c, t))
}

/// The weighted centroid of `points` (point, weight) and the unit direction
/// of their principal axis (the weighted total-least-squares line);
/// `None` without weight.
pub(super) fn principal_axis(
    points: impl Iterator<Item = ([f64; 2], f64)> + Clone,
) -> Option<([f64; 2], [f64; 2])> {
    let (mut sw, mut sx, mut sy) = (0.0, 0.0, 0.0);
    for (p, w) in points.clone() {
        sw += w;
        sx += w * p[0];
        sy += w * p[1];
    }
    if sw <= 0.0 {
        return None;
    }
    let c = [sx / sw, sy / sw];
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    for (p, w) in points {
        let (dx, dy) = (p[0] - c[0], p[1] - c[1]);
        xx += w * dx * dx;
        yy += w * dy * dy;
        xy += w * dx * dy;
    }
    let th = 0.5 * (2.0 * xy).atan2(xx - yy);
    Some((c, [th.cos(), th.sin()]))
}

/// The displacement jump across `line` over `[s0, s1]`: (along, opening,
/// particles above, particles below), from first-frame positions between
/// 1 d and 4 d of the line, leaving out the plate's footprint.
fn jump_across(inp: &SlipInput, line: &Line, s0: f64, s1: f64, d: f64) -> (f64, f64, usize, usize) {
    let (mut up, mut dn) = (([0.0, 0.0], 0usize), ([0.0, 0.0], 0usize));
    for (k, r) in inp.reference.iter().enumerate().take(inp.current.len()) {
        if inp.footprint.is_some_and(|(a, b)| r[0] >= a && r[0] <= b) {
            continue;
        }
        let (s, n) = line.coords(*r);
        if s < s0 || s > s1 || n.abs() < d || n.abs() > 4.0 * d {
            continue;
        }
        let u = disp(inp, k);
        let side = if n > 0.0 { &mut up } else { &mut dn };
        side.0[0] += u[0];
        side.0[1] += u[1];
        side.1 += 1;
    }
    if up.1 == 0 || dn.1 == 0 {
        return (0.0, 0.0, up.1, dn.1);
    }
    let mean = |s: ([f64; 2], usize)| [s.0[0] / s.1 as f64, s.0[1] / s.1 as f64];
    let (a, b) = (mean(up), mean(dn));
    let dj = [a[0] - b[0], a[1] - b[1]];
    let along = dj[0] * line.t[0] + dj[1] * line.t[1];
    let opening = -dj[0] * line.t[1] + dj[1] * line.t[0];
    (along.abs(), opening, up.1, dn.1)
}

struct Hypothesis {
    line: Line,
    idx: Vec<usize>,
    s0: f64,
    s1: f64,
}

fn refine(mut line: Line, cands: &[Candidate], band: f64, gap: f64) -> Option<Hypothesis> {
    let (mut idx, _, mut s0, mut s1) = inliers(&line, cands, band, gap);
    for _ in 0..3 {
        line = tls(idx.iter().map(|&k| (cands[k].p, cands[k].w)))?;
        let (i2, _, a, b) = inliers(&line, cands, band, gap);
        if i2.len() < 2 {
            break;
        }
        (idx, s0, s1) = (i2, a, b);
    }
    Some(Hypothesis { line, idx, s0, s1 })
}

fn wrap180(a: f64) -> f64 {
    let mut a = a % 180.0;
    if a > 90.0 {
        a -= 180.0;
    } else if a <= -90.0 {
        a += 180.0;
    }
    a
}

/// Detects the slip surface at the time of `inp.current` (see the module doc).
pub fn detect(inp: &SlipInput, o: &SlipOptions) -> Slip {
    detect_with_pairs(inp, &touching_pairs(inp.reference, inp.radius), o)
}

/// [`detect`] with the reference frame's touching pairs given (they are the
/// same for every evaluation time).
fn detect_with_pairs(inp: &SlipInput, pairs: &[(usize, usize)], o: &SlipOptions) -> Slip {
    let none = |reason: String| Slip::None { reason };
    let d = mean_diameter(inp.radius);
    if d <= 0.0 || inp.reference.is_empty() {
        return none("the log has no particles to measure".into());
    }
    let cands = candidates(inp, pairs, d, o);
    let (n_bonds, n_pairs) = (inp.bonds.len(), cands.len() - inp.bonds.len());
    if cands.len() < o.min_support.max(2) {
        return none(format!(
            "only {n_bonds} broken bonds and {n_pairs} touching pairs moved apart by ≥ {} d; a surface needs {} candidates",
            o.pair_jump, o.min_support
        ));
    }
    let (band, gap) = (o.band * d, 3.0 * d);
    // RANSAC hypotheses, best first
    let mut rng = SplitMix64::new(o.seed);
    let mut hyps: Vec<(f64, Line)> = Vec::new();
    let n = cands.len();
    for _ in 0..o.iterations {
        let a = (rng.next_u64() % n as u64) as usize;
        let b = (rng.next_u64() % n as u64) as usize;
        let (pa, pb) = (cands[a].p, cands[b].p);
        if (pa[0] - pb[0]).hypot(pa[1] - pb[1]) < 2.0 * d {
            continue;
        }
        if let Some(line) = Line::through(pa, pb) {
            let (_, w, _, _) = inliers(&line, &cands, band, gap);
            hyps.push((w, line));
        }
    }
    hyps.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut tried: Vec<Line> = Vec::new();
    let mut first_failure: Option<String> = None;
    for (_, line) in hyps {
        // distinct hypotheses only: skip lines close in angle and offset to one tried
        let similar = tried.iter().any(|t| {
            wrap180(t.angle_deg() - line.angle_deg()).abs() < 5.0 && t.coords(line.c).1.abs() < band
        });
        if similar {
            continue;
        }
        tried.push(line);
        if tried.len() > 25 {
            break;
        }
        let Some(h) = refine(line, &cands, band, gap) else {
            continue;
        };
        let span = h.s1 - h.s0;
        let (along, opening, n_up, n_dn) = jump_across(inp, &h.line, h.s0, h.s1, d);
        let fail = if h.idx.len() < o.min_support {
            Some(format!(
                "{} candidates on the line (needs {})",
                h.idx.len(),
                o.min_support
            ))
        } else if span < o.min_span * d {
            Some(format!(
                "the candidates span {:.1} mm (needs {:.1} mm = {} d)",
                span * 1e3,
                o.min_span * d * 1e3,
                o.min_span
            ))
        } else if n_up < 5 || n_dn < 5 {
            Some(format!(
                "{n_up} and {n_dn} particles on its two sides away from the plate (needs 5 each)"
            ))
        } else if along < o.min_jump * d {
            Some(format!(
                "the displacement jump along it is {:.2} mm (needs {:.2} mm = {} d)",
                along * 1e3,
                o.min_jump * d * 1e3,
                o.min_jump
            ))
        } else {
            None
        };
        if let Some(f) = fail {
            if first_failure.is_none() {
                first_failure = Some(format!(
                    "the best line ({:.1}° to the horizontal, {} candidates) fails: {f}",
                    wrap180(h.line.angle_deg()).abs(),
                    h.idx.len()
                ));
            }
            continue;
        }
        return Slip::Surface(surface(o, &cands, h, along, opening));
    }
    none(format!(
        "{} ({n_bonds} broken bonds, {n_pairs} touching pairs moved apart by ≥ {} d)",
        first_failure.unwrap_or_else(|| "no line through the candidates".into()),
        o.pair_jump
    ))
}

fn surface(
    o: &SlipOptions,
    cands: &[Candidate],
    h: Hypothesis,
    along: f64,
    opening: f64,
) -> SlipSurface {
    let a0 = wrap180(h.line.angle_deg());
    let mut rng = SplitMix64::new(o.seed ^ 0x5eed);
    let m = h.idx.len();
    let mut angles = Vec::with_capacity(o.bootstrap);
    for _ in 0..o.bootstrap {
        let pick: Vec<usize> = (0..m)
            .map(|_| h.idx[(rng.next_u64() % m as u64) as usize])
            .collect();
        if let Some(l) = tls(pick.iter().map(|&k| (cands[k].p, cands[k].w))) {
            angles.push(wrap180(l.angle_deg() - a0));
        }
    }
    let sd = if angles.len() > 1 {
        let mean = angles.iter().sum::<f64>() / angles.len() as f64;
        (angles.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (angles.len() - 1) as f64).sqrt()
    } else {
        0.0
    };
    let (mut bond_inliers, mut pair_inliers) = (Vec::new(), Vec::new());
    for &k in &h.idx {
        match cands[k].src {
            Source::Bond(b) => bond_inliers.push(b),
            Source::Pair(i, j) => pair_inliers.push((i, j)),
        }
    }
    SlipSurface {
        angle_deg: a0.abs(),
        angle_uncertainty_deg: sd,
        formed_at_s: None,
        n_broken_bonds_used: bond_inliers.len(),
        n_pairs_used: pair_inliers.len(),
        span_m: h.s1 - h.s0,
        jump_m: along,
        opening_m: opening,
        dips_toward: if a0 < 0.0 { "+x" } else { "-x" },
        ends: [h.line.at(h.s0), h.line.at(h.s1)],
        bond_inliers,
        pair_inliers,
        method: format!(
            "RANSAC + weighted TLS on broken bonds and moved-apart pairs (band {} d, ≥ {} candidates over ≥ {} d, jump ≥ {} d away from the plate), bootstrap ×{}",
            o.band, o.min_support, o.min_span, o.min_jump, o.bootstrap
        ),
    }
}

/// The first of `frames` (time, centres) at which `s` is supported: at least
/// `min_support` of its inliers present (bonds broken by then, pairs moved
/// apart by `pair_jump`) and the displacement jump across it ≥ `min_jump`.
pub fn formation_time(
    s: &SlipSurface,
    inp: &SlipInput,
    frames: &[(f64, &[[f64; 2]])],
    o: &SlipOptions,
) -> Option<f64> {
    let d = mean_diameter(inp.radius);
    let (a, b) = (s.ends[0], s.ends[1]);
    let line = Line::through(a, b)?;
    let (s0, s1) = (line.coords(a).0, line.coords(b).0);
    for &(t, pos) in frames {
        let at = SlipInput {
            current: pos,
            ..*inp
        };
        let bonds = s
            .bond_inliers
            .iter()
            .filter(|&&k| inp.bonds[k].time <= t)
            .count();
        let pairs = s
            .pair_inliers
            .iter()
            .filter(|&&(i, j)| jump_of(&at, i, j) >= o.pair_jump * d)
            .count();
        if bonds + pairs < o.min_support {
            continue;
        }
        let (along, _, nu, nd) = jump_across(&at, &line, s0, s1, d);
        if nu >= 5 && nd >= 5 && along >= o.min_jump * d {
            return Some(t);
        }
    }
    None
}

/// The slip surface at the onset of failure (the paper's "angle of the slip
/// cracking surface when the slope is unstable"): the surface [`detect`]
/// finds at the first of `frames` (time, centres) at which it finds one,
/// from the bonds broken by then and the centres then. `inp.current` and
/// `inp.bonds` are ignored in favour of each frame's; `inp.bonds` must be in
/// time order (the log's event order). Later failures, such as a plate
/// punching on after the slope has slid, do not change it; the surface at
/// the last frame ([`detect`] on it) is the one to read for those.
///
/// Frames are scanned every `stride` (≥ 1) and the first passing frame is
/// then searched frame by frame back to the previous scanned one, so a
/// surface that passes and fails again within one stride may be missed.
/// Returns the surface with `formed_at_s` set to that frame's time.
pub fn onset(
    inp: &SlipInput,
    frames: &[(f64, &[[f64; 2]])],
    stride: usize,
    o: &SlipOptions,
) -> Option<SlipSurface> {
    let stride = stride.max(1);
    let pairs = touching_pairs(inp.reference, inp.radius);
    let at = |k: usize| -> Option<SlipSurface> {
        let (t, pos) = frames[k];
        let n = inp.bonds.partition_point(|b| b.time <= t);
        let frame = SlipInput {
            current: pos,
            bonds: &inp.bonds[..n],
            ..*inp
        };
        match detect_with_pairs(&frame, &pairs, o) {
            Slip::Surface(mut sf) => {
                sf.formed_at_s = Some(t);
                Some(sf)
            }
            Slip::None { .. } => None,
        }
    };
    let mut last_miss = 0;
    let mut k = 0;
    while k < frames.len() {
        if let Some(found) = at(k) {
            return (last_miss + 1..k).find_map(at).or(Some(found));
        }
        last_miss = k;
        k = if k + 1 == frames.len() {
            frames.len()
        } else {
            (k + stride).min(frames.len() - 1)
        };
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tls_recovers_a_line_and_angles_wrap() {
        let pts: Vec<([f64; 2], f64)> = (0..10)
            .map(|k| ([k as f64, 2.0 - 0.5 * k as f64], 1.0))
            .collect();
        let l = tls(pts.iter().copied()).unwrap();
        assert!((wrap180(l.angle_deg()) + 0.5f64.atan().to_degrees()).abs() < 1e-9);
        assert!(l.t[0] > 0.0);
        assert_eq!(wrap180(170.0), -10.0);
        assert_eq!(wrap180(-100.0), 80.0);
        assert!(tls(std::iter::empty()).is_none());
    }

    #[test]
    fn touching_pairs_of_a_row() {
        let pos = [[0.0, 0.0], [2.0, 0.0], [4.1, 0.0], [9.0, 0.0]];
        assert_eq!(touching_pairs(&pos, &[1.0; 4]), vec![(0, 1), (1, 2)]);
        assert!(touching_pairs(&[], &[]).is_empty());
    }

    #[test]
    fn inliers_keep_the_heaviest_contiguous_run() {
        let c = |x: f64, w: f64| Candidate {
            p: [x, 0.0],
            w,
            src: Source::Bond(0),
        };
        // a run of three near 0, a gap, a heavier pair near 20, and one off the line
        let cands = [
            c(0.0, 1.0),
            c(1.0, 1.0),
            c(2.0, 1.0),
            c(20.0, 2.0),
            c(21.0, 2.0),
            Candidate {
                p: [5.0, 9.0],
                w: 9.0,
                src: Source::Bond(0),
            },
        ];
        let line = Line::through([0.0, 0.0], [1.0, 0.0]).unwrap();
        let (idx, w, s0, s1) = inliers(&line, &cands, 1.0, 3.0);
        assert_eq!((idx, w, s0, s1), (vec![3, 4], 4.0, 20.0, 21.0));
    }
}

//! Exact distances between persistence diagrams with the L∞ ground metric:
//! the bottleneck distance and the 1-Wasserstein distance (W1).
//!
//! Both work on the *finite* bars; bars with persistence < [`MIN_PERSISTENCE`]
//! are cut first. A point `(b, d)` is at distance `(d − b)/2` from the diagonal.
//!
//! - Bottleneck: binary search for the smallest δ at which the diagrams can be
//!   matched (every point to a point within δ or to the diagonal within δ).
//!   The search runs over the ordered doubles between 0 and the all-to-diagonal
//!   bound, so the n·m candidate values need not be listed: feasibility only
//!   changes at a candidate, so the smallest feasible double *is* the candidate
//!   (computed with the same expressions). Feasibility: the points with
//!   `(d − b)/2 > δ` on each side must be matched to the other side; by the
//!   Mendelsohn–Dulmage theorem it suffices to saturate each side's forced set
//!   separately (Kuhn's augmenting paths on the δ-neighbour graph, whose
//!   neighbours come from a uniform grid over the plane; on a line, when all
//!   births agree, a greedy sweep is exact and O(n)).
//! - W1 ([`wasserstein1`]): points present in both diagrams are paired off
//!   first. When every remaining point has the same birth (H0 of Rips: all
//!   born at 0), the problem lives on a line and a convex sweep ("slope
//!   trick") solves it exactly in O(n log n). Otherwise it is a min-cost flow
//!   (each point of A to a point of B or to the diagonal) on the sparse
//!   graph of *profitable* pairs, `d∞(a, b) < (pers_a + pers_b)/2`, solved
//!   exactly by successive shortest paths (Dijkstra with potentials). The
//!   earlier dense Hungarian per connected component stays as
//!   [`wasserstein1_hungarian`], the test oracle; GUDHI's optimal-transport
//!   W1 and hera's are the external checks (`tools/analyze_check.py`).

use crate::topo::Bar;

/// Bars shorter than this are cut before any distance.
pub const MIN_PERSISTENCE: f64 = 1e-9;

#[derive(Debug, Clone, Copy)]
struct Pt {
    b: f64,
    d: f64,
    /// The sort and range-search key: the birth, or the death when all births agree.
    k: f64,
}

impl Pt {
    fn half(&self) -> f64 {
        (self.d - self.b) / 2.0
    }
    fn dist(&self, o: &Pt) -> f64 {
        (self.b - o.b).abs().max((self.d - o.d).abs())
    }
}

/// The finite points of a diagram, persistence ≥ [`MIN_PERSISTENCE`], sorted by birth
/// (or by death when `by_death`).
fn points_by(bars: &[Bar], by_death: bool) -> Vec<Pt> {
    let mut v: Vec<Pt> = bars
        .iter()
        .filter(|x| {
            x.death.is_finite() && x.birth.is_finite() && x.death - x.birth >= MIN_PERSISTENCE
        })
        .map(|x| Pt {
            b: x.birth,
            d: x.death,
            k: if by_death { x.death } else { x.birth },
        })
        .collect();
    v.sort_by(|x, y| x.k.total_cmp(&y.k));
    v
}

fn points(bars: &[Bar]) -> Vec<Pt> {
    points_by(bars, false)
}

/// Whether all finite bars of both diagrams share one birth (then the death is the better key).
fn common_birth(a: &[Bar], b: &[Bar]) -> bool {
    let mut births = a
        .iter()
        .chain(b)
        .filter(|x| x.death.is_finite())
        .map(|x| x.birth);
    match births.next() {
        Some(b0) => births.all(|x| x == b0),
        None => false,
    }
}

/// Indices of `to` (sorted by key) with key in `[k − r, k + r]`; `d∞` bounds the key difference.
fn birth_range(to: &[Pt], k: f64, r: f64) -> std::ops::Range<usize> {
    let lo = to.partition_point(|p| p.k < k - r);
    let hi = to.partition_point(|p| p.k <= k + r);
    lo..hi
}

/// A uniform grid over the (birth, death) plane holding one diagram's
/// points, for the L∞ range queries of the bottleneck tests.
struct PlaneGrid {
    b0: f64,
    d0: f64,
    cell: f64,
    nb: usize,
    nd: usize,
    /// CSR over the cells (`cb·nd + cd`): `items[start[c]..start[c+1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl PlaneGrid {
    /// About one cell per point over the bounding box of `all`.
    fn new(pts: &[Pt], all: &[&[Pt]]) -> Self {
        let mut bb = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut n = 0;
        for p in all.iter().flat_map(|s| s.iter()) {
            bb = [
                bb[0].min(p.b),
                bb[1].max(p.b),
                bb[2].min(p.d),
                bb[3].max(p.d),
            ];
            n += 1;
        }
        let (wb, wd) = ((bb[1] - bb[0]).max(0.0), (bb[3] - bb[2]).max(0.0));
        let n = n.max(1) as f64;
        // about one point per cell; a degenerate box (one birth or one death)
        // falls back to cells along its long side, an empty one to 1
        let usable = |c: f64| c.is_finite() && c > 0.0;
        let cell = [(wb * wd / n).sqrt(), wb.max(wd) / n, 1.0]
            .into_iter()
            .find(|&c| usable(c))
            .unwrap_or(1.0);
        let (nb, nd) = ((wb / cell) as usize + 1, (wd / cell) as usize + 1);
        let mut g = PlaneGrid {
            b0: if bb[0].is_finite() { bb[0] } else { 0.0 },
            d0: if bb[2].is_finite() { bb[2] } else { 0.0 },
            cell,
            nb,
            nd,
            start: vec![0; nb * nd + 1],
            items: vec![0; pts.len()],
        };
        let cells: Vec<usize> = pts.iter().map(|p| g.cell_index(p)).collect();
        for &c in &cells {
            g.start[c + 1] += 1;
        }
        for c in 0..nb * nd {
            g.start[c + 1] += g.start[c];
        }
        let mut fill = g.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            g.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        g
    }

    fn coord(&self, v: f64, origin: f64, n: usize) -> usize {
        (((v - origin) / self.cell).floor().max(0.0) as usize).min(n - 1)
    }

    fn cell_index(&self, p: &Pt) -> usize {
        self.coord(p.b, self.b0, self.nb) * self.nd + self.coord(p.d, self.d0, self.nd)
    }

    /// Calls `f(j)` for each point `j` of `pts` (the grid's points) with
    /// `d∞(p, pts[j]) ≤ delta`; one extra cell each way absorbs rounding.
    fn within(&self, pts: &[Pt], p: &Pt, delta: f64, mut f: impl FnMut(usize)) {
        let lo_b = self.coord(p.b - delta, self.b0, self.nb).saturating_sub(1);
        let hi_b = (self.coord(p.b + delta, self.b0, self.nb) + 1).min(self.nb - 1);
        let lo_d = self.coord(p.d - delta, self.d0, self.nd).saturating_sub(1);
        let hi_d = (self.coord(p.d + delta, self.d0, self.nd) + 1).min(self.nd - 1);
        for cb in lo_b..=hi_b {
            let row = cb * self.nd;
            let (s, e) = (self.start[row + lo_d], self.start[row + hi_d + 1]);
            for &j in &self.items[s as usize..e as usize] {
                if p.dist(&pts[j as usize]) <= delta {
                    f(j as usize);
                }
            }
        }
    }
}

/// Reused buffers of the bottleneck feasibility tests.
#[derive(Default)]
struct Scratch {
    first: Vec<usize>,
    adj: Vec<u32>,
    owner: Vec<u32>,
    seen: Vec<u32>,
    stack: Vec<(usize, usize)>,
    via: Vec<u32>,
}

/// Whether every point of `from` with half-persistence > δ can be matched to
/// a distinct point of `to` within δ (Kuhn's augmenting paths on the
/// δ-neighbour graph, found through `grid`, the grid of `to`).
fn saturates(from: &[Pt], to: &[Pt], grid: &PlaneGrid, delta: f64, s: &mut Scratch) -> bool {
    s.first.clear();
    s.adj.clear();
    s.first.push(0);
    for p in from.iter().filter(|p| p.half() > delta) {
        if s.first.len() > to.len() {
            return false; // more forced points than partners
        }
        let before = s.adj.len();
        grid.within(to, p, delta, |j| s.adj.push(j as u32));
        if s.adj.len() == before {
            return false;
        }
        s.first.push(s.adj.len());
    }
    let forced = s.first.len() - 1;
    s.owner.clear();
    s.owner.resize(to.len(), UNSET);
    s.seen.clear();
    s.seen.resize(to.len(), 0);
    let mut stamp = 0u32;
    for k in 0..forced {
        if let Some(&j) = s.adj[s.first[k]..s.first[k + 1]]
            .iter()
            .find(|&&j| s.owner[j as usize] == UNSET)
        {
            s.owner[j as usize] = k as u32;
            continue;
        }
        stamp += 1;
        if !augment(k, s, stamp) {
            return false;
        }
    }
    true
}

/// Kuhn's augmenting path from forced point `k` (iterative, no deep recursion).
fn augment(k: usize, s: &mut Scratch, stamp: u32) -> bool {
    // per level: (left vertex, next adjacency position); via[l] = right vertex taken at level l
    s.stack.clear();
    s.via.clear();
    s.stack.push((k, s.first[k]));
    while let Some(&mut (u, ref mut pos)) = s.stack.last_mut() {
        if *pos == s.first[u + 1] {
            s.stack.pop();
            s.via.pop();
            continue;
        }
        let j = s.adj[*pos] as usize;
        *pos += 1;
        if s.seen[j] == stamp {
            continue;
        }
        s.seen[j] = stamp;
        s.via.push(j as u32);
        if s.owner[j] == UNSET {
            for (lvl, &(left, _)) in s.stack.iter().enumerate() {
                s.owner[s.via[lvl] as usize] = left as u32;
            }
            return true;
        }
        let w = s.owner[j] as usize;
        s.stack.push((w, s.first[w]));
    }
    false
}

/// [`saturates`] when every point has the same birth (keys are deaths, both
/// sides sorted): the neighbourhoods are equal-width intervals of the sorted
/// `to`, so matching each forced point, in order, to the first unused point
/// not left of its interval is optimal. O(n + m).
fn saturates_on_a_line(from: &[Pt], to: &[Pt], delta: f64) -> bool {
    let mut j = 0;
    for p in from.iter().filter(|p| p.half() > delta) {
        // points of `to` too far left of p are too far left of every later p too
        while j < to.len() && to[j].k < p.k && p.dist(&to[j]) > delta {
            j += 1;
        }
        if j == to.len() || p.dist(&to[j]) > delta {
            return false;
        }
        j += 1;
    }
    true
}

/// The grids of both diagrams, for the general (2-D) feasibility test.
struct Grids {
    a: PlaneGrid,
    b: PlaneGrid,
}

fn feasible(a: &[Pt], b: &[Pt], delta: f64, grids: Option<&Grids>, s: &mut Scratch) -> bool {
    match grids {
        None => saturates_on_a_line(a, b, delta) && saturates_on_a_line(b, a, delta),
        Some(g) => saturates(a, b, &g.b, delta, s) && saturates(b, a, &g.a, delta, s),
    }
}

/// The bottleneck distance between the finite parts of two diagrams.
pub fn bottleneck(a: &[Bar], b: &[Bar]) -> f64 {
    let by_death = common_birth(a, b);
    let (pa, pb) = (points_by(a, by_death), points_by(b, by_death));
    let mut hi = pa.iter().chain(&pb).map(Pt::half).fold(0.0, f64::max);
    if hi == 0.0 {
        return 0.0;
    }
    let grids = (!by_death).then(|| Grids {
        a: PlaneGrid::new(&pa, &[&pa, &pb]),
        b: PlaneGrid::new(&pb, &[&pa, &pb]),
    });
    let mut buf = Scratch::default();
    let mut test = |delta: f64| feasible(&pa, &pb, delta, grids.as_ref(), &mut buf);
    // bracket the answer by halving from the all-to-diagonal bound: (lo, hi]
    let mut lo = hi / 2.0;
    let mut bracketed = false;
    for _ in 0..40 {
        if !test(lo) {
            bracketed = true;
            break;
        }
        hi = lo;
        lo /= 2.0;
    }
    if bracketed {
        if let Some(g) = &grids {
            // the answer is one of the candidate values (a half-persistence or
            // a pair distance, computed with the feasibility test's own
            // expressions) in (lo, hi]: binary search over them when few
            let mut cand: Vec<f64> = pa
                .iter()
                .chain(&pb)
                .map(Pt::half)
                .filter(|&h| lo < h && h <= hi)
                .collect();
            let cap = 16 * (pa.len() + pb.len());
            for p in &pa {
                g.b.within(&pb, p, hi, |j| {
                    let d = p.dist(&pb[j]);
                    if lo < d && cand.len() <= cap {
                        cand.push(d);
                    }
                });
            }
            if cand.len() <= cap {
                cand.push(hi);
                cand.sort_by(f64::total_cmp);
                cand.dedup();
                // the first feasible candidate (the last one, hi, is feasible)
                let last = cand.len() as u64 - 1;
                return cand[first_true(0, last, |i| test(cand[i as usize])) as usize];
            }
        }
    }
    // the doubles in (lo, hi], or in [0, hi] when the answer is below 2^-40 of
    // the bound (or 0: the diagrams agree); non-negative doubles order like
    // their bit patterns
    let from = if bracketed { lo.to_bits() + 1 } else { 0 };
    f64::from_bits(first_true(from, hi.to_bits(), |bits| {
        test(f64::from_bits(bits))
    }))
}

/// The smallest `x` in `[l, r]` with `f(x)`, for `f` monotone and `f(r)` true.
fn first_true(mut l: u64, mut r: u64, mut f: impl FnMut(u64) -> bool) -> u64 {
    while l < r {
        let mid = l + (r - l) / 2;
        if f(mid) {
            r = mid;
        } else {
            l = mid + 1;
        }
    }
    l
}

/// The 1-Wasserstein distance (L∞ ground metric) between the finite parts of two diagrams.
///
/// Exact. Points present in both diagrams are matched to each other first (an
/// exchange argument: the L∞ metric and the distance to the diagonal are both
/// 1-Lipschitz, so some optimal matching pairs identical points). What is left
/// is solved on a line when every point has the same birth (H0 of Rips), and
/// as a sparse min-cost flow otherwise (module docs).
pub fn wasserstein1(a: &[Bar], b: &[Bar]) -> f64 {
    let (mut pa, mut pb) = (points(a), points(b));
    remove_common(&mut pa, &mut pb);
    if pa.is_empty() || pb.is_empty() {
        return pa.iter().chain(&pb).map(Pt::half).sum();
    }
    let b0 = pa[0].b;
    if pa.iter().chain(&pb).all(|p| p.b == b0) {
        return w1_on_a_line(&pa, &pb, b0);
    }
    w1_min_cost_flow(&pa, &pb)
}

/// Drops the points that occur in both diagrams (as multisets), keeping the
/// birth order of the rest.
fn remove_common(pa: &mut Vec<Pt>, pb: &mut Vec<Pt>) {
    let key = |p: &Pt, q: &Pt| p.b.total_cmp(&q.b).then(p.d.total_cmp(&q.d));
    pa.sort_by(key);
    pb.sort_by(key);
    let (mut i, mut j) = (0, 0);
    let (mut ka, mut kb) = (Vec::with_capacity(pa.len()), Vec::with_capacity(pb.len()));
    while i < pa.len() && j < pb.len() {
        match key(&pa[i], &pb[j]) {
            std::cmp::Ordering::Less => {
                ka.push(pa[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                kb.push(pb[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    ka.extend_from_slice(&pa[i..]);
    kb.extend_from_slice(&pb[j..]);
    *pa = ka;
    *pb = kb;
}

/// An `f64` ordered by `total_cmp`, for the heaps.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Total(f64);

impl Eq for Total {}

impl PartialOrd for Total {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Total {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// W1 when every point of both diagrams is born at `b0`, in O(n log n).
///
/// Then `d∞ = |Δdeath|` and a point at death `x` costs `(x − b0)/2` to delete,
/// so the problem lives on a line. Sweep the deaths in increasing order with
/// the state `k` = the number of A points still waiting for a B partner to
/// their right (`k < 0`: B points waiting for A); both kinds never wait at
/// once, since matching them to each other would be cheaper. `f(k)`, the
/// least cost so far, is convex: a gap `g` adds `g·|k|`, and a point is the
/// infimal convolution of `f` with a two-point function (delete at cost `c`,
/// or step `k` by ±1 for free), which keeps convexity. So `f` is kept as its
/// sorted slopes in two heaps split at `k = 0` ("slope trick"): a gap shifts
/// the left slopes by `−g` and the right ones by `+g`, a point inserts one
/// slope (`−c` for A, `+c` for B), and `f(0)` is updated in O(1). The answer
/// is `f(0)` after the last point.
fn w1_on_a_line(pa: &[Pt], pb: &[Pt], b0: f64) -> f64 {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let mut events: Vec<(f64, bool)> = pa
        .iter()
        .map(|p| (p.d, true))
        .chain(pb.iter().map(|p| (p.d, false)))
        .collect();
    events.sort_by(|x, y| x.0.total_cmp(&y.0));
    // slopes f(k+1) − f(k): `left` for k < 0 (max on top), `right` for k ≥ 0
    // (min on top); each stored minus its heap's running offset
    let mut left: BinaryHeap<Total> = BinaryHeap::with_capacity(events.len());
    let mut right: BinaryHeap<Reverse<Total>> = BinaryHeap::with_capacity(events.len());
    let (mut off_left, mut off_right) = (0.0, 0.0);
    let mut f0 = 0.0;
    let mut at = events[0].0;
    for (x, from_a) in events {
        let gap = x - at;
        at = x;
        off_left -= gap;
        off_right += gap;
        let c = (x - b0) / 2.0;
        if from_a {
            // f'(0) = min(f(0) + c, f(−1)), f(−1) = f(0) − (largest left slope)
            let s = left.peek().map(|t| t.0 + off_left);
            f0 += s.map_or(c, |s| c.min(-s));
            match s {
                Some(s) if -c < s => {
                    left.pop();
                    left.push(Total(-c - off_left));
                    right.push(Reverse(Total(s - off_right)));
                }
                _ => right.push(Reverse(Total(-c - off_right))),
            }
        } else {
            // f'(0) = min(f(0) + c, f(1)), f(1) = f(0) + (smallest right slope)
            let s = right.peek().map(|t| t.0 .0 + off_right);
            f0 += s.map_or(c, |s| c.min(s));
            match s {
                Some(s) if c > s => {
                    right.pop();
                    right.push(Reverse(Total(c - off_right)));
                    left.push(Total(s - off_left));
                }
                _ => left.push(Total(c - off_left)),
            }
        }
    }
    f0.max(0.0)
}

const UNSET: u32 = u32::MAX;
const TO_DIAGONAL: u32 = u32::MAX - 1;

/// Calls `f(j, d∞)` for each profitable partner `j` of `a` in `pb` (sorted by birth).
fn for_each_profitable(a: &Pt, pb: &[Pt], max_half_b: f64, mut f: impl FnMut(usize, f64)) {
    for j in birth_range(pb, a.k, a.half() + max_half_b) {
        let d = a.dist(&pb[j]);
        if d < a.half() + pb[j].half() {
            f(j, d);
        }
    }
}

/// Candidate arcs kept per point (each A point's nearest B points, and each B
/// point's nearest A points) before the optimality check adds what is missing.
const NEAREST: usize = 8;

/// W1 of two general diagrams as a min-cost flow, by successive shortest
/// paths with Dijkstra and potentials.
///
/// Network: a unit of supply at each A point, a unit of demand at each B
/// point, and one diagonal node Δ of unlimited capacity; arcs `a → b` at
/// `d∞(a, b)`, `a → Δ` at `pers_a/2`, `Δ → b` at `pers_b/2`. Only profitable
/// pairs, `d∞(a, b) < (pers_a + pers_b)/2`, can matter: an optimal matching
/// that uses another pair costs no less after sending both ends to the
/// diagonal instead. Long bars make even that graph dense, so the flow is
/// first solved on a few nearest candidates per point ([`NEAREST`]); its
/// potentials then certify optimality on *every* profitable pair (LP
/// duality: a feasible flow whose residual arcs all have non-negative
/// reduced cost is optimal). Pairs that fail the check are added and the
/// flow is solved again, until none fails: the result is that of the full
/// graph. The distance is summed from the final matching itself.
fn w1_min_cost_flow(pa: &[Pt], pb: &[Pt]) -> f64 {
    let (na, nb) = (pa.len(), pb.len());
    let max_half_b = pb.iter().map(Pt::half).fold(0.0, f64::max);
    let mut cand: Vec<Vec<(u32, f64)>> = vec![Vec::new(); na];
    let mut near_b: Vec<[(f64, u32); NEAREST]> = vec![[(f64::INFINITY, UNSET); NEAREST]; nb];
    let by_dist = |x: &(u32, f64), y: &(u32, f64)| x.1.total_cmp(&y.1);
    for (i, a) in pa.iter().enumerate() {
        let c = &mut cand[i];
        for_each_profitable(a, pb, max_half_b, |j, d| {
            c.push((j as u32, d));
            let slot = &mut near_b[j];
            if d < slot[NEAREST - 1].0 {
                slot[NEAREST - 1] = (d, i as u32);
                slot.sort_by(|x, y| x.0.total_cmp(&y.0));
            }
        });
        if c.len() > NEAREST {
            c.select_nth_unstable_by(NEAREST - 1, by_dist);
            c.truncate(NEAREST);
        }
    }
    for (j, slot) in near_b.iter().enumerate() {
        for &(d, i) in slot.iter().filter(|x| x.1 != UNSET) {
            let c = &mut cand[i as usize];
            if !c.iter().any(|e| e.0 == j as u32) {
                c.push((j as u32, d));
            }
        }
    }
    let scale = pa.iter().chain(pb).map(|p| p.d.abs()).fold(1.0, f64::max);
    let tol = 1e-12 * scale;
    loop {
        let mut first = Vec::with_capacity(na + 1);
        let mut arcs: Vec<(u32, f64)> = Vec::new();
        first.push(0);
        for c in &cand {
            arcs.extend_from_slice(c);
            first.push(arcs.len());
        }
        let flow = successive_shortest_paths(pa, pb, &first, &arcs);
        let pot = &flow.pot;
        let mut added = 0;
        for (i, a) in pa.iter().enumerate() {
            let c = &mut cand[i];
            for_each_profitable(a, pb, max_half_b, |j, d| {
                if d + pot[i] - pot[na + j] < -tol && !c.iter().any(|e| e.0 == j as u32) {
                    c.push((j as u32, d));
                    added += 1;
                }
            });
        }
        if added == 0 {
            let mut total = 0.0;
            for (i, &m) in flow.mate_a.iter().enumerate() {
                total += match m {
                    TO_DIAGONAL => pa[i].half(),
                    j => pa[i].dist(&pb[j as usize]),
                };
            }
            for (j, &m) in flow.mate_b.iter().enumerate() {
                if m == UNSET {
                    total += pb[j].half();
                }
            }
            return total;
        }
    }
}

/// An optimal flow on the candidate arcs and its potentials (reduced costs
/// `c(u, v) + pot[u] − pot[v] ≥ 0` on every residual arc).
struct Flow {
    mate_a: Vec<u32>,
    mate_b: Vec<u32>,
    pot: Vec<f64>,
}

/// The successive-shortest-path solve of [`w1_min_cost_flow`] on the arcs
/// `arcs[first[i]..first[i + 1]]` of each A point `i`.
///
/// Start with every B point fed by Δ (the only feasible flow without A
/// points), then add the A points one at a time, each by a shortest path to Δ
/// in the residual network (Dijkstra, stopped when Δ's label is final). A
/// shortest path ending at Δ never leaves Δ, and the new point has no
/// incoming arc, so each step keeps the flow optimal (Ahuja, Magnanti &
/// Orlin, *Network Flows*, §9.7). The arcs out of Δ are never searched; they
/// keep non-negative reduced costs anyway, since Δ's potential grows at
/// least as fast as any other node's.
fn successive_shortest_paths(pa: &[Pt], pb: &[Pt], first: &[usize], arcs: &[(u32, f64)]) -> Flow {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    let (na, nb) = (pa.len(), pb.len());
    let delta = na + nb;
    // node v: a = 0..na, b = na..na+nb, Δ = na+nb. Potential π(v) = pot[v] + lift
    // (`lift` adds the same amount to every node at once).
    let mut pot = vec![0.0; delta + 1];
    for (j, p) in pb.iter().enumerate() {
        pot[na + j] = p.half(); // b → Δ (the reverse of Δ feeding b) at −pers_b/2: reduced 0
    }
    let mut lift = 0.0;
    let mut mate_a = vec![UNSET; na];
    let mut mate_b = vec![UNSET; nb]; // UNSET: fed by Δ
    let mut dist = vec![f64::INFINITY; delta + 1];
    let mut pred = vec![UNSET; delta + 1];
    let mut done = vec![false; delta + 1];
    let mut touched: Vec<usize> = Vec::new();
    let mut heap: BinaryHeap<Reverse<(Total, u32)>> = BinaryHeap::new();
    let mut settled: Vec<usize> = Vec::new();
    // long bars first: a short bar that took a long bar's twin would only be
    // displaced again
    let mut order: Vec<usize> = (0..na).collect();
    order.sort_by(|&x, &y| pa[y].half().total_cmp(&pa[x].half()));
    for s in order {
        // the new source's potential: its arcs get reduced cost ≥ 0
        let mut p = pot[delta] + lift - pa[s].half();
        for &(j, d) in &arcs[first[s]..first[s + 1]] {
            p = p.max(pot[na + j as usize] + lift - d);
        }
        pot[s] = p - lift;
        for &v in &touched {
            dist[v] = f64::INFINITY;
            pred[v] = UNSET;
            done[v] = false;
        }
        touched.clear();
        heap.clear();
        settled.clear();
        dist[s] = 0.0;
        touched.push(s);
        heap.push(Reverse((Total(0.0), s as u32)));
        while let Some(Reverse((Total(du), u))) = heap.pop() {
            let u = u as usize;
            // Δ's label is final once nothing cheaper is left (this also
            // settles ties in Δ's favour: consecutive frames give many)
            if du >= dist[delta] {
                break;
            }
            if done[u] {
                continue;
            }
            done[u] = true;
            settled.push(u);
            let pu = pot[u];
            let mut relax = |v: usize, cost: f64, heap: &mut BinaryHeap<_>| {
                let nd = du + (cost + pu - pot[v]).max(0.0);
                if nd < dist[v] {
                    if dist[v].is_infinite() {
                        touched.push(v);
                    }
                    dist[v] = nd;
                    pred[v] = u as u32;
                    heap.push(Reverse((Total(nd), v as u32)));
                }
            };
            if u < na {
                for &(j, d) in &arcs[first[u]..first[u + 1]] {
                    if mate_a[u] != j {
                        relax(na + j as usize, d, &mut heap);
                    }
                }
                relax(delta, pa[u].half(), &mut heap);
            } else {
                let j = u - na;
                match mate_b[j] {
                    UNSET => relax(delta, -pb[j].half(), &mut heap),
                    k => relax(k as usize, -pa[k as usize].dist(&pb[j]), &mut heap),
                }
            }
        }
        let reach = dist[delta];
        debug_assert!(reach.is_finite(), "Δ is always reachable from a source");
        // new potentials: π += min(dist, reach)
        lift += reach;
        for &v in &settled {
            pot[v] += dist[v] - reach;
        }
        // augment: the arcs a → b on the path become matches
        let last = pred[delta] as usize;
        if last < na {
            mate_a[last] = TO_DIAGONAL;
        }
        let mut v = last;
        while v != s {
            let u = pred[v] as usize;
            if v >= na {
                mate_b[v - na] = u as u32;
                mate_a[u] = (v - na) as u32;
            }
            v = u;
        }
    }
    Flow {
        mate_a,
        mate_b,
        pot,
    }
}

/// The 1-Wasserstein distance by the dense Hungarian algorithm on each
/// connected component of the profitable pairs: O(n³), slow on large
/// diagrams, kept as an independent test oracle for [`wasserstein1`].
pub fn wasserstein1_hungarian(a: &[Bar], b: &[Bar]) -> f64 {
    let (pa, pb) = (points(a), points(b));
    let base: f64 = pa.iter().chain(&pb).map(Pt::half).sum();
    if pa.is_empty() || pb.is_empty() {
        return base;
    }
    let max_half_b = pb.iter().map(Pt::half).fold(0.0, f64::max);
    // sparse profitable pairs and their components (union-find over A ∪ B)
    let na = pa.len();
    let mut parent: Vec<usize> = (0..na + pb.len()).collect();
    fn find(p: &mut [usize], mut x: usize) -> usize {
        while p[x] != x {
            p[x] = p[p[x]];
            x = p[x];
        }
        x
    }
    let mut edges = Vec::new();
    for (i, a) in pa.iter().enumerate() {
        for j in birth_range(&pb, a.k, a.half() + max_half_b) {
            let w = a.half() + pb[j].half() - a.dist(&pb[j]);
            if w > 0.0 {
                edges.push((i, j, w));
                let (x, y) = (find(&mut parent, i), find(&mut parent, na + j));
                parent[x] = y;
            }
        }
    }
    let mut comp_edges: std::collections::BTreeMap<usize, Vec<(usize, usize, f64)>> =
        Default::default();
    for e in edges {
        let r = find(&mut parent, e.0);
        comp_edges.entry(r).or_default().push(e);
    }
    // sum the costs of the optimal matching itself (not base − gain, whose
    // cancellation would leave ~1e-14 for identical diagrams)
    let (mut used_a, mut used_b) = (vec![false; na], vec![false; pb.len()]);
    let mut total = 0.0;
    for (_, es) in comp_edges {
        for (i, j) in max_weight_matching(&es) {
            used_a[i] = true;
            used_b[j] = true;
            total += pa[i].dist(&pb[j]);
        }
    }
    let unmatched = |p: &[Pt], used: &[bool]| -> f64 {
        p.iter()
            .zip(used)
            .filter(|(_, u)| !**u)
            .map(|(p, _)| p.half())
            .sum()
    };
    total + unmatched(&pa, &used_a) + unmatched(&pb, &used_b)
}

/// Maximum total weight of a matching in a small bipartite graph (Hungarian).
fn max_weight_matching(edges: &[(usize, usize, f64)]) -> Vec<(usize, usize)> {
    let mut left: Vec<usize> = edges.iter().map(|e| e.0).collect();
    let mut right: Vec<usize> = edges.iter().map(|e| e.1).collect();
    left.sort_unstable();
    left.dedup();
    right.sort_unstable();
    right.dedup();
    // square k×k: padding rows/columns and missing pairs cost 0 (= to the diagonal)
    let k = left.len().max(right.len());
    let mut cost = vec![0.0; k * k];
    for &(i, j, w) in edges {
        let r = left.binary_search(&i).unwrap_or(0);
        let c = right.binary_search(&j).unwrap_or(0);
        cost[r * k + c] = -w;
    }
    hungarian(&cost, k)
        .into_iter()
        .filter(|&(r, c)| cost[r * k + c] < 0.0)
        .map(|(r, c)| (left[r], right[c]))
        .collect()
}

/// Minimum-cost perfect assignment of a square `n×n` matrix: the
/// `(row, column)` pairs. Hungarian algorithm (shortest augmenting paths with
/// potentials), warm-started by column reduction (`v_j = min_i c_ij`, each
/// column's argmin row taken when free): between consecutive frames most
/// points have an obvious partner, so few rows need an augmenting search.
fn hungarian(cost: &[f64], n: usize) -> Vec<(usize, usize)> {
    let (rows, cols) = (n, n);
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; rows + 1], vec![0.0; cols + 1]);
    let mut p = vec![0usize; cols + 1]; // p[j]: row assigned to column j (1-based, 0 = none)
    let mut way = vec![0usize; cols + 1];
    let mut assigned = vec![false; rows + 1];
    for j in 1..=cols {
        let (mut best, mut arg) = (inf, 0);
        for i in 1..=rows {
            let c = cost[(i - 1) * cols + (j - 1)];
            if c < best {
                best = c;
                arg = i;
            }
        }
        v[j] = best; // u = 0: every reduced cost c − u − v ≥ 0
        if !assigned[arg] {
            assigned[arg] = true;
            p[j] = arg; // tight: c = v
        }
    }
    let free: Vec<usize> = (1..=rows).filter(|&i| !assigned[i]).collect();
    for i in free {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; cols + 1];
        let mut used = vec![false; cols + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let (mut delta, mut j1) = (inf, 0);
            for j in 1..=cols {
                if !used[j] {
                    let cur = cost[(i0 - 1) * cols + (j - 1)] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=cols {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    (1..=cols)
        .filter(|&j| p[j] != 0)
        .map(|j| (p[j] - 1, j - 1))
        .collect()
}

//! Exact distances between persistence diagrams with the L∞ ground metric:
//! the bottleneck distance and the 1-Wasserstein distance (W1).
//!
//! Both work on the *finite* bars; bars with persistence < [`MIN_PERSISTENCE`]
//! are cut first. A point `(b, d)` is at distance `(d − b)/2` from the diagonal.
//!
//! - Bottleneck: binary search for the smallest δ at which the diagrams can be
//!   matched (every point to a point within δ or to the diagonal within δ).
//!   The answer is a candidate value (a half-persistence or a pair distance,
//!   computed with the feasibility test's own expressions). It is bracketed
//!   from below: `max_p min(pers_p/2, distance to p's nearest partner)` is a
//!   lower bound and itself a candidate; doubling from it finds an upper
//!   bracket (tests below the answer are cheap: they fail at the first forced
//!   point without a partner). Off a line, the candidates inside the
//!   bracket are then listed, with every pair within the bracket sorted by
//!   distance per point, so each test of the binary search takes prefixes of
//!   those lists; on a line (cheap tests, crowded deaths) or when there are
//!   too many, the search runs over the ordered doubles of the bracket
//!   instead (feasibility only changes at a candidate, so the
//!   smallest feasible double *is* the candidate). Feasibility: the points
//!   with `(d − b)/2 > δ` on each side must be matched to the other side; by
//!   the Mendelsohn–Dulmage theorem it suffices to saturate each side's
//!   forced set separately (Kuhn's augmenting paths on the δ-neighbour graph,
//!   whose neighbours come from a uniform grid over the plane; on a line,
//!   when all births agree, a greedy sweep is exact and O(n)).
//! - W1 ([`wasserstein1`]): points present in both diagrams are paired off
//!   first. When every remaining point has the same birth (H0 of Rips: all
//!   born at 0), the problem lives on a line and a convex sweep ("slope
//!   trick") solves it exactly in O(n log n). Otherwise it is an
//!   uncapacitated min-cost flow (each point of A to a point of B or to the
//!   diagonal) solved exactly by the network simplex
//!   (`analysis::network_simplex`) on a growing set of arcs: each point's
//!   nearest partners first, from a greedy matching as the starting tree;
//!   then the potentials are checked on *all* n·m pairs at once, in
//!   O(n log n), since the L∞ metric is the L1 metric in the rotated
//!   coordinates `((b + d)/2, (d − b)/2)` and the most negative reduced cost
//!   around a point is a dominance maximum per quadrant (four sweeps with a
//!   Fenwick tree). Violating pairs enter and the simplex continues from its
//!   tree until none is left. The dense Hungarian per connected component
//!   stays as [`wasserstein1_hungarian`], the test oracle; GUDHI's
//!   optimal-transport W1 and hera's are the external checks
//!   (`tools/analyze_check.py`).

use super::network_simplex::{NetworkSimplex, TreeArc};
use crate::geom::grid::Bins;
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
/// points, for the L∞ range queries of the bottleneck tests. Deaths run
/// along the grid's x, births along its y.
struct PlaneGrid {
    bins: Bins,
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
        let origin = [
            if bb[2].is_finite() { bb[2] } else { 0.0 },
            if bb[0].is_finite() { bb[0] } else { 0.0 },
        ];
        let dims = [Bins::cells_along(wd, cell), Bins::cells_along(wb, cell)];
        let mut bins = Bins::default();
        bins.rebuild(origin, cell, dims, pts.iter().map(|p| [p.d, p.b]));
        PlaneGrid { bins }
    }

    /// Calls `f(j)` for each point `j` of `pts` (the grid's points) with
    /// `d∞(p, pts[j]) ≤ delta`; one extra cell each way absorbs rounding.
    fn within(&self, pts: &[Pt], p: &Pt, delta: f64, mut f: impl FnMut(usize)) {
        let [nd, nb] = self.bins.dims();
        let (lo_d, lo_b) = self.bins.cell_xy([p.d - delta, p.b - delta]);
        let (hi_d, hi_b) = self.bins.cell_xy([p.d + delta, p.b + delta]);
        let (lo_b, hi_b) = (lo_b.saturating_sub(1), (hi_b + 1).min(nb - 1));
        let (lo_d, hi_d) = (lo_d.saturating_sub(1), (hi_d + 1).min(nd - 1));
        for cb in lo_b..=hi_b {
            let span = self.bins.row_span(cb, lo_d, hi_d);
            for &j in &self.bins.items()[span.start as usize..span.end as usize] {
                if p.dist(&pts[j as usize]) <= delta {
                    f(j as usize);
                }
            }
        }
    }
    /// The (up to) `k` points of `pts` (the grid's points) nearest to `p` in
    /// L∞, as `(distance, index)` into `out`, nearest first.
    fn nearest(&self, pts: &[Pt], p: &Pt, k: usize, out: &mut Vec<(f64, u32)>) {
        let [nd, nb] = self.bins.dims();
        let span = self.bins.cell() * (nb.max(nd) + 2) as f64;
        let mut r = self.bins.cell();
        loop {
            out.clear();
            self.within(pts, p, r, |j| out.push((p.dist(&pts[j]), j as u32)));
            if out.len() >= k || r > span {
                break;
            }
            r *= 2.0;
        }
        let by = |x: &(f64, u32), y: &(f64, u32)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
        if out.len() > k {
            out.select_nth_unstable_by(k - 1, by);
            out.truncate(k);
        }
        out.sort_by(by);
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
    saturates_with(from, to.len(), delta, s, |_, p, adj| {
        grid.within(to, p, delta, |j| adj.push(j as u32))
    })
}

/// [`saturates`] with the δ-neighbours of `from[i]` listed by `neighbours(i, p, adj)`.
fn saturates_with(
    from: &[Pt],
    to_len: usize,
    delta: f64,
    s: &mut Scratch,
    mut neighbours: impl FnMut(usize, &Pt, &mut Vec<u32>),
) -> bool {
    s.first.clear();
    s.adj.clear();
    s.first.push(0);
    for (i, p) in from.iter().enumerate().filter(|(_, p)| p.half() > delta) {
        if s.first.len() > to_len {
            return false; // more forced points than partners
        }
        let before = s.adj.len();
        neighbours(i, p, &mut s.adj);
        if s.adj.len() == before {
            return false;
        }
        s.first.push(s.adj.len());
    }
    let forced = s.first.len() - 1;
    s.owner.clear();
    s.owner.resize(to_len, UNSET);
    s.seen.clear();
    s.seen.resize(to_len, 0);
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
    // every point goes to the diagonal or to a point of the other side, so
    // the answer is at least max_p min(pers_p/2, nearest partner of p), a
    // candidate value itself
    let mut near = Vec::new();
    let mut lb: f64 = 0.0;
    for (from, to, grid) in [
        (&pa, &pb, grids.as_ref().map(|g| &g.b)),
        (&pb, &pa, grids.as_ref().map(|g| &g.a)),
    ] {
        for p in from.iter() {
            if p.half() <= lb {
                continue;
            }
            let nearest = match grid {
                Some(grid) => {
                    grid.nearest(to, p, 1, &mut near);
                    near.first().map(|x| x.0)
                }
                None => nearest_on_a_line(to, p),
            };
            lb = lb.max(nearest.map_or(p.half(), |d| d.min(p.half())));
        }
    }
    if feasible(&pa, &pb, lb, grids.as_ref(), &mut buf) {
        return lb;
    }
    // bracket (lo, hi] by doubling from the bound: tests below the answer
    // are cheap (they fail at the first forced point without a partner)
    let all = hi;
    let mut lo = lb;
    hi = (2.0 * lb).max(all * 2f64.powi(-20)).min(all);
    while !feasible(&pa, &pb, hi, grids.as_ref(), &mut buf) {
        lo = hi;
        hi = (2.0 * hi).min(all);
    }
    // the answer is one of the candidate values in (lo, hi]: binary search
    // over them when few (on a line a test is a linear sweep, cheaper than
    // listing the many pair distances of the bracket: deaths crowd)
    if let Some(g) = &grids {
        let mut cand: Vec<f64> = pa
            .iter()
            .chain(&pb)
            .map(Pt::half)
            .filter(|&h| lo < h && h <= hi)
            .collect();
        let cap = 16 * (pa.len() + pb.len());
        // every pair within hi, listed once per side by distance: the tests
        // then take prefixes instead of range queries
        if let Some(near) = Neighbours::within(&pa, &pb, &g.b, hi, 2 * cap) {
            cand.extend(near.of_a.adj.iter().map(|x| x.0).filter(|&d| lo < d));
            if cand.len() <= cap {
                return first_candidate(cand, hi, |delta| {
                    saturates_with(&pa, pb.len(), delta, &mut buf, |i, _, adj| {
                        near.of_a.prefix(i, delta, adj)
                    }) && saturates_with(&pb, pa.len(), delta, &mut buf, |j, _, adj| {
                        near.of_b.prefix(j, delta, adj)
                    })
                });
            }
        }
    }
    // on a line, or too many candidates: the doubles in (lo, hi]
    // (non-negative doubles order like their bit patterns)
    f64::from_bits(first_true(lo.to_bits() + 1, hi.to_bits(), |bits| {
        feasible(&pa, &pb, f64::from_bits(bits), grids.as_ref(), &mut buf)
    }))
}

/// The smallest of `cand` and `hi` at which the monotone `test` holds,
/// given that it holds at `hi`.
fn first_candidate(mut cand: Vec<f64>, hi: f64, mut test: impl FnMut(f64) -> bool) -> f64 {
    cand.push(hi);
    cand.sort_by(f64::total_cmp);
    cand.dedup();
    let last = cand.len() as u64 - 1;
    cand[first_true(0, last, |i| test(cand[i as usize])) as usize]
}

/// The distance from `p` to its nearest point of `to` (sorted by key, all
/// with `p`'s birth), if any.
fn nearest_on_a_line(to: &[Pt], p: &Pt) -> Option<f64> {
    let i = to.partition_point(|q| q.k < p.k);
    let after = to.get(i).map(|q| p.dist(q));
    let before = i.checked_sub(1).map(|k| p.dist(&to[k]));
    match (after, before) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, y) => x.or(y),
    }
}

/// Neighbour lists, CSR: `adj[first[i]..first[i + 1]]` holds `(d∞, j)` by increasing distance.
struct Listed {
    first: Vec<usize>,
    adj: Vec<(f64, u32)>,
}

impl Listed {
    /// Appends the neighbours of `i` within `delta`.
    fn prefix(&self, i: usize, delta: f64, adj: &mut Vec<u32>) {
        let list = &self.adj[self.first[i]..self.first[i + 1]];
        adj.extend(list.iter().take_while(|x| x.0 <= delta).map(|x| x.1));
    }
}

/// Every pair of A and B points within some δ, listed from both sides.
struct Neighbours {
    of_a: Listed,
    of_b: Listed,
}

impl Neighbours {
    /// The pairs within `delta` (found through `grid_b`, the grid of `pb`);
    /// `None` when there are more than `cap`.
    fn within(pa: &[Pt], pb: &[Pt], grid_b: &PlaneGrid, delta: f64, cap: usize) -> Option<Self> {
        let by = |x: &(f64, u32), y: &(f64, u32)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
        let mut first = Vec::with_capacity(pa.len() + 1);
        let mut adj: Vec<(f64, u32)> = Vec::new();
        first.push(0);
        for p in pa {
            let before = adj.len();
            grid_b.within(pb, p, delta, |j| adj.push((p.dist(&pb[j]), j as u32)));
            if adj.len() > cap {
                return None;
            }
            adj[before..].sort_unstable_by(by);
            first.push(adj.len());
        }
        // the transpose, by counting sort on j
        let mut first_b = vec![0usize; pb.len() + 1];
        for x in &adj {
            first_b[x.1 as usize + 1] += 1;
        }
        for j in 0..pb.len() {
            first_b[j + 1] += first_b[j];
        }
        let mut fill = first_b.clone();
        let mut adj_b = vec![(0.0, 0u32); adj.len()];
        for i in 0..pa.len() {
            for &(d, j) in &adj[first[i]..first[i + 1]] {
                adj_b[fill[j as usize]] = (d, i as u32);
                fill[j as usize] += 1;
            }
        }
        for j in 0..pb.len() {
            adj_b[first_b[j]..first_b[j + 1]].sort_unstable_by(by);
        }
        Some(Neighbours {
            of_a: Listed { first, adj },
            of_b: Listed {
                first: first_b,
                adj: adj_b,
            },
        })
    }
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
    w1_network_simplex(&pa, &pb)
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

/// W1 of two general diagrams as an uncapacitated min-cost flow solved by
/// the network simplex ([`NetworkSimplex`]), exact over *all* pairs.
///
/// Network: a unit of supply at each A point, a unit of demand at each B
/// point, and the diagonal Δ as the root; spokes `a → Δ` at `pers_a/2` and
/// `Δ → b` at `pers_b/2` (all to the diagonal: the starting basis), and arcs
/// `a → b` at `d∞(a, b)`, added as needed. After each solve the potentials
/// are checked on every pair at once by [`most_violating`] (the L∞ metric
/// is the L1 metric in rotated coordinates, so the largest `π_b − d(a, b)`
/// over each quadrant around `a` is a dominance maximum, found by a sweep);
/// a pair whose reduced cost `d + π_a − π_b` is negative enters the network
/// and the simplex continues from its last tree. When no pair is left, the
/// flow is optimal for the complete bipartite network (LP duality: a
/// feasible flow whose residual arcs all have non-negative reduced cost),
/// whose optimum is W1. The distance is summed from the final flow itself.
fn w1_network_simplex(pa: &[Pt], pb: &[Pt]) -> f64 {
    let (na, nb) = (pa.len(), pb.len());
    let root = na + nb;
    let scale = pa.iter().chain(pb).map(|p| p.d.abs()).fold(1.0, f64::max);
    let eps = 1e-12 * scale;
    // the starting arcs: each point's nearest profitable partners;
    // `partners[i]`: the B points joined to A point i so far
    let mut partners: Vec<Vec<u32>> = vec![Vec::new(); na];
    let mut start: Vec<(f64, u32, u32, f64)> = Vec::new();
    let (ga, gb) = (PlaneGrid::new(pa, &[pa, pb]), PlaneGrid::new(pb, &[pa, pb]));
    let mut near = Vec::new();
    let mut join = |i: u32, j: u32, d: f64, partners: &mut Vec<Vec<u32>>| {
        let saving = pa[i as usize].half() + pb[j as usize].half() - d;
        let known = &mut partners[i as usize];
        if saving > 0.0 && !known.contains(&j) {
            known.push(j);
            start.push((saving, i, j, d));
        }
    };
    for (i, a) in pa.iter().enumerate() {
        gb.nearest(pb, a, NEAREST_START, &mut near);
        for &(d, j) in &near {
            join(i as u32, j, d, &mut partners);
        }
    }
    for (j, b) in pb.iter().enumerate() {
        ga.nearest(pa, b, NEAREST_START, &mut near);
        for &(d, i) in &near {
            join(i, j as u32, d, &mut partners);
        }
    }
    // a greedy matching on them, by the largest saving over the diagonal,
    // is the starting tree: a matched a hangs below its b, whose spoke
    // from Δ then carries no flow (pointing away from the root: strongly
    // feasible)
    start.sort_unstable_by(|x, y| y.0.total_cmp(&x.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut mate_a = vec![UNSET; na];
    let mut mate_b = vec![UNSET; nb];
    for &(_, i, j, _) in &start {
        if mate_a[i as usize] == UNSET && mate_b[j as usize] == UNSET {
            mate_a[i as usize] = j;
            mate_b[j as usize] = i;
        }
    }
    let tree: Vec<TreeArc> = (0..na)
        .map(|i| match mate_a[i] {
            UNSET => TreeArc {
                parent: root,
                toward_parent: true,
                cost: pa[i].half(),
                flow: 1,
            },
            j => TreeArc {
                parent: na + j as usize,
                toward_parent: true,
                cost: pa[i].dist(&pb[j as usize]),
                flow: 1,
            },
        })
        .chain((0..nb).map(|j| TreeArc {
            parent: root,
            toward_parent: false,
            cost: pb[j].half(),
            flow: (mate_b[j] == UNSET) as i64,
        }))
        .collect();
    let mut ns = NetworkSimplex::from_tree(&tree);
    for (i, &j) in mate_a.iter().enumerate() {
        if j != UNSET {
            ns.add_arc(i, root, pa[i].half());
        }
    }
    for &(_, i, j, d) in &start {
        if mate_a[i as usize] != j {
            ns.add_arc(i as usize, na + j as usize, d);
        }
    }
    ns.solve(eps);
    let sweep = QuadrantSweep::new(pa, pb);
    let (mut found, mut entering) = (Vec::new(), Vec::new());
    loop {
        let pi = ns.potentials();
        sweep.most_violating(&pi[..na], &pi[na..na + nb], &mut found);
        entering.clear();
        for &(i, j) in &found {
            let (iu, ju) = (i as usize, j as usize);
            let d = pa[iu].dist(&pb[ju]);
            // −eps/2: an arc already in the network is within −eps
            if d + pi[iu] - pi[na + ju] < -0.5 * eps && !partners[iu].contains(&j) {
                partners[iu].push(j);
                entering.push((iu, na + ju, d));
            }
        }
        for &(s, t, d) in &entering {
            ns.add_arc(s, t, d);
        }
        if entering.is_empty() {
            break;
        }
        ns.solve(eps);
    }
    (0..ns.arcs())
        .map(|e| {
            let (s, t) = ns.ends(e);
            match ns.flow(e) {
                0 => 0.0,
                f if s < na && t < na + nb => f as f64 * pa[s].dist(&pb[t - na]),
                f if s < na => f as f64 * pa[s].half(),
                f => f as f64 * pb[t - na].half(),
            }
        })
        .sum()
}

/// The four quadrant sweeps of [`w1_network_simplex`]'s optimality check, in
/// the rotated coordinates `u = (b + d)/2`, `w = (d − b)/2`, where
/// `d∞(a, b) = |Δu| + |Δw|`.
struct QuadrantSweep {
    /// (u, w) of the A points, then of the B points.
    a: Vec<(f64, f64)>,
    b: Vec<(f64, f64)>,
    /// Ranks of w over A ∪ B (equal values share a rank).
    rank_a: Vec<u32>,
    rank_b: Vec<u32>,
    ranks: usize,
    /// All points by increasing u, the B points of a tie first: `(is_a, index)`.
    order: Vec<(bool, u32)>,
}

impl QuadrantSweep {
    fn new(pa: &[Pt], pb: &[Pt]) -> Self {
        let rot = |p: &Pt| ((p.b + p.d) / 2.0, (p.d - p.b) / 2.0);
        let a: Vec<(f64, f64)> = pa.iter().map(rot).collect();
        let b: Vec<(f64, f64)> = pb.iter().map(rot).collect();
        let mut ws: Vec<f64> = a.iter().chain(&b).map(|x| x.1).collect();
        ws.sort_by(f64::total_cmp);
        ws.dedup();
        let rank = |w: f64| ws.partition_point(|&x| x < w) as u32;
        let rank_a = a.iter().map(|x| rank(x.1)).collect();
        let rank_b = b.iter().map(|x| rank(x.1)).collect();
        let mut order: Vec<(bool, u32)> = (0..a.len() as u32)
            .map(|i| (true, i))
            .chain((0..b.len() as u32).map(|j| (false, j)))
            .collect();
        let u_of = |&(is_a, k): &(bool, u32)| {
            if is_a {
                a[k as usize].0
            } else {
                b[k as usize].0
            }
        };
        order.sort_by(|x, y| u_of(x).total_cmp(&u_of(y)).then(x.0.cmp(&y.0)));
        QuadrantSweep {
            a,
            b,
            rank_a,
            rank_b,
            ranks: ws.len(),
            order,
        }
    }

    /// For each A point `i`, the B point `j` with the largest `π_b[j] − d(a_i, b_j)`
    /// in each quadrant around `a_i` (boundaries belong to both sides), when it
    /// beats `π_a[i]`, i.e. its reduced cost is negative (up to round-off; the
    /// caller checks with the exact distance): `(i, j)` into `out`.
    fn most_violating(&self, pi_a: &[f64], pi_b: &[f64], out: &mut Vec<(u32, u32)>) {
        out.clear();
        let mut low = MaxFenwick::new(self.ranks);
        let mut high = MaxFenwick::new(self.ranks);
        let top = self.ranks as u32 - 1;
        // forward: b with u_b ≤ u_a; backward: u_b ≥ u_a (ties: B before A
        // in the forward order, so the backward pass visits A before B at a tie
        // and must insert the B points of a tie first: done by grouping)
        for forward in [true, false] {
            low.clear();
            high.clear();
            let su = if forward { 1.0 } else { -1.0 };
            let mut k = 0;
            let n = self.order.len();
            while k < n {
                // the group of equal u
                let idx = |k: usize| if forward { k } else { n - 1 - k };
                let u0 = self.u(self.order[idx(k)]);
                let mut e = k;
                while e < n && self.u(self.order[idx(e)]) == u0 {
                    e += 1;
                }
                for t in k..e {
                    if let (false, j) = self.order[idx(t)] {
                        let (u, w) = self.b[j as usize];
                        let r = self.rank_b[j as usize];
                        let base = pi_b[j as usize] + su * u;
                        low.insert(r, base + w, j);
                        high.insert(top - r, base - w, j);
                    }
                }
                for t in k..e {
                    if let (true, i) = self.order[idx(t)] {
                        let (u, w) = self.a[i as usize];
                        let r = self.rank_a[i as usize];
                        let lim = pi_a[i as usize] + su * u;
                        if let Some((v, j)) = low.max_upto(r) {
                            if v - w > lim {
                                out.push((i, j));
                            }
                        }
                        if let Some((v, j)) = high.max_upto(top - r) {
                            if v + w > lim {
                                out.push((i, j));
                            }
                        }
                    }
                }
                k = e;
            }
        }
    }

    fn u(&self, (is_a, k): (bool, u32)) -> f64 {
        if is_a {
            self.a[k as usize].0
        } else {
            self.b[k as usize].0
        }
    }
}

/// A Fenwick tree of prefix maxima with the index of the maximum.
struct MaxFenwick {
    t: Vec<(f64, u32)>,
}

impl MaxFenwick {
    fn new(n: usize) -> Self {
        MaxFenwick {
            t: vec![(f64::NEG_INFINITY, UNSET); n + 1],
        }
    }

    fn clear(&mut self) {
        self.t.fill((f64::NEG_INFINITY, UNSET));
    }

    fn insert(&mut self, rank: u32, v: f64, id: u32) {
        let mut k = rank as usize + 1;
        while k < self.t.len() {
            if v > self.t[k].0 {
                self.t[k] = (v, id);
            }
            k += k & k.wrapping_neg();
        }
    }

    /// The maximum over ranks `0..=rank`, if any was inserted.
    fn max_upto(&self, rank: u32) -> Option<(f64, u32)> {
        let mut k = rank as usize + 1;
        let mut best = (f64::NEG_INFINITY, UNSET);
        while k > 0 {
            if self.t[k].0 > best.0 {
                best = self.t[k];
            }
            k -= k & k.wrapping_neg();
        }
        (best.1 != UNSET).then_some(best)
    }
}

/// Nearest partners per point (both ways) among the starting arcs of
/// [`w1_network_simplex`]; the optimality check adds what is missing.
const NEAREST_START: usize = 4;

const UNSET: u32 = u32::MAX;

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

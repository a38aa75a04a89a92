//! The 1-Wasserstein distance (module docs of `analysis::distance`): a
//! convex sweep on a line, the network simplex on a growing set of arcs
//! otherwise.

use super::plane_grid::PlaneGrid;
use super::{points, Pt, UNSET};
use crate::analysis::network_simplex::{NetworkSimplex, TreeArc};
use crate::topo::Bar;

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

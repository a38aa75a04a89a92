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
//!   separately (Kuhn's augmenting paths on the δ-neighbour graph).
//! - W1: on the augmented diagrams (each side plus the other's diagonal
//!   projections), `W1 = Σ pers_A/2 + Σ pers_B/2 − max Σ w_ab` over matchings
//!   of A with B, `w_ab = (pers_a + pers_b)/2 − d∞(a, b)`; only pairs with
//!   `w_ab > 0` can pay off, so the graph is sparse. Each connected component
//!   is solved exactly by the Hungarian algorithm.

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

/// Whether every point of `from` with half-persistence > δ can be matched to
/// a distinct point of `to` within δ. Neighbours are enumerated on the fly
/// from the key-sorted `to` (no adjacency lists: this runs ~64 times per pair).
fn saturates(
    from: &[Pt],
    to: &[Pt],
    delta: f64,
    owner: &mut Vec<u32>,
    seen: &mut Vec<u32>,
) -> bool {
    let forced = from.iter().filter(|p| p.half() > delta).count();
    if forced > to.len() {
        return false;
    }
    owner.clear();
    owner.resize(to.len(), u32::MAX);
    seen.clear();
    seen.resize(to.len(), 0);
    let mut stamp = 0u32;
    for (i, p) in from.iter().enumerate() {
        if p.half() <= delta {
            continue;
        }
        let range = birth_range(to, p.k, delta);
        if let Some(j) = range
            .clone()
            .find(|&j| owner[j] == u32::MAX && p.dist(&to[j]) <= delta)
        {
            owner[j] = i as u32;
            continue;
        }
        stamp += 1;
        if !augment(i, from, to, delta, owner, seen, stamp) {
            return false;
        }
    }
    true
}

/// Kuhn's augmenting path from `from[k]` (iterative, no deep recursion).
fn augment(
    k: usize,
    from: &[Pt],
    to: &[Pt],
    delta: f64,
    owner: &mut [u32],
    seen: &mut [u32],
    stamp: u32,
) -> bool {
    // per level: (left vertex, its remaining neighbour range); via[l] = right vertex taken at level l
    let mut stack: Vec<(usize, std::ops::Range<usize>)> =
        vec![(k, birth_range(to, from[k].k, delta))];
    let mut via: Vec<u32> = Vec::new();
    while let Some((u, range)) = stack.last_mut() {
        let u = *u;
        let Some(j) = range.next() else {
            stack.pop();
            via.pop();
            continue;
        };
        if seen[j] == stamp || from[u].dist(&to[j]) > delta {
            continue;
        }
        seen[j] = stamp;
        via.push(j as u32);
        if owner[j] == u32::MAX {
            for (lvl, (left, _)) in stack.iter().enumerate() {
                owner[via[lvl] as usize] = *left as u32;
            }
            return true;
        }
        let w = owner[j] as usize;
        stack.push((w, birth_range(to, from[w].k, delta)));
    }
    false
}

fn feasible(a: &[Pt], b: &[Pt], delta: f64, buf: &mut (Vec<u32>, Vec<u32>)) -> bool {
    saturates(a, b, delta, &mut buf.0, &mut buf.1) && saturates(b, a, delta, &mut buf.0, &mut buf.1)
}

/// The bottleneck distance between the finite parts of two diagrams.
pub fn bottleneck(a: &[Bar], b: &[Bar]) -> f64 {
    let by_death = common_birth(a, b);
    let (pa, pb) = (points_by(a, by_death), points_by(b, by_death));
    let hi = pa.iter().chain(&pb).map(Pt::half).fold(0.0, f64::max);
    if hi == 0.0 {
        return 0.0;
    }
    // non-negative doubles order like their bit patterns
    let mut buf = (Vec::new(), Vec::new());
    let (mut lo, mut hi) = (0u64, hi.to_bits());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if feasible(&pa, &pb, f64::from_bits(mid), &mut buf) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    f64::from_bits(lo)
}

/// The 1-Wasserstein distance (L∞ ground metric) between the finite parts of two diagrams.
pub fn wasserstein1(a: &[Bar], b: &[Bar]) -> f64 {
    let (pa, pb) = (points(a), points(b));
    let base: f64 = pa.iter().chain(&pb).map(Pt::half).sum();
    if pa.is_empty() || pb.is_empty() {
        return base;
    }
    if let Some(w) = wasserstein1_common_birth(&pa, &pb) {
        return w;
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

/// W1 when every point of both diagrams has the same birth (H0 of Rips: all
/// born at 0). Then the problem lives on a line (`d∞ = |Δdeath|`, deletion
/// costs `(d − b)/2`), and an optimal matching is monotone (|x − y| has the
/// Monge property), so an edit-distance DP over the sorted deaths is exact.
fn wasserstein1_common_birth(pa: &[Pt], pb: &[Pt]) -> Option<f64> {
    let b0 = pa[0].b;
    if pa.iter().chain(pb).any(|p| p.b != b0) {
        return None;
    }
    let mut x: Vec<f64> = pa.iter().map(|p| p.d).collect();
    let mut y: Vec<f64> = pb.iter().map(|p| p.d).collect();
    x.sort_by(f64::total_cmp);
    y.sort_by(f64::total_cmp);
    let del = |v: f64| (v - b0) / 2.0;
    // row[j]: cost of the first i of x against the first j of y
    let mut row: Vec<f64> = std::iter::once(0.0)
        .chain(y.iter().scan(0.0, |acc, &v| {
            *acc += del(v);
            Some(*acc)
        }))
        .collect();
    for &xi in &x {
        let mut diag = row[0];
        row[0] += del(xi);
        for (j, &yj) in y.iter().enumerate() {
            let up = row[j + 1];
            let best = (up + del(xi))
                .min(row[j] + del(yj))
                .min(diag + (xi - yj).abs());
            diag = up;
            row[j + 1] = best;
        }
    }
    Some(row[y.len()])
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

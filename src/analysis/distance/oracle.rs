//! The test oracles of the distances: W1 by the dense Hungarian algorithm,
//! the bottleneck by its definition. Slow and independent of the fast paths.

use super::{points, Pt};
use crate::topo::Bar;

/// The 1-Wasserstein distance by the dense Hungarian algorithm on each
/// connected component of the profitable pairs: O(n³), slow on large
/// diagrams, kept as an independent test oracle for [`super::wasserstein1`].
pub(super) fn wasserstein1_hungarian(a: &[Bar], b: &[Bar]) -> f64 {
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

/// Indices of `to` (sorted by key) with key in `[k − r, k + r]`; `d∞` bounds the key difference.
fn birth_range(to: &[Pt], k: f64, r: f64) -> std::ops::Range<usize> {
    let lo = to.partition_point(|p| p.k < k - r);
    let hi = to.partition_point(|p| p.k <= k + r);
    lo..hi
}

/// Bottleneck by the definition: the smallest candidate value (a pair
/// distance or a half-persistence) at which the augmented diagrams (each
/// side plus the other's diagonal projections) have a perfect matching,
/// found by plain augmenting paths over the whole augmented graph.
pub(super) fn bottleneck_reference(a: &[Bar], b: &[Bar]) -> f64 {
    let keep = |x: &&Bar| x.death.is_finite() && x.death - x.birth >= 1e-9;
    let a: Vec<Bar> = a.iter().filter(keep).copied().collect();
    let b: Vec<Bar> = b.iter().filter(keep).copied().collect();
    let (n, m) = (a.len(), b.len());
    let half = |x: &Bar| (x.death - x.birth) / 2.0;
    let d = |x: &Bar, y: &Bar| (x.birth - y.birth).abs().max((x.death - y.death).abs());
    // left: a_0..a_n, then diag(b_0..b_m); right: b_0..b_m, then diag(a_0..a_n)
    let cost = |l: usize, r: usize| match (l < n, r < m) {
        (true, true) => d(&a[l], &b[r]),
        (true, false) if r - m == l => half(&a[l]),
        (true, false) => f64::INFINITY,
        (false, true) if l - n == r => half(&b[r]),
        (false, true) => f64::INFINITY,
        (false, false) => 0.0,
    };
    let k = n + m;
    let perfect = |delta: f64| -> bool {
        let mut owner = vec![usize::MAX; k];
        fn try_kuhn(
            l: usize,
            k: usize,
            ok: &dyn Fn(usize, usize) -> bool,
            seen: &mut [bool],
            owner: &mut [usize],
        ) -> bool {
            for r in 0..k {
                if ok(l, r) && !seen[r] {
                    seen[r] = true;
                    if owner[r] == usize::MAX || try_kuhn(owner[r], k, ok, seen, owner) {
                        owner[r] = l;
                        return true;
                    }
                }
            }
            false
        }
        let ok = |l: usize, r: usize| cost(l, r) <= delta;
        (0..k).all(|l| try_kuhn(l, k, &ok, &mut vec![false; k], &mut owner))
    };
    let mut cand: Vec<f64> = vec![0.0];
    cand.extend(a.iter().chain(&b).map(half));
    for x in &a {
        cand.extend(b.iter().map(|y| d(x, y)));
    }
    cand.sort_by(f64::total_cmp);
    cand.into_iter().find(|&c| perfect(c)).unwrap_or(0.0)
}

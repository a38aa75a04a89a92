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
}

impl Pt {
    fn half(&self) -> f64 {
        (self.d - self.b) / 2.0
    }
    fn dist(&self, o: &Pt) -> f64 {
        (self.b - o.b).abs().max((self.d - o.d).abs())
    }
}

/// The finite points of a diagram, persistence ≥ [`MIN_PERSISTENCE`], sorted by birth.
fn points(bars: &[Bar]) -> Vec<Pt> {
    let mut v: Vec<Pt> = bars
        .iter()
        .filter(|x| {
            x.death.is_finite() && x.birth.is_finite() && x.death - x.birth >= MIN_PERSISTENCE
        })
        .map(|x| Pt {
            b: x.birth,
            d: x.death,
        })
        .collect();
    v.sort_by(|x, y| x.b.total_cmp(&y.b));
    v
}

/// Indices of `to` (sorted by birth) with birth in `[b − r, b + r]`.
fn birth_range(to: &[Pt], b: f64, r: f64) -> std::ops::Range<usize> {
    let lo = to.partition_point(|p| p.b < b - r);
    let hi = to.partition_point(|p| p.b <= b + r);
    lo..hi
}

/// Whether every point of `from` with half-persistence > δ can be matched to
/// a distinct point of `to` within δ.
fn saturates(from: &[Pt], to: &[Pt], delta: f64) -> bool {
    let forced: Vec<usize> = (0..from.len())
        .filter(|&i| from[i].half() > delta)
        .collect();
    if forced.len() > to.len() {
        return false;
    }
    let adj: Vec<Vec<u32>> = forced
        .iter()
        .map(|&i| {
            birth_range(to, from[i].b, delta)
                .filter(|&j| from[i].dist(&to[j]) <= delta)
                .map(|j| j as u32)
                .collect()
        })
        .collect();
    let mut owner = vec![u32::MAX; to.len()];
    let mut seen = vec![0u32; to.len()];
    for (k, nb) in adj.iter().enumerate() {
        if nb.is_empty() {
            return false;
        }
        if let Some(&j) = nb.iter().find(|&&j| owner[j as usize] == u32::MAX) {
            owner[j as usize] = k as u32;
            continue;
        }
        let stamp = k as u32 + 1;
        if !augment(k, &adj, &mut owner, &mut seen, stamp) {
            return false;
        }
    }
    true
}

/// Kuhn's augmenting path from left vertex `k` (iterative, no deep recursion).
fn augment(k: usize, adj: &[Vec<u32>], owner: &mut [u32], seen: &mut [u32], stamp: u32) -> bool {
    // stack of (left vertex, next neighbour position); parent right vertex per level
    let mut stack: Vec<(usize, usize)> = vec![(k, 0)];
    let mut via: Vec<u32> = Vec::new();
    while let Some(&mut (u, ref mut pos)) = stack.last_mut() {
        if *pos >= adj[u].len() {
            stack.pop();
            via.pop();
            continue;
        }
        let j = adj[u][*pos] as usize;
        *pos += 1;
        if seen[j] == stamp {
            continue;
        }
        seen[j] = stamp;
        if owner[j] == u32::MAX {
            // flip the path: each level's left vertex takes the right vertex it went through
            via.push(j as u32);
            for (lvl, &(left, _)) in stack.iter().enumerate() {
                owner[via[lvl] as usize] = left as u32;
            }
            return true;
        }
        via.push(j as u32);
        stack.push((owner[j] as usize, 0));
    }
    false
}

fn feasible(a: &[Pt], b: &[Pt], delta: f64) -> bool {
    saturates(a, b, delta) && saturates(b, a, delta)
}

/// The bottleneck distance between the finite parts of two diagrams.
pub fn bottleneck(a: &[Bar], b: &[Bar]) -> f64 {
    let (pa, pb) = (points(a), points(b));
    let hi = pa.iter().chain(&pb).map(Pt::half).fold(0.0, f64::max);
    if hi == 0.0 {
        return 0.0;
    }
    // non-negative doubles order like their bit patterns
    let (mut lo, mut hi) = (0u64, hi.to_bits());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if feasible(&pa, &pb, f64::from_bits(mid)) {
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
        for j in birth_range(&pb, a.b, a.half() + max_half_b) {
            let w = a.half() + pb[j].half() - a.dist(&pb[j]);
            if w > 0.0 {
                edges.push((i, j, w));
                let (x, y) = (find(&mut parent, i), find(&mut parent, na + j));
                parent[x] = y;
            }
        }
    }
    let mut comp_edges: std::collections::HashMap<usize, Vec<(usize, usize, f64)>> =
        Default::default();
    for e in edges {
        let r = find(&mut parent, e.0);
        comp_edges.entry(r).or_default().push(e);
    }
    let mut gain = 0.0;
    let mut roots: Vec<_> = comp_edges.into_iter().collect();
    roots.sort_by_key(|(r, _)| *r); // deterministic summation order
    for (_, es) in roots {
        gain += max_weight_matching(&es);
    }
    (base - gain).max(0.0)
}

/// Maximum total weight of a matching in a small bipartite graph (Hungarian).
fn max_weight_matching(edges: &[(usize, usize, f64)]) -> f64 {
    let mut left: Vec<usize> = edges.iter().map(|e| e.0).collect();
    let mut right: Vec<usize> = edges.iter().map(|e| e.1).collect();
    left.sort_unstable();
    left.dedup();
    right.sort_unstable();
    right.dedup();
    let transpose = left.len() > right.len();
    let (rows, cols) = if transpose {
        (right.len(), left.len())
    } else {
        (left.len(), right.len())
    };
    // cost = −w; a missing pair costs 0 (= both to the diagonal)
    let mut cost = vec![0.0; rows * cols];
    for &(i, j, w) in edges {
        let li = left.binary_search(&i).unwrap_or(0);
        let rj = right.binary_search(&j).unwrap_or(0);
        let (r, c) = if transpose { (rj, li) } else { (li, rj) };
        cost[r * cols + c] = -w;
    }
    -hungarian(&cost, rows, cols)
}

/// Minimum-cost assignment of `rows ≤ cols` rows (dense, O(rows²·cols)).
fn hungarian(cost: &[f64], rows: usize, cols: usize) -> f64 {
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; rows + 1], vec![0.0; cols + 1]);
    let mut p = vec![0usize; cols + 1]; // p[j]: row assigned to column j (1-based, 0 = none)
    let mut way = vec![0usize; cols + 1];
    for i in 1..=rows {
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
        .map(|j| cost[(p[j] - 1) * cols + (j - 1)])
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bars(v: &[(f64, f64)]) -> Vec<Bar> {
        v.iter().map(|&(b, d)| Bar::new(b, d)).collect()
    }

    /// Brute force over all matchings of the augmented diagrams.
    fn brute(a: &[Bar], b: &[Bar]) -> (f64, f64) {
        let (pa, pb) = (points(a), points(b));
        let (n, m) = (pa.len(), pb.len());
        // left: A then diag copies of B; right: B then diag copies of A
        let cost = |l: usize, r: usize| -> f64 {
            match (l < n, r < m) {
                (true, true) => pa[l].dist(&pb[r]),
                (true, false) => {
                    if r - m == l {
                        pa[l].half()
                    } else {
                        f64::INFINITY
                    }
                }
                (false, true) => {
                    if l - n == r {
                        pb[r].half()
                    } else {
                        f64::INFINITY
                    }
                }
                (false, false) => 0.0,
            }
        };
        let k = n + m;
        let mut perm: Vec<usize> = (0..k).collect();
        let (mut best_b, mut best_w) = (f64::INFINITY, f64::INFINITY);
        fn rec(i: usize, perm: &mut Vec<usize>, f: &dyn Fn(&[usize])) {
            if i == perm.len() {
                f(perm);
                return;
            }
            for j in i..perm.len() {
                perm.swap(i, j);
                rec(i + 1, perm, f);
                perm.swap(i, j);
            }
        }
        let cell = std::cell::RefCell::new((&mut best_b, &mut best_w));
        rec(0, &mut perm, &|p: &[usize]| {
            let cs: Vec<f64> = p.iter().enumerate().map(|(l, &r)| cost(l, r)).collect();
            let mx = cs.iter().cloned().fold(0.0, f64::max);
            let sm: f64 = cs.iter().sum();
            let mut c = cell.borrow_mut();
            if mx < *c.0 {
                *c.0 = mx;
            }
            if sm < *c.1 {
                *c.1 = sm;
            }
        });
        (best_b, best_w)
    }

    #[test]
    fn matches_brute_force_on_small_diagrams() {
        let mut rng = crate::record::synthetic::Rng::new(5);
        for _ in 0..200 {
            let mut gen = || {
                let n = (rng.next_u64() % 4) as usize;
                (0..n)
                    .map(|_| {
                        let b = rng.uniform();
                        Bar::new(b, b + rng.uniform())
                    })
                    .collect::<Vec<_>>()
            };
            let (a, b) = (gen(), gen());
            let (bb, ww) = brute(&a, &b);
            assert!((bottleneck(&a, &b) - bb).abs() < 1e-12, "{a:?} {b:?}");
            assert!((wasserstein1(&a, &b) - ww).abs() < 1e-9, "{a:?} {b:?}");
        }
    }

    #[test]
    fn hand_computed() {
        let a = bars(&[(0.0, 2.0)]);
        let b = bars(&[(0.0, 2.5)]);
        assert_eq!(bottleneck(&a, &b), 0.5);
        assert_eq!(wasserstein1(&a, &b), 0.5);
        assert_eq!(bottleneck(&a, &[]), 1.0);
        assert_eq!(wasserstein1(&a, &bars(&[(0.0, 2.0), (1.0, 1.5)])), 0.25);
    }
}

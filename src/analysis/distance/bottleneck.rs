//! The bottleneck distance (module docs of `analysis::distance`): a bracket
//! from a lower bound, then a binary search over candidate values with a
//! matching feasibility test.

use super::plane_grid::PlaneGrid;
use super::{points_by, Pt, UNSET};
use crate::topo::Bar;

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

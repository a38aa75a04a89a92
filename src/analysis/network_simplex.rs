//! The primal network simplex for an uncapacitated min-cost flow, started
//! from a feasible star around a root node; the W1 solver of
//! [`super::distance`].
//!
//! The spanning tree is stored as LEMON's `NetworkSimplex` stores it
//! (Kovács, *Minimum-cost flow algorithms: an experimental evaluation*,
//! Optim. Methods Softw. 30, 2015): parent and predecessor arc, a preorder
//! `thread` with its reverse, subtree sizes and each subtree's last node in
//! the preorder. A pivot then touches only the cycle and the moved subtree.
//! Entering arcs are found by block search; the leaving arc is the last
//! blocking arc of the cycle in its orientation, which keeps the tree
//! strongly feasible and rules out cycling on the many degenerate pivots of
//! an assignment problem. The start is a star with positive flow on every
//! spoke (strongly feasible), so no artificial arcs and no big-M costs are
//! needed: every potential stays of the size of the costs.
//!
//! Arcs can be added between solves (at zero flow, outside the tree): the
//! next [`NetworkSimplex::solve`] continues from the current optimal tree.

const NONE: u32 = u32::MAX;
/// `pred_dir`: the tree arc runs from the node up to its parent.
const UP: i8 = 1;
/// `pred_dir`: the tree arc runs from the parent down to the node.
const DOWN: i8 = -1;
/// `state` of an arc in the spanning tree.
const TREE: i8 = 0;
/// `state` of a non-tree arc (at flow zero: every arc is uncapacitated).
const LOWER: i8 = 1;

/// An uncapacitated min-cost flow problem and its current spanning-tree basis.
pub(crate) struct NetworkSimplex {
    source: Vec<u32>,
    target: Vec<u32>,
    cost: Vec<f64>,
    flow: Vec<i64>,
    state: Vec<i8>,
    parent: Vec<u32>,
    pred: Vec<u32>,
    pred_dir: Vec<i8>,
    thread: Vec<u32>,
    rev_thread: Vec<u32>,
    succ_num: Vec<u32>,
    last_succ: Vec<u32>,
    pi: Vec<f64>,
    root: u32,
    next_arc: usize,
    dirty_revs: Vec<u32>,
}

/// One spoke of a starting star: the arc between a node and the root.
#[cfg(test)]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Spoke {
    /// The arc runs node → root (else root → node).
    pub toward_root: bool,
    pub cost: f64,
    /// Its flow in the starting solution; must be positive.
    pub flow: i64,
}

/// One arc of a starting spanning tree ([`NetworkSimplex::from_tree`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct TreeArc {
    pub parent: usize,
    /// The arc runs node → parent (else parent → node).
    pub toward_parent: bool,
    pub cost: f64,
    pub flow: i64,
}

/// The pivot's working values.
struct Pivot {
    in_arc: usize,
    join: u32,
    u_in: u32,
    v_in: u32,
    u_out: u32,
}

impl NetworkSimplex {
    /// A basis made of the star `spokes[u]` between node `u` and the root,
    /// which is node `spokes.len()`. The spokes' flows must form a feasible
    /// flow (the supplies are implied by them) and be positive.
    #[cfg(test)]
    pub fn star(spokes: &[Spoke]) -> Self {
        let tree: Vec<TreeArc> = spokes
            .iter()
            .map(|sp| TreeArc {
                parent: spokes.len(),
                toward_parent: sp.toward_root,
                cost: sp.cost,
                flow: sp.flow,
            })
            .collect();
        Self::from_tree(&tree)
    }

    /// A basis given by its spanning tree: `tree[u]` joins node `u` to its
    /// parent; the root is node `tree.len()`. The tree arcs' flows must form
    /// a feasible flow (the supplies are implied by them), and the tree must
    /// be strongly feasible: an arc at zero flow points away from the root.
    /// Tree arc `u` is arc index `u`.
    pub fn from_tree(tree: &[TreeArc]) -> Self {
        let n = tree.len();
        let root = n as u32;
        let mut s = NetworkSimplex {
            source: Vec::with_capacity(4 * n),
            target: Vec::with_capacity(4 * n),
            cost: Vec::with_capacity(4 * n),
            flow: Vec::with_capacity(4 * n),
            state: Vec::with_capacity(4 * n),
            parent: vec![NONE; n + 1],
            pred: vec![NONE; n + 1],
            pred_dir: vec![UP; n + 1],
            thread: vec![root; n + 1],
            rev_thread: vec![root; n + 1],
            succ_num: vec![1; n + 1],
            last_succ: (0..=n as u32).collect(),
            pi: vec![0.0; n + 1],
            root,
            next_arc: 0,
            dirty_revs: Vec::new(),
        };
        // children lists (CSR) for the preorder
        let mut first = vec![0u32; n + 2];
        for t in tree {
            first[t.parent + 1] += 1;
        }
        for v in 0..=n {
            first[v + 1] += first[v];
        }
        let mut fill = first.clone();
        let mut child = vec![0u32; n];
        for (u, t) in tree.iter().enumerate() {
            debug_assert!(
                t.flow > 0 || !t.toward_parent,
                "not strongly feasible at {u}"
            );
            let (from, to) = if t.toward_parent {
                (u as u32, t.parent as u32)
            } else {
                (t.parent as u32, u as u32)
            };
            s.push_arc(from, to, t.cost, t.flow, TREE);
            s.parent[u] = t.parent as u32;
            s.pred[u] = u as u32;
            s.pred_dir[u] = if t.toward_parent { UP } else { DOWN };
            child[fill[t.parent] as usize] = u as u32;
            fill[t.parent] += 1;
        }
        // preorder by an explicit stack: thread, then sizes and last successors backwards
        let mut order = Vec::with_capacity(n + 1);
        let mut stack = vec![root];
        while let Some(u) = stack.pop() {
            order.push(u);
            let (a, b) = (first[u as usize] as usize, first[u as usize + 1] as usize);
            stack.extend(child[a..b].iter().rev());
        }
        debug_assert_eq!(order.len(), n + 1, "the tree must span every node");
        for k in 0..order.len() {
            let (u, next) = (order[k], order[(k + 1) % order.len()]);
            s.thread[u as usize] = next;
            s.rev_thread[next as usize] = u;
        }
        for &u in order.iter().rev() {
            let p = s.parent[u as usize];
            if p != NONE {
                s.succ_num[p as usize] += s.succ_num[u as usize];
            }
        }
        let pos: Vec<u32> = {
            let mut pos = vec![0u32; n + 1];
            for (k, &u) in order.iter().enumerate() {
                pos[u as usize] = k as u32;
            }
            pos
        };
        for u in 0..=n {
            s.last_succ[u] = order[(pos[u] + s.succ_num[u] - 1) as usize];
        }
        s.recompute_potentials();
        s
    }

    fn push_arc(&mut self, from: u32, to: u32, cost: f64, flow: i64, state: i8) -> usize {
        self.source.push(from);
        self.target.push(to);
        self.cost.push(cost);
        self.flow.push(flow);
        self.state.push(state);
        self.source.len() - 1
    }

    /// Adds the arc `from → to` at zero flow (outside the tree); its index.
    pub fn add_arc(&mut self, from: usize, to: usize, cost: f64) -> usize {
        self.push_arc(from as u32, to as u32, cost, 0, LOWER)
    }

    /// The flow on arc `e`.
    pub fn flow(&self, e: usize) -> i64 {
        self.flow[e]
    }

    /// The number of arcs (the spokes first, one per node, in node order).
    pub fn arcs(&self) -> usize {
        self.source.len()
    }

    /// The arc's end nodes.
    pub fn ends(&self, e: usize) -> (usize, usize) {
        (self.source[e] as usize, self.target[e] as usize)
    }

    /// The node potentials: `cost + π(source) − π(target)` is 0 on tree arcs
    /// and, after [`solve`](Self::solve), `≥ −eps` on every arc.
    pub fn potentials(&self) -> &[f64] {
        &self.pi
    }

    fn reduced_cost(&self, e: usize) -> f64 {
        self.cost[e] + self.pi[self.source[e] as usize] - self.pi[self.target[e] as usize]
    }

    /// Pivots until no arc has a reduced cost below `−eps`, then recomputes
    /// the potentials from the tree (no drift from the incremental updates)
    /// and checks again. Returns the number of pivots.
    pub fn solve(&mut self, eps: f64) -> usize {
        let mut pivots = 0;
        loop {
            while let Some(in_arc) = self.find_entering_arc(eps) {
                let Some(p) = self.find_cycle(in_arc) else {
                    // an unbounded cycle needs a negative cycle of costs; with
                    // costs ≥ 0 it is round-off only: nothing left to gain
                    break;
                };
                self.change_flow(&p);
                self.update_tree(&p);
                self.update_potential(&p);
                pivots += 1;
            }
            self.recompute_potentials();
            if (0..self.arcs()).all(|e| self.state[e] == TREE || self.reduced_cost(e) >= -eps) {
                return pivots;
            }
        }
    }

    /// Block search: the most negative reduced cost within the first block
    /// (of about √m arcs, cyclically from the last position) that has one.
    fn find_entering_arc(&mut self, eps: f64) -> Option<usize> {
        let m = self.arcs();
        if m == 0 {
            return None;
        }
        // small blocks: after the greedy start few arcs price out, and a
        // long scan per pivot costs more than the extra pivots (measured)
        let block = ((m as f64).sqrt() / 8.0).ceil().max(10.0) as usize;
        let mut min = -eps;
        let mut best = None;
        let mut cnt = block;
        let start = self.next_arc.min(m);
        for k in 0..m {
            let e = if start + k < m {
                start + k
            } else {
                start + k - m
            };
            if self.state[e] != TREE {
                let c = self.reduced_cost(e);
                if c < min {
                    min = c;
                    best = Some(e);
                }
            }
            cnt -= 1;
            if cnt == 0 {
                if best.is_some() {
                    self.next_arc = e + 1;
                    return best;
                }
                cnt = block;
            }
        }
        self.next_arc = start;
        best
    }

    /// The join node of the entering arc's cycle and the leaving arc (the
    /// last blocking one in the cycle's orientation); `None` when no arc of
    /// the cycle limits the flow.
    fn find_cycle(&self, in_arc: usize) -> Option<Pivot> {
        let (mut u, mut v) = (self.source[in_arc], self.target[in_arc]);
        while u != v {
            if self.succ_num[u as usize] < self.succ_num[v as usize] {
                u = self.parent[u as usize];
            } else {
                v = self.parent[v as usize];
            }
        }
        let join = u;
        // flow runs first → second on the entering arc, then second up to
        // join, then join down to first
        let (first, second) = (self.source[in_arc], self.target[in_arc]);
        let mut delta = i64::MAX;
        let mut out: Option<(u32, bool)> = None;
        let mut u = first;
        while u != join {
            // flow runs parent → u: an UP arc loses flow
            if self.pred_dir[u as usize] == UP {
                let d = self.flow[self.pred[u as usize] as usize];
                if d < delta {
                    delta = d;
                    out = Some((u, true));
                }
            }
            u = self.parent[u as usize];
        }
        let mut u = second;
        while u != join {
            // flow runs u → parent: a DOWN arc loses flow
            if self.pred_dir[u as usize] == DOWN {
                let d = self.flow[self.pred[u as usize] as usize];
                if d <= delta {
                    delta = d;
                    out = Some((u, false));
                }
            }
            u = self.parent[u as usize];
        }
        let (u_out, on_first) = out?;
        let (u_in, v_in) = if on_first {
            (first, second)
        } else {
            (second, first)
        };
        Some(Pivot {
            in_arc,
            join,
            u_in,
            v_in,
            u_out,
        })
    }

    fn change_flow(&mut self, p: &Pivot) {
        let e_out = self.pred[p.u_out as usize] as usize;
        let val = self.flow[e_out];
        if val > 0 {
            self.flow[p.in_arc] += val;
            let mut u = self.source[p.in_arc];
            while u != p.join {
                let e = self.pred[u as usize] as usize;
                self.flow[e] -= self.pred_dir[u as usize] as i64 * val;
                u = self.parent[u as usize];
            }
            let mut u = self.target[p.in_arc];
            while u != p.join {
                let e = self.pred[u as usize] as usize;
                self.flow[e] += self.pred_dir[u as usize] as i64 * val;
                u = self.parent[u as usize];
            }
        }
        self.state[p.in_arc] = TREE;
        debug_assert_eq!(self.flow[e_out], 0);
        self.state[e_out] = LOWER;
    }

    /// Re-hangs the subtree of `u_out` below `v_in` by the entering arc,
    /// reversing the stem from `u_in` to `u_out` (LEMON's
    /// `updateTreeStructure`).
    fn update_tree(&mut self, p: &Pivot) {
        let (u_in, v_in, u_out, join) = (p.u_in, p.v_in, p.u_out, p.join);
        let ui = |x: u32| x as usize;
        let old_rev_thread = self.rev_thread[ui(u_out)];
        let old_succ_num = self.succ_num[ui(u_out)];
        let old_last_succ = self.last_succ[ui(u_out)];
        let v_out = self.parent[ui(u_out)];

        if u_in == u_out {
            self.parent[ui(u_in)] = v_in;
            self.pred[ui(u_in)] = p.in_arc as u32;
            self.pred_dir[ui(u_in)] = if u_in == self.source[p.in_arc] {
                UP
            } else {
                DOWN
            };
            if self.thread[ui(v_in)] != u_out {
                let mut after = self.thread[ui(old_last_succ)];
                self.thread[ui(old_rev_thread)] = after;
                self.rev_thread[ui(after)] = old_rev_thread;
                after = self.thread[ui(v_in)];
                self.thread[ui(v_in)] = u_out;
                self.rev_thread[ui(u_out)] = v_in;
                self.thread[ui(old_last_succ)] = after;
                self.rev_thread[ui(after)] = old_last_succ;
            }
        } else {
            // when old_rev_thread is v_in, join and v_out coincide
            let thread_continue = if old_rev_thread == v_in {
                self.thread[ui(old_last_succ)]
            } else {
                self.thread[ui(v_in)]
            };
            // the stem nodes between u_in and u_out change their parents
            let mut stem = u_in;
            let mut par_stem = v_in;
            let mut last = self.last_succ[ui(u_in)];
            let mut after = self.thread[ui(last)];
            self.thread[ui(v_in)] = u_in;
            self.dirty_revs.clear();
            self.dirty_revs.push(v_in);
            while stem != u_out {
                let next_stem = self.parent[ui(stem)];
                self.thread[ui(last)] = next_stem;
                self.dirty_revs.push(last);
                // cut the subtree of stem out of the thread
                let before = self.rev_thread[ui(stem)];
                self.thread[ui(before)] = after;
                self.rev_thread[ui(after)] = before;
                self.parent[ui(stem)] = par_stem;
                par_stem = stem;
                stem = next_stem;
                last = if self.last_succ[ui(stem)] == self.last_succ[ui(par_stem)] {
                    self.rev_thread[ui(par_stem)]
                } else {
                    self.last_succ[ui(stem)]
                };
                after = self.thread[ui(last)];
            }
            self.parent[ui(u_out)] = par_stem;
            self.thread[ui(last)] = thread_continue;
            self.rev_thread[ui(thread_continue)] = last;
            self.last_succ[ui(u_out)] = last;
            if old_rev_thread != v_in {
                self.thread[ui(old_rev_thread)] = after;
                self.rev_thread[ui(after)] = old_rev_thread;
            }
            for k in 0..self.dirty_revs.len() {
                let u = self.dirty_revs[k];
                let t = self.thread[ui(u)];
                self.rev_thread[ui(t)] = u;
            }
            // pred, pred_dir, last_succ and succ_num along the stem, u_out → u_in
            let mut tmp_sc = 0u32;
            let tmp_ls = self.last_succ[ui(u_out)];
            let mut u = u_out;
            while u != u_in {
                let par = self.parent[ui(u)];
                self.pred[ui(u)] = self.pred[ui(par)];
                self.pred_dir[ui(u)] = -self.pred_dir[ui(par)];
                tmp_sc = tmp_sc
                    .wrapping_add(self.succ_num[ui(u)])
                    .wrapping_sub(self.succ_num[ui(par)]);
                self.succ_num[ui(u)] = tmp_sc;
                self.last_succ[ui(par)] = tmp_ls;
                u = par;
            }
            self.pred[ui(u_in)] = p.in_arc as u32;
            self.pred_dir[ui(u_in)] = if u_in == self.source[p.in_arc] {
                UP
            } else {
                DOWN
            };
            self.succ_num[ui(u_in)] = old_succ_num;
        }

        // last_succ from v_in towards the root
        let up_limit_out = if self.last_succ[ui(join)] == v_in {
            join
        } else {
            NONE
        };
        let last_succ_out = self.last_succ[ui(u_out)];
        let mut u = v_in;
        while u != NONE && self.last_succ[ui(u)] == v_in {
            self.last_succ[ui(u)] = last_succ_out;
            u = self.parent[ui(u)];
        }
        // last_succ from v_out towards the root
        let fill = if join != old_rev_thread && v_in != old_rev_thread {
            Some(old_rev_thread)
        } else if last_succ_out != old_last_succ {
            Some(last_succ_out)
        } else {
            None
        };
        if let Some(value) = fill {
            let mut u = v_out;
            while u != up_limit_out && u != NONE && self.last_succ[ui(u)] == old_last_succ {
                self.last_succ[ui(u)] = value;
                u = self.parent[ui(u)];
            }
        }
        // succ_num from v_in and from v_out up to join
        let mut u = v_in;
        while u != join {
            self.succ_num[ui(u)] += old_succ_num;
            u = self.parent[ui(u)];
        }
        let mut u = v_out;
        while u != join {
            self.succ_num[ui(u)] -= old_succ_num;
            u = self.parent[ui(u)];
        }
    }

    /// Shifts the potentials of the moved subtree so the entering arc gets
    /// reduced cost 0.
    fn update_potential(&mut self, p: &Pivot) {
        let (u_in, v_in) = (p.u_in as usize, p.v_in as usize);
        let c = self.cost[p.in_arc];
        let sigma = if self.pred_dir[u_in] == UP {
            self.pi[v_in] - self.pi[u_in] - c
        } else {
            self.pi[v_in] - self.pi[u_in] + c
        };
        let end = self.thread[self.last_succ[u_in] as usize];
        let mut u = p.u_in;
        while u != end {
            self.pi[u as usize] += sigma;
            u = self.thread[u as usize];
        }
    }

    /// Potentials from the tree itself, in preorder from the root.
    fn recompute_potentials(&mut self) {
        let root = self.root;
        self.pi[root as usize] = 0.0;
        let mut u = self.thread[root as usize];
        while u != root {
            let ui = u as usize;
            let e = self.pred[ui] as usize;
            let par = self.parent[ui] as usize;
            self.pi[ui] = if self.pred_dir[ui] == UP {
                self.pi[par] - self.cost[e]
            } else {
                self.pi[par] + self.cost[e]
            };
            u = self.thread[ui];
        }
    }

    /// Checks the tree bookkeeping (tests only): the thread is a preorder of
    /// the parent tree, with the right subtree sizes and last successors,
    /// and the tree arcs join each node to its parent.
    #[cfg(test)]
    fn check_tree(&self) {
        let n = self.parent.len();
        let mut order = Vec::with_capacity(n);
        let mut u = self.root;
        loop {
            order.push(u);
            let t = self.thread[u as usize];
            assert_eq!(self.rev_thread[t as usize], u, "rev_thread of {t}");
            u = t;
            if u == self.root {
                break;
            }
            assert!(order.len() <= n, "thread does not close");
        }
        assert_eq!(order.len(), n, "thread misses nodes");
        let mut pos = vec![0usize; n];
        for (k, &u) in order.iter().enumerate() {
            pos[u as usize] = k;
        }
        for (u, &k) in pos.iter().enumerate() {
            let size = self.succ_num[u] as usize;
            assert_eq!(order[k + size - 1], self.last_succ[u], "last_succ of {u}");
            // the subtree is a contiguous block after u
            for &v in &order[k + 1..k + size] {
                let mut x = v;
                while x != u as u32 {
                    x = self.parent[x as usize];
                    assert_ne!(x, NONE, "{v} is not below {u}");
                }
            }
            if u as u32 != self.root {
                let e = self.pred[u] as usize;
                let par = self.parent[u];
                assert_eq!(self.state[e], TREE);
                let (s, t) = (self.source[e], self.target[e]);
                if self.pred_dir[u] == UP {
                    assert_eq!((s, t), (u as u32, par));
                } else {
                    assert_eq!((s, t), (par, u as u32));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::rng::SplitMix64;

    /// A random transportation problem: `na` supplies of 1 to `nb` demands of
    /// 1 through a root that takes or gives the rest, all arcs costed;
    /// checked against brute force over all assignments.
    #[test]
    fn small_assignments_match_brute_force() {
        let mut rng = SplitMix64::new(11);
        for _ in 0..400 {
            let na = 1 + (rng.next_u64() % 4) as usize;
            let nb = 1 + (rng.next_u64() % 4) as usize;
            let del: Vec<f64> = (0..na + nb)
                .map(|_| (rng.uniform() * 4.0).round() / 4.0)
                .collect();
            let c: Vec<Vec<f64>> = (0..na)
                .map(|_| {
                    (0..nb)
                        .map(|_| (rng.uniform() * 4.0).round() / 4.0)
                        .collect()
                })
                .collect();
            let spokes: Vec<Spoke> = (0..na + nb)
                .map(|u| Spoke {
                    toward_root: u < na,
                    cost: del[u],
                    flow: 1,
                })
                .collect();
            let mut ns = NetworkSimplex::star(&spokes);
            for (i, row) in c.iter().enumerate() {
                for (j, &cij) in row.iter().enumerate() {
                    ns.add_arc(i, na + j, cij);
                }
            }
            ns.solve(1e-12);
            ns.check_tree();
            let total: f64 = (0..ns.arcs()).map(|e| ns.flow(e) as f64 * ns.cost[e]).sum();
            // brute force: each a to a distinct b or to the root
            fn best(i: usize, used: &mut Vec<bool>, c: &[Vec<f64>], del: &[f64]) -> f64 {
                let na = c.len();
                if i == na {
                    return (0..used.len())
                        .filter(|&j| !used[j])
                        .map(|j| del[na + j])
                        .sum();
                }
                let mut v = del[i] + best(i + 1, used, c, del);
                for j in 0..used.len() {
                    if !used[j] {
                        used[j] = true;
                        v = v.min(c[i][j] + best(i + 1, used, c, del));
                        used[j] = false;
                    }
                }
                v
            }
            let brute = best(0, &mut vec![false; nb], &c, &del);
            assert!((total - brute).abs() < 1e-12, "{total} vs {brute}");
        }
    }

    /// Arcs added between solves continue from the optimal tree; the tree
    /// bookkeeping stays consistent through many pivots.
    #[test]
    fn warm_start_after_adding_arcs() {
        let mut rng = SplitMix64::new(3);
        let (na, nb) = (30, 25);
        let spokes: Vec<Spoke> = (0..na + nb)
            .map(|u| Spoke {
                toward_root: u < na,
                cost: 0.5 + rng.uniform(),
                flow: 1,
            })
            .collect();
        let mut ns = NetworkSimplex::star(&spokes);
        let mut all = Vec::new();
        for i in 0..na {
            for j in 0..nb {
                all.push((i, na + j, rng.uniform()));
            }
        }
        let mut cold = NetworkSimplex::star(&spokes);
        for &(i, j, c) in &all {
            cold.add_arc(i, j, c);
        }
        cold.solve(1e-12);
        cold.check_tree();
        for chunk in all.chunks(97) {
            for &(i, j, c) in chunk {
                ns.add_arc(i, j, c);
            }
            ns.solve(1e-12);
            ns.check_tree();
        }
        let cost = |s: &NetworkSimplex| -> f64 {
            (0..s.arcs()).map(|e| s.flow(e) as f64 * s.cost[e]).sum()
        };
        assert!((cost(&ns) - cost(&cold)).abs() < 1e-12);
    }
}

//! The persistent-cohomology loop of Ripser (Bauer 2021) over Z/2, for a flag
//! complex given by its sparse 1-skeleton ([`NeighborGraph`]).
//!
//! * H0 by union-find over the edges in filtration order (elder rule).
//! * Columns are simplices in reverse filtration order; a column's coboundary is
//!   never stored but enumerated by merge-intersecting the neighbour rows of its
//!   vertices (§5.4), and only the reduction matrix V is kept (§3.3).
//! * Clearing (Chen–Kerber 2011): edges that merged components, and triangles that
//!   were H1 pivots, never become columns.
//! * Apparent pairs (§3.5) are skipped as columns and, met as a pivot during a
//!   reduction, their facet's coboundary is added instead of a stored column.
//! * Emergent pairs (§3.6): a column whose first equal-diameter cofacet is free is
//!   paired without building a heap.
//!
//! The one total order everywhere is (value ascending, index descending), packed
//! in a [`Key`] so that comparing keys compares filtration positions.

use super::barcode::{Bar, Barcode};
use super::binomial::{Binomial, Index};
use super::neighbors::NeighborGraph;
use super::union_find::UnionFind;

/// A simplex's filtration position: order-preserving bits of its value in the high
/// 64 bits, the complement of its index in the low 64 (ties: larger index first).
pub type Key = u128;

/// Maps an f64 (not NaN, `-0.0` canonicalised) to u64 bits with the same order.
#[inline(always)]
fn ord_bits(v: f64) -> u64 {
    let b = v.to_bits();
    if b >> 63 == 1 {
        !b
    } else {
        b | (1 << 63)
    }
}

#[inline(always)]
fn from_ord_bits(b: u64) -> f64 {
    f64::from_bits(if b >> 63 == 1 { b & !(1 << 63) } else { !b })
}

/// The key of a simplex with value `v` and index `idx`.
#[inline(always)]
pub fn make_key(v: f64, idx: Index) -> Key {
    ((ord_bits(v) as u128) << 64) | (!idx) as u128
}

/// Value part of a key.
#[inline(always)]
pub fn key_value(k: Key) -> f64 {
    from_ord_bits((k >> 64) as u64)
}

/// Index part of a key.
#[inline(always)]
pub fn key_index(k: Key) -> Index {
    !(k as u64)
}

/// Splits an edge key of [`Engine::sorted_edges`] into the plain key and its tag.
/// The tag is the low bit; `!index` is shifted up one, which keeps the order since
/// its top bit is always set (indices are below 2^63).
#[inline(always)]
fn untag(k: Key) -> (Key, bool) {
    let low = ((k as u64) >> 1) | (1 << 63);
    ((k & !(u64::MAX as u128)) | low as u128, k & 1 == 1)
}

/// Binary min-heap of keys; the working coboundary column (§5.3).
#[derive(Default)]
struct MinHeap {
    data: Vec<Key>,
}

impl MinHeap {
    #[inline]
    fn push(&mut self, k: Key) {
        let d = &mut self.data;
        d.push(k);
        let mut i = d.len() - 1;
        while i > 0 {
            let p = (i - 1) / 2;
            if d[p] <= k {
                break;
            }
            d[i] = d[p];
            i = p;
        }
        d[i] = k;
    }

    #[inline]
    fn pop(&mut self) {
        let d = &mut self.data;
        let Some(last) = d.pop() else { return };
        let n = d.len();
        if n == 0 {
            return;
        }
        let mut i = 0;
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && d[l + 1] < d[l] {
                l + 1
            } else {
                l
            };
            if d[c] >= last {
                break;
            }
            d[i] = d[c];
            i = c;
        }
        d[i] = last;
    }

    /// The pivot (smallest key) after cancelling equal pairs (Z/2).
    #[inline]
    fn pivot(&mut self) -> Option<Key> {
        loop {
            let top = *self.data.first()?;
            let d = &self.data;
            if d.get(1) == Some(&top) || d.get(2) == Some(&top) {
                self.pop();
                self.pop();
                continue;
            }
            return Some(top);
        }
    }
}

/// Open-addressing map from a pivot simplex index to its column (linear probing;
/// a dense array would not fit the triangle index range).
struct PivotMap<V: Copy + Default = u32> {
    keys: Vec<Index>,
    vals: Vec<V>,
    len: usize,
    shift: u32,
}

const EMPTY: Index = Index::MAX;

impl<V: Copy + Default> PivotMap<V> {
    fn with_capacity(n: usize) -> Self {
        let cap = (2 * n.max(8)).next_power_of_two();
        PivotMap {
            keys: vec![EMPTY; cap],
            vals: vec![V::default(); cap],
            len: 0,
            shift: 64 - cap.trailing_zeros(),
        }
    }

    #[inline(always)]
    fn slot(&self, k: Index) -> usize {
        (k.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> self.shift) as usize
    }

    #[inline]
    fn get(&self, k: Index) -> Option<V> {
        let mask = self.keys.len() - 1;
        let mut i = self.slot(k);
        loop {
            let x = self.keys[i];
            if x == k {
                return Some(self.vals[i]);
            }
            if x == EMPTY {
                return None;
            }
            i = (i + 1) & mask;
        }
    }

    fn insert(&mut self, k: Index, v: V) {
        if 2 * (self.len + 1) > self.keys.len() {
            let old = std::mem::replace(self, PivotMap::with_capacity(self.keys.len()));
            for (&k, &v) in old.keys.iter().zip(&old.vals) {
                if k != EMPTY {
                    self.insert(k, v);
                }
            }
        }
        let mask = self.keys.len() - 1;
        let mut i = self.slot(k);
        while self.keys[i] != EMPTY && self.keys[i] != k {
            i = (i + 1) & mask;
        }
        if self.keys[i] == EMPTY {
            self.len += 1;
        }
        self.keys[i] = k;
        self.vals[i] = v;
    }
}

/// A simplex with its vertices (ascending) and pairwise edge values, enough to
/// compute every facet's value without lookups.
#[derive(Clone, Copy)]
struct Simplex {
    len: usize,
    v: [u32; 4],
    pd: [[f64; 4]; 4],
}

/// One cofacet `σ ∪ {j}` produced by [`Cofacets`].
#[derive(Clone, Copy)]
struct Cofacet {
    value: f64,
    index: Index,
    j: u32,
    /// Edge values `d(v_i, j)` for the vertices of σ.
    dj: [f64; 3],
}

/// Enumerates the cofacets of a simplex in index-descending order by intersecting the
/// neighbour rows of its vertices from their ends (Bauer 2021, §5.4).
struct Cofacets<'a> {
    k1: usize,
    ids: [&'a [u32]; 3],
    vals: [&'a [f64]; 3],
    pos: [usize; 3],
    vs: [u32; 3],
    above: [Index; 4],
    below: [Index; 4],
    diam: f64,
    binom: &'a Binomial,
    /// Only cofacets whose new vertex is above all of σ's (each simplex once).
    only_top: bool,
}

impl<'a> Cofacets<'a> {
    #[inline]
    fn new(
        g: &'a NeighborGraph,
        binom: &'a Binomial,
        vs: &[u32],
        diam: f64,
        only_top: bool,
    ) -> Self {
        let k1 = vs.len();
        debug_assert!((2..=3).contains(&k1));
        let empty: &[u32] = &[];
        let emptyf: &[f64] = &[];
        let mut c = Cofacets {
            k1,
            ids: [empty; 3],
            vals: [emptyf; 3],
            pos: [0; 3],
            vs: [0; 3],
            above: [0; 4],
            below: [0; 4],
            diam,
            binom,
            only_top,
        };
        for (i, &v) in vs.iter().enumerate() {
            let (a, b) = g.row(v);
            c.ids[i] = a;
            c.vals[i] = b;
            c.pos[i] = a.len();
            c.vs[i] = v;
        }
        // vertex i sits at position i below j and at i+1 above it
        if k1 == 2 {
            let (v0, v1) = (vs[0] as usize, vs[1] as usize);
            let (a0, a1) = (binom.get(v0, 2), binom.get(v1, 3));
            let (b0, b1) = (v0 as Index, binom.get(v1, 2));
            c.above = [a0 + a1, a1, 0, 0];
            c.below = [0, b0, b0 + b1, 0];
            return c;
        }
        for p in 0..=k1 {
            c.above[p] = (p..k1).map(|i| binom.get(vs[i] as usize, i + 2)).sum();
            c.below[p] = (0..p).map(|i| binom.get(vs[i] as usize, i + 1)).sum();
        }
        c
    }

    #[inline]
    fn next(&mut self) -> Option<Cofacet> {
        if self.k1 == 2 {
            return self.next_of_edge();
        }
        self.next_general()
    }

    /// Two-row merge for an edge, branch-light: the hot loop of H1.
    #[inline(always)]
    fn next_of_edge(&mut self) -> Option<Cofacet> {
        let (a, b) = (self.ids[0], self.ids[1]);
        let (mut i, mut k) = (self.pos[0], self.pos[1]);
        while i > 0 && k > 0 {
            let (x, y) = (a[i - 1], b[k - 1]);
            if x == y {
                i -= 1;
                k -= 1;
                self.pos = [i, k, 0];
                if self.only_top && x < self.vs[1] {
                    return None;
                }
                let (d0, d1) = (self.vals[0][i], self.vals[1][k]);
                let p = (x > self.vs[0]) as usize + (x > self.vs[1]) as usize;
                let index = self.above[p] + self.binom.get(x as usize, p + 1) + self.below[p];
                return Some(Cofacet {
                    value: self.diam.max(d0).max(d1),
                    index,
                    j: x,
                    dj: [d0, d1, 0.0],
                });
            }
            i -= (x > y) as usize;
            k -= (y > x) as usize;
        }
        self.pos = [i, k, 0];
        None
    }

    fn next_general(&mut self) -> Option<Cofacet> {
        let k1 = self.k1;
        'outer: loop {
            if self.pos[0] == 0 {
                return None;
            }
            let c = self.ids[0][self.pos[0] - 1];
            for r in 1..k1 {
                let ids = self.ids[r];
                let mut p = self.pos[r];
                while p > 0 && ids[p - 1] > c {
                    p -= 1;
                }
                self.pos[r] = p;
                if p == 0 {
                    return None;
                }
                let x = ids[p - 1];
                if x < c {
                    let ids0 = self.ids[0];
                    let mut p0 = self.pos[0];
                    while p0 > 0 && ids0[p0 - 1] > x {
                        p0 -= 1;
                    }
                    self.pos[0] = p0;
                    continue 'outer;
                }
            }
            if self.only_top && c < self.vs[k1 - 1] {
                return None;
            }
            let mut dj = [0.0; 3];
            let mut value = self.diam;
            for (r, slot) in dj.iter_mut().enumerate().take(k1) {
                self.pos[r] -= 1;
                let d = self.vals[r][self.pos[r]];
                *slot = d;
                value = value.max(d);
            }
            let p = self.vs[..k1].iter().filter(|&&v| v < c).count();
            let index = self.above[p] + self.binom.get(c as usize, p + 1) + self.below[p];
            return Some(Cofacet {
                value,
                index,
                j: c,
                dj,
            });
        }
    }
}

/// Reusable state of one persistence computation.
struct Engine<'a> {
    g: &'a NeighborGraph,
    binom: Binomial,
    heap: MinHeap,
    buf: Vec<Key>,
    red: Vec<Key>,
    /// With H2 only: zero-persistence apparent pairs (edge, triangle) keyed by the
    /// triangle, so that assembling the triangle columns tests apparent facets by
    /// lookup (cf. Ripser++'s apparent-pair table). For H1 alone building it costs
    /// more than it saves.
    apparent_tri: Option<PivotMap<Index>>,
}

/// Checks that every simplex index up to dimension `max_dim + 1` fits in 63 bits
/// (the top bit is used to tag edges), i.e. `C(n, max_dim + 2) < 2^63`.
pub fn check_size(n: usize, max_dim: usize) -> Result<(), super::TopoError> {
    let k = max_dim.min(2) + 2;
    // C(n, k) without a table: multiply up in u128, dividing as we go (exact)
    let mut c: u128 = 1;
    for i in 0..k as u128 {
        c = c * (n as u128).saturating_sub(i) / (i + 1);
        if c >= 1 << 63 {
            return Err(super::TopoError::TooLarge { n, max_dim, k });
        }
    }
    Ok(())
}

/// Persistence barcodes of the flag complex of `g` in dimensions `0..=max_dim`
/// (`max_dim ≤ 2`). Bars of zero length are not emitted; noise bars are left to
/// [`Barcode::cleaned`].
pub fn compute(g: &NeighborGraph, max_dim: usize) -> Barcode {
    run(g, max_dim, None)
}

/// The simplices of the H1 bars: for the k-th bar of `dims[1]` (before
/// cleaning), its birth edge's index and, when it dies, its death triangle's.
pub type H1Pairs = Vec<(Index, Option<Index>)>;

/// [`compute`], and where each H1 bar is born and dies (`max_dim ≥ 1`). The
/// bars are the same; recording the pairs costs one push per H1 bar.
pub fn compute_located(g: &NeighborGraph, max_dim: usize) -> (Barcode, H1Pairs) {
    let mut pairs = H1Pairs::new();
    let b = run(g, max_dim, Some(&mut pairs));
    (b, pairs)
}

fn run(g: &NeighborGraph, max_dim: usize, h1: Option<&mut H1Pairs>) -> Barcode {
    let max_dim = max_dim.min(2);
    let n = g.num_vertices();
    let mut out = Barcode::empty(max_dim);
    if n == 0 {
        return out;
    }
    let mut e = Engine {
        g,
        binom: Binomial::new(n, max_dim + 2),
        heap: MinHeap::default(),
        buf: Vec::new(),
        red: Vec::new(),
        apparent_tri: None,
    };
    let (edges, apparent_tri) = e.sorted_edges(max_dim >= 1, max_dim >= 2);
    e.apparent_tri = apparent_tri;
    let columns = e.dim0(&edges, max_dim >= 1, &mut out.dims[0]);
    if max_dim >= 1 {
        let pivots = e.compute_pairs(1, &columns, &mut out.dims[1], h1);
        if max_dim >= 2 {
            let tri = e.assemble_triangles(&edges, &pivots);
            e.compute_pairs(2, &tri, &mut out.dims[2], None);
        }
    }
    out
}

impl Engine<'_> {
    /// All edges `{u > v}`, index `C(u,2) + v`, in filtration order, each tagged (see
    /// [`untag`]) with whether it has a zero-apparent cofacet when `with_apparent`.
    ///
    /// The apparent test runs here, row by row, rather than in the H0 loop: with
    /// `mark[j] = d(u, j)` for the neighbours of `u`, the earliest cofacet of edge
    /// `uv` is the first `j` down `v`'s row with `d(v,j) ≤ d` and `mark[j] ≤ d`,
    /// usually a few steps instead of a full two-row merge.
    fn sorted_edges(
        &self,
        with_apparent: bool,
        with_map: bool,
    ) -> (Vec<Key>, Option<PivotMap<Index>>) {
        let g = self.g;
        let n = g.num_vertices();
        let mut edges = Vec::with_capacity(g.num_edges());
        let mut map = with_map.then(|| PivotMap::with_capacity(g.num_edges()));
        let mut mark = vec![f64::INFINITY; if with_apparent { n } else { 0 }];
        for u in 0..n as u32 {
            let (ids, vals) = g.row(u);
            let base = self.binom.get(u as usize, 2);
            if with_apparent {
                for (&j, &d) in ids.iter().zip(vals) {
                    mark[j as usize] = d;
                }
            }
            for (&v, &d) in ids.iter().zip(vals) {
                if v >= u {
                    break;
                }
                let index = base + v as Index;
                let apparent = with_apparent && {
                    let (vi, vv) = g.row(v);
                    let hit = vi
                        .iter()
                        .zip(vv)
                        .rev()
                        .find(|&(&j, &dv)| dv <= d && mark[j as usize] <= d);
                    hit.is_some_and(|(&j, &dv)| {
                        // both other edges shorter: uv is the triangle's only
                        // facet of value d, hence its zero-pivot facet
                        if dv < d && mark[j as usize] < d && map.is_none() {
                            return true;
                        }
                        let c = Cofacet {
                            value: d,
                            index: 0,
                            j,
                            dj: [dv, mark[j as usize], 0.0],
                        };
                        let t = Self::extend(&self.edge_simplex([v, u], d), &c);
                        let ok = self
                            .zero_pivot_facet(&t, d)
                            .is_some_and(|(fi, _)| fi == index);
                        if let (true, Some(m)) = (ok, map.as_mut()) {
                            let ti = (0..3).map(|i| self.binom.get(t.v[i] as usize, i + 1)).sum();
                            m.insert(ti, index);
                        }
                        ok
                    })
                };
                let k = make_key(d, index);
                edges.push(
                    (k & !(u64::MAX as u128)) | (((k as u64) << 1) | apparent as u64) as u128,
                );
            }
            if with_apparent {
                for &j in ids {
                    mark[j as usize] = f64::INFINITY;
                }
            }
        }
        edges.sort_unstable();
        (edges, map)
    }

    /// H0 by union-find; returns the dimension-1 columns in reverse filtration order.
    fn dim0(&mut self, edges: &[Key], want_columns: bool, bars: &mut Vec<Bar>) -> Vec<Key> {
        let g = self.g;
        let mut uf = UnionFind::new(&g.vertex_birth);
        let mut columns = Vec::new();
        for &tagged in edges {
            let (k, apparent) = untag(tagged);
            let vs = self.binom.decode_edge(key_index(k));
            let d = key_value(k);
            let (a, b) = (uf.find(vs[0]), uf.find(vs[1]));
            if a != b {
                let young = uf.link(a, b);
                let birth = uf.birth(young);
                if d > birth {
                    bars.push(Bar::new(birth, d));
                }
            } else if want_columns && !apparent {
                columns.push(k);
            }
        }
        for v in 0..uf.len() as u32 {
            if uf.find(v) == v {
                bars.push(Bar::new(uf.birth(v), f64::INFINITY));
            }
        }
        columns.reverse();
        columns
    }

    fn edge_simplex(&self, vs: [u32; 2], d: f64) -> Simplex {
        let mut s = Simplex {
            len: 2,
            v: [vs[0], vs[1], 0, 0],
            pd: [[0.0; 4]; 4],
        };
        s.pd[0][1] = d;
        s.pd[1][0] = d;
        s
    }

    /// Decodes simplex `idx` of dimension `dim` and looks up its edge values.
    fn simplex(&self, idx: Index, dim: usize) -> Simplex {
        let mut s = Simplex {
            len: dim + 1,
            v: [0; 4],
            pd: [[0.0; 4]; 4],
        };
        self.binom.decode_into(idx, dim, &mut s.v[..dim + 1]);
        for a in 0..=dim {
            for b in a + 1..=dim {
                // every edge of a simplex in the complex is present
                let d = self.g.edge_value(s.v[a], s.v[b]).unwrap_or(f64::INFINITY);
                s.pd[a][b] = d;
                s.pd[b][a] = d;
            }
        }
        s
    }

    /// σ ∪ {j} from an enumerated cofacet.
    fn extend(s: &Simplex, c: &Cofacet) -> Simplex {
        let p = s.v[..s.len].iter().filter(|&&v| v < c.j).count();
        let mut t = Simplex {
            len: s.len + 1,
            v: [0; 4],
            pd: [[0.0; 4]; 4],
        };
        // old position i maps to i (below j) or i+1 (above j); j sits at p
        let at = |i: usize| if i < p { i } else { i + 1 };
        for a in 0..s.len {
            t.v[at(a)] = s.v[a];
            for b in 0..s.len {
                t.pd[at(a)][at(b)] = s.pd[a][b];
            }
            t.pd[at(a)][p] = c.dj[a];
            t.pd[p][at(a)] = c.dj[a];
        }
        t.v[p] = c.j;
        t
    }

    /// The latest facet of τ with τ's value (facets in increasing index order, i.e.
    /// removing the top vertex first), with its index.
    fn zero_pivot_facet(&self, t: &Simplex, value: f64) -> Option<(Index, Simplex)> {
        for r in (0..t.len).rev() {
            let mut fd = f64::NEG_INFINITY;
            for a in 0..t.len {
                for b in a + 1..t.len {
                    if a != r && b != r {
                        fd = fd.max(t.pd[a][b]);
                    }
                }
            }
            if fd == value {
                let mut f = Simplex {
                    len: t.len - 1,
                    v: [0; 4],
                    pd: [[0.0; 4]; 4],
                };
                let mut keep = [0usize; 4];
                let mut m = 0;
                for i in (0..t.len).filter(|&i| i != r) {
                    keep[m] = i;
                    m += 1;
                }
                let keep = &keep[..m];
                let mut idx = 0;
                for (i, &a) in keep.iter().enumerate() {
                    f.v[i] = t.v[a];
                    idx += self.binom.get(t.v[a] as usize, i + 1);
                    for (j, &b) in keep.iter().enumerate() {
                        f.pd[i][j] = t.pd[a][b];
                    }
                }
                return Some((idx, f));
            }
        }
        None
    }

    /// The earliest cofacet of σ when it has σ's value (first of equal value in
    /// index-descending enumeration).
    fn zero_pivot_cofacet(&self, s: &Simplex, value: f64) -> Option<Cofacet> {
        let mut it = Cofacets::new(self.g, &self.binom, &s.v[..s.len], value, false);
        while let Some(c) = it.next() {
            if c.value == value {
                return Some(c);
            }
        }
        None
    }

    /// τ when (σ, τ) is a zero-persistence apparent pair.
    fn zero_apparent_cofacet(&self, s: &Simplex, s_index: Index, value: f64) -> Option<Cofacet> {
        let c = self.zero_pivot_cofacet(s, value)?;
        let t = Self::extend(s, &c);
        let (fi, _) = self.zero_pivot_facet(&t, value)?;
        (fi == s_index).then_some(c)
    }

    /// σ (its index) when (σ, τ) is a zero-persistence apparent pair.
    fn zero_apparent_facet(&self, t: &Simplex, t_index: Index, value: f64) -> Option<Index> {
        let (fi, f) = self.zero_pivot_facet(t, value)?;
        let c = self.zero_pivot_cofacet(&f, value)?;
        (c.index == t_index).then_some(fi)
    }

    /// Pushes the coboundary of simplex `k` (dimension `dim`) onto the heap.
    fn push_coboundary(&mut self, k: Key, dim: usize) {
        let mut vs = [0u32; 3];
        if dim == 1 {
            let e = self.binom.decode_edge(key_index(k));
            vs[..2].copy_from_slice(&e);
        } else {
            self.binom
                .decode_into(key_index(k), dim, &mut vs[..dim + 1]);
        }
        let mut it = Cofacets::new(self.g, &self.binom, &vs[..dim + 1], key_value(k), false);
        while let Some(c) = it.next() {
            self.heap.push(make_key(c.value, c.index));
        }
    }

    /// Reduces the columns (dimension `dim`, reverse filtration order); emits the H_dim
    /// bars (and, with `located`, each bar's column and pivot simplex) and returns
    /// the pivot map (for clearing the next dimension).
    fn compute_pairs(
        &mut self,
        dim: usize,
        columns: &[Key],
        bars: &mut Vec<Bar>,
        mut located: Option<&mut H1Pairs>,
    ) -> PivotMap {
        let mut pivots = PivotMap::with_capacity(columns.len());
        let mut v_off: Vec<u32> = Vec::with_capacity(columns.len() + 1);
        let mut v_entries: Vec<Key> = Vec::new();
        v_off.push(0);
        for (ci, &col) in columns.iter().enumerate() {
            let birth = key_value(col);
            self.heap.data.clear();
            self.red.clear();
            let mut pivot = self.init_column(col, dim, &pivots);
            loop {
                let Some(p) = pivot else {
                    bars.push(Bar::new(birth, f64::INFINITY));
                    if let Some(l) = located.as_deref_mut() {
                        l.push((key_index(col), None));
                    }
                    break;
                };
                let pidx = key_index(p);
                if let Some(cj) = pivots.get(pidx) {
                    let add = columns[cj as usize];
                    self.red.push(add);
                    self.push_coboundary(add, dim);
                    let (a, b) = (v_off[cj as usize] as usize, v_off[cj as usize + 1] as usize);
                    for &s in &v_entries[a..b] {
                        self.red.push(s);
                        self.push_coboundary(s, dim);
                    }
                    pivot = self.heap.pivot();
                } else if let Some(f) = {
                    let t = self.simplex(pidx, dim + 1);
                    self.zero_apparent_facet(&t, pidx, key_value(p))
                } {
                    let fk = make_key(key_value(p), f);
                    self.red.push(fk);
                    self.push_coboundary(fk, dim);
                    pivot = self.heap.pivot();
                } else {
                    let death = key_value(p);
                    if death > birth {
                        bars.push(Bar::new(birth, death));
                        if let Some(l) = located.as_deref_mut() {
                            l.push((key_index(col), Some(pidx)));
                        }
                    }
                    pivots.insert(pidx, ci as u32);
                    // keep V's column: the added simplices, cancelled mod 2
                    self.red.sort_unstable();
                    let r = &self.red;
                    let mut i = 0;
                    while i < r.len() {
                        if i + 1 < r.len() && r[i] == r[i + 1] {
                            i += 2;
                        } else {
                            v_entries.push(r[i]);
                            i += 1;
                        }
                    }
                    break;
                }
            }
            v_off.push(v_entries.len() as u32);
        }
        pivots
    }

    /// Builds the coboundary of column σ; returns its pivot. Takes the emergent-pair
    /// shortcut when σ's first equal-value cofacet is free (Bauer 2021, §3.6).
    fn init_column(&mut self, col: Key, dim: usize, pivots: &PivotMap) -> Option<Key> {
        let value = key_value(col);
        let s = if dim == 1 {
            self.edge_simplex(self.binom.decode_edge(key_index(col)), value)
        } else {
            self.simplex(key_index(col), dim)
        };
        let mut it = Cofacets::new(self.g, &self.binom, &s.v[..s.len], value, false);
        self.buf.clear();
        let mut check_emergent = true;
        while let Some(c) = it.next() {
            let k = make_key(c.value, c.index);
            if check_emergent && c.value == value {
                if pivots.get(c.index).is_none() {
                    let t = Self::extend(&s, &c);
                    if self.zero_apparent_facet(&t, c.index, value).is_none() {
                        return Some(k);
                    }
                }
                check_emergent = false;
            }
            self.buf.push(k);
        }
        for i in 0..self.buf.len() {
            let k = self.buf[i];
            self.heap.push(k);
        }
        self.heap.pivot()
    }

    /// Triangles that can start H2 classes: not H1 pivots (clearing) and not in a
    /// zero-persistence apparent pair; reverse filtration order.
    fn assemble_triangles(&self, edges: &[Key], pivots: &PivotMap) -> Vec<Key> {
        let mut out = Vec::new();
        for &tagged in edges {
            let (k, _) = untag(tagged);
            let vs = self.binom.decode_edge(key_index(k));
            let d = key_value(k);
            let mut it = Cofacets::new(self.g, &self.binom, &vs, d, true);
            let s = self.edge_simplex(vs, d);
            while let Some(c) = it.next() {
                if pivots.get(c.index).is_some() {
                    continue;
                }
                let t = Self::extend(&s, &c);
                let has_apparent_facet = match &self.apparent_tri {
                    Some(m) => m.get(c.index).is_some(),
                    None => self.zero_apparent_facet(&t, c.index, c.value).is_some(),
                };
                if has_apparent_facet || self.zero_apparent_cofacet(&t, c.index, c.value).is_some()
                {
                    continue;
                }
                out.push(make_key(c.value, c.index));
            }
        }
        out.sort_unstable_by(|a, b| b.cmp(a));
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_order_is_value_then_index_desc() {
        let a = make_key(1.0, 5);
        let b = make_key(1.0, 3);
        let c = make_key(-2.0, 0);
        let d = make_key(2.0, 100);
        assert!(c < b && b > a && a < d && b < d);
        for v in [-3.5, -0.0 + 0.0, 0.0, 1e-300, 7.25, f64::INFINITY] {
            assert_eq!(key_value(make_key(v, 42)), v);
            assert_eq!(key_index(make_key(v, 42)), 42);
        }
    }

    #[test]
    fn size_limits() {
        assert!(check_size(5000, 2).is_ok());
        assert!(check_size(3_000_000, 1).is_ok());
        assert!(check_size(5_000_000, 1).is_err());
        assert!(check_size(200_000, 2).is_err());
    }

    #[test]
    fn heap_cancels_pairs() {
        let mut h = MinHeap::default();
        for k in [5u128, 3, 3, 7, 5, 5, 1, 1] {
            h.push(k);
        }
        assert_eq!(h.pivot(), Some(5));
        h.pop();
        assert_eq!(h.pivot(), Some(7));
        h.pop();
        assert_eq!(h.pivot(), None);
    }

    #[test]
    fn pivot_map_grows() {
        let mut m = PivotMap::with_capacity(2);
        for i in 0..1000u64 {
            m.insert(i * 7919, i as u32);
        }
        assert!((0..1000u64).all(|i| m.get(i * 7919) == Some(i as u32)));
        assert_eq!(m.get(3), None);
    }
}

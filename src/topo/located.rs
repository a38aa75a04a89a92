//! Where the H1 bars are: each bar's birth edge, its death triangle, the
//! triangle's death edge, and a cycle through the birth edge.
//!
//! The reduction pairs each H1 bar's birth edge (the column) with its death
//! triangle (the pivot). The *death edge* is the triangle's edge that enters
//! last, the one whose value the triangle takes: what GUDHI's
//! `flag_persistence_generators` reports for a death.
//!
//! What is unique: with distinct edge values the pairing of a filtration fixes
//! each bar's birth edge and death value (every persistence algorithm finds
//! the same pairs), hence also the death edge (the only edge of that value).
//! The death triangle is not unique even then: every triangle whose longest
//! edge is the death edge has the death value, and which of them kills the
//! class depends on how the engine orders equal-valued triangles. With tied
//! edge values the birth and death edges are not unique either; what holds
//! for any engine is that the birth edge has the bar's birth value and the
//! death triangle the bar's death value (`tools/gen_ph_refs.py` checks both
//! against GUDHI on fixtures of each kind).
//!
//! The *cycle* closes the birth edge with the shortest path (fewest edges,
//! ties to lower vertex ids) through edges that enter before it. It is a cycle
//! of the complex at the birth value that is not a boundary there, born at
//! the birth edge: the bar's class is its class plus, possibly, classes born
//! earlier, which a drawing of where the loop lies can ignore.

use super::barcode::{Bar, Barcode};
use super::binomial::{Binomial, Index};
use super::neighbors::NeighborGraph;
use super::reduce::{self, make_key, Key};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// One H1 bar with its place. Vertex ids are the caller's (input order).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocatedBar {
    /// Birth value (the birth edge's value).
    pub birth: f64,
    /// Death value; `None` for a bar that never dies (JSON `null`).
    pub death: Option<f64>,
    /// The edge whose entry creates the class, ascending ids.
    pub birth_edge: [u32; 2],
    /// The triangle whose entry kills it, ascending ids; `None` when it never dies.
    pub death_triangle: Option<[u32; 3]>,
    /// The death triangle's last edge (its value is the death), ascending ids.
    pub death_edge: Option<[u32; 2]>,
    /// A cycle through the birth edge: `birth_edge[0]`, …, `birth_edge[1]`,
    /// closed by the birth edge (module doc).
    pub cycle: Vec<u32>,
}

impl LocatedBar {
    /// The bar `[birth, death)`.
    pub fn bar(&self) -> Bar {
        Bar::new(self.birth, self.death.unwrap_or(f64::INFINITY))
    }

    /// `death − birth` (infinite for a bar that never dies).
    pub fn persistence(&self) -> f64 {
        self.bar().length()
    }

    /// The same bar with every vertex id `v` replaced by `id(v)` (e.g. node
    /// index → particle id). Ids keep their positions, not their order.
    pub fn relabel(&self, id: impl Fn(u32) -> u32) -> LocatedBar {
        LocatedBar {
            birth: self.birth,
            death: self.death,
            birth_edge: self.birth_edge.map(&id),
            death_triangle: self.death_triangle.map(|t| t.map(&id)),
            death_edge: self.death_edge.map(|e| e.map(&id)),
            cycle: self.cycle.iter().map(|&v| id(v)).collect(),
        }
    }
}

/// A readable listing of located bars, one line each.
pub fn to_text(h1: &[LocatedBar]) -> String {
    let mut s = format!("H1 places ({} bars; vertex ids):\n", h1.len());
    for b in h1 {
        let death = match (b.death, b.death_triangle, b.death_edge) {
            (Some(d), Some([x, y, z]), Some([p, q])) => {
                format!("{d:.6}), dies at triangle {x}-{y}-{z} (edge {p}-{q})")
            }
            _ => "inf), never dies".into(),
        };
        let cycle: Vec<String> = b.cycle.iter().map(u32::to_string).collect();
        s += &format!(
            "  [{:.6}, {death}; born at edge {}-{}; cycle {}\n",
            b.birth,
            b.birth_edge[0],
            b.birth_edge[1],
            cycle.join(" ")
        );
    }
    s
}

/// A barcode with its H1 bars located: `h1[k]` is the bar `barcode.dims[1][k]`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Located {
    /// The barcode, the same as the unlocated computation gives.
    pub barcode: Barcode,
    /// The H1 bars with their places, in the order of `barcode.dims[1]`.
    pub h1: Vec<LocatedBar>,
}

/// Barcodes of the flag complex of `g` (dimensions `0..=max_dim`, cleaned as
/// [`Barcode::cleaned`]) with the H1 bars located (none when `max_dim` is 0).
pub fn locate(g: &NeighborGraph, max_dim: usize) -> Located {
    if max_dim == 0 {
        return Located {
            barcode: reduce::compute(g, 0).cleaned(),
            h1: Vec::new(),
        };
    }
    let (mut raw, pairs) = reduce::compute_located(g, max_dim);
    let binom = Binomial::new(g.num_vertices(), 3);
    let mut bfs = Bfs::new(g.num_vertices());
    let mut h1: Vec<LocatedBar> = raw.dims[1]
        .iter()
        .zip(&pairs)
        .filter(|(b, _)| !b.is_noise())
        .map(|(b, &(e, t))| place(g, &binom, &mut bfs, *b, e, t))
        .collect();
    // the stable sort of `cleaned`, so that `h1[k]` stays the k-th bar
    h1.sort_by(|a, b| Bar::order(&a.bar(), &b.bar()));
    raw.dims[1] = h1.iter().map(LocatedBar::bar).collect();
    Located {
        barcode: raw.cleaned(),
        h1,
    }
}

/// The index of edge `{a, b}` in the combinatorial number system.
fn edge_index(a: u32, b: u32) -> Index {
    let (lo, hi) = (a.min(b) as Index, a.max(b) as Index);
    hi * hi.saturating_sub(1) / 2 + lo
}

/// The filtration key of edge `{a, b}` of value `d`.
fn edge_key(a: u32, b: u32, d: f64) -> Key {
    make_key(d, edge_index(a, b))
}

/// The located bar of birth edge `e` and death triangle `t`, in the caller's ids.
fn place(
    g: &NeighborGraph,
    binom: &Binomial,
    bfs: &mut Bfs,
    bar: Bar,
    e: Index,
    t: Option<Index>,
) -> LocatedBar {
    let [a, b] = binom.decode_edge(e);
    let cycle = bfs.path(g, a, b, (g.edge_value(a, b).unwrap_or(bar.birth), e));
    let triangle = t.map(|t| {
        let mut v = [0u32; 3];
        binom.decode_into(t, 2, &mut v);
        v
    });
    let death_edge = triangle.map(|[x, y, z]| {
        // the edge that enters last: the largest key
        [[x, y], [x, z], [y, z]]
            .into_iter()
            .max_by_key(|&[p, q]| edge_key(p, q, g.edge_value(p, q).unwrap_or(f64::INFINITY)))
            .unwrap_or([x, y])
    });
    let label = |v: u32| g.label(v);
    let sorted2 = |[p, q]: [u32; 2]| {
        let (p, q) = (label(p), label(q));
        [p.min(q), p.max(q)]
    };
    let mut cycle: Vec<u32> = cycle.into_iter().map(label).collect();
    if cycle.first() > cycle.last() {
        cycle.reverse(); // from the smaller end of the birth edge, as it is listed
    }
    LocatedBar {
        birth: bar.birth,
        death: (!bar.is_infinite()).then_some(bar.death),
        birth_edge: sorted2([a, b]),
        death_triangle: triangle.map(|t| {
            let mut l = t.map(label);
            l.sort_unstable();
            l
        }),
        death_edge: death_edge.map(sorted2),
        cycle,
    }
}

/// Breadth-first search with its marks kept between searches (reset by what
/// each search touched, so a search costs what it visits, not the graph).
struct Bfs {
    parent: Vec<u32>,
    touched: Vec<u32>,
    queue: VecDeque<u32>,
}

const UNSEEN: u32 = u32::MAX;

impl Bfs {
    fn new(n: usize) -> Bfs {
        Bfs {
            parent: vec![UNSEEN; n],
            touched: Vec::new(),
            queue: VecDeque::new(),
        }
    }

    /// The fewest-edge path `a, …, b` through edges that enter before the
    /// edge of value and index `birth` (value below, or equal with a larger
    /// index: the filtration order; lower ids first among equal paths);
    /// `[a, b]` when there is none, which cannot happen for a birth edge (its
    /// ends are already connected).
    fn path(&mut self, g: &NeighborGraph, a: u32, b: u32, birth: (f64, Index)) -> Vec<u32> {
        let (bv, bi) = birth;
        self.parent[a as usize] = a;
        self.touched.push(a);
        self.queue.push_back(a);
        let mut found = false;
        'search: while let Some(x) = self.queue.pop_front() {
            let (ids, vals) = g.row(x);
            for (&y, &d) in ids.iter().zip(vals) {
                // the value first: most neighbours enter after the birth edge
                let earlier = d < bv || (d == bv && edge_index(x, y) > bi);
                if !earlier || self.parent[y as usize] != UNSEEN {
                    continue;
                }
                self.parent[y as usize] = x;
                self.touched.push(y);
                if y == b {
                    found = true;
                    break 'search;
                }
                self.queue.push_back(y);
            }
        }
        let mut path = vec![b];
        if found {
            let mut v = b;
            while v != a {
                v = self.parent[v as usize];
                path.push(v);
            }
        } else {
            debug_assert!(false, "a birth edge's ends are connected before it");
            path.push(a);
        }
        path.reverse();
        for &v in &self.touched {
            self.parent[v as usize] = UNSEEN;
        }
        self.touched.clear();
        self.queue.clear();
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topo::flag::FilteredGraph;

    /// A square 0-1-2-3 with distinct sides and one diagonal 0-2.
    fn square() -> NeighborGraph {
        let mut g = FilteredGraph::new(4);
        g.add_edge(0, 1, 1.0);
        g.add_edge(1, 2, 1.1);
        g.add_edge(2, 3, 1.2);
        g.add_edge(3, 0, 1.3);
        g.add_edge(0, 2, 2.0);
        g.neighbor_graph().unwrap()
    }

    #[test]
    fn a_square_is_born_at_its_last_side_and_dies_at_its_diagonal() {
        let l = locate(&square(), 1);
        assert_eq!(l.barcode, reduce::compute(&square(), 1).cleaned());
        assert_eq!(l.h1.len(), 1);
        let b = &l.h1[0];
        assert_eq!((b.birth, b.death), (1.3, Some(2.0)));
        assert_eq!(b.birth_edge, [0, 3]);
        // both triangles 0-1-2 and 0-2-3 end at the diagonal
        assert_eq!(b.death_edge, Some([0, 2]));
        let t = b.death_triangle.unwrap();
        assert!(t == [0, 1, 2] || t == [0, 2, 3], "{t:?}");
        assert_eq!(b.cycle, [0, 1, 2, 3]);
    }

    #[test]
    fn an_open_loop_has_no_death_and_grid_numbering_is_undone() {
        // a unit square of points in an order the grid renumbers
        let pts = [[1.0, 1.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let g = NeighborGraph::from_points_2d(&pts, 1.0).unwrap();
        let l = locate(&g, 1);
        assert_eq!(l.h1.len(), 1);
        let b = &l.h1[0];
        assert_eq!(
            (b.death, b.death_triangle, b.death_edge),
            (None, None, None)
        );
        // the four sides tie at 1: the birth edge is one of them, in input ids
        let sides = [[0, 2], [0, 3], [1, 2], [1, 3]];
        assert!(sides.contains(&b.birth_edge), "{b:?}");
        let mut c = b.cycle.clone();
        c.sort_unstable();
        assert_eq!(c, [0, 1, 2, 3], "{b:?}");
    }

    #[test]
    fn noise_bars_are_dropped_with_their_places() {
        let l = locate(&square(), 0);
        assert!(l.h1.is_empty() && l.barcode.dims.len() == 1);
        // relabel keeps positions
        let b = locate(&square(), 1).h1[0].relabel(|v| 10 + v);
        assert_eq!(b.birth_edge, [10, 13]);
        assert_eq!(b.cycle, [10, 11, 12, 13]);
    }
}

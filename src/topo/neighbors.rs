//! Sparse neighbour lists: the 1-skeleton of a filtered flag complex in CSR layout.
//!
//! Row `u` lists the neighbours of `u` sorted by vertex index, with the edge value
//! next to it in a parallel array, so the cofacet enumerator can merge-intersect rows
//! (Bauer 2021, §5.4). For 2D points a uniform grid of cell size ≥ t finds all pairs
//! with `d ≤ t` in O(n·k); vertices are renumbered in grid-cell order first, which
//! keeps each row's indices close together (barcodes do not depend on the labels).

use super::TopoError;
use crate::geom::grid::Bins;

/// A vertex-weighted graph with edge values, in compressed sparse row form.
#[derive(Debug, Clone, Default)]
pub struct NeighborGraph {
    /// Birth value of each vertex (0 for Rips).
    pub(crate) vertex_birth: Vec<f64>,
    /// `offsets[u]..offsets[u+1]` is row `u` in `nbr` / `value`.
    pub(crate) offsets: Vec<u32>,
    /// Neighbour vertex ids, ascending within a row.
    pub(crate) nbr: Vec<u32>,
    /// Edge values parallel to `nbr`.
    pub(crate) value: Vec<f64>,
    /// The caller's id of each vertex when the graph renumbered them
    /// ([`NeighborGraph::from_points_2d`]); empty: vertex `u` is the caller's `u`.
    pub(crate) labels: Vec<u32>,
}

impl NeighborGraph {
    /// Number of vertices.
    pub fn num_vertices(&self) -> usize {
        self.vertex_birth.len()
    }

    /// Number of (undirected) edges.
    pub fn num_edges(&self) -> usize {
        self.nbr.len() / 2
    }

    /// The caller's id of vertex `u` (the input point's index).
    #[inline]
    pub fn label(&self, u: u32) -> u32 {
        self.labels.get(u as usize).copied().unwrap_or(u)
    }

    /// Neighbours of `u` and their edge values.
    #[inline(always)]
    pub fn row(&self, u: u32) -> (&[u32], &[f64]) {
        let (a, b) = (
            self.offsets[u as usize] as usize,
            self.offsets[u as usize + 1] as usize,
        );
        (&self.nbr[a..b], &self.value[a..b])
    }

    /// Value of edge `{u, v}`, or `None` when absent (binary search in the shorter row).
    #[inline]
    pub fn edge_value(&self, u: u32, v: u32) -> Option<f64> {
        let (ru, rv) = (self.row(u), self.row(v));
        let (ids, vals, key) = if ru.0.len() <= rv.0.len() {
            (ru.0, ru.1, v)
        } else {
            (rv.0, rv.1, u)
        };
        ids.binary_search(&key).ok().map(|i| vals[i])
    }

    /// Builds the graph from an undirected edge list. Edge values are raised to the
    /// births of their endpoints (a flag complex needs `f(uv) ≥ f(u), f(v)`); a
    /// repeated edge keeps its smallest value. Endpoints must be `< births.len()` and
    /// distinct, values finite (checked by the caller).
    pub fn from_edges(births: &[f64], edges: &[(u32, u32, f64)]) -> Self {
        let n = births.len();
        let mut deg = vec![0u32; n + 1];
        for &(u, v, _) in edges {
            deg[u as usize] += 1;
            deg[v as usize] += 1;
        }
        let mut offsets = vec![0u32; n + 1];
        for u in 0..n {
            offsets[u + 1] = offsets[u] + deg[u];
        }
        let mut fill = offsets.clone();
        let total = offsets[n] as usize;
        let mut pairs = vec![(0u32, 0.0f64); total];
        for &(u, v, w) in edges {
            let w = w.max(births[u as usize]).max(births[v as usize]) + 0.0;
            pairs[fill[u as usize] as usize] = (v, w);
            fill[u as usize] += 1;
            pairs[fill[v as usize] as usize] = (u, w);
            fill[v as usize] += 1;
        }
        // sort rows and merge duplicates (min value)
        let mut nbr = Vec::with_capacity(total);
        let mut value = Vec::with_capacity(total);
        let mut new_off = vec![0u32; n + 1];
        for u in 0..n {
            let row = &mut pairs[offsets[u] as usize..offsets[u + 1] as usize];
            row.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
            let mut last = u32::MAX;
            for &(v, w) in row.iter() {
                if v != last {
                    nbr.push(v);
                    value.push(w);
                    last = v;
                }
            }
            new_off[u + 1] = nbr.len() as u32;
        }
        NeighborGraph {
            vertex_birth: births.iter().map(|b| b + 0.0).collect(),
            offsets: new_off,
            nbr,
            value,
            labels: Vec::new(),
        }
    }

    /// All pairs with `d(i, j) ≤ t` of a full symmetric matrix given as a row-major
    /// slice of `n*n` values; the diagonal holds vertex births (ripser's convention).
    pub fn from_distance_matrix(n: usize, d: &[f64], t: f64) -> Self {
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let (mut nbr, mut value) = (Vec::new(), Vec::new());
        let births: Vec<f64> = (0..n).map(|i| d[i * n + i] + 0.0).collect();
        for i in 0..n {
            for j in 0..n {
                let w = d[i * n + j].max(births[i]).max(births[j]) + 0.0;
                if i != j && w <= t {
                    nbr.push(j as u32);
                    value.push(w);
                }
            }
            offsets.push(nbr.len() as u32);
        }
        NeighborGraph {
            vertex_birth: births,
            offsets,
            nbr,
            value,
            labels: Vec::new(),
        }
    }

    /// All pairs with Euclidean distance `≤ t` by brute force, for points of any
    /// dimension (`coords` row-major, `dim` values per point).
    pub fn from_points_brute(coords: &[f64], dim: usize, t: f64) -> Self {
        let n = coords.len().checked_div(dim).unwrap_or(0);
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let (mut nbr, mut value) = (Vec::new(), Vec::new());
        for i in 0..n {
            for j in 0..n {
                if i == j {
                    continue;
                }
                let d = euclid(
                    &coords[i * dim..(i + 1) * dim],
                    &coords[j * dim..(j + 1) * dim],
                );
                if d <= t {
                    nbr.push(j as u32);
                    value.push(d);
                }
            }
            offsets.push(nbr.len() as u32);
        }
        NeighborGraph {
            vertex_birth: vec![0.0; n],
            offsets,
            nbr,
            value,
            labels: Vec::new(),
        }
    }

    /// All pairs of 2D points with `d ≤ t`, found with a uniform grid. Vertices are
    /// renumbered in cell order; the returned graph uses the new numbering.
    pub fn from_points_2d(points: &[[f64; 2]], t: f64) -> Result<Self, TopoError> {
        let n = points.len();
        if n == 0 {
            return Ok(NeighborGraph {
                offsets: vec![0],
                ..Default::default()
            });
        }
        let (mut x0, mut y0, mut x1, mut y1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
        for p in points {
            x0 = x0.min(p[0]);
            y0 = y0.min(p[1]);
            x1 = x1.max(p[0]);
            y1 = y1.max(p[1]);
        }
        let extent = (x1 - x0).max(y1 - y0);
        if !extent.is_finite() {
            return Err(TopoError::NonFinite {
                what: "point coordinate range".into(),
            });
        }
        // Cell size ≥ t keeps neighbours in the 3×3 block; the cap bounds the cell count
        // to O(n) when t is tiny compared with the cloud.
        let per_axis_cap = (2.0 * (n as f64).sqrt()).ceil().max(1.0);
        let cell = t.max(extent / per_axis_cap).max(f64::MIN_POSITIVE);
        let dims = [
            Bins::cells_along(x1 - x0, cell),
            Bins::cells_along(y1 - y0, cell),
        ];
        let [nx, ny] = dims;
        let mut bins = Bins::default();
        bins.rebuild([x0, y0], cell, dims, points.iter().copied());
        // vertex u is the u-th point in cell order
        let pts: Vec<[f64; 2]> = bins.items().iter().map(|&i| points[i as usize]).collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut nbr = Vec::with_capacity(n * 32);
        let mut value = Vec::with_capacity(n * 32);
        for cy in 0..ny {
            for cx in 0..nx {
                let (xa, xb) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
                for u in bins.row_span(cy, cx, cx) {
                    let p = pts[u as usize];
                    // rows of cells in increasing cy, each a contiguous id range, so the
                    // row comes out sorted by vertex id
                    for ry in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                        for v in bins.row_span(ry, xa, xb) {
                            if v == u {
                                continue;
                            }
                            let q = pts[v as usize];
                            let d = dist2d(&p, &q);
                            if d <= t {
                                nbr.push(v);
                                value.push(d);
                            }
                        }
                    }
                    offsets.push(nbr.len() as u32);
                }
            }
        }
        Ok(NeighborGraph {
            vertex_birth: vec![0.0; n],
            offsets,
            nbr,
            value,
            labels: bins.items().to_vec(),
        })
    }
}

/// Euclidean distance of two 2D points; symmetric bit for bit (negation is exact).
#[inline(always)]
pub fn dist2d(p: &[f64; 2], q: &[f64; 2]) -> f64 {
    let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
    (dx * dx + dy * dy).sqrt()
}

/// Euclidean distance of two points of equal dimension.
#[inline]
pub fn euclid(p: &[f64], q: &[f64]) -> f64 {
    p.iter()
        .zip(q)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg_points(n: usize, seed: u64, scale: f64) -> Vec<[f64; 2]> {
        let mut s = seed;
        let mut next = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        (0..n).map(|_| [next() * scale, next() * scale]).collect()
    }

    /// Sorted multiset of edge values, label-free, to compare graphs up to renumbering.
    fn edge_values(g: &NeighborGraph) -> Vec<f64> {
        let mut v = g.value.clone();
        v.sort_by(f64::total_cmp);
        v
    }

    #[test]
    fn grid_matches_brute_force() {
        for (n, t, scale) in [
            (300, 1.5, 20.0),
            (50, 0.0, 5.0),
            (200, 100.0, 10.0),
            (400, 0.3, 30.0),
        ] {
            let pts = lcg_points(n, n as u64, scale);
            let g = NeighborGraph::from_points_2d(&pts, t).unwrap();
            let flat: Vec<f64> = pts.iter().flat_map(|p| [p[0], p[1]]).collect();
            let b = NeighborGraph::from_points_brute(&flat, 2, t);
            assert_eq!(edge_values(&g), edge_values(&b), "n={n} t={t}");
            for u in 0..n as u32 {
                let (ids, vals) = g.row(u);
                assert!(ids.windows(2).all(|w| w[0] < w[1]), "row {u} not sorted");
                for (&v, &d) in ids.iter().zip(vals) {
                    assert_eq!(g.edge_value(v, u), Some(d), "asymmetric {u}-{v}");
                }
            }
        }
    }

    #[test]
    fn inclusive_threshold_on_lattice() {
        let pts: Vec<[f64; 2]> = (0..4)
            .flat_map(|i| (0..4).map(move |j| [i as f64, j as f64]))
            .collect();
        let g = NeighborGraph::from_points_2d(&pts, 1.0).unwrap();
        assert_eq!(g.num_edges(), 24, "d = t exactly is an edge");
    }

    #[test]
    fn edges_dedup_and_raise_to_births() {
        let g =
            NeighborGraph::from_edges(&[0.0, 2.0, 0.0], &[(0, 1, 1.0), (1, 0, 0.5), (1, 2, 3.0)]);
        assert_eq!(g.num_edges(), 2);
        assert_eq!(g.edge_value(0, 1), Some(2.0));
        assert_eq!(g.edge_value(2, 1), Some(3.0));
        assert_eq!(g.edge_value(0, 2), None);
    }
}

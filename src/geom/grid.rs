//! The uniform cell grid of 2D points, and the pairs of discs it finds.
//!
//! [`Bins`] sorts points into the cells of a grid over a box (a counting
//! sort, so each cell keeps its points in ascending index): the engine's
//! contact detection ([`CellGrid`]), the persistence engine's neighbour graph
//! (`topo::neighbors`) and the bottleneck distance's range queries
//! (`analysis::distance`) each choose their own cell size and query, and
//! share this one binning.
//!
//! [`CellGrid`] yields the pairs of discs within a margin of touching: the
//! engine's candidate contacts (it never calls a force law) and the scene
//! checks' initial overlaps. Pairs come out sorted by (i, j) with i < j.
//! Sorted lists let contact history be carried to a new list by a merge, and
//! make the force reduction order independent of how the grid was traversed
//! (determinism).

use nalgebra::Vector2;
use std::ops::Range;

/// Points binned into the `nx × ny` cells of a uniform grid, in CSR form.
/// Cell (cx, cy) is number `cy·nx + cx`, so the cells of one row are
/// contiguous and a run of them is one range of [`Bins::items`].
#[derive(Debug, Default, Clone)]
pub struct Bins {
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    /// `items[start[c]..start[c + 1]]` are the points of cell c.
    start: Vec<u32>,
    items: Vec<u32>,
    item_cell: Vec<u32>,
}

impl Bins {
    /// Cells along an axis that spans `extent` (≥ 0) at cell size `cell`.
    pub fn cells_along(extent: f64, cell: f64) -> usize {
        (extent / cell) as usize + 1
    }

    /// Sorts `points` into the `dims[0] × dims[1]` cells of size `cell` from
    /// `origin`; a point outside falls into the nearest edge cell.
    pub fn rebuild(
        &mut self,
        origin: [f64; 2],
        cell: f64,
        dims: [usize; 2],
        points: impl Iterator<Item = [f64; 2]>,
    ) {
        (self.origin, self.cell, self.nx, self.ny) = (origin, cell, dims[0], dims[1]);
        let ncell = self.nx * self.ny;
        self.start.clear();
        self.start.resize(ncell + 1, 0);
        self.item_cell.clear();
        for p in points {
            let (cx, cy) = self.cell_xy(p);
            let c = (cy * self.nx + cx) as u32;
            self.item_cell.push(c);
            self.start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(self.item_cell.len(), 0);
        let mut fill = self.start.clone();
        for (k, &c) in self.item_cell.iter().enumerate() {
            self.items[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
    }

    /// Column and row of the cell holding `p`, clamped into the grid.
    pub fn cell_xy(&self, p: [f64; 2]) -> (usize, usize) {
        (
            Self::coord(p[0], self.origin[0], self.cell, self.nx),
            Self::coord(p[1], self.origin[1], self.cell, self.ny),
        )
    }

    /// Index along one axis: below the origin (or NaN) 0, beyond the grid n − 1.
    fn coord(v: f64, origin: f64, cell: f64, n: usize) -> usize {
        (((v - origin) / cell) as usize).min(n - 1)
    }

    /// Cells along x and y.
    pub fn dims(&self) -> [usize; 2] {
        [self.nx, self.ny]
    }

    /// The cell size.
    pub fn cell(&self) -> f64 {
        self.cell
    }

    /// Column and row of the cell of point `k`.
    pub fn cell_of_item(&self, k: usize) -> (usize, usize) {
        let c = self.item_cell[k] as usize;
        (c % self.nx, c / self.nx)
    }

    /// The positions in [`Bins::items`] of the points in cells `cx_lo..=cx_hi`
    /// of row `cy` (all indices inside the grid).
    pub fn row_span(&self, cy: usize, cx_lo: usize, cx_hi: usize) -> Range<u32> {
        let row = cy * self.nx;
        self.start[row + cx_lo]..self.start[row + cx_hi + 1]
    }

    /// The points, cell by cell (ascending index within a cell).
    pub fn items(&self) -> &[u32] {
        &self.items
    }
}

/// Reusable grid for the pairs of discs within a margin of touching.
#[derive(Debug, Default, Clone)]
pub struct CellGrid {
    bins: Bins,
    scratch: Vec<u32>,
}

impl CellGrid {
    /// All pairs i < j with |x_i - x_j| < r_i + r_j + margin, sorted, into `out_i`, `out_j`.
    pub fn pairs_within(
        &mut self,
        pos: &[Vector2<f64>],
        radius: &[f64],
        margin: f64,
        r_max: f64,
        out_i: &mut Vec<u32>,
        out_j: &mut Vec<u32>,
    ) {
        out_i.clear();
        out_j.clear();
        let n = pos.len();
        if n < 2 {
            return;
        }
        let (mut x0, mut y0, mut x1, mut y1) = (
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        );
        for p in pos {
            x0 = x0.min(p.x);
            y0 = y0.min(p.y);
            x1 = x1.max(p.x);
            y1 = y1.max(p.y);
        }
        let mut cell = 2.0 * r_max + margin;
        // A particle far away would make the grid huge: cap the cell count at ~4N.
        let max_cells = (4 * n).max(16) as f64;
        while ((x1 - x0) / cell + 1.0) * ((y1 - y0) / cell + 1.0) > max_cells {
            cell *= 2.0;
        }
        let dims = [
            Bins::cells_along(x1 - x0, cell),
            Bins::cells_along(y1 - y0, cell),
        ];
        let bins = &mut self.bins;
        bins.rebuild([x0, y0], cell, dims, pos.iter().map(|p| [p.x, p.y]));
        let [nx, ny] = dims;
        for i in 0..n {
            let (cx, cy) = bins.cell_of_item(i);
            self.scratch.clear();
            let pi = pos[i];
            let (gx_lo, gx_hi) = (cx.saturating_sub(1), (cx + 1).min(nx - 1));
            for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                let span = bins.row_span(gy, gx_lo, gx_hi);
                for &j in &bins.items()[span.start as usize..span.end as usize] {
                    if (j as usize) <= i {
                        continue;
                    }
                    let pj = pos[j as usize];
                    let cut = radius[i] + radius[j as usize] + margin;
                    let d2 = (pi - pj).norm_squared();
                    if d2 < cut * cut {
                        self.scratch.push(j);
                    }
                }
            }
            self.scratch.sort_unstable();
            for &j in &self.scratch {
                out_i.push(i as u32);
                out_j.push(j);
            }
        }
    }
}

/// Convenience: all pairs within `margin` of touching (fresh grid).
pub fn all_pairs_within(
    pos: &[Vector2<f64>],
    radius: &[f64],
    margin: f64,
    r_max: f64,
) -> Vec<(u32, u32)> {
    let mut g = CellGrid::default();
    let (mut a, mut b) = (Vec::new(), Vec::new());
    g.pairs_within(pos, radius, margin, r_max, &mut a, &mut b);
    a.into_iter().zip(b).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::rng::Rng;

    #[test]
    fn grid_matches_all_pairs_brute_force() {
        let mut rng = Rng::new(3);
        for n in [0usize, 1, 2, 50, 400] {
            let pos: Vec<Vector2<f64>> = (0..n)
                .map(|_| Vector2::new(rng.uniform() * 0.1, rng.uniform() * 0.05))
                .collect();
            let rad: Vec<f64> = (0..n).map(|_| 1e-3 + 1e-3 * rng.uniform()).collect();
            let got = all_pairs_within(&pos, &rad, 5e-4, 2e-3);
            let mut want = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d2 = (pos[i] - pos[j]).norm_squared();
                    let c = rad[i] + rad[j] + 5e-4;
                    if d2 < c * c {
                        want.push((i as u32, j as u32));
                    }
                }
            }
            assert_eq!(got, want, "n = {n}");
        }
    }

    #[test]
    fn far_outlier_does_not_blow_up_grid() {
        let pos = vec![
            Vector2::new(0.0, 0.0),
            Vector2::new(2.0e-3, 0.0),
            Vector2::new(1.0e6, 1.0e6),
        ];
        let rad = vec![1e-3; 3];
        assert_eq!(all_pairs_within(&pos, &rad, 1e-4, 1e-3), vec![(0, 1)]);
    }
}

//! A uniform cell grid of 2D discs that yields the pairs within a margin of
//! touching: the engine's candidate contacts (it never calls a force law) and
//! the scene checks' initial overlaps.
//!
//! Pairs come out sorted by (i, j) with i < j. Sorted lists let contact history
//! be carried to a new list by a merge, and make the force reduction order
//! independent of how the grid was traversed (determinism).

use nalgebra::Vector2;

/// Reusable cell grid.
#[derive(Debug, Default, Clone)]
pub struct CellGrid {
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    item_cell: Vec<u32>,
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
        let nx = ((x1 - x0) / cell) as usize + 1;
        let ny = ((y1 - y0) / cell) as usize + 1;
        let ncell = nx * ny;
        self.cell_start.clear();
        self.cell_start.resize(ncell + 1, 0);
        self.item_cell.clear();
        for p in pos {
            let cx = (((p.x - x0) / cell) as usize).min(nx - 1);
            let cy = (((p.y - y0) / cell) as usize).min(ny - 1);
            let c = (cy * nx + cx) as u32;
            self.item_cell.push(c);
            self.cell_start[c as usize + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.cell_items.clear();
        self.cell_items.resize(n, 0);
        let mut fill = self.cell_start.clone();
        for (k, &c) in self.item_cell.iter().enumerate() {
            self.cell_items[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
        for i in 0..n {
            let c = self.item_cell[i] as usize;
            let (cx, cy) = (c % nx, c / nx);
            self.scratch.clear();
            let pi = pos[i];
            for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                    let g = gy * nx + gx;
                    for &j in &self.cell_items
                        [self.cell_start[g] as usize..self.cell_start[g + 1] as usize]
                    {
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

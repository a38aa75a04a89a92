//! The (birth, death) plane's uniform grid for the L∞ range and nearest
//! queries of both distances: it picks a cell size for a diagram's bounding
//! box and turns an L∞ ball into a block of cells; the binning itself is the
//! one cell grid, [`Bins`].

use super::Pt;
use crate::geom::grid::Bins;

/// A uniform grid over the (birth, death) plane holding one diagram's
/// points, for the L∞ range queries of the bottleneck tests. Deaths run
/// along the grid's x, births along its y.
pub(super) struct PlaneGrid {
    bins: Bins,
}

impl PlaneGrid {
    /// About one cell per point over the bounding box of `all`.
    pub(super) fn new(pts: &[Pt], all: &[&[Pt]]) -> Self {
        let mut bb = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut n = 0;
        for p in all.iter().flat_map(|s| s.iter()) {
            bb = [
                bb[0].min(p.b),
                bb[1].max(p.b),
                bb[2].min(p.d),
                bb[3].max(p.d),
            ];
            n += 1;
        }
        let (wb, wd) = ((bb[1] - bb[0]).max(0.0), (bb[3] - bb[2]).max(0.0));
        let n = n.max(1) as f64;
        // about one point per cell; a degenerate box (one birth or one death)
        // falls back to cells along its long side, an empty one to 1
        let usable = |c: f64| c.is_finite() && c > 0.0;
        let cell = [(wb * wd / n).sqrt(), wb.max(wd) / n, 1.0]
            .into_iter()
            .find(|&c| usable(c))
            .unwrap_or(1.0);
        let origin = [
            if bb[2].is_finite() { bb[2] } else { 0.0 },
            if bb[0].is_finite() { bb[0] } else { 0.0 },
        ];
        let dims = [Bins::cells_along(wd, cell), Bins::cells_along(wb, cell)];
        let mut bins = Bins::default();
        bins.rebuild(origin, cell, dims, pts.iter().map(|p| [p.d, p.b]));
        PlaneGrid { bins }
    }

    /// Calls `f(j)` for each point `j` of `pts` (the grid's points) with
    /// `d∞(p, pts[j]) ≤ delta`; one extra cell each way absorbs rounding.
    pub(super) fn within(&self, pts: &[Pt], p: &Pt, delta: f64, mut f: impl FnMut(usize)) {
        let [nd, nb] = self.bins.dims();
        let (lo_d, lo_b) = self.bins.cell_xy([p.d - delta, p.b - delta]);
        let (hi_d, hi_b) = self.bins.cell_xy([p.d + delta, p.b + delta]);
        let (lo_b, hi_b) = (lo_b.saturating_sub(1), (hi_b + 1).min(nb - 1));
        let (lo_d, hi_d) = (lo_d.saturating_sub(1), (hi_d + 1).min(nd - 1));
        for cb in lo_b..=hi_b {
            let span = self.bins.row_span(cb, lo_d, hi_d);
            for &j in &self.bins.items()[span.start as usize..span.end as usize] {
                if p.dist(&pts[j as usize]) <= delta {
                    f(j as usize);
                }
            }
        }
    }
    /// The (up to) `k` points of `pts` (the grid's points) nearest to `p` in
    /// L∞, as `(distance, index)` into `out`, nearest first.
    pub(super) fn nearest(&self, pts: &[Pt], p: &Pt, k: usize, out: &mut Vec<(f64, u32)>) {
        let [nd, nb] = self.bins.dims();
        let span = self.bins.cell() * (nb.max(nd) + 2) as f64;
        let mut r = self.bins.cell();
        loop {
            out.clear();
            self.within(pts, p, r, |j| out.push((p.dist(&pts[j]), j as u32)));
            if out.len() >= k || r > span {
                break;
            }
            r *= 2.0;
        }
        let by = |x: &(f64, u32), y: &(f64, u32)| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1));
        if out.len() > k {
            out.select_nth_unstable_by(k - 1, by);
            out.truncate(k);
        }
        out.sort_by(by);
    }
}

//! The neighbour-list rebuild: particle pairs from the cell grid and
//! particle–wall and particle–plate pairs within the skin, with each pair's
//! contact history carried over by a merge of the sorted lists.

use super::World;
use crate::geom::segment::{box_distance, segment_distance};
use crate::sim::contact::ContactHistory;
use crate::sim::neighbor_list::{PairOut, PLATE_BODY};

impl World {
    /// Rebuild the Verlet lists, carrying contact history over by a merge.
    pub fn rebuild_neighbors(&mut self) {
        self.rebuilds += 1;
        self.list_generation += 1;
        let margin = self.skin;
        self.grid.pairs_within(
            &self.p.pos,
            &self.p.radius,
            margin,
            self.r_max,
            &mut self.scratch_i,
            &mut self.scratch_j,
        );
        // Merge old history into the new list (both sorted by (i, j)).
        let mut hist = Vec::with_capacity(self.scratch_i.len());
        let old = &self.pairs;
        let mut o = 0;
        for k in 0..self.scratch_i.len() {
            let key = (self.scratch_i[k], self.scratch_j[k]);
            while o < old.i.len() && (old.i[o], old.j[o]) < key {
                o += 1;
            }
            if o < old.i.len() && (old.i[o], old.j[o]) == key {
                hist.push(old.hist[o]);
            } else {
                hist.push(ContactHistory::default());
            }
        }
        self.pairs.i = std::mem::take(&mut self.scratch_i);
        self.pairs.j = std::mem::take(&mut self.scratch_j);
        self.pairs.hist = hist;
        self.pairs.out.clear();
        self.pairs
            .out
            .resize(self.pairs.i.len(), PairOut::default());
        self.scratch_i = Vec::new();
        self.scratch_j = Vec::new();

        // Walls and plate.
        let plate_box = self.plate_box();
        let mut wi = Vec::new();
        let mut wb = Vec::new();
        for k in 0..self.p.len() {
            let q = [self.p.pos[k].x, self.p.pos[k].y];
            let cut = self.p.radius[k] + margin;
            for (w, wall) in self.scene.walls.iter().enumerate() {
                if segment_distance(q, wall.from, wall.to).0 < cut {
                    wi.push(k as u32);
                    wb.push(w as u32);
                }
            }
            if let Some((x0, x1, y0, y1)) = plate_box {
                if box_distance(q, x0, x1, y0, y1).0 < cut {
                    wi.push(k as u32);
                    wb.push(PLATE_BODY);
                }
            }
        }
        let old = &self.wall_pairs;
        let mut hist = Vec::with_capacity(wi.len());
        let mut o = 0;
        for k in 0..wi.len() {
            let key = (wi[k], wb[k]);
            while o < old.i.len() && (old.i[o], old.body[o]) < key {
                o += 1;
            }
            if o < old.i.len() && (old.i[o], old.body[o]) == key {
                hist.push(old.hist[o]);
            } else {
                hist.push(ContactHistory::default());
            }
        }
        self.wall_pairs.out.clear();
        self.wall_pairs.out.resize(wi.len(), PairOut::default());
        self.wall_pairs.i = wi;
        self.wall_pairs.body = wb;
        self.wall_pairs.hist = hist;
        self.neighbor_ref.clone_from(&self.p.pos);
        if let Some(st) = &self.plate {
            self.plate_ref = st.bottom_center;
        }
    }
}

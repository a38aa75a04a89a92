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
        self.state.rebuilds += 1;
        self.scratch.list_generation += 1;
        let margin = self.skin;
        self.scratch.grid.pairs_within(
            &self.state.p.pos,
            &self.state.p.radius,
            margin,
            self.r_max,
            &mut self.scratch.scratch_i,
            &mut self.scratch.scratch_j,
        );
        // Merge old history into the new list (both sorted by (i, j)).
        let mut hist = Vec::with_capacity(self.scratch.scratch_i.len());
        let old = &self.state.pairs;
        let mut o = 0;
        for k in 0..self.scratch.scratch_i.len() {
            let key = (self.scratch.scratch_i[k], self.scratch.scratch_j[k]);
            while o < old.i.len() && (old.i[o], old.j[o]) < key {
                o += 1;
            }
            if o < old.i.len() && (old.i[o], old.j[o]) == key {
                hist.push(old.hist[o]);
            } else {
                hist.push(ContactHistory::default());
            }
        }
        self.state.pairs.i = std::mem::take(&mut self.scratch.scratch_i);
        self.state.pairs.j = std::mem::take(&mut self.scratch.scratch_j);
        self.state.pairs.hist = hist;
        self.state.pairs.out.clear();
        self.state
            .pairs
            .out
            .resize(self.state.pairs.i.len(), PairOut::default());
        self.scratch.scratch_i = Vec::new();
        self.scratch.scratch_j = Vec::new();

        // Walls and plate.
        let plate_box = self.plate_box();
        let mut wi = Vec::new();
        let mut wb = Vec::new();
        for k in 0..self.state.p.len() {
            let q = [self.state.p.pos[k].x, self.state.p.pos[k].y];
            let cut = self.state.p.radius[k] + margin;
            for (w, wall) in self.state.scene.walls.iter().enumerate() {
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
        let old = &self.state.wall_pairs;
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
        self.state.wall_pairs.out.clear();
        self.state
            .wall_pairs
            .out
            .resize(wi.len(), PairOut::default());
        self.state.wall_pairs.i = wi;
        self.state.wall_pairs.body = wb;
        self.state.wall_pairs.hist = hist;
        self.state.neighbor_ref.clone_from(&self.state.p.pos);
        if let Some(st) = &self.state.plate {
            self.state.plate_ref = st.bottom_center;
        }
    }
}

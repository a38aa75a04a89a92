//! The shape of a slope read from its grains: the top surface column by
//! column, the plateau's height, the side the free face looks to, and the
//! crest corner. Everything the mechanism reading and the standing test need
//! to know about the geometry comes from the particles themselves, so any
//! scene (another crest, another face angle, a mirrored slope) reads alike.

/// A slope's free surface, from particle centres and radii.
#[derive(Debug, Clone, PartialEq)]
pub struct SlopeProfile {
    /// Mean particle diameter, m: the width of a column.
    pub d: f64,
    /// Left edge of column 0, m.
    pub x0: f64,
    /// The highest grain of each column (by its top, y + r), if any.
    pub top_grain: Vec<Option<usize>>,
    /// Top of each column (y + r of its highest grain), m; NaN when empty.
    pub top: Vec<f64>,
    /// Height of the plateau (the median top of the columns within 2 d of
    /// the highest one), m.
    pub plateau_y: f64,
    /// The side the free face looks to: +1 when the surface falls toward +x.
    pub face_side: f64,
    /// The crest corner: the outer top of the last plateau column (top within
    /// half a grain of the plateau) before the face, m.
    pub crest: [f64; 2],
    /// The floor: the lowest grain bottom (y − r), m.
    pub floor_y: f64,
    /// The toe point, the face–floor corner at the grains' centres: the
    /// centre of the floor layer's outermost grain toward the face (the
    /// floor layer: grains whose bottom lies within half a grain of the
    /// floor), m.
    pub toe: [f64; 2],
}

/// Whether a grain whose bottom is at `bottom` lies in the floor layer: its
/// bottom within half a grain of the floor.
fn in_floor_layer(bottom: f64, floor_y: f64, d: f64) -> bool {
    bottom < floor_y + 0.5 * d
}

impl SlopeProfile {
    /// Whether a grain at `centre` with `radius` lies in the floor layer
    /// (its bottom within half a grain of the floor).
    pub fn on_floor(&self, centre: [f64; 2], radius: f64) -> bool {
        in_floor_layer(centre[1] - radius, self.floor_y, self.d)
    }

    /// The profile of `pos` (m) with radii `radius` (m); `None` without
    /// particles.
    pub fn new(pos: &[[f64; 2]], radius: &[f64]) -> Option<SlopeProfile> {
        let n = pos.len().min(radius.len());
        if n == 0 {
            return None;
        }
        let d = 2.0 * radius[..n].iter().sum::<f64>() / n as f64;
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        let x_min = pos[..n].iter().map(|p| p[0]).fold(f64::INFINITY, f64::min);
        let x_max = pos[..n]
            .iter()
            .map(|p| p[0])
            .fold(f64::NEG_INFINITY, f64::max);
        let cols = ((x_max - x_min) / d).floor() as usize + 1;
        let mut top_grain: Vec<Option<usize>> = vec![None; cols];
        let mut top = vec![f64::NAN; cols];
        for k in 0..n {
            let c = (((pos[k][0] - x_min) / d) as usize).min(cols - 1);
            let t = pos[k][1] + radius[k];
            if top[c].is_nan() || t > top[c] {
                top[c] = t;
                top_grain[c] = Some(k);
            }
        }
        let floor_y = (0..n)
            .map(|k| pos[k][1] - radius[k])
            .fold(f64::INFINITY, f64::min);
        let highest = top
            .iter()
            .copied()
            .filter(|t| !t.is_nan())
            .fold(f64::NEG_INFINITY, f64::max);
        let mut plateau: Vec<f64> = top
            .iter()
            .copied()
            .filter(|t| !t.is_nan() && *t >= highest - 2.0 * d)
            .collect();
        plateau.sort_by(f64::total_cmp);
        let plateau_y = plateau[plateau.len() / 2];
        // The face looks to the side whose outer tenth of the columns is lower.
        let tenth = (cols / 10).max(1);
        let mean = |it: &mut dyn Iterator<Item = &f64>| {
            let v: Vec<f64> = it.copied().filter(|t| !t.is_nan()).collect();
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let left = mean(&mut top[..tenth].iter());
        let right = mean(&mut top[cols - tenth..].iter());
        let face_side = if right.is_nan() || left <= right {
            -1.0
        } else {
            1.0
        };
        // Walk from the plateau toward the face: the crest column is the last
        // plateau column (top within half a grain of the plateau) before three
        // columns in a row fall below it, so a low grain in the plateau's
        // top layer does not end the plateau.
        let order: Vec<usize> = if face_side > 0.0 {
            (0..cols).collect()
        } else {
            (0..cols).rev().collect()
        };
        let on_plateau = |c: usize| !top[c].is_nan() && top[c] >= plateau_y - 0.5 * d;
        let start = order.iter().position(|&c| on_plateau(c)).unwrap_or(0);
        let mut crest_col = order[start];
        let mut below = 0;
        for &c in &order[start..] {
            if on_plateau(c) {
                crest_col = c;
                below = 0;
            } else {
                below += 1;
                if below == 3 {
                    break;
                }
            }
        }
        let k = top_grain[crest_col].unwrap_or(0);
        let crest = [pos[k][0] + face_side * radius[k], plateau_y];
        let toe = (0..n)
            .filter(|&k| in_floor_layer(pos[k][1] - radius[k], floor_y, d))
            .max_by(|&a, &b| (face_side * pos[a][0]).total_cmp(&(face_side * pos[b][0])))
            .map_or([crest[0], floor_y], |k| pos[k]);
        Some(SlopeProfile {
            d,
            x0: x_min,
            top_grain,
            top,
            plateau_y,
            face_side,
            crest,
            floor_y,
            toe,
        })
    }

    /// The column holding x (clamped to the profile).
    pub fn column(&self, x: f64) -> usize {
        (((x - self.x0) / self.d).max(0.0) as usize).min(self.top.len() - 1)
    }

    /// The columns beyond x toward `side` (+1: toward +x), nearest first.
    pub fn columns_beyond(&self, x: f64, side: f64) -> Vec<usize> {
        let c = self.column(x);
        let centre = |c: usize| self.x0 + (c as f64 + 0.5) * self.d;
        if side > 0.0 {
            (c..self.top.len()).filter(|&k| centre(k) > x).collect()
        } else {
            (0..=c).rev().filter(|&k| centre(k) < x).collect()
        }
    }

    /// Top of the surface at x, m: the median top of the five columns around
    /// x (a single grain sticking up or a gap in the top layer moves it by
    /// less than a radius), or the plateau where they are empty.
    pub fn top_at(&self, x: f64) -> f64 {
        let c = self.column(x);
        let mut v: Vec<f64> = self.top[c.saturating_sub(2)..(c + 3).min(self.top.len())]
            .iter()
            .copied()
            .filter(|t| !t.is_nan())
            .collect();
        if v.is_empty() {
            return self.plateau_y;
        }
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hexagonal slope: plateau to x = 0 at height h, a face at `angle`.
    pub(crate) fn slope(angle_deg: f64, mirrored: bool) -> (Vec<[f64; 2]>, Vec<f64>) {
        let (r, h) = (1.5e-3, 60e-3);
        let tan = angle_deg.to_radians().tan();
        let mut pos = Vec::new();
        for row in 0..40 {
            let y = r + row as f64 * r * 3f64.sqrt();
            if y + r > h {
                break;
            }
            for col in 0..80 {
                let x = -90e-3 + col as f64 * 2.0 * r + if row % 2 == 1 { r } else { 0.0 };
                if x <= 0.0 || y <= h - x * tan {
                    pos.push([if mirrored { -x } else { x }, y]);
                }
            }
        }
        let n = pos.len();
        (pos, vec![r; n])
    }

    #[test]
    fn reads_plateau_face_side_and_crest() {
        for mirrored in [false, true] {
            let (pos, rad) = slope(55.0, mirrored);
            let p = SlopeProfile::new(&pos, &rad).unwrap();
            let sign = if mirrored { -1.0 } else { 1.0 };
            assert_eq!(p.face_side, sign);
            let top_row = pos.iter().map(|q| q[1]).fold(0.0, f64::max) + 1.5e-3;
            assert!((p.plateau_y - top_row).abs() < 1e-12, "{}", p.plateau_y);
            // the crest: the outer edge of the top row's last grain
            let y_top = top_row - 1.5e-3;
            let edge = pos
                .iter()
                .filter(|q| (q[1] - y_top).abs() < 1e-9)
                .map(|q| sign * q[0] + 1.5e-3)
                .fold(f64::MIN, f64::max);
            assert!(
                (sign * p.crest[0] - edge).abs() < 1e-12,
                "crest {:?}, top row to {edge}",
                p.crest
            );
            assert!(p.floor_y.abs() < 1e-12);
            // the toe: the outermost grain of the bottom row
            let outer = pos
                .iter()
                .filter(|q| (q[1] - 1.5e-3).abs() < 1e-9)
                .map(|q| sign * q[0])
                .fold(f64::MIN, f64::max);
            assert!(
                (sign * p.toe[0] - outer).abs() < 1e-12 && (p.toe[1] - 1.5e-3).abs() < 1e-12,
                "toe {:?}",
                p.toe
            );
            // columns beyond the crest fall
            let beyond = p.columns_beyond(p.crest[0], p.face_side);
            assert!(p.top[beyond[5]] < p.plateau_y - 5e-3);
        }
    }

    #[test]
    fn empty_input_has_no_profile() {
        assert!(SlopeProfile::new(&[], &[]).is_none());
    }
}

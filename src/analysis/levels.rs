//! The "levels" of an H0 barcode (the paper's Fig. 6: "the 0-dimensional
//! Betty number is divided into three levels as a whole"): how many
//! separate groups the finite H0 deaths form.
//!
//! Rule (docs/paper-study.md, Readings): the Gaussian kernel density of the
//! finite deaths with bandwidth [`BANDWIDTH`] (in mean diameters), on a grid
//! of [`GRID_STEP`]; every local maximum holding at least [`MIN_MASS`] of the
//! deaths within ± [`MASS_HALF_WIDTH`] of it is a level.

/// Kernel bandwidth, mean diameters.
pub const BANDWIDTH: f64 = 0.02;
/// Grid step of the density, mean diameters.
pub const GRID_STEP: f64 = 0.001;
/// Half width of the window a level's mass is counted in, mean diameters.
pub const MASS_HALF_WIDTH: f64 = 0.03;
/// The fraction of the deaths a maximum must hold to be a level.
pub const MIN_MASS: f64 = 0.05;

/// The levels of `deaths` (non-finite values are left out): the positions
/// of the qualifying maxima, ascending.
pub fn levels(deaths: &[f64]) -> Vec<f64> {
    let d: Vec<f64> = deaths.iter().copied().filter(|x| x.is_finite()).collect();
    if d.is_empty() {
        return vec![];
    }
    let lo = d.iter().copied().fold(f64::INFINITY, f64::min) - 5.0 * BANDWIDTH;
    let hi = d.iter().copied().fold(f64::NEG_INFINITY, f64::max) + 5.0 * BANDWIDTH;
    let n = ((hi - lo) / GRID_STEP).ceil() as usize + 1;
    let density: Vec<f64> = (0..n)
        .map(|k| {
            let x = lo + k as f64 * GRID_STEP;
            d.iter()
                .map(|&y| (-0.5 * ((x - y) / BANDWIDTH).powi(2)).exp())
                .sum()
        })
        .collect();
    let mut out = Vec::new();
    let mut k = 1;
    while k + 1 < n {
        // a maximum, or the middle of a flat top
        if density[k] > density[k - 1] {
            let mut j = k;
            while j + 1 < n && density[j + 1] == density[k] {
                j += 1;
            }
            if j + 1 < n && density[j + 1] < density[k] {
                let x = lo + 0.5 * (k + j) as f64 * GRID_STEP;
                let mass = d
                    .iter()
                    .filter(|&&y| (y - x).abs() <= MASS_HALF_WIDTH)
                    .count() as f64
                    / d.len() as f64;
                if mass >= MIN_MASS {
                    out.push(x);
                }
            }
            k = j + 1;
        } else {
            k += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cluster(at: f64, n: usize, spread: f64) -> Vec<f64> {
        (0..n)
            .map(|k| at + spread * ((k as f64 / n as f64) - 0.5))
            .collect()
    }

    #[test]
    fn counts_separate_groups_of_deaths() {
        // three groups: most at 0.99 (touching), some at 1.08, a few at 1.3
        let mut d = cluster(0.99, 200, 0.01);
        d.extend(cluster(1.08, 40, 0.02));
        d.extend(cluster(1.30, 20, 0.04));
        let l = levels(&d);
        assert_eq!(l.len(), 3, "{l:?}");
        assert!(
            (l[0] - 0.99).abs() < 0.01 && (l[1] - 1.08).abs() < 0.01 && (l[2] - 1.30).abs() < 0.02,
            "{l:?}"
        );
        // one group
        assert_eq!(levels(&cluster(1.0, 100, 0.02)).len(), 1);
        // a third group of 2 % of the deaths is not a level
        let mut d = cluster(0.99, 200, 0.01);
        d.extend(cluster(1.2, 50, 0.02));
        d.extend(cluster(1.5, 5, 0.01));
        assert_eq!(levels(&d).len(), 2);
        // two groups closer than the bandwidth are one
        let mut d = cluster(1.0, 50, 0.0);
        d.extend(cluster(1.02, 50, 0.0));
        assert_eq!(levels(&d).len(), 1);
        assert!(levels(&[]).is_empty());
        assert_eq!(levels(&[f64::INFINITY, 1.0]).len(), 1);
    }
}

//! The hexatic order of a packing (a sweep's ψ6): how near each grain's
//! neighbours sit to a hexagonal lattice, the order that a monodisperse
//! rain crystallizes into and a spread of sizes breaks.

use serde::{Deserialize, Serialize};

/// |ψ6| of each grain: the hexatic order of its neighbours (centres closer
/// than 1.2 × the sum of radii), `None` for a grain with fewer than two.
pub fn psi6(x: &[f64], y: &[f64], r: &[f64]) -> Vec<Option<f64>> {
    let n = x.len();
    (0..n)
        .map(|i| {
            let (mut re, mut im, mut k) = (0.0, 0.0, 0usize);
            for j in 0..n {
                if j == i {
                    continue;
                }
                let (dx, dy) = (x[j] - x[i], y[j] - y[i]);
                let cut = 1.2 * (r[i] + r[j]);
                if dx * dx + dy * dy < cut * cut {
                    let th = 6.0 * dy.atan2(dx);
                    re += th.cos();
                    im += th.sin();
                    k += 1;
                }
            }
            (k >= 2).then(|| (re * re + im * im).sqrt() / k as f64)
        })
        .collect()
}

/// The order of one packing: mean |ψ6| and the fraction of grains above 0.9.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PackingOrder {
    /// The packed log, relative to the sweep's packings (`<geometry>/seed-N.mcap`).
    pub packing: String,
    /// Rain seed.
    pub seed: u64,
    /// Mean |ψ6| over grains with two or more neighbours.
    pub psi6_mean: f64,
    /// Fraction of them with |ψ6| > 0.9.
    pub psi6_above_0_9: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn psi6_is_one_on_a_hexagonal_lattice_and_zero_on_a_square_one() {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for row in 0..9 {
            for col in 0..9 {
                x.push(col as f64 * 2.0 + if row % 2 == 1 { 1.0 } else { 0.0 });
                y.push(row as f64 * 3f64.sqrt());
            }
        }
        let r = vec![1.0; x.len()];
        let p = psi6(&x, &y, &r);
        let centre = 4 * 9 + 4;
        assert!((p[centre].unwrap() - 1.0).abs() < 1e-12);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for row in 0..5 {
            for col in 0..5 {
                x.push(col as f64 * 2.0);
                y.push(row as f64 * 2.0);
            }
        }
        let p = psi6(&x, &y, &vec![1.0; x.len()]);
        assert!(p[12].unwrap() < 1e-12, "{:?}", p[12]);
    }

    #[test]
    fn a_lone_grain_has_no_psi6() {
        assert_eq!(
            psi6(&[0.0, 10.0], &[0.0, 0.0], &[1.0, 1.0]),
            vec![None, None]
        );
    }
}

//! The statistics of an ensemble: means with standard errors and bootstrap
//! intervals over packings, Wilson intervals of rates, exact binomial tails,
//! Spearman's ρ with a within-packing permutation test, and the
//! Kolmogorov–Smirnov test of angles against a uniform spread. Every random
//! draw comes from a fixed seed, so a summary is the same bytes every time.

use crate::geom::rng::SplitMix64;

/// Resamples of a bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 4000;

/// Random permutations of a permutation test (when the exact count is larger).
pub const PERMUTATIONS: usize = 20000;

/// The mean (`None` for no values).
pub fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// The sample standard deviation (`None` below two values).
pub fn sd(v: &[f64]) -> Option<f64> {
    let m = mean(v)?;
    (v.len() >= 2)
        .then(|| (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt())
}

/// The standard error of the mean (`None` below two values).
pub fn se(v: &[f64]) -> Option<f64> {
    Some(sd(v)? / (v.len() as f64).sqrt())
}

/// The `q` quantile of sorted values, linear between neighbours.
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (pos.floor() as usize, pos.ceil() as usize);
    sorted[lo] + (pos - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The percentile bootstrap 95 % interval of the mean of `v` (resampling
/// the values, e.g. packings, with replacement); `None` below two values.
pub fn bootstrap_mean_ci(v: &[f64], seed: u64) -> Option<(f64, f64)> {
    if v.len() < 2 {
        return None;
    }
    let mut rng = SplitMix64::new(seed);
    let n = v.len();
    let mut means: Vec<f64> = (0..BOOTSTRAP_RESAMPLES)
        .map(|_| {
            (0..n)
                .map(|_| v[(rng.next_u64() % n as u64) as usize])
                .sum::<f64>()
                / n as f64
        })
        .collect();
    means.sort_by(f64::total_cmp);
    Some((quantile(&means, 0.025), quantile(&means, 0.975)))
}

/// The Wilson 95 % interval of a rate of `k` in `n` (`None` for n = 0).
pub fn wilson(k: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let z = 1.959_963_984_540_054;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let d = 1.0 + z * z / nf;
    let c = (p + z * z / (2.0 * nf)) / d;
    let h = z * (p * (1.0 - p) / nf + z * z / (4.0 * nf * nf)).sqrt() / d;
    Some(((c - h).max(0.0), (c + h).min(1.0)))
}

/// P(X ≥ k) for X ~ Binomial(n, p), exact.
pub fn binomial_upper_tail(k: usize, n: usize, p: f64) -> f64 {
    if k == 0 {
        return 1.0;
    }
    if k > n {
        return 0.0;
    }
    // log C(n, j) p^j (1-p)^(n-j), summed from j = k
    let ln_choose =
        |j: usize| -> f64 { (1..=j).map(|i| ((n - j + i) as f64 / i as f64).ln()).sum() };
    (k..=n)
        .map(|j| (ln_choose(j) + j as f64 * p.ln() + (n - j) as f64 * (1.0 - p).ln()).exp())
        .sum::<f64>()
        .min(1.0)
}

/// Ranks 1..n with ties averaged.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < idx.len() {
        let mut j = i;
        while j + 1 < idx.len() && v[idx[j + 1]] == v[idx[i]] {
            j += 1;
        }
        let rank = (i + j) as f64 / 2.0 + 1.0;
        for &k in &idx[i..=j] {
            r[k] = rank;
        }
        i = j + 1;
    }
    r
}

/// Spearman's ρ of paired values (`None` below three pairs or when either
/// side is constant).
pub fn spearman(x: &[f64], y: &[f64]) -> Option<f64> {
    let n = x.len().min(y.len());
    if n < 3 {
        return None;
    }
    let (rx, ry) = (ranks(&x[..n]), ranks(&y[..n]));
    let (mx, my) = (mean(&rx)?, mean(&ry)?);
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        sxy += (rx[k] - mx) * (ry[k] - my);
        sxx += (rx[k] - mx).powi(2);
        syy += (ry[k] - my).powi(2);
    }
    (sxx > 0.0 && syy > 0.0).then(|| sxy / (sxx * syy).sqrt())
}

/// The within-group Spearman test: the mean of each group's ρ (groups with
/// at least three pairs and ρ defined), and its two-sided p-value under
/// permutations of y within each group (exact when there are at most
/// [`PERMUTATIONS`] joint permutations, else that many random ones).
pub fn within_group_spearman(groups: &[Vec<(f64, f64)>], seed: u64) -> Option<(f64, f64, usize)> {
    let usable: Vec<&Vec<(f64, f64)>> = groups
        .iter()
        .filter(|g| {
            let (x, y): (Vec<f64>, Vec<f64>) = g.iter().copied().unzip();
            spearman(&x, &y).is_some()
        })
        .collect();
    if usable.is_empty() {
        return None;
    }
    let stat = |ys: &[Vec<f64>]| -> f64 {
        usable
            .iter()
            .zip(ys)
            .map(|(g, y)| {
                let x: Vec<f64> = g.iter().map(|p| p.0).collect();
                spearman(&x, y).unwrap_or(0.0)
            })
            .sum::<f64>()
            / usable.len() as f64
    };
    let ys: Vec<Vec<f64>> = usable
        .iter()
        .map(|g| g.iter().map(|p| p.1).collect())
        .collect();
    let observed = stat(&ys);
    let factorial = |n: usize| (1..=n).map(|k| k as f64).product::<f64>();
    let total: f64 = ys.iter().map(|y| factorial(y.len())).product();
    let tol = 1e-12;
    let (mut hits, mut count) = (0usize, 0usize);
    if total <= PERMUTATIONS as f64 {
        // every joint permutation, as a mixed-radix counter over each group's permutations
        let perms: Vec<Vec<Vec<f64>>> = ys.iter().map(|y| permutations(y)).collect();
        let mut digit = vec![0usize; perms.len()];
        loop {
            let pick: Vec<Vec<f64>> = perms
                .iter()
                .zip(&digit)
                .map(|(p, &d)| p[d].clone())
                .collect();
            count += 1;
            hits += (stat(&pick).abs() >= observed.abs() - tol) as usize;
            let mut k = 0;
            while k < digit.len() {
                digit[k] += 1;
                if digit[k] < perms[k].len() {
                    break;
                }
                digit[k] = 0;
                k += 1;
            }
            if k == digit.len() {
                break;
            }
        }
    } else {
        let mut rng = SplitMix64::new(seed);
        for _ in 0..PERMUTATIONS {
            let pick: Vec<Vec<f64>> = ys
                .iter()
                .map(|y| {
                    let mut y = y.clone();
                    for i in (1..y.len()).rev() {
                        y.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
                    }
                    y
                })
                .collect();
            count += 1;
            hits += (stat(&pick).abs() >= observed.abs() - tol) as usize;
        }
    }
    Some((observed, hits as f64 / count as f64, usable.len()))
}

fn permutations(v: &[f64]) -> Vec<Vec<f64>> {
    if v.len() <= 1 {
        return vec![v.to_vec()];
    }
    let mut out = Vec::new();
    for i in 0..v.len() {
        let mut rest = v.to_vec();
        let first = rest.remove(i);
        for mut p in permutations(&rest) {
            p.insert(0, first);
            out.push(p);
        }
    }
    out
}

/// The Kolmogorov distribution's upper tail, Q(λ) = 2 Σ (−1)^(k−1) e^(−2k²λ²).
fn kolmogorov_q(lambda: f64) -> f64 {
    if lambda < 0.2 {
        return 1.0;
    }
    let s: f64 = (1..=100)
        .map(|k| {
            let k = k as f64;
            let sign = if k as usize % 2 == 1 { 1.0 } else { -1.0 };
            sign * (-2.0 * k * k * lambda * lambda).exp()
        })
        .sum();
    (2.0 * s).clamp(0.0, 1.0)
}

/// The Kolmogorov–Smirnov test of `v` against the uniform distribution on
/// `[lo, hi]`: the statistic D and its p-value (the asymptotic distribution
/// with Stephens' small-sample correction, λ = (√n + 0.12 + 0.11/√n) D).
/// `None` for no values.
pub fn ks_uniform(v: &[f64], lo: f64, hi: f64) -> Option<(f64, f64)> {
    if v.is_empty() || hi <= lo {
        return None;
    }
    let mut x: Vec<f64> = v
        .iter()
        .map(|a| ((a - lo) / (hi - lo)).clamp(0.0, 1.0))
        .collect();
    x.sort_by(f64::total_cmp);
    let n = x.len() as f64;
    let d = x
        .iter()
        .enumerate()
        .map(|(i, &f)| ((i as f64 + 1.0) / n - f).max(f - i as f64 / n))
        .fold(0.0, f64::max);
    let sn = n.sqrt();
    Some((d, kolmogorov_q((sn + 0.12 + 0.11 / sn) * d)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_known_paired_difference_has_a_point_interval() {
        // every packing's A - C is exactly 2
        let diffs = [2.0; 8];
        assert_eq!(mean(&diffs), Some(2.0));
        assert_eq!(sd(&diffs), Some(0.0));
        let (lo, hi) = bootstrap_mean_ci(&diffs, 1).unwrap();
        assert_eq!((lo, hi), (2.0, 2.0));
        // a spread one: the interval holds the mean and is about mean ± 1.96 se
        let v: Vec<f64> = (0..40).map(|k| (k % 10) as f64).collect();
        let (m, s) = (mean(&v).unwrap(), se(&v).unwrap());
        let (lo, hi) = bootstrap_mean_ci(&v, 7).unwrap();
        assert!(lo < m && m < hi);
        assert!(
            ((hi - lo) / (2.0 * 1.96 * s) - 1.0).abs() < 0.1,
            "{lo} {hi} {s}"
        );
        assert_eq!(bootstrap_mean_ci(&v, 7), bootstrap_mean_ci(&v, 7), "seeded");
    }

    #[test]
    fn wilson_intervals_match_the_formula_tables() {
        // 8 of 10: 0.4902 to 0.9433 (Newcombe 1998, method 3)
        let (lo, hi) = wilson(8, 10).unwrap();
        assert!(
            (lo - 0.4902).abs() < 1e-4 && (hi - 0.9433).abs() < 1e-4,
            "{lo} {hi}"
        );
        // 0 of 15: 0 to 0.2039
        let (lo, hi) = wilson(0, 15).unwrap();
        assert!(lo == 0.0 && (hi - 0.2039).abs() < 1e-4, "{hi}");
        assert_eq!(wilson(0, 0), None);
    }

    #[test]
    fn binomial_tails_are_exact() {
        // P(X >= 5 | 10, 1/6) = 0.015462 (sum of the exact terms)
        assert!((binomial_upper_tail(5, 10, 1.0 / 6.0) - 0.015_462).abs() < 1e-6);
        assert!((binomial_upper_tail(1, 3, 0.5) - 0.875).abs() < 1e-12);
        assert_eq!(binomial_upper_tail(0, 3, 0.2), 1.0);
        assert_eq!(binomial_upper_tail(4, 3, 0.2), 0.0);
        assert!((binomial_upper_tail(3, 3, 0.2) - 0.008).abs() < 1e-12);
    }

    #[test]
    fn spearman_and_its_exact_permutation_p() {
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]), Some(1.0));
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), Some(-1.0));
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[5.0, 5.0, 5.0]), None);
        // one group of three in order: of its 6 permutations, one gives +1
        // and one -1, so the two-sided p is 2/6
        let g = vec![vec![(1.0, 1.0), (2.0, 2.0), (3.0, 3.0)]];
        let (rho, p, used) = within_group_spearman(&g, 1).unwrap();
        assert_eq!((rho, used), (1.0, 1));
        assert!((p - 1.0 / 3.0).abs() < 1e-12, "{p}");
        // two such groups: only both +1 or both -1 reach |mean| = 1: 2/36
        let g2 = vec![g[0].clone(), g[0].clone()];
        let (_, p, _) = within_group_spearman(&g2, 1).unwrap();
        assert!((p - 2.0 / 36.0).abs() < 1e-12, "{p}");
        // many groups of four: the random permutations; 8 ordered groups
        // give p near 2 (1/24)^8, far below 1e-3
        let g8: Vec<Vec<(f64, f64)>> = (0..8)
            .map(|_| (0..4).map(|k| (k as f64, k as f64)).collect())
            .collect();
        let (rho, p, _) = within_group_spearman(&g8, 3).unwrap();
        assert_eq!(rho, 1.0);
        assert!(p < 1e-3, "{p}");
    }

    #[test]
    fn ks_against_uniform() {
        // an evenly spread sample is uniform: D = 1/(2n), p near 1
        let v: Vec<f64> = (0..60).map(|k| (k as f64 + 0.5) * 1.5).collect();
        let (d, p) = ks_uniform(&v, 0.0, 90.0).unwrap();
        assert!((d - 1.0 / 120.0).abs() < 1e-12, "{d}");
        assert!(p > 0.999, "{p}");
        // all at 45 degrees: D = 1/2, λ = (√30 + 0.12 + 0.11/√30) / 2 = 2.809,
        // p = 2 e^(−2 λ²) (the first term) = 2.8e-7
        let (d, p) = ks_uniform(&[45.0; 30], 0.0, 90.0).unwrap();
        assert_eq!(d, 0.5);
        assert!((p / 2.8e-7 - 1.0).abs() < 0.02, "{p}");
        // the Kolmogorov tail at its 5 % point
        assert!((kolmogorov_q(1.3581) - 0.05).abs() < 1e-4);
    }
}

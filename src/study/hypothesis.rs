//! The tests of the v2 claims table (docs/paper-study.md, "Claims table
//! v2"): Fisher's exact test, paired sign-flip and two-sample permutation
//! tests, a permutation test of Spearman's ρ, and Holm's adjustment over a
//! family of p-values. Random draws come from fixed seeds; a permutation
//! test is exact when it has at most [`TEST_DRAWS`] arrangements.

use super::stats::{mean, spearman};
use crate::geom::rng::SplitMix64;

/// Draws of a Monte Carlo or random-permutation test.
pub const TEST_DRAWS: usize = 100_000;

/// The Monte Carlo p of `hits` draws at least as extreme among `draws`,
/// counting the observation itself: (hits + 1) / (draws + 1).
pub fn mc_p(hits: usize, draws: usize) -> f64 {
    (hits as f64 + 1.0) / (draws as f64 + 1.0)
}

fn ln_choose(n: usize, k: usize) -> f64 {
    let lg = |m: usize| (1..=m).map(|i| (i as f64).ln()).sum::<f64>();
    lg(n) - lg(k) - lg(n - k)
}

/// Fisher's exact test of a 2×2 table, one-sided: the p of a rate `a / (a +
/// b)` in the first group at least this much above `c / (c + d)` in the
/// second, given the margins. `None` when a group is empty.
pub fn fisher_greater(a: usize, b: usize, c: usize, d: usize) -> Option<f64> {
    let (n1, n2) = (a + b, c + d);
    if n1 == 0 || n2 == 0 {
        return None;
    }
    let k = a + c; // successes in all
    let n = n1 + n2;
    let hi = k.min(n1);
    let p: f64 = (a..=hi)
        .filter(|&x| k - x <= n2)
        .map(|x| (ln_choose(n1, x) + ln_choose(n2, k - x) - ln_choose(n, k)).exp())
        .sum();
    Some(p.min(1.0))
}

/// Which tail a test looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tail {
    /// The statistic at least as large as observed.
    Greater,
    /// At least as small.
    Less,
    /// At least as far from 0 (or the null's centre).
    Both,
}

fn extreme(tail: Tail, stat: f64, observed: f64) -> bool {
    let tol = 1e-12 * observed.abs().max(1.0);
    match tail {
        Tail::Greater => stat >= observed - tol,
        Tail::Less => stat <= observed + tol,
        Tail::Both => stat.abs() >= observed.abs() - tol,
    }
}

/// The paired sign-flip permutation test of the mean of `d` against 0:
/// every sign pattern when there are at most [`TEST_DRAWS`], else that many
/// random ones (`seed`); the exact p is hits / 2^n, the random one
/// [`mc_p`]. `None` for no values.
pub fn sign_flip_p(d: &[f64], tail: Tail, seed: u64) -> Option<f64> {
    let n = d.len();
    let observed = mean(d)?;
    let stat = |signs: u64| {
        d.iter()
            .enumerate()
            .map(|(i, x)| if signs >> i & 1 == 1 { -x } else { *x })
            .sum::<f64>()
            / n as f64
    };
    if n < 64 && (1u64 << n) as usize <= TEST_DRAWS {
        let total = 1u64 << n;
        let hits = (0..total)
            .filter(|&s| extreme(tail, stat(s), observed))
            .count();
        return Some(hits as f64 / total as f64);
    }
    let mut rng = SplitMix64::new(seed);
    let hits = (0..TEST_DRAWS)
        .filter(|_| {
            let m = d
                .iter()
                .map(|x| if rng.next_u64() & 1 == 1 { -x } else { *x })
                .sum::<f64>()
                / n as f64;
            extreme(tail, m, observed)
        })
        .count();
    Some(mc_p(hits, TEST_DRAWS))
}

/// The two-sample permutation test of mean(x) − mean(y): the pooled values
/// shuffled [`TEST_DRAWS`] times (`seed`). `None` when a sample is empty.
pub fn two_sample_p(x: &[f64], y: &[f64], tail: Tail, seed: u64) -> Option<f64> {
    let observed = mean(x)? - mean(y)?;
    let mut pool: Vec<f64> = x.iter().chain(y).copied().collect();
    let mut rng = SplitMix64::new(seed);
    let nx = x.len();
    let hits = (0..TEST_DRAWS)
        .filter(|_| {
            shuffle(&mut pool, &mut rng);
            let (a, b) = pool.split_at(nx);
            let diff = a.iter().sum::<f64>() / nx as f64 - b.iter().sum::<f64>() / b.len() as f64;
            extreme(tail, diff, observed)
        })
        .count();
    Some(mc_p(hits, TEST_DRAWS))
}

/// Fisher–Yates with `rng`.
pub fn shuffle<T>(v: &mut [T], rng: &mut SplitMix64) {
    for i in (1..v.len()).rev() {
        v.swap(i, (rng.next_u64() % (i as u64 + 1)) as usize);
    }
}

/// Spearman's ρ of `x` against `y` with its permutation p (y shuffled
/// [`TEST_DRAWS`] times, `seed`). `None` when ρ is not defined.
pub fn spearman_p(x: &[f64], y: &[f64], tail: Tail, seed: u64) -> Option<(f64, f64)> {
    let observed = spearman(x, y)?;
    let mut yy = y.to_vec();
    let mut rng = SplitMix64::new(seed);
    let hits = (0..TEST_DRAWS)
        .filter(|_| {
            shuffle(&mut yy, &mut rng);
            extreme(tail, spearman(x, &yy).unwrap_or(0.0), observed)
        })
        .count();
    Some((observed, mc_p(hits, TEST_DRAWS)))
}

/// Holm's step-down adjustment of a family of p-values, in their order:
/// the k-th smallest becomes max over j ≤ k of min(1, (m − j + 1) p_(j)).
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]).then(a.cmp(&b)));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (j, &i) in order.iter().enumerate() {
        running = running.max(((m - j) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fisher_matches_the_hypergeometric_tail_by_hand() {
        // 3/3 against 0/3: p = 1 / C(6, 3) = 0.05.
        assert!((fisher_greater(3, 0, 0, 3).unwrap() - 0.05).abs() < 1e-12);
        // The tea-tasting table, 3 of 4 right: (16 + 1) / 70.
        assert!((fisher_greater(3, 1, 1, 3).unwrap() - 17.0 / 70.0).abs() < 1e-12);
        assert_eq!(fisher_greater(0, 0, 1, 1), None);
        assert!((fisher_greater(0, 4, 4, 0).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn sign_flip_is_exact_on_small_samples() {
        // All four values positive: only the all-plus pattern is as large, 1/16.
        let d = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(sign_flip_p(&d, Tail::Greater, 1), Some(1.0 / 16.0));
        assert_eq!(sign_flip_p(&d, Tail::Both, 1), Some(2.0 / 16.0));
        assert_eq!(sign_flip_p(&d, Tail::Less, 1), Some(1.0));
        // Symmetric data: the mean 0 is matched by every pattern in both tails.
        assert_eq!(sign_flip_p(&[1.0, -1.0], Tail::Both, 1), Some(1.0));
    }

    #[test]
    fn random_tests_find_a_shift_and_miss_none() {
        let x: Vec<f64> = (0..20).map(|k| k as f64).collect();
        let shifted: Vec<f64> = x.iter().map(|v| v + 30.0).collect();
        let p = two_sample_p(&shifted, &x, Tail::Greater, 7).unwrap();
        assert!(p < 1e-3, "{p}");
        let same = two_sample_p(&x, &x, Tail::Greater, 7).unwrap();
        assert!(same > 0.4, "{same}");
        let (rho, p) = spearman_p(&x, &x, Tail::Greater, 3).unwrap();
        assert_eq!(rho, 1.0);
        assert!(p < 1e-3, "{p}");
        let rev: Vec<f64> = x.iter().rev().copied().collect();
        let (_, p) = spearman_p(&x, &rev, Tail::Greater, 3).unwrap();
        assert!(p > 0.99, "{p}");
    }

    #[test]
    fn holm_by_hand() {
        let adj = holm(&[0.01, 0.04, 0.03, 0.5]);
        // sorted 0.01, 0.03, 0.04, 0.5 -> 0.04, 0.09, 0.09 (running max of 0.08), 0.5
        let want = [0.04, 0.09, 0.09, 0.5];
        for (a, w) in adj.iter().zip(want) {
            assert!((a - w).abs() < 1e-12, "{adj:?}");
        }
        assert_eq!(holm(&[]), Vec::<f64>::new());
        assert_eq!(holm(&[0.9, 0.9]), vec![1.0, 1.0]);
    }
}

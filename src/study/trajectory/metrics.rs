//! Errors of a run against the reference run, on what users look at.

/// A time series (t in s, value), sorted by time.
pub type Curve = Vec<(f64, f64)>;

/// Linear interpolation of `c` at `t` (None outside its range).
pub fn interpolate(c: &[(f64, f64)], t: f64) -> Option<f64> {
    let (first, last) = (c.first()?, c.last()?);
    if t < first.0 - 1e-12 || t > last.0 + 1e-12 {
        return None;
    }
    let k = c.partition_point(|p| p.0 < t);
    if k == 0 {
        return Some(first.1);
    }
    if k >= c.len() {
        return Some(last.1);
    }
    let (a, b) = (c[k - 1], c[k]);
    // At a sample, its value exactly (the blend below rounds).
    if b.0 == a.0 || b.0 == t {
        return Some(b.1);
    }
    Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0))
}

/// Relative L2 error ||run - ref|| / ||ref|| over the reference's samples
/// that lie inside the run's time range (the run is interpolated there).
/// None when no sample overlaps or the reference is identically zero.
pub fn relative_l2(run: &[(f64, f64)], reference: &[(f64, f64)]) -> Option<f64> {
    let (mut num, mut den, mut n) = (0.0, 0.0, 0usize);
    for &(t, r) in reference {
        if let Some(v) = interpolate(run, t) {
            num += (v - r) * (v - r);
            den += r * r;
            n += 1;
        }
    }
    (n > 0 && den > 0.0).then(|| (num / den).sqrt())
}

/// The samples of `c` before `t` (all of them when `t` is None).
pub fn before(c: &[(f64, f64)], t: Option<f64>) -> Curve {
    c.iter()
        .copied()
        .filter(|p| t.is_none_or(|t| p.0 < t))
        .collect()
}

/// Mean |t_k - t_ref,k| over the first min(n, n_ref) break times (both
/// sorted): how much the sequence of failures shifts. None if either is empty.
pub fn break_time_shift(run: &[f64], reference: &[f64]) -> Option<f64> {
    let n = run.len().min(reference.len());
    (n > 0).then(|| {
        run.iter()
            .zip(reference)
            .take(n)
            .map(|(a, b)| (a - b).abs())
            .sum::<f64>()
            / n as f64
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_curves_have_zero_error_and_a_scaled_one_its_scale() {
        let r: Curve = (0..10)
            .map(|k| (k as f64, (k as f64).sin() + 2.0))
            .collect();
        assert_eq!(relative_l2(&r, &r), Some(0.0));
        let s: Curve = r.iter().map(|&(t, v)| (t, 1.1 * v)).collect();
        let e = relative_l2(&s, &r).unwrap();
        assert!((e - 0.1).abs() < 1e-12, "{e}");
    }

    #[test]
    fn a_coarser_run_is_interpolated_at_the_reference_times() {
        let fine: Curve = (0..=10).map(|k| (k as f64 * 0.1, k as f64 * 0.1)).collect();
        let coarse: Curve = vec![(0.0, 0.0), (1.0, 1.0)];
        // a straight line is reproduced exactly by linear interpolation
        assert!(relative_l2(&coarse, &fine).unwrap() < 1e-15);
    }

    #[test]
    fn a_curve_against_itself_is_exactly_zero() {
        let c: Curve = (0..50)
            .map(|k| (k as f64 * 1e-3, (k as f64 * 0.37).sin()))
            .collect();
        assert!(c.iter().all(|p| interpolate(&c, p.0) == Some(p.1)));
        assert_eq!(relative_l2(&c, &c), Some(0.0));
    }

    #[test]
    fn before_keeps_the_samples_ahead_of_a_time() {
        let c = vec![(0.0, 1.0), (1.0, 2.0), (2.0, 3.0)];
        assert_eq!(before(&c, Some(1.5)), vec![(0.0, 1.0), (1.0, 2.0)]);
        assert_eq!(before(&c, Some(1.0)), vec![(0.0, 1.0)]);
        assert_eq!(before(&c, None), c);
        // A run that diverges only after the reference's first break scores 0 before it.
        let run = vec![(0.0, 1.0), (1.0, 2.0), (2.0, 30.0)];
        assert_eq!(relative_l2(&run, &before(&c, Some(1.5))), Some(0.0));
        assert!(relative_l2(&run, &c).unwrap() > 1.0);
    }

    #[test]
    fn break_shift_compares_the_common_prefix() {
        assert_eq!(break_time_shift(&[1.0, 2.0, 9.0], &[1.5, 2.5]), Some(0.5));
        assert_eq!(break_time_shift(&[], &[1.0]), None);
    }
}

//! Rule 3, the warning against a fixed clock: each run as an alarm sees
//! it, the clock fitted on odd seeds, Youden's J on even seeds and its
//! paired permutation p.

use super::*;
/// A run as an alarm sees it: a face slip forming at `formed_s`, or a
/// control whose window ends at the matched time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlarmCase {
    /// Odd or even seed.
    pub odd: bool,
    /// A face slip (else a control).
    pub slip: bool,
    /// The formation time of a slip, the matched time of a control, s.
    pub until_s: f64,
    /// The topology warning's trigger, s.
    pub warning_s: Option<f64>,
}

/// The alarm's outcome in a case: a hit for a slip, a false alarm for a
/// control, when it fires before `until_s`.
fn fires_before(alarm_s: Option<f64>, case: &AlarmCase) -> bool {
    alarm_s.is_some_and(|t| t < case.until_s)
}

/// Youden's J of per-case outcomes: hit rate − false-alarm rate.
fn youden(cases: &[AlarmCase], fired: &[bool]) -> Option<f64> {
    let rate = |slip: bool| {
        let v: Vec<f64> = cases
            .iter()
            .zip(fired)
            .filter(|(c, _)| c.slip == slip)
            .map(|(_, &f)| f as u8 as f64)
            .collect();
        mean(&v)
    };
    Some(rate(true)? - rate(false)?)
}

/// The clock fitted on `cases`: the fixed time with the largest J (the
/// smallest such), among 0 and every case's end time.
pub fn fit_clock(cases: &[AlarmCase]) -> Option<f64> {
    let mut candidates: Vec<f64> = cases.iter().map(|c| c.until_s).collect();
    candidates.push(0.0);
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    let j = |tau: f64| {
        let fired: Vec<bool> = cases.iter().map(|c| fires_before(Some(tau), c)).collect();
        youden(cases, &fired)
    };
    let mut best: Option<(f64, f64)> = None;
    for tau in candidates {
        if let Some(v) = j(tau) {
            if best.is_none_or(|(b, _)| v > b + 1e-12) {
                best = Some((v, tau));
            }
        }
    }
    best.map(|(_, tau)| tau)
}

/// The paired permutation p of J(warning) − J(clock) on `cases`, swapping
/// the two alarms' outcomes case by case, in `tail`.
fn paired_youden_p(cases: &[AlarmCase], tau: f64, tail: Tail, seed: u64) -> Option<(f64, f64)> {
    let topo: Vec<bool> = cases.iter().map(|c| fires_before(c.warning_s, c)).collect();
    let clock: Vec<bool> = cases.iter().map(|c| fires_before(Some(tau), c)).collect();
    let observed = youden(cases, &topo)? - youden(cases, &clock)?;
    let mut rng = SplitMix64::new(seed);
    let draws = crate::study::hypothesis::TEST_DRAWS;
    let mut a = topo.clone();
    let mut b = clock.clone();
    let mut hits = 0;
    for _ in 0..draws {
        for k in 0..cases.len() {
            let swap = rng.next_u64() & 1 == 1;
            (a[k], b[k]) = if swap {
                (clock[k], topo[k])
            } else {
                (topo[k], clock[k])
            };
        }
        let d = youden(cases, &a).unwrap_or(0.0) - youden(cases, &b).unwrap_or(0.0);
        let tol = 1e-12;
        hits += match tail {
            Tail::Greater => d >= observed - tol,
            Tail::Less => d <= observed + tol,
            Tail::Both => d.abs() >= observed.abs() - tol,
        } as usize;
    }
    Some((observed, crate::study::hypothesis::mc_p(hits, draws)))
}

/// Rule 8.
pub(super) fn warning_claim(c: &str, runs: &[&RunFacts]) -> Pending {
    let matched = matched_times(runs);
    let cases: Vec<AlarmCase> = runs
        .iter()
        .filter_map(|r| {
            let (slip, until_s) = if r.face_slip {
                (true, r.formed_s?)
            } else if r.complete {
                (false, *matched.get(&r.position)?)
            } else {
                return None;
            };
            Some(AlarmCase {
                odd: r.seed % 2 == 1,
                slip,
                until_s,
                warning_s: r.warning_s,
            })
        })
        .collect();
    let (hits, slips) = count(&cases, true);
    let (alarms, controls) = count(&cases, false);
    let enough = slips >= MIN_N && controls >= MIN_N;
    let s = seed_of(c, "8");
    let p_a = enough
        .then(|| fisher_greater(hits, slips - hits, alarms, controls - alarms))
        .flatten();
    let odd: Vec<AlarmCase> = cases.iter().copied().filter(|c| c.odd).collect();
    let even: Vec<AlarmCase> = cases.iter().copied().filter(|c| !c.odd).collect();
    let tau = fit_clock(&odd);
    let b = tau.and_then(|t| paired_youden_p(&even, t, Tail::Greater, s));
    let b_rev = tau.and_then(|t| paired_youden_p(&even, t, Tail::Less, s ^ 1));
    let timing: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.face_slip)
        .filter_map(|r| Some((r.warning_s?, r.formed_s?)))
        .collect();
    let (tw, tf): (Vec<f64>, Vec<f64>) = timing.iter().copied().unzip();
    let rho = spearman_p(&tw, &tf, Tail::Greater, s ^ 2);
    let measured = format!(
        "hits {hits}/{slips}, false alarms {alarms}/{controls}; clock at {} (odd seeds): J on even seeds {} against the warning's; ρ(trigger, formation) {}",
        tau.map_or("n/a".into(), |t| format!("{:.1} ms", t * 1e3)),
        b.map_or("n/a".into(), |(d, _)| format!("{d:+.2}")),
        rho.map_or("n/a".into(), |(r, _)| format!("{r:.2}"))
    );
    let gate = |p: Option<f64>| if enough { p } else { None };
    pending(
        c,
        "8",
        "the topology warns before the slip",
        "controls: false alarms in runs without a face slip; a clock fitted on the odd seeds; a permutation of timing",
        Reading {
            measured,
            interval: None,
        },
        vec![
            ("8a hits above false alarms (Fisher)", gate(p_a)),
            ("8b J above the clock's (even seeds)", gate(b.map(|x| x.1))),
            ("8c trigger follows formation", gate(rho.map(|x| x.1))),
            ("8b reversed: the clock's J above", gate(b_rev.map(|x| x.1))),
        ],
        Rule::Warning { enough },
    )
}

fn count(cases: &[AlarmCase], slip: bool) -> (usize, usize) {
    let of: Vec<&AlarmCase> = cases.iter().filter(|c| c.slip == slip).collect();
    (
        of.iter().filter(|c| fires_before(c.warning_s, c)).count(),
        of.len(),
    )
}

//! The v2 rules on synthetic ensembles whose answer is known: slopes with
//! no mechanics (exits drawn by the null itself, a warning that is a
//! clock) must not read "reproduced", and slopes with the effect must.

use super::*;
use crate::geom::rng::SplitMix64;
use crate::study::summary::{Rate, Verdict as V1};

const CREST: [f64; 2] = [-45.0, 90.0];

fn toe() -> [f64; 2] {
    [-45.0 + 90.0 / 55f64.to_radians().tan(), 0.0]
}

/// The plate's crest-side edge at a position (5 mm half width).
fn edge(position: &str) -> [f64; 2] {
    let x = crate::presets::paper::load_position(position).unwrap() * 1e3 + 5.0;
    [x, 90.0]
}

/// A face-slip run at `position` whose exit lies at fraction `u` of the face.
fn slip(seed: u64, position: &str, u: f64, formed_s: f64, warning_s: Option<f64>) -> RunFacts {
    let t = toe();
    let exit = [
        CREST[0] + u * (t[0] - CREST[0]),
        CREST[1] + u * (t[1] - CREST[1]),
    ];
    let g = SlipGeometry {
        edge: edge(position),
        exit,
        kind: ExitKind::Face,
        crest: CREST,
        toe: t,
    };
    RunFacts {
        seed,
        position: position.into(),
        complete: true,
        face_slip: true,
        angle_deg: Some(chord_of(&g)),
        geometry: Some(g),
        exit_depth_d: Some((CREST[1] - exit[1]) / 3.0),
        formed_s: Some(formed_s),
        warning_s,
        h1_grid: vec![10; 101],
        h1_place_d: None,
    }
}

fn control(seed: u64, position: &str, warning_s: Option<f64>) -> RunFacts {
    RunFacts {
        seed,
        position: position.into(),
        complete: true,
        face_slip: false,
        warning_s,
        h1_grid: vec![10; 101],
        ..RunFacts::default()
    }
}

fn summary(condition: &str) -> ConditionSummary {
    ConditionSummary {
        condition: condition.into(),
        runs: 0,
        failed: vec![],
        packings: 0,
        positions: vec![],
        differences: vec![],
        spearman: None,
        e_up_later: None,
        e_down_weaker: None,
        h0_three_levels: Rate::of(0, 0),
        h0_three_levels_loaded: Rate::of(0, 0),
        h1_change: crate::study::summary::MeanStat::of(&[], 1),
        warning_first: Rate::of(0, 0),
        lead_s: crate::study::summary::MeanStat::of(&[], 1),
        no_baseline: 0,
        ks_uniform: None,
        claims: vec![],
    }
}

fn verdict_of<'a>(t: &'a [ClaimV2], id: &str) -> &'a ClaimV2 {
    t.iter()
        .find(|c| c.id == id)
        .unwrap_or_else(|| panic!("no claim {id}"))
}

#[test]
fn the_rules_by_hand() {
    let eq = |matched, contradicted| Rule::Equivalence {
        enough: true,
        matched,
        contradicted,
    };
    assert_eq!(eq(true, false).decide(&[Some(0.01)]), Verdict::Reproduced);
    assert_eq!(eq(true, false).decide(&[Some(0.2)]), Verdict::SetByGeometry);
    assert_eq!(eq(true, false).decide(&[None]), Verdict::SetByGeometry);
    assert_eq!(eq(false, true).decide(&[Some(0.01)]), Verdict::Contradicted);
    assert_eq!(eq(false, false).decide(&[Some(0.01)]), Verdict::NotResolved);
    let few = Rule::Equivalence {
        enough: false,
        matched: true,
        contradicted: true,
    };
    assert_eq!(few.decide(&[]), Verdict::NotResolved);
    let w = Rule::Warning { enough: true };
    let ps = |v: [f64; 4]| v.map(Some);
    assert_eq!(w.decide(&ps([0.01, 0.01, 0.01, 1.0])), Verdict::Reproduced);
    assert_eq!(w.decide(&ps([0.01, 0.2, 0.01, 1.0])), Verdict::NotResolved);
    assert_eq!(
        w.decide(&ps([0.01, 0.9, 0.01, 0.01])),
        Verdict::Contradicted
    );
    assert_eq!(
        w.decide(&[Some(0.01), None, Some(0.01), None]),
        Verdict::NotResolved
    );
    let d = |sup, against| Rule::Directed {
        enough: true,
        ci_supports: sup,
        ci_against: against,
    };
    assert_eq!(d(true, false).decide(&[Some(0.04)]), Verdict::Reproduced);
    assert_eq!(d(true, false).decide(&[Some(0.06)]), Verdict::NotResolved);
    assert_eq!(d(false, true).decide(&[Some(0.9)]), Verdict::Contradicted);
    let _ = V1::Reproduced; // v1's verdicts stay their own type
}

/// 15 packings with no mechanics: every exit uniform on the face, the same
/// at every position; a warning at a fixed 7.4 ms in every run.
fn geometry_only() -> Vec<RunFacts> {
    let mut rng = SplitMix64::new(9);
    let mut runs = vec![];
    for seed in 1..=15u64 {
        for p in ["A", "B", "C", "D"] {
            if p == "D" && seed.is_multiple_of(3) {
                runs.push(control(seed, p, Some(7.4e-3)));
            } else {
                let formed = 0.01 + 0.3 * rng.uniform();
                runs.push(slip(seed, p, rng.uniform(), formed, Some(7.4e-3)));
            }
        }
    }
    runs
}

#[test]
fn a_slope_with_no_mechanics_reproduces_nothing() {
    let s = summary("null");
    let t = table(&[(&s, geometry_only())]);
    for c in &t {
        assert_ne!(c.verdict, Verdict::Reproduced, "{c:?}");
    }
    // The fall from A to C is all geometry: its mechanical part is noise.
    let fall = verdict_of(&t, "3a");
    assert!(fall.tests[0].p.unwrap() > 0.01, "{fall:?}");
    // The clock-like warning does not beat a clock.
    let w = verdict_of(&t, "8");
    assert_ne!(w.verdict, Verdict::Reproduced);
    // Every p is adjusted, and never below its raw value.
    for c in &t {
        for p in &c.tests {
            assert_eq!(p.p.is_some(), p.p_holm.is_some(), "{c:?}");
            if let (Some(raw), Some(adj)) = (p.p, p.p_holm) {
                assert!(adj >= raw && adj <= 1.0, "{c:?}");
            }
        }
    }
}

#[test]
fn a_slope_whose_slip_leaves_deeper_as_the_plate_moves_back_shows_it() {
    let mut rng = SplitMix64::new(4);
    let mut runs = vec![];
    for seed in 1..=15 {
        let jitter = 0.05 * rng.signed();
        for (p, u) in [("A", 0.2), ("B", 0.5), ("C", 0.8)] {
            runs.push(slip(seed, p, u + jitter, 0.05, None));
        }
    }
    let s = summary("deeper");
    let t = table(&[(&s, runs)]);
    assert_eq!(verdict_of(&t, "3b").verdict, Verdict::Reproduced);
    // The chord's fall is not geometry's alone: the deeper exit at C
    // steepens C's chord, so the mechanical part is negative and resolved.
    let fall = verdict_of(&t, "3a");
    assert!(fall.tests[0].p.unwrap() < 0.01, "{fall:?}");
}

#[test]
fn a_warning_that_knows_the_slip_beats_its_controls() {
    let mut rng = SplitMix64::new(11);
    let mut runs = vec![];
    for seed in 1..=16u64 {
        for (k, p) in ["A", "B", "C"].into_iter().enumerate() {
            if (seed + k as u64).is_multiple_of(4) {
                // controls: no warning at all
                runs.push(control(seed, p, None));
            } else {
                let formed = 0.02 + 0.3 * rng.uniform();
                runs.push(slip(seed, p, 0.5, formed, Some(formed - 5e-3)));
            }
        }
    }
    let s = summary("warned");
    let t = table(&[(&s, runs)]);
    let w = verdict_of(&t, "8");
    assert_eq!(w.verdict, Verdict::Reproduced, "{w:?}");
}

#[test]
fn a_clock_is_fitted_where_it_best_splits_slips_from_controls() {
    let case = |odd, slip, until_s| AlarmCase {
        odd,
        slip,
        until_s,
        warning_s: None,
    };
    // Slips form late (0.2, 0.3), controls end early (0.05): a clock at
    // 0.05 fires in no control and before both slips.
    let cases = [
        case(true, true, 0.2),
        case(true, true, 0.3),
        case(true, false, 0.05),
    ];
    assert_eq!(fit_clock(&cases), Some(0.05));
}

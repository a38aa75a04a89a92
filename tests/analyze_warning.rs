//! The early-warning rule on synthetic indicator series with a known onset
//! (it must fire at the onset, by the right indicator) and without one (it
//! must stay quiet), including a region that loses nodes as it loosens.
use slope::analysis::baseline::FailureOnset;
use slope::analysis::indicators::{DimStats, Indicators};
use slope::analysis::warning::{evaluate, WarningRule};
use slope::geom::rng::SplitMix64;

const FRAMES: usize = 100;
const DT: f64 = 0.01;
/// The slope starts to fail at 0.2 s: 20 baseline frames.
const BASELINE_END: f64 = 0.195;

/// Roughly normal noise with unit standard deviation (sum of three uniforms).
fn noise(rng: &mut SplitMix64) -> f64 {
    rng.signed() + rng.signed() + rng.signed()
}

/// One frame: H0 mean and spread of the deaths, H1 bars above 1.5.
fn frame(k: usize, nodes: usize, h0_mean: f64, h0_sd: f64, h1_big: usize) -> Indicators {
    Indicators {
        time: k as f64 * DT,
        step: k as u64,
        nodes,
        edges: 2 * nodes,
        dims: vec![
            DimStats {
                bars: nodes,
                mean_death: h0_mean,
                sd_death: h0_sd,
                // sums over bars follow the node count, not the gaps
                total_persistence: h0_mean * nodes as f64,
                ..Default::default()
            },
            DimStats {
                death_gt_cut: h1_big,
                length_gt_cut: 0,
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

/// A quiet slope: gaps of ~0.98 d with 0.003 d of frame-to-frame noise, a
/// spread of ~0.05 d, 0–2 large pores, 450 ± 50 nodes.
fn quiet(rng: &mut SplitMix64) -> (usize, f64, f64, usize) {
    let nodes = (450.0 + 50.0 * rng.signed()) as usize;
    (
        nodes,
        0.98 + 0.003 * noise(rng),
        0.05 + 0.002 * noise(rng),
        (rng.next_u64() % 3) as usize,
    )
}

fn series(seed: u64, onset: impl Fn(usize, &mut (usize, f64, f64, usize))) -> Vec<Indicators> {
    let mut rng = SplitMix64::new(seed);
    (0..FRAMES)
        .map(|k| {
            let mut v = quiet(&mut rng);
            onset(k, &mut v);
            frame(k, v.0, v.1, v.2, v.3)
        })
        .collect()
}

#[test]
fn no_onset_no_trigger() {
    for seed in 0..200 {
        let s = series(seed, |_, _| {});
        let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(BASELINE_END));
        assert!(w.note.is_none(), "{:?}", w.note);
        assert_eq!(w.trigger_time, None, "seed {seed}: {}", w.line());
    }
}

#[test]
fn h0_bars_lengthening_fire_at_the_onset_even_as_nodes_leave() {
    // from frame 60 the gaps open by 0.01 d per frame and grains drop out of
    // the network (so H0 total persistence falls while the bars lengthen)
    for seed in 0..50 {
        let s = series(seed, |k, v| {
            if k >= 60 {
                v.1 += 0.01 * (k - 59) as f64;
                v.0 = v.0.saturating_sub(5 * (k - 59));
            }
        });
        let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(BASELINE_END));
        let t = w
            .trigger_time
            .unwrap_or_else(|| panic!("seed {seed}: {}", w.line()));
        // level ≈ median + 3 × 0.01 d: crossed on the 3rd–5th frame of the ramp
        assert!(
            (62.0 * DT - 1e-9..=65.0 * DT + 1e-9).contains(&t),
            "seed {seed}: {}",
            w.line()
        );
        assert_eq!(w.fired, vec!["h0_mean_death".to_string()], "seed {seed}");
        assert!(s[99].dims[0].total_persistence < s[50].dims[0].total_persistence);
    }
}

#[test]
fn h0_bars_spreading_fire_at_the_step() {
    for seed in 0..50 {
        let s = series(seed, |k, v| {
            if k >= 50 {
                v.2 += 0.06;
            }
        });
        let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(BASELINE_END));
        assert_eq!(w.trigger_time, Some(50.0 * DT), "seed {seed}: {}", w.line());
        assert_eq!(w.fired, vec!["h0_sd_death".to_string()]);
    }
}

#[test]
fn large_h1_pores_appearing_fire_when_they_appear() {
    for seed in 0..50 {
        let s = series(seed, |k, v| {
            if k >= 70 {
                v.3 = 6 + k % 3;
            }
        });
        let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(BASELINE_END));
        assert_eq!(w.trigger_time, Some(70.0 * DT), "seed {seed}: {}", w.line());
        assert_eq!(w.fired, vec!["h1_death_gt_1.5".to_string()]);
    }
}

#[test]
fn a_single_frame_excursion_does_not_fire() {
    // persist = 3: one or two frames above the level are not a trend
    let s = series(1, |k, v| {
        if k == 40 || k == 70 || k == 71 {
            v.1 += 0.2;
            v.3 = 20;
        }
    });
    let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(BASELINE_END));
    assert_eq!(w.trigger_time, None, "{}", w.line());
}

#[test]
fn too_short_a_window_is_not_evaluated() {
    let s = series(1, |_, _| {});
    let w = evaluate(&s[..7], &WarningRule::default(), &FailureOnset::at(0.05));
    assert!(w.trigger_time.is_none());
    assert!(
        w.note.as_deref().unwrap_or("").contains("longer window"),
        "{:?}",
        w.note
    );
}

#[test]
fn a_failure_before_five_frames_leaves_no_baseline() {
    // the onset of H1 pores at frame 70 would fire, but the slope started to
    // fail at 0.04 s: 4 frames of baseline are no baseline, and no lead
    let s = series(1, |k, v| {
        if k >= 70 {
            v.3 = 8;
        }
    });
    let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(0.035));
    assert_eq!(
        (w.trigger_time, w.baseline_frames),
        (None, 4),
        "{}",
        w.line()
    );
    assert!(
        w.note.as_deref().unwrap_or("").starts_with("no baseline"),
        "{:?}",
        w.note
    );
    // 5 frames are enough
    let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(0.045));
    assert_eq!(
        (w.trigger_time, w.baseline_frames),
        (Some(70.0 * DT), 5),
        "{}",
        w.line()
    );
}

#[test]
fn the_baseline_ends_where_the_failure_starts() {
    // a step at frame 30 inside a fraction-of-frames baseline would be hidden
    // in it; with the failure starting at 0.3 s it is caught
    let s = series(2, |k, v| {
        if k >= 30 {
            v.3 = 9;
        }
    });
    let w = evaluate(&s, &WarningRule::default(), &FailureOnset::at(0.295));
    assert_eq!(w.trigger_time, Some(30.0 * DT), "{}", w.line());
    assert_eq!(w.baseline_frames, 30);
}

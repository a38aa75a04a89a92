//! `slope-topo kinematics`: slip detection on synthetic fields with a known
//! angle and without slip, and the subcommand on a small recorded log,
//! including bad input.
use slope::cli::kinematics::{run, KinematicsArgs};
use slope::config::raw::*;
use slope::config::Scene;
use slope::geom::rng::SplitMix64;
use slope::kinematics::bonds::{BrokenBond, Mode};
use slope::kinematics::slip::{detect, formation_time, onset, Slip, SlipInput, SlipOptions};
use slope::kinematics::KinematicsError;
use slope::record::{McapOptions, McapSink, Sink, Topic, TopicSet};
use slope::runs::record::{record, RecordPlan};
use slope::sim::{World, WorldOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

mod common;

const R: f64 = 1.5e-3;

/// A hexagonal packing of d = 3 mm grains, `cols` × `rows`, from (x0, R).
fn lattice(x0: f64, cols: usize, rows: usize) -> Vec<[f64; 2]> {
    let (dx, dy) = (2.0 * R, 2.0 * R * 0.75f64.sqrt());
    let mut p = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let shift = if r % 2 == 1 { R } else { 0.0 };
            p.push([x0 + c as f64 * dx + shift, R + r as f64 * dy]);
        }
    }
    p
}

fn bond(i: usize, j: usize, p: &[[f64; 2]], t: f64, mode: Mode) -> BrokenBond {
    BrokenBond {
        time: t,
        step: 0,
        i: i as u32,
        j: j as u32,
        x: 0.5 * (p[i][0] + p[j][0]),
        y: 0.5 * (p[i][1] + p[j][1]),
        mode,
        tensile_stress: 0.0,
        shear_stress: 0.0,
    }
}

/// A block above a plane through (0, 30 mm) at `angle` (dipping toward +x)
/// slides `slide` m down the plane; the grains get ±0.1 mm noise. Bonds
/// between touching grains across the plane break (at times in (0, 1) s,
/// earlier further up), plus `outliers` random breaks anywhere.
struct Sliding {
    reference: Vec<[f64; 2]>,
    current: Vec<[f64; 2]>,
    radius: Vec<f64>,
    bonds: Vec<BrokenBond>,
}

fn sliding_block(
    angle_deg: f64,
    slide: f64,
    outliers: usize,
    with_bonds: bool,
    seed: u64,
) -> Sliding {
    let reference = lattice(-0.06, 40, 26);
    let (s, c) = angle_deg.to_radians().sin_cos();
    let above = |p: &[f64; 2]| p[1] - 0.030 > -(s / c) * p[0];
    let mut rng = SplitMix64::new(seed);
    let current: Vec<[f64; 2]> = reference
        .iter()
        .map(|p| {
            let (ux, uy) = if above(p) {
                (slide * c, -slide * s)
            } else {
                (0.0, 0.0)
            };
            [
                p[0] + ux + 1e-4 * rng.signed(),
                p[1] + uy + 1e-4 * rng.signed(),
            ]
        })
        .collect();
    let mut bonds = Vec::new();
    let n = reference.len();
    for i in 0..n {
        for j in i + 1..n {
            let d = (reference[i][0] - reference[j][0]).hypot(reference[i][1] - reference[j][1]);
            if with_bonds && d < 2.1 * R && above(&reference[i]) != above(&reference[j]) {
                let t = 0.3 + 0.5 * (reference[i][0] + 0.06) / 0.12 + 0.01 * rng.uniform();
                let mode = if rng.uniform() < 0.7 {
                    Mode::Shear
                } else {
                    Mode::Tension
                };
                bonds.push(bond(i, j, &reference, t, mode));
            }
        }
    }
    for _ in 0..outliers {
        let i = (rng.next_u64() % n as u64) as usize;
        let j = (i + 1).min(n - 1);
        bonds.push(bond(i, j, &reference, rng.uniform(), Mode::Tension));
    }
    bonds.sort_by(|a, b| a.time.total_cmp(&b.time));
    Sliding {
        radius: vec![R; n],
        reference,
        current,
        bonds,
    }
}

fn input(s: &Sliding, footprint: Option<(f64, f64)>) -> SlipInput<'_> {
    SlipInput {
        reference: &s.reference,
        current: &s.current,
        radius: &s.radius,
        bonds: &s.bonds,
        footprint,
    }
}

/// Within 3° (one grain over the ~25 grain long surface is about 2°).
const TOL_DEG: f64 = 3.0;

#[test]
fn a_block_sliding_on_a_40_degree_plane_gives_40_degrees() {
    for (seed, outliers) in [(1, 0), (2, 30), (3, 60)] {
        let s = sliding_block(40.0, 3e-3, outliers, true, seed);
        let slip = detect(&input(&s, Some((-0.050, -0.040))), &SlipOptions::default());
        let Slip::Surface(sf) = slip else {
            panic!("no surface found: {slip:?}")
        };
        eprintln!(
            "seed {seed}: {:.2} ± {:.2}°, {} bonds, {} pairs",
            sf.angle_deg, sf.angle_uncertainty_deg, sf.n_broken_bonds_used, sf.n_pairs_used
        );
        assert!(
            (sf.angle_deg - 40.0).abs() < TOL_DEG,
            "seed {seed}: {} ± {}",
            sf.angle_deg,
            sf.angle_uncertainty_deg
        );
        assert!(
            sf.angle_uncertainty_deg < 3.0,
            "{}",
            sf.angle_uncertainty_deg
        );
        assert_eq!(sf.dips_toward, "+x");
        assert!(sf.n_broken_bonds_used >= 20, "{}", sf.n_broken_bonds_used);
        assert!((sf.jump_m - 3e-3).abs() < 0.5e-3, "jump {}", sf.jump_m);
    }
}

#[test]
fn other_angles_and_a_surface_without_bonds() {
    for angle in [25.0, 60.0] {
        let s = sliding_block(angle, 3e-3, 20, true, 4);
        let Slip::Surface(sf) = detect(&input(&s, None), &SlipOptions::default()) else {
            panic!("no surface at {angle}°")
        };
        assert!(
            (sf.angle_deg - angle).abs() < TOL_DEG,
            "{angle}: {}",
            sf.angle_deg
        );
    }
    // unbonded: the surface is found from the displacement field alone
    let s = sliding_block(40.0, 3e-3, 0, false, 5);
    let Slip::Surface(sf) = detect(&input(&s, None), &SlipOptions::default()) else {
        panic!("no surface from displacements")
    };
    assert!((sf.angle_deg - 40.0).abs() < TOL_DEG, "{}", sf.angle_deg);
    assert_eq!(sf.n_broken_bonds_used, 0);
}

#[test]
fn formation_time_is_when_the_surface_is_supported() {
    let s = sliding_block(40.0, 3e-3, 10, true, 6);
    let inp = input(&s, None);
    let o = SlipOptions::default();
    let Slip::Surface(sf) = detect(&inp, &o) else {
        panic!()
    };
    // the block starts to slide at 0.5 s; bonds break from 0.3 s on
    let frames: Vec<(f64, Vec<[f64; 2]>)> = (0..=10)
        .map(|k| {
            let t = k as f64 * 0.1;
            let f = ((t - 0.5) / 0.5).clamp(0.0, 1.0);
            (
                t,
                s.reference
                    .iter()
                    .zip(&s.current)
                    .map(|(r, c)| [r[0] + f * (c[0] - r[0]), r[1] + f * (c[1] - r[1])])
                    .collect(),
            )
        })
        .collect();
    let fr: Vec<(f64, &[[f64; 2]])> = frames.iter().map(|(t, p)| (*t, p.as_slice())).collect();
    let t = formation_time(&sf, &inp, &fr, &o).unwrap();
    // jump ≥ 0.5 d = 1.5 mm needs half of the 3 mm slide: t = 0.75 s → the 0.8 s frame
    assert!((t - 0.8).abs() < 1e-9, "{t}");
}

/// A steep surface fails first and a flatter, longer one later takes over:
/// the onset reports the first (angle and time), the last frame the second.
#[test]
fn onset_is_the_first_surface_and_the_last_frame_the_later_one() {
    let reference = lattice(-0.06, 40, 26);
    let n = reference.len();
    // (angle, point on the plane, slide, sliding from t0 to t1, bonds break in [t0, t0 + 0.1])
    let stages = [
        (60.0f64, [0.0, 0.045], 2e-3, 0.1, 0.3),
        (25.0f64, [0.0, 0.030], 4e-3, 0.5, 0.9),
    ];
    let above = |st: &(f64, [f64; 2], f64, f64, f64), p: &[f64; 2]| {
        let (s, c) = st.0.to_radians().sin_cos();
        p[1] - st.1[1] > -(s / c) * (p[0] - st.1[0])
    };
    let mut rng = SplitMix64::new(11);
    let mut bonds = Vec::new();
    for st in &stages {
        for i in 0..n {
            for j in i + 1..n {
                let d =
                    (reference[i][0] - reference[j][0]).hypot(reference[i][1] - reference[j][1]);
                if d < 2.1 * R && above(st, &reference[i]) != above(st, &reference[j]) {
                    let t = st.3 + 0.1 * rng.uniform();
                    bonds.push(bond(i, j, &reference, t, Mode::Shear));
                }
            }
        }
    }
    bonds.sort_by(|a, b| a.time.total_cmp(&b.time));
    let noise: Vec<[f64; 2]> = (0..n)
        .map(|_| [1e-4 * rng.signed(), 1e-4 * rng.signed()])
        .collect();
    let frames: Vec<(f64, Vec<[f64; 2]>)> = (0..=100)
        .map(|k| {
            let t = k as f64 * 0.01;
            let pos = reference
                .iter()
                .zip(&noise)
                .map(|(p, e)| {
                    let mut q = [p[0] + e[0], p[1] + e[1]];
                    for st in &stages {
                        if above(st, p) {
                            let f = ((t - st.3) / (st.4 - st.3)).clamp(0.0, 1.0);
                            let (s, c) = st.0.to_radians().sin_cos();
                            q[0] += f * st.2 * c;
                            q[1] -= f * st.2 * s;
                        }
                    }
                    q
                })
                .collect();
            (t, pos)
        })
        .collect();
    let fr: Vec<(f64, &[[f64; 2]])> = frames.iter().map(|(t, p)| (*t, p.as_slice())).collect();
    let radius = vec![R; n];
    let inp = SlipInput {
        reference: &frames[0].1,
        current: &frames[100].1,
        radius: &radius,
        bonds: &bonds,
        footprint: None,
    };
    let o = SlipOptions::default();
    let Slip::Surface(last) = detect(&inp, &o) else {
        panic!("no surface at the last frame")
    };
    assert!(
        (last.angle_deg - 25.0).abs() < TOL_DEG,
        "last frame: {}",
        last.angle_deg
    );
    for stride in [1, 10, 30] {
        let first = onset(&inp, &fr, stride, &o).expect("an onset");
        assert!(
            (first.angle_deg - 60.0).abs() < TOL_DEG,
            "onset: {}",
            first.angle_deg
        );
        // the 2 mm slide reaches 0.5 d = 1.5 mm at 3/4 of 0.1..0.3 s: the 0.25 s frame
        let t = first.formed_at_s.unwrap();
        assert!((t - 0.25).abs() < 0.015, "stride {stride}: onset at {t}");
    }
    // nothing moves: no onset
    let still: Vec<(f64, &[[f64; 2]])> = fr.iter().map(|(t, _)| (*t, fr[0].1)).collect();
    let no_bonds = SlipInput { bonds: &[], ..inp };
    assert!(onset(&no_bonds, &still, 10, &o).is_none());
}

#[test]
fn compression_under_a_plate_is_no_slip_surface() {
    let reference = lattice(-0.06, 40, 26);
    let n = reference.len();
    let h = reference.iter().map(|p| p[1]).fold(0.0, f64::max);
    let (half, u) = (0.005, 6e-3);
    let mut rng = SplitMix64::new(9);
    // uniform vertical strain in the column under the plate (and one grain beside it)
    let current: Vec<[f64; 2]> = reference
        .iter()
        .map(|p| {
            let uy = if p[0].abs() <= half + 2.0 * R {
                -u * p[1] / h
            } else {
                0.0
            };
            [p[0] + 1e-4 * rng.signed(), p[1] + uy + 1e-4 * rng.signed()]
        })
        .collect();
    // bonds break in the column under the plate
    let mut bonds = Vec::new();
    for i in 0..n {
        for j in i + 1..n {
            let d = (reference[i][0] - reference[j][0]).hypot(reference[i][1] - reference[j][1]);
            let mid = [
                0.5 * (reference[i][0] + reference[j][0]),
                0.5 * (reference[i][1] + reference[j][1]),
            ];
            if d < 2.1 * R
                && mid[0].abs() <= half + 2.0 * R
                && mid[1] > h - 0.03
                && rng.uniform() < 0.3
            {
                bonds.push(bond(i, j, &reference, rng.uniform(), Mode::Tension));
            }
        }
    }
    bonds.sort_by(|a, b| a.time.total_cmp(&b.time));
    assert!(bonds.len() > 40);
    let radius = vec![R; n];
    let inp = SlipInput {
        reference: &reference,
        current: &current,
        radius: &radius,
        bonds: &bonds,
        footprint: Some((-half, half)),
    };
    match detect(&inp, &SlipOptions::default()) {
        Slip::None { reason } => {
            eprintln!("no-slip reason: {reason}");
            assert!(reason.contains("fails"), "{reason}")
        }
        Slip::Surface(s) => panic!("found a surface under a plate: {s:?}"),
    }
    // nothing moved, nothing broke
    let inp = SlipInput {
        current: &reference,
        bonds: &[],
        ..inp
    };
    let Slip::None { reason } = detect(&inp, &SlipOptions::default()) else {
        panic!()
    };
    assert!(reason.contains("only 0 broken bonds"), "{reason}");
}

// --- the subcommand on a recorded log ---

fn scene(monitor: bool) -> Scene {
    let mut raw = common::pile_under_plate();
    let top = common::PILE_TOP;
    if monitor {
        raw.monitors = vec![RawMonitor {
            name: "E".into(),
            position: [0.015, top - 0.004],
            radius: 0.006,
        }];
    }
    Scene::resolve(raw).unwrap()
}

fn record_log(dir: &Path, name: &str, topics: TopicSet, monitor: bool) -> PathBuf {
    let path = dir.join(name);
    let mut w = World::new(scene(monitor), WorldOptions::default()).unwrap();
    let mut sink = McapSink::create(
        &path,
        McapOptions {
            topics,
            ..McapOptions::default()
        },
    )
    .unwrap();
    let plan = RecordPlan {
        end_time: 2000.0 * w.dt(),
        frame_interval: 200.0 * w.dt(),
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    record(
        &mut w,
        &mut sink as &mut dyn Sink,
        &plan,
        &AtomicBool::new(false),
    )
    .unwrap();
    path
}

fn args(log: &Path, out: &Path, times: Vec<f64>) -> KinematicsArgs {
    KinematicsArgs {
        log: log.to_path_buf(),
        times,
        out: out.to_path_buf(),
        monitor: None,
        smooth: None,
        quiet: true,
    }
}

#[test]
fn the_subcommand_on_a_recorded_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = record_log(dir.path(), "run.mcap", TopicSet::all(), true);
    let out = dir.path().join("out");
    let l = slope::replay::Log::open(&log).unwrap();
    let times: Vec<f64> = l
        .frame_times(Topic::Particles)
        .unwrap()
        .into_iter()
        .map(slope::record::ns_to_time)
        .collect();
    let (t_mid, t_end) = (times[times.len() / 2], *times.last().unwrap());
    let rep = run(&args(&log, &out, vec![t_mid, t_end, 5.0])).unwrap();
    let j = &rep.json;
    assert_eq!(j["frames"].as_u64().unwrap() as usize, times.len());
    assert_eq!(j["times"]["skipped_s"][0].as_f64(), Some(5.0));
    assert_eq!(j["times"]["used"].as_array().unwrap().len(), 2);
    // E's disc and its tagged grains both read; the mechanism classifies the last frame.
    assert!(
        j["monitor"]["disc"]["mean_count"].as_f64().unwrap() > 3.0,
        "{}",
        j["monitor"]
    );
    assert!(j["monitor"]["tagged"]["grains"].as_u64().unwrap() >= 5);
    assert!(j["monitor"]["tagged"]["peaks"]["upward_peak"]["time_s"].is_f64());
    assert!(
        j["mechanism"]["final"]["class"].is_string(),
        "{}",
        j["mechanism"]
    );
    // the developed instant: the first frame with the plate 10 mm down, else
    // the last frame, flagged
    let m = &j["mechanism"];
    assert_eq!(m["developed_push_m"].as_f64(), Some(0.010));
    let dv = &m["developed"];
    let push = dv["push_m"].as_f64().unwrap();
    assert_eq!(dv["reached"].as_bool(), Some(push >= 0.010), "{dv}");
    if push < 0.010 {
        let t = dv["time_s"].as_f64().unwrap();
        assert!(
            (t - t_end).abs() < 1e-6,
            "developed at {t} s, last frame {t_end} s"
        );
    }
    assert!(dv["mechanism"]["class"].is_string());
    // the plate edge is where every chord starts, on the top layer's centres
    let edge = &m["final"]["edge"];
    assert!(edge[0].is_f64() && edge[1].is_f64(), "{edge}");
    for f in [
        "kinematics.json",
        "mechanism_final.svg",
        "mechanism_developed.svg",
        "monitor_E.csv",
        "monitor_E.svg",
        "plate.csv",
        "plate_force.svg",
        "bonds_broken.csv",
        "bonds_broken_time.svg",
        "bonds_broken_map.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing; wrote {:?}", rep.files);
    }
    let svgs = rep
        .files
        .iter()
        .filter(|f| f.starts_with("velocity_") || f.starts_with("speed_"))
        .count();
    assert_eq!(svgs, 4);
    // the monitor recomputed from the particles agrees with the simulator's /dem/stats
    // (the disc's mean; both empty where the disc holds no grain)
    let csv = std::fs::read_to_string(out.join("monitor_E.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (disc, stats) = (col("disc_vy_m_s"), col("stats_vy_m_s"));
    let mut compared = 0;
    for line in csv.lines().skip(1) {
        let v: Vec<&str> = line.split(',').collect();
        assert_eq!(v[disc].is_empty(), v[stats].is_empty(), "{line}");
        if v[disc].is_empty() {
            continue;
        }
        let (mine, sim): (f64, f64) = (v[disc].parse().unwrap(), v[stats].parse().unwrap());
        assert!((mine - sim).abs() <= 1e-6 * (1.0 + sim.abs()), "{line}");
        compared += 1;
    }
    assert!(compared >= 2, "{compared} frames compared");
    // default times: 4 evenly spaced
    let rep = run(&args(&log, &dir.path().join("out2"), vec![])).unwrap();
    assert_eq!(rep.json["times"]["used"].as_array().unwrap().len(), 4);
}

#[test]
fn bad_input_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let log = record_log(dir.path(), "run.mcap", TopicSet::all(), true);
    let out = dir.path().join("out");
    let e = run(&KinematicsArgs {
        monitor: Some("F".into()),
        ..args(&log, &out, vec![])
    })
    .unwrap_err();
    assert!(matches!(e, KinematicsError::UnknownMonitor { .. }), "{e}");
    assert!(
        e.to_string().contains("`F`") && e.to_string().contains("defines: E"),
        "{e}"
    );
    // every time outside the log: all reported as skipped, the rest still written
    let rep = run(&args(&log, &out, vec![-1.0, 7.0])).unwrap();
    assert_eq!(rep.json["times"]["skipped_s"].as_array().unwrap().len(), 2);
    assert!(out.join("kinematics.json").is_file());
    // a log without particle frames
    let no_particles = record_log(
        dir.path(),
        "np.mcap",
        TopicSet::all().without(Topic::Particles),
        true,
    );
    let e = run(&args(&no_particles, &out, vec![])).unwrap_err();
    assert!(e.to_string().contains("/dem/particles"), "{e}");
    // a scene without monitors: no monitor outputs, no error
    let plain = record_log(dir.path(), "plain.mcap", TopicSet::all(), false);
    let rep = run(&args(&plain, &dir.path().join("plain"), vec![])).unwrap();
    assert!(rep.json["monitor"].is_null());
    assert!(!rep.files.iter().any(|f| f.starts_with("monitor_")));
}

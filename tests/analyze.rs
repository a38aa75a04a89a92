//! `slope-topo analyze`: the network rule, the force filtration, indicators,
//! exact diagram distances, bad input, and the binary as a user runs it (the
//! figures it writes and its messages for bad input).
use slope::analysis::distance::{bottleneck, wasserstein1};
use slope::analysis::filtration::{self, Filtration, FiltrationOptions};
use slope::analysis::indicators::{dim_stats, Grid};
use slope::analysis::network::{self, ForceThreshold, Links, Network, NetworkOptions, NodeRule};
use slope::analysis::region::Region;
use slope::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use slope::geom::rng::SplitMix64;
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{pb, McapOptions, McapSink, Topic, TopicSet};
use slope::replay::Frame;
use slope::topo::Bar;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn region(x0: f64, x1: f64, y0: f64, y1: f64) -> Region {
    Region {
        name: "box".into(),
        x_min: x0,
        x_max: x1,
        y_min: y0,
        y_max: y1,
    }
}

/// Five particles on a line at x = 0, 1, 2, 3, 4 (m), region x ≤ 2.5.
fn hand_frame() -> Frame {
    let particles = pb::ParticleFrame {
        x: vec![0.0, 1.0, 2.0, 3.0, 4.0],
        y: vec![0.0; 5],
        ..Default::default()
    };
    let pp = pb::PartnerKind::Particle as i32;
    let contacts = pb::ContactFrame {
        i: vec![0, 1, 2, 3, 0],
        j: vec![1, 2, 3, 4, 0],
        // 0-1 compressive, 1-2 tensile (not a link), 2-3 compressive (3 is outside),
        // 3-4 outside, and a wall contact of 0
        force_n: vec![2.0, -1.0, 4.0, 5.0, 9.0],
        force_t: vec![0.0; 5],
        overlap: vec![0.0; 5],
        kind: vec![pp, pp, pp, pp, pb::PartnerKind::Wall as i32],
        ..Default::default()
    };
    let bonds = pb::BondFrame {
        i: vec![1],
        j: vec![2],
        force_n: vec![-3.0],
        force_t: vec![0.0],
        moment: vec![0.0],
        ..Default::default()
    };
    Frame {
        step: 1,
        time: 0.1,
        particles,
        contacts: Some(contacts),
        bonds: Some(bonds),
        plate: None,
        stats: None,
    }
}

#[test]
fn node_rule_on_a_hand_made_frame() {
    let f = hand_frame();
    let radius = vec![0.5; 5];
    let opts = |links, threshold| NetworkOptions {
        region: region(-1.0, 2.5, -1.0, 1.0),
        links,
        threshold,
        nodes: NodeRule::Loaded,
        members: None,
    };
    // contacts: links 0-1 (2 N) and 2-3 (4 N; 3 outside). Nodes 0, 1, 2; edge 0-1 only.
    let n = network::build(&f, &radius, &opts(Links::Contacts, ForceThreshold::None));
    assert_eq!(n.ids, vec![0, 1, 2]);
    assert_eq!(n.edges, vec![(0, 1, 2.0)]);
    assert_eq!(n.strongest, vec![2.0, 2.0, 4.0]);
    assert!((n.mean_diameter() - 1.0).abs() < 1e-12);
    // bonds: |−3| on 1-2
    let n = network::build(&f, &radius, &opts(Links::Bonds, ForceThreshold::None));
    assert_eq!(n.ids, vec![1, 2]);
    assert_eq!(n.edges, vec![(0, 1, 3.0)]);
    // both
    let n = network::build(&f, &radius, &opts(Links::Both, ForceThreshold::None));
    assert_eq!(n.ids, vec![0, 1, 2]);
    assert_eq!(n.edges, vec![(0, 1, 2.0), (1, 2, 3.0)]);
    // mean over the candidates {2, 4} is 3: only 2-3 survives; node 2 alone, no edge
    let n = network::build(&f, &radius, &opts(Links::Contacts, ForceThreshold::Mean));
    assert_eq!(n.cut, 3.0);
    assert_eq!(n.ids, vec![2]);
    assert!(n.edges.is_empty());
    let n = network::build(
        &f,
        &radius,
        &opts(Links::Contacts, ForceThreshold::Value(10.0)),
    );
    assert!(n.is_empty());
}

#[test]
fn force_filtration_on_a_known_graph() {
    // a 4-cycle with forces 4, 2, 1, 1 (mean 2): values −2, −1, −0.5, −0.5
    let net = Network {
        ids: vec![0, 1, 2, 3],
        pos: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]],
        radius: vec![0.5; 4],
        strongest: vec![4.0, 4.0, 2.0, 1.0],
        edges: vec![(0, 1, 4.0), (1, 2, 2.0), (2, 3, 1.0), (0, 3, 1.0)],
        cut: 0.0,
        region_particles: 4,
    };
    let g = filtration::force_graph(&net);
    assert_eq!(g.vertex_birth, vec![-2.0, -2.0, -1.0, -0.5]);
    let o = FiltrationOptions {
        kind: Filtration::Force,
        max_dim: 1,
        threshold: 3.0,
    };
    let b = filtration::barcode(&net, &o).unwrap();
    assert_eq!(b.dims[0], vec![Bar::new(-2.0, f64::INFINITY)]);
    // the loop closes when the last (weakest) links enter and is never filled
    assert_eq!(b.dims[1], vec![Bar::new(-0.5, f64::INFINITY)]);
    // a chord 0-2 of force 3 fills it: two triangles, no H1
    let mut net2 = net.clone();
    net2.edges.push((0, 2, 3.0));
    net2.strongest = vec![4.0, 4.0, 3.0, 1.0];
    let b = filtration::barcode(&net2, &o).unwrap();
    assert!(b.dims[1].is_empty());
    // Rips of the unit square (mean diameter 1): H0 three [0,1), H1 [1, √2)
    let b = filtration::barcode(&net, &FiltrationOptions::default()).unwrap();
    assert_eq!(b.dims[0].len(), 4);
    assert_eq!(b.dims[1].len(), 1);
    assert!((b.dims[1][0].death - 2f64.sqrt()).abs() < 1e-12);
}

#[test]
fn located_bars_name_particles_on_a_known_graph() {
    use slope::analysis::places::placed;
    // the 4-cycle of particles 10..13 with forces 4, 2, 1, 1: the loop closes
    // at the last weakest link, 10-13 (both links at −0.5; the later in the
    // engine's order), and a chord 10-12 of force 3 fills it at −1.5
    let mut net = Network {
        ids: vec![10, 11, 12, 13],
        pos: vec![[0.0, 0.0], [0.002, 0.0], [0.002, 0.002], [0.0, 0.002]],
        radius: vec![0.001; 4],
        strongest: vec![4.0, 4.0, 3.0, 1.0],
        edges: vec![
            (0, 1, 4.0),
            (1, 2, 2.0),
            (2, 3, 1.0),
            (0, 3, 1.0),
            (0, 2, 3.0),
        ],
        cut: 0.0,
        region_particles: 4,
    };
    let o = FiltrationOptions {
        kind: Filtration::Force,
        max_dim: 1,
        threshold: 3.0,
    };
    let l = filtration::located(&net, &o).unwrap();
    assert_eq!(l.barcode, filtration::barcode(&net, &o).unwrap());
    assert!(
        l.h1.is_empty(),
        "the chord enters before the loop closes (−1.5 < −0.5)"
    );
    net.edges.pop();
    net.strongest = vec![4.0, 4.0, 2.0, 1.0];
    let p = placed(&filtration::located(&net, &o).unwrap().h1, &net);
    assert_eq!(p.len(), 1);
    let b = &p[0];
    assert_eq!((b.bar.birth, b.bar.death), (-0.5, None));
    assert!(
        b.bar.birth_edge == [12, 13] || b.bar.birth_edge == [10, 13],
        "{b:?}"
    );
    assert_eq!(b.bar.cycle.len(), 4);
    assert!(b.bar.cycle.iter().all(|i| (10..14).contains(i)));
    // the birth edge's midpoint, mm
    let [u, v] = b.bar.birth_edge.map(|i| net.pos[(i - 10) as usize]);
    assert_eq!(
        b.birth_midpoint_mm,
        [0.5e3 * (u[0] + v[0]), 0.5e3 * (u[1] + v[1])]
    );
    // Rips of the square, diameter 2 mm: born at ε 1 on a side, dies at √2 on a diagonal
    let l = filtration::located(&net, &FiltrationOptions::default()).unwrap();
    let b = &placed(&l.h1, &net)[0];
    assert!((b.bar.death.unwrap() - 2f64.sqrt()).abs() < 1e-12);
    let [p0, p1] = b.bar.death_edge.unwrap();
    assert!(p1 - p0 == 2, "a diagonal: 10-12 or 11-13, got {p0}-{p1}");
}

#[test]
fn indicators_on_known_diagrams() {
    let bars = vec![
        Bar::new(0.0, 1.0),
        Bar::new(0.0, 2.0),
        Bar::new(0.0, f64::INFINITY),
    ];
    let g = Grid::linspace(0.0, 3.0, 7); // 0, 0.5, ..., 3
    let s = dim_stats(&bars, &g);
    assert_eq!((s.bars, s.infinite), (3, 1));
    assert_eq!(s.total_persistence, 3.0);
    let e = -((1.0f64 / 3.0) * (1.0f64 / 3.0).ln() + (2.0f64 / 3.0) * (2.0f64 / 3.0).ln());
    assert!((s.entropy - e).abs() < 1e-12);
    assert_eq!(
        (s.max_length, s.max_length_death, s.max_death),
        (2.0, 2.0, 2.0)
    );
    assert_eq!(s.death_gt_cut, 1);
    assert_eq!(s.length_gt_cut, 2); // the 2-long bar and the infinite one
    assert_eq!(s.betti, vec![3, 3, 2, 2, 1, 1, 1]);
    assert!((s.mean_death - 1.5).abs() < 1e-12 && (s.sd_death - 0.5).abs() < 1e-12);
    let s = dim_stats(&[], &g);
    assert_eq!((s.bars, s.total_persistence, s.entropy), (0, 0.0, 0.0));
}

/// Brute force over every matching of the augmented diagrams (L∞ ground metric).
fn brute(a: &[Bar], b: &[Bar]) -> (f64, f64) {
    let (n, m) = (a.len(), b.len());
    let half = |x: &Bar| (x.death - x.birth) / 2.0;
    let d = |x: &Bar, y: &Bar| (x.birth - y.birth).abs().max((x.death - y.death).abs());
    let cost = |l: usize, r: usize| match (l < n, r < m) {
        (true, true) => d(&a[l], &b[r]),
        (true, false) if r - m == l => half(&a[l]),
        (false, true) if l - n == r => half(&b[r]),
        (false, false) => 0.0,
        _ => f64::INFINITY,
    };
    fn perms(k: usize, p: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        if k == p.len() {
            out.push(p.clone());
            return;
        }
        for j in k..p.len() {
            p.swap(k, j);
            perms(k + 1, p, out);
            p.swap(k, j);
        }
    }
    let mut all = vec![];
    perms(0, &mut (0..n + m).collect(), &mut all);
    let (mut bb, mut ww) = (f64::INFINITY, f64::INFINITY);
    for p in all {
        let c: Vec<f64> = p.iter().enumerate().map(|(l, &r)| cost(l, r)).collect();
        bb = bb.min(c.iter().cloned().fold(0.0, f64::max));
        ww = ww.min(c.iter().sum());
    }
    (bb, ww)
}

fn random_diagram(rng: &mut SplitMix64, n: usize, common_birth: bool) -> Vec<Bar> {
    (0..n)
        .map(|_| {
            let b = if common_birth { 0.0 } else { rng.uniform() };
            Bar::new(b, b + 0.05 + rng.uniform())
        })
        .collect()
}

#[test]
fn distances_match_brute_force_and_hand_values() {
    let mut rng = SplitMix64::new(11);
    for it in 0..300 {
        let common = it % 3 == 0;
        let na = (rng.next_u64() % 4) as usize;
        let nb = (rng.next_u64() % 4) as usize;
        let (a, b) = (
            random_diagram(&mut rng, na, common),
            random_diagram(&mut rng, nb, common),
        );
        let (bb, ww) = brute(&a, &b);
        assert!(
            (bottleneck(&a, &b) - bb).abs() < 1e-12,
            "bottleneck {a:?} {b:?}"
        );
        assert!((wasserstein1(&a, &b) - ww).abs() < 1e-9, "W1 {a:?} {b:?}");
    }
    let a = [Bar::new(0.0, 2.0)];
    assert_eq!(bottleneck(&a, &[Bar::new(0.0, 2.5)]), 0.5);
    assert_eq!(wasserstein1(&a, &[Bar::new(0.0, 2.5)]), 0.5);
    assert_eq!(bottleneck(&a, &[]), 1.0);
    // the short extra bar goes to the diagonal: (1.5 − 1)/2
    assert_eq!(
        wasserstein1(&a, &[Bar::new(0.0, 2.0), Bar::new(1.0, 1.5)]),
        0.25
    );
    // infinite bars and sub-1e-9 bars are ignored
    assert_eq!(
        bottleneck(
            &[Bar::new(0.0, f64::INFINITY), Bar::new(1.0, 1.0 + 1e-12)],
            &[]
        ),
        0.0
    );
}

#[test]
fn distance_properties_on_random_diagrams() {
    let mut rng = SplitMix64::new(3);
    for it in 0..40 {
        let common = it % 2 == 0;
        let mut d = || {
            let n = 5 + (rng.next_u64() % 60) as usize;
            random_diagram(&mut rng, n, common)
        };
        let (a, b, c) = (d(), d(), d());
        for f in [bottleneck as fn(&[Bar], &[Bar]) -> f64, wasserstein1] {
            assert_eq!(f(&a, &a), 0.0);
            assert!((f(&a, &b) - f(&b, &a)).abs() < 1e-9);
            assert!(f(&a, &c) <= f(&a, &b) + f(&b, &c) + 1e-9);
        }
        assert!(bottleneck(&a, &b) <= wasserstein1(&a, &b) + 1e-12);
    }
}

fn small_log(dir: &Path, topics: TopicSet) -> PathBuf {
    let path = dir.join("s.mcap");
    let syn = Synthetic::new(SyntheticRun {
        particles: 60,
        frames: 12,
        steps_per_frame: 500,
        dt: 2e-6,
        events_per_frame: 0,
        seed: 1,
    });
    let mut sink = McapSink::create(
        &path,
        McapOptions {
            topics,
            ..Default::default()
        },
    )
    .unwrap();
    syn.record(&mut sink).unwrap();
    path
}

fn opts(dir: &Path) -> AnalyzeOptions {
    AnalyzeOptions {
        window: WindowSpec::Range(0.0, 1.0),
        region: Some("-1000:1000,-1000:1000".into()),
        out: dir.join("out"),
        ..Default::default()
    }
}

#[test]
fn end_to_end_on_a_small_log() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let r = analyze(&log, &opts(dir.path())).unwrap();
    assert_eq!(r.series.len(), 12);
    assert!(r.series.iter().all(|s| s.nodes > 50 && s.change.len() == 2));
    assert!(r.series[0].change[0].is_none() && r.series[1].change[0].is_some());
    for f in [
        "barcodes.json",
        "indicators.csv",
        "summary.json",
        "betti.svg",
        "indicators.svg",
    ] {
        assert!(dir.path().join("out").join(f).exists(), "{f}");
    }
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/barcodes.json")).unwrap(),
    )
    .unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 12);
    assert_eq!(
        frames[0]["dim0"].as_array().unwrap().len(),
        r.series[0].dims[0].bars
    );
    // every frame's H1 bars located: the bars of dim1, at particles of the
    // frame (the birth edge's length in mean diameters is the birth, Rips)
    let logged = slope::replay::Log::open(&log).unwrap();
    let parts: Vec<Frame> = logged
        .frames(slope::replay::Window::ALL)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let mut located = 0;
    for (f, frame) in frames.iter().zip(&parts) {
        let h1 = f["h1_bars"].as_array().unwrap();
        let dim1 = f["dim1"].as_array().unwrap();
        assert_eq!(h1.len(), dim1.len());
        let d = f["mean_diameter_mm"].as_f64().unwrap() * 1e-3;
        for (b, bar) in h1.iter().zip(dim1) {
            assert_eq!((&b["birth"], &b["death"]), (&bar[0], &bar[1]));
            let [i, j] = [0, 1].map(|k| b["birth_edge"][k].as_u64().unwrap() as usize);
            let (p, q) = (&frame.particles, [i, j]);
            let at = |k: usize| [p.x[q[k]] as f64, p.y[q[k]] as f64];
            let len = (at(0)[0] - at(1)[0]).hypot(at(0)[1] - at(1)[1]) / d;
            let birth = b["birth"].as_f64().unwrap();
            assert!(
                (len - birth).abs() < 1e-9 * birth.max(1.0),
                "{len} vs {birth}"
            );
            let mid = [0, 1].map(|c| b["birth_midpoint_mm"][c].as_f64().unwrap());
            assert!((mid[0] - 0.5e3 * (at(0)[0] + at(1)[0])).abs() < 1e-9);
            assert!((mid[1] - 0.5e3 * (at(0)[1] + at(1)[1])).abs() < 1e-9);
            located += 1;
        }
    }
    assert!(located > 0, "the synthetic frames have loops");
    let csv = std::fs::read_to_string(dir.path().join("out/indicators.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13);
    // --window at one time, --every
    let mut o = opts(dir.path());
    o.window = WindowSpec::At(0.0051);
    let r = analyze(&log, &o).unwrap();
    assert_eq!(r.series.len(), 1);
    assert_eq!(r.series[0].step, 5 * 500);
    o.window = WindowSpec::Range(0.0, 1.0);
    o.every = 5;
    assert_eq!(analyze(&log, &o).unwrap().series.len(), 3);
}

#[test]
fn window_outside_the_log_names_its_range() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let mut o = opts(dir.path());
    for w in [WindowSpec::At(5.0), WindowSpec::Range(2.0, 3.0)] {
        o.window = w;
        let e = analyze(&log, &o).unwrap_err().to_string();
        assert!(
            e.contains("outside the log") && e.contains("[0.000000 s, 0.011000 s]"),
            "{e}"
        );
    }
}

#[test]
fn region_with_fewer_than_two_nodes_gives_empty_barcodes() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let mut o = opts(dir.path());
    o.region = Some("slope-top".into()); // the synthetic slope-top lies above the particles
    let r = analyze(&log, &o).unwrap();
    assert!(r
        .series
        .iter()
        .all(|s| s.nodes == 0 && s.dims[0].bars == 0 && s.dims[1].bars == 0));
    assert!(r.warning.trigger_time.is_none());
    let v: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("out/barcodes.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(v["frames"][0]["dim0"], serde_json::json!([]));
    // a one-node box: one infinite H0 bar
    let mut o = opts(dir.path());
    o.region = Some("0:3.5,0:3.5".into());
    let r = analyze(&log, &o).unwrap();
    assert!(r.series.iter().all(|s| s.nodes <= 1));
}

#[test]
fn log_without_contacts_says_how_to_record_them() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all().without(Topic::Contacts));
    let e = analyze(&log, &opts(dir.path())).unwrap_err().to_string();
    assert!(
        e.contains("/dem/contacts") && e.contains("--topics") && e.contains("contacts"),
        "{e}"
    );
}

#[test]
fn unknown_region_lists_the_known_ones() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let mut o = opts(dir.path());
    o.region = Some("slope-toe".into());
    let e = analyze(&log, &o).unwrap_err().to_string();
    assert!(
        e.contains("slope-toe") && e.contains("known regions: slope-top"),
        "{e}"
    );
    o.region = Some("1:2,3".into());
    let e = analyze(&log, &o).unwrap_err().to_string();
    assert!(e.contains("x0:x1,y0:y1"), "{e}");
}

/// Runs `slope-topo analyze LOG --out OUT ARGS…`; the output and stdout + stderr.
fn run_cli(log: &Path, out: &Path, args: &[&str]) -> (Output, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_slope-topo"))
        .arg("analyze")
        .arg(log)
        .arg("--out")
        .arg(out)
        .args(args)
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o, text)
}

#[test]
fn writes_barcodes_indicators_and_every_figure() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    // without -q: the progress bar path runs too (drawn only on a terminal)
    let (o, text) = run_cli(
        &log,
        &out,
        &["--window", "0s..1s", "--region", "-1000:1000,-1000:1000"],
    );
    assert!(o.status.success(), "{text}");
    assert!(text.contains("analysed 12 frames"), "{text}");
    assert!(text.contains("early warning:"), "{text}");
    let names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    for f in [
        "barcodes.json",
        "indicators.csv",
        "summary.json",
        "betti.svg",
        "indicators.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    // barcodes and networks at the first, middle and last frames (Fig. 5–8)
    let count = |prefix: &str| names.iter().filter(|n| n.starts_with(prefix)).count();
    assert_eq!(count("barcode_"), 3, "{names:?}");
    assert_eq!(count("network_"), 3, "{names:?}");
    for n in names.iter().filter(|n| n.ends_with(".svg")) {
        let svg = std::fs::read_to_string(out.join(n)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{n}"
        );
    }
}

#[test]
fn a_region_with_fewer_than_two_nodes_says_so_and_writes_empty_barcodes() {
    let dir = tempfile::tempdir().unwrap();
    let log = small_log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    // the synthetic slope-top lies above the particles
    let (o, text) = run_cli(&log, &out, &["--region", "slope-top", "-q"]);
    assert!(o.status.success(), "{text}");
    assert!(
        text.contains("12 of 12 frames have fewer than 2 nodes in region slope-top"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("barcodes.json")).unwrap()).unwrap();
    let frames = v["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 12);
    assert!(frames
        .iter()
        .all(|f| f["nodes"] == 0 && f["dim0"] == serde_json::json!([])));
}

#[test]
fn bad_input_fails_with_a_message_that_says_what_to_do() {
    let dir = tempfile::tempdir().unwrap();
    let log_all = small_log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    let (o, text) = run_cli(&log_all, &out, &["--window", "5s", "-q"]);
    assert!(!o.status.success());
    assert!(
        text.contains("outside the log") && text.contains("[0.000000 s, 0.011000 s]"),
        "{text}"
    );
    let (o, text) = run_cli(&log_all, &out, &["--region", "slope-toe", "-q"]);
    assert!(!o.status.success());
    assert!(text.contains("known regions: slope-top"), "{text}");
    let sub = dir.path().join("no-contacts");
    std::fs::create_dir_all(&sub).unwrap();
    let log_nc = small_log(&sub, TopicSet::all().without(Topic::Contacts));
    let (o, text) = run_cli(&log_nc, &out, &["-q"]);
    assert!(!o.status.success());
    assert!(
        text.contains("/dem/contacts") && text.contains("--topics"),
        "{text}"
    );
}

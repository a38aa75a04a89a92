//! End-to-end benchmark of `slope-topo analyze`: a synthetic 1000-frame log with
//! 2000 particles per frame (all in the region, ~2000 nodes), Rips filtration,
//! H0+H1, threshold 3, every indicator including the exact distances.
//! Target (issue 6): ≤ 10 s on 2 cores.
//!
//! `cargo bench --bench analyze` (env `ANALYZE_FRAMES`, `ANALYZE_PARTICLES` to resize).
use slope::analysis::distance::{bottleneck, wasserstein1};
use slope::analysis::filtration::{self, FiltrationOptions};
use slope::analysis::network::{self, ForceThreshold, Links, NetworkOptions, NodeRule};
use slope::analysis::region::Region;
use slope::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink};
use slope::replay::Frame;
use slope::topo::Barcode;
use std::time::Instant;

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn main() {
    let frames = env("ANALYZE_FRAMES", 1000);
    let particles = env("ANALYZE_PARTICLES", 2000);
    let dir = tempfile::tempdir().expect("tempdir");
    let log = dir.path().join("bench.mcap");
    let t = Instant::now();
    let syn = Synthetic::new(SyntheticRun {
        particles,
        frames,
        steps_per_frame: 500,
        dt: 2e-6,
        events_per_frame: 0,
        seed: 7,
    });
    let mut sink = McapSink::create(&log, McapOptions::default()).expect("create log");
    syn.record(&mut sink).expect("write log");
    let size = std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    println!(
        "log: {frames} frames x {particles} particles, {:.1} MB, written in {:.2} s",
        size as f64 / 1e6,
        t.elapsed().as_secs_f64()
    );
    let run = |frames_end: f64, distances: bool| {
        let opts = AnalyzeOptions {
            window: WindowSpec::Range(0.0, frames_end),
            region: Some("-1e6:1e6,-1e6:1e6".into()),
            out: dir.path().join("out"),
            distances,
            ..Default::default()
        };
        let t = Instant::now();
        let r = analyze(&log, &opts).expect("analyze");
        let secs = t.elapsed().as_secs_f64();
        let n = r.series.len().max(1) as f64;
        let nodes = r.series.iter().map(|s| s.nodes).sum::<usize>() as f64 / n;
        let h1 = r.series.iter().map(|s| s.dims[1].bars).sum::<usize>() as f64 / n;
        println!(
            "analyze (distances {}): {} frames, {nodes:.0} nodes and {h1:.0} H1 bars per frame, {secs:.2} s end to end ({:.1} ms/frame, {} threads)",
            if distances { "on" } else { "off" },
            r.series.len(),
            1e3 * secs / n,
            rayon::current_num_threads()
        );
    };
    distances_alone(&syn, env("ANALYZE_DIST_PAIRS", 40));
    // the same window side by side: without and with the exact distances
    // (the issue-6 target, <= 10 s, is for the run with distances)
    run(1e9, false);
    run(1e9, true);
}

/// Each distance alone, per dimension, over consecutive frame pairs of the
/// same synthetic run (single thread), so a slow one shows by name.
fn distances_alone(syn: &Synthetic, pairs: usize) {
    let radius = syn.scene().radius;
    let opts = NetworkOptions {
        region: Region::everything(),
        links: Links::Contacts,
        threshold: ForceThreshold::None,
        nodes: NodeRule::Loaded,
        members: None,
    };
    let barcodes: Vec<Barcode> = (0..=pairs)
        .map(|k| {
            let f = Frame {
                step: syn.step(k),
                time: syn.time(syn.step(k)),
                particles: syn.particles(k),
                contacts: Some(syn.contacts(k)),
                bonds: None,
                plate: None,
                stats: None,
            };
            let net = network::build(&f, &radius, &opts);
            filtration::barcode(&net, &FiltrationOptions::default()).expect("barcode")
        })
        .collect();
    // ANALYZE_DUMP=FILE: the barcodes and each pair's four distances, for an
    // outside check (e.g. GUDHI) of the dense synthetic diagrams
    if let Ok(path) = std::env::var("ANALYZE_DUMP") {
        let pairs: Vec<serde_json::Value> = barcodes
            .windows(2)
            .map(|w| {
                let d = |k: usize| {
                    let (a, b) = (&w[0].dims[k], &w[1].dims[k]);
                    serde_json::json!({"bottleneck": bottleneck(a, b), "w1": wasserstein1(a, b)})
                };
                serde_json::json!([d(0), d(1)])
            })
            .collect();
        let bars: Vec<serde_json::Value> = barcodes.iter().map(|b| b.to_json()).collect();
        let j = serde_json::json!({"barcodes": bars, "distances": pairs});
        std::fs::write(path, j.to_string()).expect("write ANALYZE_DUMP");
    }
    for dim in 0..2 {
        let mut line = format!("H{dim} ({} bars):", barcodes[0].dims[dim].len());
        for (name, f) in [
            ("bottleneck", bottleneck as fn(&[_], &[_]) -> f64),
            ("W1", wasserstein1),
        ] {
            let t = Instant::now();
            let mut sum = 0.0;
            for w in barcodes.windows(2) {
                sum += f(&w[0].dims[dim], &w[1].dims[dim]);
            }
            let ms = 1e3 * t.elapsed().as_secs_f64() / pairs.max(1) as f64;
            line += &format!(
                " {name} {ms:.2} ms/pair (mean {:.3e}),",
                sum / pairs.max(1) as f64
            );
        }
        println!("distances alone, {line}");
    }
}

//! End-to-end benchmark of `slope-topo analyze`: a synthetic 1000-frame log with
//! 2000 particles per frame (all in the region, ~2000 nodes), Rips filtration,
//! H0+H1, threshold 3, every indicator including the exact distances.
//! Target (issue 6): ≤ 10 s on 2 cores.
//!
//! `cargo bench --bench analyze` (env `ANALYZE_FRAMES`, `ANALYZE_PARTICLES` to resize).
use slope::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink};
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
    let frame_dt = 500.0 * 2e-6;
    // the whole window without the distances: the issue-6 target (<= 10 s)
    run(1e9, false);
    // with the exact distances on the first ANALYZE_DIST_FRAMES frames
    run(
        env("ANALYZE_DIST_FRAMES", 50) as f64 * frame_dt - frame_dt / 2.0,
        true,
    );
}

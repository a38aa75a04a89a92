//! `slope-topo analyze` as a user runs it: the figures it writes, and the
//! messages for bad input (issue 6 acceptance: window outside the log, region
//! with fewer than 2 nodes, log without contacts, unknown region).
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink, Topic, TopicSet};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn log(dir: &Path, topics: TopicSet) -> PathBuf {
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

fn analyze(log: &Path, out: &Path, args: &[&str]) -> (Output, String) {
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
    let log = log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    // without -q: the progress bar path runs too (drawn only on a terminal)
    let (o, text) = analyze(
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
    let log = log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    // the synthetic slope-top lies above the particles
    let (o, text) = analyze(&log, &out, &["--region", "slope-top", "-q"]);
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
    let log_all = log(dir.path(), TopicSet::all());
    let out = dir.path().join("out");
    let (o, text) = analyze(&log_all, &out, &["--window", "5s", "-q"]);
    assert!(!o.status.success());
    assert!(
        text.contains("outside the log") && text.contains("[0.000000 s, 0.011000 s]"),
        "{text}"
    );
    let (o, text) = analyze(&log_all, &out, &["--region", "slope-toe", "-q"]);
    assert!(!o.status.success());
    assert!(text.contains("known regions: slope-top"), "{text}");
    let sub = dir.path().join("no-contacts");
    std::fs::create_dir_all(&sub).unwrap();
    let log_nc = log(&sub, TopicSet::all().without(Topic::Contacts));
    let (o, text) = analyze(&log_nc, &out, &["-q"]);
    assert!(!o.status.success());
    assert!(
        text.contains("/dem/contacts") && text.contains("--topics"),
        "{text}"
    );
}

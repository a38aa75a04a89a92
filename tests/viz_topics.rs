//! Viewer topics (issue 9): `slope-sim record --viz-every N` and
//! `slope-topo export-viz` give the same viewer bytes, leave the data topics
//! untouched, follow the viewer rules (frame `world`, entity timestamps =
//! log time, stable ids, even LINE_LISTs), and bad input gets a clear error.
use foxglove::messages::{FrameTransforms, SceneUpdate};
use prost::Message as _;
use slope::replay::Log;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// Every message of a file by topic: (log time, bytes), in file order.
fn messages(path: &Path) -> BTreeMap<String, Vec<(u64, Vec<u8>)>> {
    let bytes = std::fs::read(path).unwrap();
    let mut out: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        out.entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.to_vec()));
    }
    out
}

fn run(bin: &str, args: &[&str]) -> std::process::Output {
    Command::new(bin).args(args).output().unwrap()
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `slope-topo export-viz INPUT OUTPUT EXTRA...`, which must succeed.
fn export(input: &Path, output: &Path, extra: &[&str]) {
    let mut args = vec![
        "export-viz",
        input.to_str().unwrap(),
        output.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(&run(env!("CARGO_BIN_EXE_slope-topo"), &args));
}

fn record(out: &Path, extra: &[&str]) {
    let packed = repo("recordings/paper-packed/packed.mcap");
    let mut args = vec![
        "record",
        "--from",
        packed.to_str().unwrap(),
        "--load-position",
        "B",
        "--duration",
        "2ms",
        "--frame-interval",
        "0.5ms",
        "-q",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    ok(&run(env!("CARGO_BIN_EXE_slope-sim"), &args));
}

#[test]
fn recorded_and_exported_viewer_topics_are_the_same_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let (with, plain, exported) = (
        dir.path().join("with.mcap"),
        dir.path().join("plain.mcap"),
        dir.path().join("exported.mcap"),
    );
    record(&with, &["--viz-every", "2"]);
    record(&plain, &[]);
    export(&plain, &exported, &["--every", "2"]);
    let (a, b, c) = (messages(&with), messages(&plain), messages(&exported));
    // 5 frames (0, 0.5, ..., 2 ms): viewer topics at frames 0, 2, 4.
    let viz = [
        "/tf",
        "/viz/particles",
        "/viz/force_chains",
        "/viz/broken_bonds",
        "/viz/plate",
    ];
    for t in viz {
        assert_eq!(a[t].len(), 3, "{t}");
        assert_eq!(a[t], c[t], "{t}: recorded and exported bytes differ");
        assert!(!b.contains_key(t));
    }
    let times: Vec<u64> = a["/viz/particles"].iter().map(|m| m.0).collect();
    let frames: Vec<u64> = a["/dem/particles"].iter().map(|m| m.0).collect();
    assert_eq!(frames.len(), 5);
    assert_eq!(times, [frames[0], frames[2], frames[4]]);
    // The data topics are untouched by either path (stats carry a wall-clock rate, so not them).
    for t in [
        "/dem/scene",
        "/dem/particles",
        "/dem/contacts",
        "/dem/bonds",
        "/dem/plate",
    ] {
        assert_eq!(a[t], b[t], "{t}: recording viewer topics changed the data");
        assert_eq!(b[t], c[t], "{t}: the export changed the data");
    }
    // The copy is still a slope log the replay opens, with its run status.
    let log = Log::open(&exported).unwrap();
    assert_eq!(log.run_status().unwrap()["status"], "complete");
    assert_eq!(log.metadata()["slope.viz"]["every"], "2");
}

#[test]
fn exported_topics_follow_the_viewer_rules() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.mcap");
    let input = repo("recordings/paper-b-short/run.mcap");
    export(&input, &out, &["--every", "1"]);
    let log = Log::open(&input).unwrap();
    let n = log.scene().radius.len();
    let m = messages(&out);
    let frames = m["/dem/particles"].len();
    assert_eq!(m["/viz/particles"].len(), frames);
    let mut breaks_seen = Vec::new();
    for topic in [
        "/viz/particles",
        "/viz/force_chains",
        "/viz/broken_bonds",
        "/viz/plate",
    ] {
        for (t, data) in &m[topic] {
            let u = SceneUpdate::decode(data.as_slice()).unwrap();
            assert_eq!(u.entities.len(), 1, "{topic}");
            let e = &u.entities[0];
            assert_eq!(e.frame_id, "world");
            assert_eq!(e.id, topic.trim_start_matches("/viz/"), "stable id");
            assert_eq!(
                e.timestamp.unwrap().total_nanos(),
                *t,
                "{topic}: entity time = log time"
            );
            for l in &e.lines {
                assert_eq!(l.r#type, 2, "LINE_LIST");
                assert!(!l.points.is_empty() && l.points.len() % 2 == 0);
                // Above the spheres (radius 1.5 mm).
                assert!(l.points.iter().all(|p| p.z > 1.5e-3));
            }
            match topic {
                "/viz/particles" => assert_eq!(e.spheres.len(), n),
                "/viz/broken_bonds" => breaks_seen.push(e.spheres.len()),
                "/viz/plate" => assert_eq!(e.cubes.len(), 1),
                _ => {}
            }
        }
    }
    for (t, data) in &m["/tf"] {
        let tf = FrameTransforms::decode(data.as_slice()).unwrap();
        assert_eq!(tf.transforms[0].parent_frame_id, "world");
        assert_eq!(tf.transforms[0].timestamp.unwrap().total_nanos(), *t);
    }
    // Markers accumulate with the recorded bond-broken events.
    assert!(
        breaks_seen.windows(2).all(|w| w[0] <= w[1]),
        "{breaks_seen:?}"
    );
    let broken_events = m["/dem/events"]
        .iter()
        .filter(|(_, d)| slope::record::pb::Event::decode(d.as_slice()).unwrap().kind == 3)
        .count();
    assert!(broken_events > 0, "the committed log has broken bonds");
    assert_eq!(*breaks_seen.last().unwrap(), broken_events);
    // Strong network by default: fewer chain points than with every compressive contact.
    let all = dir.path().join("all.mcap");
    export(
        &input,
        &all,
        &["--window", "50ms", "--force-threshold", "none"],
    );
    let points = |data: &[u8]| -> usize {
        let u = SceneUpdate::decode(data).unwrap();
        u.entities[0].lines.iter().map(|l| l.points.len()).sum()
    };
    let strong = points(&m["/viz/force_chains"].last().unwrap().1);
    let every = points(&messages(&all)["/viz/force_chains"][0].1);
    assert!(strong > 0 && strong < every, "strong {strong}, all {every}");
}

#[test]
fn export_errors_are_clear() {
    let dir = tempfile::tempdir().unwrap();
    let input = repo("recordings/paper-b-short/run.mcap");
    let inp = input.to_str().unwrap();
    let out = dir.path().join("x.mcap");
    let o = out.to_str().unwrap();
    let not_mcap = dir.path().join("not.mcap");
    std::fs::write(&not_mcap, b"hello").unwrap();
    let cases: [(Vec<&str>, &str); 5] = [
        (vec!["export-viz", inp, inp], "is the input"),
        (vec!["export-viz", inp, o, "--every", "0"], "at least 1"),
        (
            vec!["export-viz", inp, o, "--window", "2s..3s"],
            "no recorded frame in the window",
        ),
        (
            vec!["export-viz", not_mcap.to_str().unwrap(), o],
            "not.mcap",
        ),
        (
            vec!["export-viz", inp, o, "--speed-max", "0"],
            "--speed-max",
        ),
    ];
    for (args, want) in cases {
        let r = run(env!("CARGO_BIN_EXE_slope-topo"), &args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(want) && !err.contains("panicked"),
            "{args:?}: {err}"
        );
    }
    let r = run(
        env!("CARGO_BIN_EXE_slope-sim"),
        &[
            "record",
            "--preset",
            "liggghts-slope",
            "--duration",
            "1ms",
            "--viz-every",
            "0",
            "-q",
            "--out",
            o,
        ],
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("--viz-every 0"));
    assert!(!r.status.success());
}

//! Viewer topics: `slope-sim record --viz-every N` and `slope-topo
//! export-viz` give the same viewer bytes and the same fitted layout, leave
//! the data topics untouched, follow the viewer rules (frame `world`, entity
//! timestamps = log time, stable ids, even LINE_LISTs); a windowed export
//! holds only the window; the shipped layout is the paper preset's; and bad
//! input gets a clear error.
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
    let (recorded_layout, exported_layout) = (
        dir.path().join("recorded.json"),
        dir.path().join("exported.json"),
    );
    let path = |p: &Path| p.to_str().unwrap().to_string();
    record(
        &with,
        &["--viz-every", "2", "--layout-out", &path(&recorded_layout)],
    );
    record(&plain, &[]);
    export(
        &plain,
        &exported,
        &["--every", "2", "--layout-out", &path(&exported_layout)],
    );
    // The same layout but for the camera: a recording fits its first frame
    // (and the plate's path), an export the material over its window.
    let read = |p: &Path| -> serde_json::Value {
        let mut l: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        l["configById"]["3D!slope"]["cameraState"] = serde_json::Value::Null;
        l
    };
    assert_eq!(read(&recorded_layout), read(&exported_layout));
    let (a, b, c) = (messages(&with), messages(&plain), messages(&exported));
    // 5 frames (0, 0.5, ..., 2 ms): viewer topics at frames 0, 2, 4.
    let viz = [
        "/tf",
        "/viz/particles",
        "/viz/force_chains",
        "/viz/broken_bonds",
        "/viz/monitor",
        "/viz/monitor_tagged",
        "/viz/slip",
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

/// The camera of `tools/slope-layout.json`: centre x and height, m.
const CAMERA_X: f64 = -0.0733;
const CAMERA_DISTANCE: f64 = 0.2019;

/// How `tools/slope-layout.json` is made (docs/viewer.md).
const REGENERATE_LAYOUT: &str = "slope-sim record --from recordings/paper-packed/packed.mcap --load-position B --duration 2ms --frame-interval 0.5ms --viz-every 2 --layout-out tools/slope-layout.json --out /tmp/layout.mcap -q";

#[test]
fn the_shipped_layout_is_the_one_the_paper_preset_gives() {
    let dir = tempfile::tempdir().unwrap();
    let layout = dir.path().join("layout.json");
    record(
        &dir.path().join("b.mcap"),
        &["--viz-every", "2", "--layout-out", layout.to_str().unwrap()],
    );
    let made = std::fs::read_to_string(&layout).unwrap();
    let shipped = std::fs::read_to_string(repo("tools/slope-layout.json")).unwrap();
    let first_difference = made
        .lines()
        .zip(shipped.lines())
        .position(|(a, b)| a != b)
        .map_or_else(|| "in length".to_string(), |k| format!("at line {}", k + 1));
    assert!(
        made == shipped,
        "tools/slope-layout.json differs {first_difference} from the layout of the paper preset; regenerate it with\n  {REGENERATE_LAYOUT}"
    );
    // The fitted camera: the slope's grains and the plate, x = -165 ... 18 mm
    // (the box's walls reach 205 mm), 5 % a side in a square panel.
    let l: serde_json::Value = serde_json::from_str(&made).unwrap();
    let c = &l["configById"]["3D!slope"]["cameraState"];
    assert_eq!(c["targetOffset"][0], CAMERA_X, "{c}");
    assert_eq!(c["distance"], CAMERA_DISTANCE, "{c}");
}

#[test]
fn a_windowed_export_holds_only_the_window() {
    let dir = tempfile::tempdir().unwrap();
    let input = repo("recordings/paper-b-short/run.mcap");
    let out = dir.path().join("w.mcap");
    export(&input, &out, &["--window", "10ms..30ms", "--every", "1"]);
    // a frame lies at the step nearest its time, up to half a step off its
    // grid; the window keeps what `analyze --window` keeps: a quarter frame of
    // slack at both ends
    let (start, end) = (10_000_000 - 1_250_000, 30_000_000 + 1_250_000);
    let m = messages(&out);
    let inside = |t: &u64| (start..=end).contains(t);
    let stats = &m["/dem/stats"];
    assert_eq!(stats.len(), 5, "frames at 10, 15, ..., 30 ms");
    assert!(stats.iter().all(|(t, _)| inside(t)));
    for (topic, msgs) in &m {
        let outside: Vec<u64> = msgs.iter().map(|x| x.0).filter(|t| !inside(t)).collect();
        match topic.as_str() {
            "/dem/scene" => assert_eq!(outside, [0], "the scene is copied whole"),
            // The key frame holding the pairs of the window's bond frames.
            "/dem/bonds" => assert!(outside.len() <= 1 && outside.iter().all(|t| *t < start)),
            _ => assert!(
                outside.is_empty(),
                "{topic}: {outside:?} outside the window"
            ),
        }
    }
    assert_eq!(m["/viz/particles"].len(), 5);
    // The copy is a slope log whose bond frames still expand.
    assert!(slope::replay::verify(&out).unwrap().ok());
    let log = Log::open(&out).unwrap();
    let frames: Vec<_> = log
        .frames(slope::replay::Window::ALL)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    assert_eq!(frames.len(), 5);
    assert!(frames
        .iter()
        .all(|f| f.bonds.as_ref().is_some_and(|b| !b.i.is_empty())));
    // One time: that frame only.
    let one = dir.path().join("one.mcap");
    export(&input, &one, &["--window", "20ms"]);
    assert_eq!(messages(&one)["/dem/stats"].len(), 1);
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
    let cases: [(Vec<&str>, &str); 6] = [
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
        (
            vec!["export-viz", inp, o, "--layout-out", "/nonexistent/l.json"],
            "the directory /nonexistent does not exist",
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
    // Bad viewer flags of `record` are refused before the log is created.
    let refused = |flags: &[&str], want: &str| {
        let mut args = vec!["record", "--preset", "liggghts-slope", "--duration", "1ms"];
        args.extend_from_slice(flags);
        args.extend_from_slice(&["-q", "--out", o]);
        let r = run(env!("CARGO_BIN_EXE_slope-sim"), &args);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            err.contains(want) && !r.status.success(),
            "{flags:?}: {err}"
        );
        assert!(!out.exists(), "{flags:?}");
    };
    refused(&["--viz-every", "0"], "--viz-every 0");
    // A layout shows the viewer topics.
    refused(&["--layout-out", "l.json"], "add --viz-every N");
    refused(
        &["--viz-every", "1", "--layout-out", "/nonexistent/l.json"],
        "the directory /nonexistent does not exist",
    );
}

/// The highest z any primitive of an entity reaches, and the lowest.
fn z_range(e: &foxglove::messages::SceneEntity) -> (f64, f64) {
    let mut z: Vec<f64> = Vec::new();
    for s in &e.spheres {
        let (p, d) = (s.pose.unwrap().position.unwrap().z, s.size.unwrap().z);
        z.extend([p - d / 2.0, p + d / 2.0]);
    }
    for c in &e.cubes {
        let (p, d) = (c.pose.unwrap().position.unwrap().z, c.size.unwrap().z);
        z.extend([p - d / 2.0, p + d / 2.0]);
    }
    z.extend(e.lines.iter().flat_map(|l| l.points.iter().map(|p| p.z)));
    z.extend(e.texts.iter().map(|t| t.pose.unwrap().position.unwrap().z));
    let lo = z.iter().copied().fold(f64::INFINITY, f64::min);
    (lo, z.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

#[test]
fn the_plate_is_drawn_above_every_marker() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("b.mcap");
    export(
        &repo("recordings/paper-b-short/run.mcap"),
        &out,
        &["--every", "1"],
    );
    let m = messages(&out);
    let lowest_plate = m["/viz/plate"]
        .iter()
        .map(|(_, d)| z_range(&SceneUpdate::decode(d.as_slice()).unwrap().entities[0]).0)
        .fold(f64::INFINITY, f64::min);
    let mut below = 0;
    for (topic, msgs) in &m {
        if !topic.starts_with("/viz/") || topic == "/viz/plate" || topic == "/viz/monitor_tagged" {
            continue;
        }
        for (t, d) in msgs {
            let top = z_range(&SceneUpdate::decode(d.as_slice()).unwrap().entities[0]).1;
            assert!(
                top < lowest_plate,
                "{topic} @ {t}: z {top} above the plate's bottom {lowest_plate}"
            );
            below += 1;
        }
    }
    assert!(below > 40, "{below} messages checked");
}

/// `slope-topo analyze LOG --out DIR EXTRA...`, which must succeed.
fn analyze(log: &Path, out: &Path, extra: &[&str]) {
    let mut args = vec![
        "analyze",
        log.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ];
    args.extend_from_slice(extra);
    ok(&run(env!("CARGO_BIN_EXE_slope-topo"), &args));
}

#[test]
fn h1_bars_are_drawn_at_every_frame_the_analysis_read() {
    let dir = tempfile::tempdir().unwrap();
    let input = repo("recordings/paper-b-short/run.mcap");
    let ana = dir.path().join("ana");
    analyze(&input, &ana, &[]);
    let out = dir.path().join("h1.mcap");
    let a = ana.to_str().unwrap();
    export(
        &input,
        &out,
        &[
            "--every",
            "2",
            "--analysis",
            a,
            "--h1-min-persistence",
            "0.3",
        ],
    );
    let bj: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(ana.join("barcodes.json")).unwrap()).unwrap();
    let analysed = bj["frames"].as_array().unwrap();
    let m = messages(&out);
    // every frame the analysis read (11), not only the drawn ones (6)
    assert_eq!(
        (m["/viz/h1"].len(), m["/viz/particles"].len()),
        (analysed.len(), 6)
    );
    let log = Log::open(&input).unwrap();
    let frames: Vec<_> = log
        .frames(slope::replay::Window::ALL)
        .unwrap()
        .map(Result::unwrap)
        .collect();
    let mut drawn = 0;
    for ((t, d), (f, frame)) in m["/viz/h1"].iter().zip(analysed.iter().zip(&frames)) {
        assert_eq!(*t, slope::record::time_to_ns(frame.time).unwrap());
        let e = &SceneUpdate::decode(d.as_slice()).unwrap().entities[0];
        let bars: Vec<&serde_json::Value> = f["h1_bars"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|b| {
                b["death"]
                    .as_f64()
                    .is_none_or(|d| d - b["birth"].as_f64().unwrap() >= 0.3)
            })
            .collect();
        assert_eq!(e.lines.len(), 3 * bars.len(), "three lines a bar");
        for (k, b) in bars.iter().enumerate() {
            let ids: Vec<usize> = b["cycle"]
                .as_array()
                .unwrap()
                .iter()
                .map(|i| i.as_u64().unwrap() as usize)
                .collect();
            let pts = &e.lines[3 * k].points;
            assert_eq!(pts.len(), ids.len());
            for (p, &i) in pts.iter().zip(&ids) {
                assert_eq!(
                    (p.x, p.y),
                    (frame.particles.x[i] as f64, frame.particles.y[i] as f64)
                );
            }
            drawn += 1;
        }
    }
    assert!(drawn > 10, "{drawn} bars drawn");
    let meta = Log::open(&out).unwrap().metadata()["slope.viz"].clone();
    assert_eq!(meta["h1_min_persistence"], "0.3");
    // an analysis of another log, and one made before the bars were located
    let mut other = bj.clone();
    other["frames"][0]["time"] = serde_json::json!(0.0123);
    let bad = dir.path().join("other.json");
    std::fs::write(&bad, other.to_string()).unwrap();
    let mut old = bj.clone();
    for f in old["frames"].as_array_mut().unwrap() {
        f.as_object_mut().unwrap().remove("h1_bars");
    }
    let stale = dir.path().join("old.json");
    std::fs::write(&stale, old.to_string()).unwrap();
    for (file, want) in [
        (&bad, "is no frame of the log"),
        (&stale, "run slope-topo analyze again"),
    ] {
        let r = run(
            env!("CARGO_BIN_EXE_slope-topo"),
            &[
                "export-viz",
                input.to_str().unwrap(),
                dir.path().join("x.mcap").to_str().unwrap(),
                "--analysis",
                file.to_str().unwrap(),
            ],
        );
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(
            !r.status.success() && err.contains(want) && !err.contains("panicked"),
            "{err}"
        );
    }
}

/// The readings topics say what `slope-topo kinematics` reads: the slip
/// surface at the final frame (a face slip forms at about 9 ms in the soil
/// condition at A from the committed packing) and the tagged monitor's mean.
#[test]
fn slip_and_monitor_topics_are_the_kinematics_readings() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("a.mcap");
    let packed = repo("recordings/paper-packed/packed.mcap");
    let rec = [
        "record",
        "--from",
        packed.to_str().unwrap(),
        "--load-position",
        "A",
        "--condition",
        "soil",
        "--duration",
        "12ms",
        "--frame-interval",
        "1ms",
        "-q",
        "--out",
        log.to_str().unwrap(),
    ];
    ok(&run(env!("CARGO_BIN_EXE_slope-sim"), &rec));
    let kin = dir.path().join("kin");
    ok(&run(
        env!("CARGO_BIN_EXE_slope-topo"),
        &[
            "kinematics",
            log.to_str().unwrap(),
            "--out",
            kin.to_str().unwrap(),
            "-q",
        ],
    ));
    let out = dir.path().join("v.mcap");
    export(&log, &out, &["--every", "1"]);
    let k: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(kin.join("kinematics.json")).unwrap())
            .unwrap();
    let m = messages(&out);
    let last = m["/viz/slip"].last().unwrap();
    let e = &SceneUpdate::decode(last.1.as_slice()).unwrap().entities[0];
    let f = &k["mechanism"]["final"];
    assert_eq!(f["class"], "face slip", "{f}");
    let trace: Vec<[f64; 2]> = serde_json::from_value(f["trace"].clone()).unwrap();
    let drawn: Vec<[f64; 2]> = e.lines[0].points.iter().map(|p| [p.x, p.y]).collect();
    assert!(trace.len() >= 2);
    assert_eq!(drawn, trace, "the traced line strip is the reading's trace");
    let angle = format!("{:.1}°", f["angle_deg"].as_f64().unwrap());
    assert!(
        e.texts[0].text.starts_with("face slip") && e.texts[0].text.contains(&angle),
        "{}",
        e.texts[0].text
    );
    // the tagged mean: monitor_E.csv's column, frame by frame
    let csv = std::fs::read_to_string(kin.join("monitor_E.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let tagged = &m["/viz/monitor_tagged"];
    assert_eq!(tagged.len(), rows.len());
    for ((_, d), row) in tagged.iter().zip(&rows) {
        let j: serde_json::Value = serde_json::from_slice(d).unwrap();
        let want: Option<f64> = (!row[1].is_empty()).then(|| row[1].parse().unwrap());
        assert_eq!(j["vy_m_s"].as_f64(), want, "{row:?}");
        assert_eq!(j["in_slope"].to_string(), row[2]);
    }
}

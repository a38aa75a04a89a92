//! A study's records (src/study/records.rs) through the study's own code
//! path: a tiny study stopped part-way (a subset first, then a deadline that
//! starts nothing), its run directory deleted, and resumed from its records
//! gives the summary of the same study run without a stop, byte for byte,
//! and the same records; a record of another engine is refused, accepted
//! with `--accept-mixed` (the summary says so) and rerun with
//! `--rerun-stale`; a sweep and the soil rule stopped by their deadline say
//! "k of N runs" and, with their cache and packings gone, rebuild the same
//! summary from their records without running anything; the engine
//! fingerprint ignores the wall clock and sees a changed time step.

mod common;

use slope::presets::paper::Condition;
use slope::study::ensemble::run_study;
use slope::study::options::StudyOptions;
use slope::study::records::RecordsOptions;
use slope::study::StudyError;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

fn packed() -> PathBuf {
    common::packed_slope()
}

fn options(
    out: &Path,
    records: &Path,
    conditions: Vec<Condition>,
    positions: &str,
) -> StudyOptions {
    StudyOptions {
        conditions,
        records: RecordsOptions {
            dir: Some(records.to_path_buf()),
            ..RecordsOptions::default()
        },
        ..common::tiny_study(out, positions)
    }
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn text(p: &Path) -> String {
    String::from_utf8(read(p)).unwrap()
}

/// The record files under `dir/rows`, relative, sorted (wall times apart).
fn record_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for level in std::fs::read_dir(dir.join("rows")).unwrap() {
        for f in std::fs::read_dir(level.unwrap().path()).unwrap() {
            let p = f.unwrap().path();
            if !p.to_string_lossy().ends_with(".wall.json") {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

const SUMMARY: [&str; 6] = [
    "rows.csv",
    "summary.md",
    "summary.json",
    "angles.svg",
    "E_velocity_literal.svg",
    "E_velocity_soil.svg",
];

#[test]
fn a_study_stopped_part_way_resumes_from_its_records_to_the_same_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let t = |p: &str| tmp.path().join(p);
    let both = Condition::ALL.to_vec();
    let stop = AtomicBool::new(false);

    // Without a stop.
    let whole = run_study(
        &options(&t("out-a"), &t("rec-a"), both.clone(), "B,D"),
        &stop,
    )
    .unwrap();
    assert_eq!((whole.ran, whole.planned, whole.rows.len()), (4, 4, 4));
    assert!(!whole.deadline_reached);

    // The first stop finishes the soil runs; the second starts nothing
    // before its deadline and writes a partial summary.
    let first = run_study(
        &options(&t("out-b"), &t("rec-b"), vec![Condition::Soil], "B,D"),
        &stop,
    )
    .unwrap();
    assert_eq!(first.ran, 2);
    std::fs::remove_dir_all(t("out-b")).unwrap();
    let mut o = options(&t("out-b"), &t("rec-b"), both.clone(), "B,D");
    o.records.deadline = Some(Duration::ZERO);
    let partial = run_study(&o, &stop).unwrap();
    assert_eq!((partial.ran, partial.rows.len()), (0, 2));
    assert!(partial.deadline_reached);
    let md = text(&t("rec-b/summary.md"));
    assert!(md.starts_with("Partial: 2 of 4 runs"), "{md}");
    assert!(md.contains("literal packing B: not run (deadline)"), "{md}");
    let s: serde_json::Value = serde_json::from_slice(&read(&t("rec-b/summary.json"))).unwrap();
    assert_eq!(
        (&s["records"]["runs_done"], &s["records"]["runs_planned"]),
        (&2.into(), &4.into())
    );
    assert_eq!(
        text(&t("out-b/summary.md")),
        md,
        "the cache holds the same summary"
    );

    // The run directory is gone: the study resumes from the records alone.
    std::fs::remove_dir_all(t("out-b")).unwrap();
    let resumed = run_study(&options(&t("out-b"), &t("rec-b"), both, "B,D"), &stop).unwrap();
    assert_eq!(resumed.ran, 2, "only the literal runs had no record");
    assert!(!t("out-b/runs/soil").exists(), "a soil run ran again");
    assert_eq!(resumed.rows, whole.rows);
    for f in SUMMARY {
        assert!(
            read(&t("rec-b").join(f)) == read(&t("rec-a").join(f)),
            "{f} differs from the study without a stop"
        );
    }
    assert!(!text(&t("rec-b/summary.md")).contains("Partial"));
    // the records themselves are the same bytes
    let files = record_files(&t("rec-a"));
    assert_eq!(files.len(), 4);
    assert_eq!(record_files(&t("rec-b")), files);
    for f in &files {
        assert!(
            read(&t("rec-a").join(f)) == read(&t("rec-b").join(f)),
            "{} differs",
            f.display()
        );
        let kb = read(&t("rec-a").join(f)).len() as f64 / 1e3;
        // a run of the one packing keeps E's curve, 9 frames here
        assert!(kb < 6.0, "{}: {kb} kB", f.display());
    }
    let rec: serde_json::Value =
        serde_json::from_slice(&read(&t("rec-a/rows/soil/B.json"))).unwrap();
    assert_eq!(rec["key"]["position"], "B");
    assert_eq!(rec["commit"], slope::build_info::GIT_COMMIT);
    assert_eq!(rec["engine"].as_str().unwrap().len(), 32);
    assert_eq!(rec["row"]["run_status"], "complete");
    assert!(rec["e_curve"].as_array().unwrap().len() > 5);
    assert!(t("rec-a/rows/soil/B.wall.json").is_file());
}

#[test]
fn a_record_of_another_engine_is_refused_unless_mixed_engines_are_accepted() {
    let tmp = tempfile::tempdir().unwrap();
    let (out, rec) = (tmp.path().join("out"), tmp.path().join("rec"));
    let stop = AtomicBool::new(false);
    let o = options(&out, &rec, vec![Condition::Soil], "B");
    assert_eq!(run_study(&o, &stop).unwrap().ran, 1);
    let path = rec.join("rows/soil/B.json");
    let own = text(&path);
    let summary = text(&rec.join("summary.md"));
    let v: serde_json::Value = serde_json::from_str(&own).unwrap();
    let engine = v["engine"].as_str().unwrap().to_string();
    let other = "0".repeat(32);
    std::fs::write(&path, own.replace(&engine, &other)).unwrap();

    // refused: the stale record with the command that reruns it; no summary
    let e = run_study(&o, &stop).unwrap_err();
    assert!(matches!(e, StudyError::StaleRecords { .. }), "{e}");
    let said = e.to_string();
    assert!(
        said.contains(&format!("stale: {} (engine {other})", path.display())),
        "{said}"
    );
    assert!(
        said.contains("rerun: slope-sim study job --condition soil --position B")
            && said.contains(&format!("--record {}", path.display())),
        "{said}"
    );
    assert!(
        said.contains("slope-sim study paper --rerun-stale"),
        "{said}"
    );
    assert_eq!(
        text(&rec.join("summary.md")),
        summary,
        "the summary was rewritten"
    );

    // accepted: nothing runs, and the summary says the engines are mixed
    let mut mixed = o.clone();
    mixed.records.accept_mixed = true;
    assert_eq!(run_study(&mixed, &stop).unwrap().ran, 0);
    let md = text(&rec.join("summary.md"));
    assert!(
        md.starts_with(&format!(
            "Mixed engines (--accept-mixed): 1 of engine {other}."
        )),
        "{md}"
    );
    let s: serde_json::Value = serde_json::from_str(&text(&rec.join("summary.json"))).unwrap();
    assert_eq!(s["records"]["mixed_engines_accepted"], true);
    assert!(text(&out.join("index.html")).contains("MIXED ENGINES"));

    // rerun: the record is this engine's again, byte for byte
    let mut again = o.clone();
    again.records.rerun_stale = true;
    assert_eq!(run_study(&again, &stop).unwrap().ran, 1);
    assert_eq!(text(&path), own);
    assert_eq!(text(&rec.join("summary.md")), summary);
}

fn slope(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_sweep_past_its_deadline_is_partial_and_rebuilds_from_its_records_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let (spec, packings) = common::tiny_sweep(
        tmp.path(),
        "[rule]\nangle_width_deg = 10.0\nrate_width = 0.5\ntime_width_s = 0.05\nvelocity_width_m_s = 0.05\ncount_width = 4.0\n",
    );
    let (out, rec) = (tmp.path().join("out"), tmp.path().join("rec"));
    let sweep = |extra: &[&str]| {
        let mut a = vec![
            "study",
            "accuracy",
            "--spec",
            spec.to_str().unwrap(),
            "--packings",
            packings.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--records",
            rec.to_str().unwrap(),
            "-q",
        ];
        a.extend_from_slice(extra);
        slope(&a)
    };
    let said = ok(&sweep(&["--deadline", "0s"]));
    assert!(said.contains("0 of 2 runs (0 ran now)"), "{said}");
    assert!(said.contains("the deadline passed"), "{said}");
    let md = text(&rec.join("levels.md"));
    assert!(md.contains("Partial: 0 of 2 runs"), "{md}");
    assert!(md.contains("| `base` | base | 0 of 1 (0) |"), "{md}");
    let bad = slope(&[
        "study",
        "accuracy",
        "--spec",
        spec.to_str().unwrap(),
        "--out",
        "x",
        "--deadline",
        "soon",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("write e.g. 2h30m"));

    let said = ok(&sweep(&[]));
    assert!(said.contains("2 of 2 runs (2 ran now)"), "{said}");
    let files = [
        "rows.csv",
        "packings.csv",
        "levels.md",
        "levels.json",
        "effects.svg",
        "scatter.svg",
    ];
    let before: Vec<Vec<u8>> = files.iter().map(|f| read(&rec.join(f))).collect();
    assert!(!text(&rec.join("levels.md")).contains("Partial"));
    let walls = text(&rec.join("walls.md"));
    assert!(
        walls.contains("Pick (the fastest level that passes"),
        "{walls}"
    );
    assert_eq!(
        text(&rec.join("packings.csv"))
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .next(),
        Some("paper/seed-1.mcap")
    );
    // the cache and the packings gone: nothing runs, nothing is prepared
    std::fs::remove_dir_all(&out).unwrap();
    std::fs::remove_dir_all(&packings).unwrap();
    let said = ok(&sweep(&[]));
    assert!(said.contains("2 of 2 runs (0 ran now)"), "{said}");
    assert!(!packings.exists() || std::fs::read_dir(&packings).unwrap().next().is_none());
    for (f, b) in files.iter().zip(&before) {
        assert!(
            read(&rec.join(f)) == *b,
            "{f} differs when rebuilt from the records"
        );
    }
    // the machine's part is rebuilt from the wall times beside the records
    assert_eq!(text(&rec.join("walls.md")), walls);
}

#[test]
fn the_engine_fingerprint_is_the_runs_content_not_its_wall_clock() {
    use slope::replay::Log;
    use slope::study::fingerprint::{digest_log, engine_fingerprint, CANONICAL_DURATION_S};
    use slope::study::job::{run_job, RunJob};
    let tmp = tempfile::tempdir().unwrap();
    // The blanking, on logs that differ in known fields only: the
    // wall-clock rate and the code version leave the digest alone, a
    // physical field changes it. (A real run's rate is a matter of the
    // machine's speed: it can be 0 in every frame of a short run.)
    let synthetic = |name: &str, rate: f64, version: &str, ke_scale: f64| {
        use slope::record::synthetic::{Synthetic, SyntheticRun};
        use slope::record::{McapOptions, McapSink, RunStatus, Sink};
        let syn = Synthetic::new(SyntheticRun {
            particles: 40,
            frames: 4,
            events_per_frame: 1,
            ..Default::default()
        });
        let path = tmp.path().join(name);
        let mut sink = McapSink::create(&path, McapOptions::default()).unwrap();
        let mut scene = syn.scene();
        scene.code_version = version.into();
        sink.scene(&scene).unwrap();
        for k in 0..4 {
            sink.particles(&syn.particles(k)).unwrap();
            let mut st = syn.stats(k);
            st.steps_per_second = rate;
            st.kinetic_energy *= ke_scale;
            sink.stats(&st).unwrap();
            for e in syn.events(k) {
                sink.event(&e).unwrap();
            }
        }
        sink.finish(&RunStatus::complete(2000, 1.0)).unwrap();
        digest_log(&Log::open(&path).unwrap()).unwrap()
    };
    let base = synthetic("s0.mcap", 1e4, "slope 0.1.0 (commit a)", 1.0);
    assert_eq!(
        base,
        synthetic("s1.mcap", 3.7e5, "slope 0.1.0 (commit b)", 1.0)
    );
    assert_ne!(
        base,
        synthetic("s2.mcap", 1e4, "slope 0.1.0 (commit a)", 1.0 + 1e-12),
        "a physical field changed, the same digest"
    );
    let job = |name: &str, dt_fraction: Option<f64>| RunJob {
        condition: "soil".into(),
        seed: None,
        position: "B".into(),
        packing: packed(),
        duration_s: CANONICAL_DURATION_S,
        frame_interval_s: 0.5e-3,
        smooth_s: 1e-3,
        dir: tmp.path().join(name),
        variant: slope::study::variant::Variant {
            dt_fraction,
            ..Default::default()
        },
        geometry: Default::default(),
        record: None,
        e_curve: false,
    };
    let stop = AtomicBool::new(false);
    let (a, b, c) = (job("a", None), job("b", None), job("c", Some(0.3)));
    for j in [&a, &b, &c] {
        assert_eq!(run_job(j, &stop).unwrap().run_status, "complete");
    }
    // the same job twice, the same digest; another time step, another
    let digest = |j: &RunJob| digest_log(&Log::open(j.log()).unwrap()).unwrap();
    assert_eq!(digest(&a), digest(&b));
    assert_ne!(digest(&a), digest(&c), "another time step, the same digest");
    // the fingerprint is that run's digest, from the packing built into the binary
    let f = engine_fingerprint(&tmp.path().join("fp")).unwrap();
    assert_eq!(f, digest(&a));
    assert!(
        !tmp.path().join("fp").exists(),
        "the scratch run is left behind"
    );
}

#[test]
fn the_soil_rule_resumes_from_its_records() {
    use slope::study::soil_rule::{run, SoilRuleOptions};
    let tmp = tempfile::tempdir().unwrap();
    let (out, rec) = (tmp.path().join("out"), tmp.path().join("rec"));
    let o = |deadline: Option<Duration>| SoilRuleOptions {
        seeds: vec![101],
        scales: vec![1e-2, 1e-3],
        duration: 2e-3,
        out: out.clone(),
        jobs: 2,
        progress: false,
        records: RecordsOptions {
            dir: Some(rec.clone()),
            deadline,
            ..RecordsOptions::default()
        },
        ..SoilRuleOptions::default()
    };
    // the committed packing stands for seed 101's
    std::fs::create_dir_all(out.join("packings")).unwrap();
    std::fs::copy(packed(), out.join("packings/seed-101.mcap")).unwrap();
    let partial = run(&o(Some(Duration::ZERO))).unwrap();
    assert_eq!(
        (partial.ran, partial.rows.len(), partial.planned),
        (0, 0, 2)
    );
    assert!(partial.deadline_reached);
    assert!(text(&rec.join("summary.md")).starts_with("Partial: 0 of 2 runs"));
    let whole = run(&o(None)).unwrap();
    assert_eq!((whole.ran, whole.rows.len()), (2, 2));
    assert!(!whole.deadline_reached);
    assert!(rec.join("rows/scale-1e-3/seed-101.json").is_file());
    let summary = (
        read(&rec.join("summary.md")),
        read(&rec.join("summary.json")),
    );
    // the cache and the packing gone: rebuilt from the records, nothing runs
    std::fs::remove_dir_all(&out).unwrap();
    let again = run(&o(None)).unwrap();
    assert_eq!(again.ran, 0);
    assert!(!out.join("packings").exists(), "a packing was prepared");
    // the rows again, their wall times from beside the records
    assert_eq!(again.rows, whole.rows);
    assert!(
        (
            read(&rec.join("summary.md")),
            read(&rec.join("summary.json"))
        ) == summary
    );
}

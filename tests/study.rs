//! `slope-sim study paper` through its own code path: a tiny study of one
//! packing (both conditions, two positions, a few ms) writes every report
//! file, one row per run whose cells come from the run's own outputs, and a
//! page whose every image exists; a tiny ensemble (two packings) writes the
//! summary's statistics and claims, and is resumed without running again;
//! the errors a user meets first.

mod common;

use slope::presets::paper::Condition;
use slope::study::ensemble::run_study;
use slope::study::options::{parse_positions, StudyOptions};
use slope::study::row::RunRow;
use slope::study::StudyError;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn packed() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap")
}

fn options(out: &Path, positions: &str) -> StudyOptions {
    common::tiny_study(out, positions)
}

fn read_json(p: &Path) -> serde_json::Value {
    serde_json::from_str(
        &std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())),
    )
    .unwrap()
}

#[test]
fn tiny_study_of_one_packing_writes_a_row_per_run() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let report = run_study(&options(&out, "B,D"), &AtomicBool::new(false)).unwrap();
    for f in [
        "index.html",
        "rows.csv",
        "summary.md",
        "summary.json",
        "angles.svg",
        "jobs.txt",
        "jobs.json",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(report.rows.len(), 4, "2 conditions x 2 positions");
    assert!(report.failures().is_empty(), "{:?}", report.failures());
    for c in ["literal", "soil"] {
        for p in ["B", "D"] {
            let dir = out.join("runs").join(c).join(p);
            for f in [
                "run.mcap",
                "row.json",
                "kinematics/kinematics.json",
                "analysis/summary.json",
            ] {
                assert!(dir.join(f).is_file(), "{c}/{p}/{f} missing");
            }
            // the row's cells are the run's own outputs
            let row: RunRow = serde_json::from_value(read_json(&dir.join("row.json"))).unwrap();
            let kin = read_json(&dir.join("kinematics/kinematics.json"));
            assert_eq!(
                row.class.as_deref(),
                kin["mechanism"]["final"]["class"].as_str()
            );
            assert_eq!(row.bonds_broken, kin["bonds"]["broken"].as_u64());
            assert_eq!(
                row.e_grains,
                kin["monitor"]["tagged"]["grains"]
                    .as_u64()
                    .map(|n| n as usize)
            );
            assert!(
                row.e_grains.unwrap() >= 5,
                "E holds {:?} grains",
                row.e_grains
            );
            let an = read_json(&dir.join("analysis/summary.json"));
            assert_eq!(row.warning_s, an["early_warning"]["trigger_time"].as_f64());
            assert_eq!((row.condition.as_str(), row.position.as_str()), (c, p));
        }
    }
    let rows = std::fs::read_to_string(out.join("rows.csv")).unwrap();
    assert_eq!(rows.lines().count(), 5, "{rows}");
    // one packing: the summary says it is one draw
    assert!(std::fs::read_to_string(out.join("summary.md"))
        .unwrap()
        .starts_with("One packing"));
    assert_eq!(read_json(&out.join("summary.json"))["one_draw"], true);
    // the soil condition ran with no local damping and weaker bonds
    let soil = slope::replay::Log::open(out.join("runs/soil/B/run.mcap")).unwrap();
    let lit = slope::replay::Log::open(out.join("runs/literal/B/run.mcap")).unwrap();
    let (bs, bl) = (soil.scene().bonds.unwrap(), lit.scene().bonds.unwrap());
    assert!(
        (bs.normal_strength / bl.normal_strength - slope::presets::paper::SOIL_BOND_SCALE).abs()
            < 1e-12
    );
    assert!(
        (bs.normal_stiffness / bl.normal_stiffness - slope::presets::paper::SOIL_BOND_SCALE).abs()
            < 1e-12
    );
    assert!(
        lit.scene().scene_toml.contains("local_damping = 0.7"),
        "literal runs with local damping"
    );
    assert!(
        !soil.scene().scene_toml.contains("local_damping"),
        "soil runs undamped (0 is not written)"
    );

    // the page: every image it shows exists
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    let srcs: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert!(srcs.len() > 20, "{} images", srcs.len());
    for s in &srcs {
        assert!(out.join(s).is_file(), "{s} is linked but missing");
    }
    for p in [
        "angles.svg",
        "runs/literal/B/kinematics/mechanism_final.svg",
        "runs/soil/D/analysis/indicators.svg",
    ] {
        assert!(srcs.contains(&p), "{p} not on the page");
    }
}

#[test]
fn tiny_ensemble_writes_statistics_and_claims_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ens");
    // two "packings": copies of the committed one (the prepare jobs find them)
    std::fs::create_dir_all(out.join("packings")).unwrap();
    for s in [1, 2] {
        std::fs::copy(
            packed(),
            out.join("packings").join(format!("seed-{s}.mcap")),
        )
        .unwrap();
    }
    let mut o = options(&out, "A,D");
    o.from = None;
    o.seeds = Some(vec![1, 2]);
    o.conditions = vec![Condition::Soil];
    let first = run_study(&o, &AtomicBool::new(false)).unwrap();
    assert_eq!((first.rows.len(), first.ran), (4, 4));
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["one_draw"], false);
    let c = &s["summaries"][0];
    assert_eq!(
        (
            c["condition"].as_str(),
            c["runs"].as_u64(),
            c["packings"].as_u64()
        ),
        (Some("soil"), Some(4), Some(2))
    );
    let positions: Vec<&str> = c["positions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["position"].as_str().unwrap())
        .collect();
    assert_eq!(positions, ["A", "D"]);
    for p in c["positions"].as_array().unwrap() {
        assert_eq!(p["face_slip"]["n"], 2);
        assert!(
            p["face_slip"]["ci"].is_array(),
            "a Wilson interval for every rate"
        );
    }
    let claims: Vec<&str> = c["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["claim"].as_str().unwrap())
        .collect();
    assert!(
        claims.contains(&"no slip surface at D")
            && claims.contains(&"the topology warns before the slip"),
        "{claims:?}"
    );
    for v in c["claims"].as_array().unwrap() {
        // two packings are fewer than a verdict needs
        assert_eq!(v["verdict"], "not resolved", "{v}");
    }
    let v2 = s["claims_v2"].as_array().expect("the v2 claims table");
    let ids: Vec<&str> = v2.iter().map(|c| c["id"].as_str().unwrap()).collect();
    for id in ["2", "3a", "3b", "4", "5", "6", "7a", "7b", "8"] {
        assert!(ids.contains(&id), "claim {id} in {ids:?}");
    }
    for c in v2 {
        // two packings are fewer than a verdict needs
        assert_eq!(c["verdict"], "not resolved", "{c}");
        assert!(c["null"].as_str().is_some_and(|n| !n.is_empty()), "{c}");
    }
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(md.starts_with("## Claims table v2"), "{md}");
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("The paper&#39;s claims") || html.contains("The paper's claims"),
        "claims on the page"
    );
    // the manifest lists every job as a command
    let jobs = std::fs::read_to_string(out.join("jobs.txt")).unwrap();
    assert_eq!(
        jobs.lines()
            .filter(|l| l.starts_with("slope-sim study job "))
            .count(),
        4
    );
    assert_eq!(
        jobs.lines()
            .filter(|l| l.starts_with("slope-sim prepare "))
            .count(),
        2
    );
    // resumed: nothing runs again, the same rows and summary
    let rows_before = std::fs::read_to_string(out.join("rows.csv")).unwrap();
    let again = run_study(&o, &AtomicBool::new(false)).unwrap();
    assert_eq!(again.ran, 0);
    assert_eq!(again.rows, first.rows);
    assert_eq!(
        std::fs::read_to_string(out.join("rows.csv")).unwrap(),
        rows_before
    );
}

#[test]
fn unknown_position_lists_the_valid_ones() {
    let e = parse_positions("B,E").unwrap_err().to_string();
    assert!(e.contains("`E`"), "{e}");
    for v in ["A (x = -52.5 mm)", "B", "C", "D (x = -82.5 mm)"] {
        assert!(e.contains(v), "{e}");
    }
    let e = parse_positions("b,B").unwrap_err();
    assert!(matches!(e, StudyError::DuplicatePosition { .. }), "{e}");
    assert_eq!(parse_positions("d, a").unwrap()[1].letter, "A");
}

#[test]
fn unwritable_out_dir_fails_before_any_run() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let t = std::time::Instant::now();
    let e = run_study(&options(&file.join("study"), "B"), &AtomicBool::new(false)).unwrap_err();
    assert!(matches!(e, StudyError::OutputDir(_)), "{e}");
    assert!(
        e.to_string()
            .contains("cannot write to the output directory"),
        "{e}"
    );
    assert!(t.elapsed().as_secs_f64() < 5.0, "it ran something first");
}

#[test]
fn from_a_log_without_checkpoint_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let mut o = options(&tmp.path().join("study"), "B");
    o.from = Some(tmp.path().join("missing.mcap"));
    let e = run_study(&o, &AtomicBool::new(false)).unwrap_err();
    assert!(matches!(e, StudyError::Source { .. }), "{e}");
}

//! `slope-sim study` orchestration (issue 7): a tiny study of two positions
//! from the committed packed slope writes the report files, one table row per
//! position with the paper's angles, cells taken from each position's own
//! kinematics and analysis outputs, and a page whose every image exists.
//! Plus the errors a user meets first (unknown letter, unwritable DIR, bad --from).

use slope::study::run::{parse_positions, run_study, StudyOptions};
use slope::study::StudyError;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

fn packed() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap")
}

fn options(out: &Path, positions: &str) -> StudyOptions {
    StudyOptions {
        positions: parse_positions(positions).unwrap(),
        duration: 4e-3,
        frame_interval: 0.5e-3,
        from: Some(packed()),
        out: out.to_path_buf(),
        threads: 1,
        jobs: 2,
        smooth: None,
        every: 1,
        progress: false,
        command: "test".into(),
    }
}

fn csv_rows(text: &str) -> Vec<std::collections::HashMap<String, String>> {
    // The notes column may be quoted with commas inside; it is the last one.
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    lines
        .map(|l| {
            let (head, notes) = match l.find(",\"") {
                Some(k) => (&l[..k], l[k + 1..].to_string()),
                None => {
                    let k = l.rfind(',').unwrap();
                    (&l[..k], l[k + 1..].to_string())
                }
            };
            let mut f: Vec<String> = head.split(',').map(String::from).collect();
            f.push(notes);
            assert_eq!(f.len(), header.len(), "{l}");
            header.iter().cloned().zip(f).collect()
        })
        .collect()
}

#[test]
fn tiny_study_writes_a_row_per_position_with_the_papers_angles() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("study");
    let report = run_study(&options(&out, "B,D"), &AtomicBool::new(false)).unwrap();
    for f in [
        "index.html",
        "summary.csv",
        "summary.md",
        "study.json",
        "E_velocity.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for p in ["B", "D"] {
        for f in [
            "run.mcap",
            "kinematics/kinematics.json",
            "analysis/summary.json",
        ] {
            assert!(out.join(p).join(f).is_file(), "{p}/{f} missing");
        }
    }
    assert_eq!(report.rows.len(), 2);
    assert!(report.failures().is_empty(), "{:?}", report.failures());

    let rows = csv_rows(&std::fs::read_to_string(out.join("summary.csv")).unwrap());
    assert_eq!(rows.len(), 2, "one row per position");
    assert_eq!(rows[0]["position"], "B");
    assert_eq!(rows[1]["position"], "D");
    // The paper (§3.3): 40° at B, no slip surface at D.
    assert_eq!(rows[0]["paper_angle_deg"], "40");
    assert_eq!(rows[0]["paper_slip_surface"], "true");
    assert_eq!(rows[1]["paper_angle_deg"], "");
    assert_eq!(rows[1]["paper_slip_surface"], "false");
    assert_eq!(rows[0]["x_m"].parse::<f64>().unwrap(), -0.0625);
    assert_eq!(rows[1]["x_m"].parse::<f64>().unwrap(), -0.0825);

    // The cells come from each position's own outputs.
    for (row, p) in rows.iter().zip(["B", "D"]) {
        let kin: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(p).join("kinematics/kinematics.json")).unwrap(),
        )
        .unwrap();
        let no_slip = kin["slip"]["no_slip_surface"].as_bool() == Some(true);
        assert_eq!(row["slip_surface"], (!no_slip).to_string(), "{p}");
        if !no_slip {
            let a: f64 = row["slip_angle_deg"].parse().unwrap();
            assert_eq!(a, kin["slip"]["angle_deg"].as_f64().unwrap());
        }
        assert_eq!(
            row["bonds_broken"].parse::<u64>().unwrap(),
            kin["bonds"]["broken"].as_u64().unwrap()
        );
        match kin["monitor"]["upward_peak"]["time_s"].as_f64() {
            Some(t) => assert_eq!(row["e_up_peak_s"].parse::<f64>().unwrap(), t),
            None => assert_eq!(row["e_up_peak_s"], ""),
        }
        let an: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(out.join(p).join("analysis/summary.json")).unwrap(),
        )
        .unwrap();
        match an["early_warning"]["trigger_time"].as_f64() {
            Some(t) => assert_eq!(row["warning_trigger_s"].parse::<f64>().unwrap(), t),
            None => assert_eq!(row["warning_trigger_s"], ""),
        }
        assert_eq!(row["run_status"], "complete");
    }

    // Markdown: header, rule, two rows with the paper's column.
    let md = std::fs::read_to_string(out.join("summary.md")).unwrap();
    let table: Vec<&str> = md.lines().take_while(|l| l.starts_with('|')).collect();
    assert_eq!(table.len(), 4, "{md}");
    assert!(
        table[2].starts_with("| B (-62.5 mm) |") && table[2].contains("| 40° |"),
        "{md}"
    );
    assert!(
        table[3].starts_with("| D (-82.5 mm) |") && table[3].contains("| none |"),
        "{md}"
    );

    // The page: a table row per position, and every image it shows exists.
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert_eq!(html.matches("<tr><td>").count(), 2);
    let srcs: Vec<&str> = html
        .split("<img src=\"")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert!(srcs.len() > 10, "{} images", srcs.len());
    for s in &srcs {
        assert!(out.join(s).is_file(), "{s} is linked but missing");
    }
    for p in ["B/kinematics/monitor_E.svg", "D/analysis/indicators.svg"] {
        assert!(srcs.contains(&p), "{p} not on the page");
    }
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
    assert!(matches!(e, StudyError::OutputDir { .. }), "{e}");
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

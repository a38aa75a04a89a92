//! `slope-topo ph` through the binary: outputs, and clear errors on bad input.
use std::path::PathBuf;
use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_slope-topo"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

fn file(dir: &tempfile::TempDir, name: &str, text: &str) -> String {
    let p: PathBuf = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const SQUARE: &str = "# unit square\nx,y\n0,0\n1,0\n1,1\n0,1\n";

#[test]
fn json_output_of_unit_square() {
    let d = tempfile::tempdir().unwrap();
    let p = file(&d, "sq.csv", SQUARE);
    let (code, out, err) = run(&["ph", "--points", &p, "--threshold", "3"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dim0"].as_array().unwrap().len(), 4);
    assert_eq!(v["dim0"][3], serde_json::json!([0.0, null]));
    assert_eq!(v["dim1"], serde_json::json!([[1.0, 2f64.sqrt()]]));
}

#[test]
fn javaplex_csv_text_out_and_plot() {
    let d = tempfile::tempdir().unwrap();
    let p = file(&d, "sq.csv", SQUARE);
    let (code, out, _) = run(&[
        "ph",
        "--points",
        &p,
        "--javaplex",
        "3,20",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 0);
    assert!(
        out.contains("0,0,0.9") && out.contains("1,0.9") && out.contains("0,0,inf"),
        "{out}"
    );
    let (code, out, _) = run(&["ph", "--points", &p, "--javaplex", "3,1000"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!((v["dim1"][0][0].as_f64().unwrap() - 0.999).abs() < 1e-12);
    assert!((v["dim1"][0][1].as_f64().unwrap() - 1.413).abs() < 1e-12);
    let svg = d.path().join("b.svg");
    let outf = d.path().join("b.txt");
    let (code, _, err) = run(&[
        "ph",
        "--points",
        &p,
        "--format",
        "text",
        "--out",
        outf.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(outf)
        .unwrap()
        .starts_with("H0: 4 bars"));
    assert!(std::fs::read_to_string(svg).unwrap().contains("<svg"));
}

#[test]
fn distance_matrix_input() {
    let d = tempfile::tempdir().unwrap();
    let s = 2f64.sqrt();
    let m = format!("0 1 {s} 1\n1 0 1 {s}\n{s} 1 0 1\n1 {s} 1 0\n");
    let p = file(&d, "m.csv", &m);
    let (code, out, err) = run(&["ph", "--distance-matrix", &p]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dim1"].as_array().unwrap().len(), 1);
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let (code, _, err) = run(args);
    assert_eq!(code, 2, "expected failure for {args:?}, stderr {err}");
    for n in needles {
        assert!(err.contains(n), "stderr {err:?} lacks {n:?}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_inputs_are_clear_errors() {
    let d = tempfile::tempdir().unwrap();
    let empty = file(&d, "empty.csv", "");
    fails_with(&["ph", "--points", &empty], &["empty.csv", "no points"]);
    let header_only = file(&d, "h.csv", "x,y\n# nothing\n");
    fails_with(&["ph", "--points", &header_only], &["no points"]);
    let nan = file(&d, "nan.csv", "0,0\n1,nan\n");
    fails_with(
        &["ph", "--points", &nan],
        &["nan.csv:2", "'nan'", "not finite"],
    );
    let word = file(&d, "w.csv", "0,0\n1,abc\n");
    fails_with(
        &["ph", "--points", &word],
        &["w.csv:2", "'abc'", "not a number"],
    );
    let ragged = file(&d, "r.csv", "0,0\n1,2,3\n");
    fails_with(
        &["ph", "--points", &ragged],
        &["r.csv:2", "same number of columns"],
    );
    let nonsq = file(&d, "ns.csv", "0,1,2\n1,0,3\n");
    fails_with(
        &["ph", "--distance-matrix", &nonsq],
        &["ns.csv", "not square"],
    );
    let asym = file(&d, "as.csv", "0,1\n2,0\n");
    fails_with(
        &["ph", "--distance-matrix", &asym],
        &["not symmetric", "d(0,1) = 1"],
    );
    let negd = file(&d, "neg.csv", "0,-1\n-1,0\n");
    fails_with(&["ph", "--distance-matrix", &negd], &["negative"]);
    let sq = file(&d, "sq.csv", SQUARE);
    fails_with(
        &["ph", "--points", &sq, "--threshold", "-1"],
        &["threshold -1 is negative"],
    );
    fails_with(
        &["ph", "--points", &sq, "--max-dim", "3"],
        &["max dimension 3"],
    );
    fails_with(
        &["ph", "--points", "/nonexistent/p.csv"],
        &["cannot read /nonexistent/p.csv"],
    );
    let (code, _, err) = run(&["ph", "--points", &sq, "--javaplex", "3"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("MAXF,DIVISIONS"));
}

#[test]
fn one_point_and_duplicates_are_fine() {
    let d = tempfile::tempdir().unwrap();
    let one = file(&d, "one.csv", "3.5 4.5\n");
    let (code, out, _) = run(&["ph", "--points", &one]);
    assert_eq!(code, 0);
    assert_eq!(out.trim(), r#"{"dim0":[[0.0,null]],"dim1":[]}"#);
    let dup = file(&d, "dup.csv", "1,1\n1,1\n1,1\n");
    let (code, out, _) = run(&["ph", "--points", &dup, "--max-dim", "2"]);
    assert_eq!(code, 0);
    assert_eq!(out.trim(), r#"{"dim0":[[0.0,null]],"dim1":[],"dim2":[]}"#);
    let three_d = file(&d, "p3.csv", "0 0 0\n1 0 0\n1 1 0\n0 1 0\n");
    let (code, out, _) = run(&["ph", "--points", &three_d]);
    assert_eq!(code, 0);
    assert!(
        out.contains(r#""dim1":[[1.0,1.4142135623730951]]"#),
        "{out}"
    );
}

#[test]
fn filtered_graph_input() {
    let d = tempfile::tempdir().unwrap();
    // a 4-cycle whose last edge closes a loop at -1 (superlevel of force 1)
    let e = file(&d, "e.csv", "u,v,value\n0,1,-5\n1,2,-4\n2,3,-3\n3,0,-1\n");
    let b = file(&d, "b.csv", "-5\n-5\n-4\n-3\n-2\n");
    let (code, out, err) = run(&["ph", "--edges", &e, "--vertex-births", &b]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["dim1"], serde_json::json!([[-1.0, null]]));
    assert_eq!(v["dim0"].as_array().unwrap().len(), 2, "{out}");
    let bad = file(&d, "bad.csv", "0,1.5,2\n");
    fails_with(&["ph", "--edges", &bad], &["bad.csv:1", "vertex id 1.5"]);
    let short = file(&d, "s.csv", "-1\n");
    fails_with(
        &["ph", "--edges", &e, "--vertex-births", &short],
        &["1 births", "vertex 3"],
    );
}

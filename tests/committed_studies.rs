//! The committed studies' summaries are what their committed records give.
//! Each study is rebuilt by this binary from a copy of its records, with a
//! deadline that starts no job, so nothing is simulated; every file of its
//! summary must come out byte for byte as committed, and no summary file
//! may be missing from the repository. A summary left behind by an older
//! binary, or edited by hand, fails here: rerun the command in the message
//! and commit what it writes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `from` copied into `to`, directories included.
fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// The files of `dir` itself, not under `rows/`, sorted.
fn summary_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Rebuilds the study committed in `recordings/<name>` with `args` (the
/// records' and output directories are added) and compares its summary.
/// `refused` is the one error the command may end with: the committed
/// study's own failed runs, which it reports after writing everything.
fn rebuilds_byte_for_byte(name: &str, args: &[&str], refused: Option<&str>) {
    let committed = root().join("recordings").join(name);
    let tmp = tempfile::tempdir().unwrap();
    let records = tmp.path().join(name);
    copy_tree(&committed, &records);
    let out = tmp.path().join("cache");
    let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(args)
        .arg("--records")
        .arg(&records)
        .arg("--out")
        .arg(&out)
        .args(["--deadline", "0s", "--quiet"])
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    match refused {
        None => assert!(o.status.success(), "{name}: {said}"),
        Some(why) => assert!(
            o.status.success() || said.contains(why),
            "{name}: the only error allowed is {why:?}; it said: {said}"
        ),
    }
    let rerun = format!(
        "slope-sim {} --records recordings/{name} --out DIR --deadline 0s",
        args.join(" ")
    );
    let before = summary_files(&committed);
    let after = summary_files(&records);
    let missing: Vec<&String> = after.iter().filter(|f| !before.contains(f)).collect();
    assert!(
        missing.is_empty(),
        "recordings/{name} lacks {missing:?}, which its records give: run `{rerun}` and commit them"
    );
    for f in &before {
        let a = std::fs::read(committed.join(f)).unwrap();
        let b = std::fs::read(records.join(f)).unwrap();
        assert!(
            a == b,
            "recordings/{name}/{f} is not what its records give: run `{rerun}` and commit it"
        );
    }
}

#[test]
fn the_paper_ensemble_summary_is_what_its_records_give() {
    rebuilds_byte_for_byte(
        "ensemble",
        &[
            "study",
            "paper",
            "--condition",
            "both",
            "--seeds",
            "1..15",
            "--duration",
            "0.5s",
        ],
        Some("3 run(s) did not run through"),
    );
}

#[test]
fn the_sensitivity_summary_is_what_its_records_give() {
    rebuilds_byte_for_byte(
        "sensitivity",
        &[
            "study",
            "sensitivity",
            "--spec",
            "recordings/sensitivity/spec.toml",
        ],
        None,
    );
}

#[test]
fn the_accuracy_summaries_are_what_their_records_give() {
    for name in ["accuracy", "accuracy-noise-floor"] {
        let spec = format!("recordings/{name}/spec.toml");
        rebuilds_byte_for_byte(name, &["study", "accuracy", "--spec", &spec], None);
    }
}

#[test]
fn accuracy_rule_v2_is_what_its_records_give_and_its_wall_times_name_its_pick() {
    rebuilds_byte_for_byte(
        "accuracy-v2",
        &[
            "study",
            "accuracy",
            "--spec",
            "recordings/accuracy-v2/spec.toml",
        ],
        None,
    );
    let dir = root().join("recordings/accuracy-v2");
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap();
    let floor_pick = read("floor.md")
        .split("Pick: **")
        .nth(1)
        .and_then(|s| s.split("**").next())
        .map(str::to_owned)
        .expect("floor.md states its pick");
    let walls = read("walls.md");
    assert!(
        walls.contains(&format!(
            "The spec's pick is accuracy rule v2's (`floor.md`): **{floor_pick}**."
        )),
        "walls.md must give floor.md's pick, {floor_pick:?}, as the spec's: {walls}"
    );
}

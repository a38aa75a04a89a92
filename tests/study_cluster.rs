//! `study paper --emit-jobs` and `study collect` end to end, with bash
//! standing in for Slurm (each task of the runs' batch script run as the
//! scheduler would: its array index in the environment, its output in its
//! log): the collected summary is byte for byte the local run's, collecting
//! twice writes the same bytes, and a job whose manifest line is broken is
//! listed with its rerun command and held by no statistic. `tools/slurm_ci.sh`
//! runs the same through a real `sbatch`.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> &'static str {
    env!("CARGO_BIN_EXE_slope-sim")
}

fn packed() -> std::path::PathBuf {
    common::packed_slope()
}

const STUDY: [&str; 10] = [
    "--condition",
    "soil",
    "--positions",
    "B,D",
    "--duration",
    "4ms",
    "--frame-interval",
    "0.5ms",
    "--smooth",
    "1ms",
];

fn slope(args: &[&str]) -> Output {
    Command::new(bin()).args(args).output().unwrap()
}

fn ok(o: &Output) -> String {
    assert!(
        o.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Runs task `task` of the runs' array the way Slurm would.
fn run_task(dir: &Path, task: usize) -> bool {
    let log = std::fs::File::create(dir.join(format!("logs/runs-{task}.log"))).unwrap();
    Command::new("bash")
        .arg(dir.join("slurm/runs.sbatch"))
        .env("SLURM_ARRAY_TASK_ID", task.to_string())
        .env("SLURM_ARRAY_JOB_ID", "7")
        .stdout(log.try_clone().unwrap())
        .stderr(log)
        .status()
        .unwrap()
        .success()
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn emitted_jobs_collect_into_the_local_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let (emit, local) = (tmp.path().join("emit"), tmp.path().join("local"));
    let from = packed().display().to_string();
    let e = emit.display().to_string();
    let mut args = vec!["study", "paper", "--from", &from, "--emit-jobs", &e];
    args.extend(STUDY);
    args.extend(["--slurm-partition", "main"]);
    let said = ok(&slope(&args));
    assert!(said.contains("0 packing job(s) and 2 run job(s)"), "{said}");
    // one packing given: no packings' array, and the runs' array has 2 tasks
    assert!(!emit.join("slurm/prepare.sbatch").exists());
    let script = read(&emit.join("slurm/runs.sbatch"));
    assert!(script.contains("#SBATCH --array=0-1\n"), "{script}");
    assert!(script.contains("\n#SBATCH --partition=main\n"), "{script}");
    let jobs = read(&emit.join("jobs.txt"));
    assert_eq!(jobs.lines().count(), 2);
    for l in jobs.lines() {
        assert!(
            l.starts_with(&format!(
                "{} study job ",
                std::fs::canonicalize(bin()).unwrap().display()
            )),
            "{l}"
        );
        assert!(
            l.contains(&format!(
                "--dir {}/runs/soil/",
                std::fs::canonicalize(&emit).unwrap().display()
            )),
            "{l}"
        );
    }
    // outside a scheduler the script refuses to guess its task
    let bare = Command::new("bash")
        .arg(emit.join("slurm/runs.sbatch"))
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!bare.status.success());
    assert!(String::from_utf8_lossy(&bare.stderr).contains("submit this script with sbatch"));

    // nothing ran yet: collect lists both runs with their commands
    let none = slope(&["study", "collect", &e, "-q"]);
    assert_eq!(none.status.code(), Some(2));
    let said = String::from_utf8_lossy(&none.stderr);
    assert_eq!(said.matches("missing: soil packing").count(), 2, "{said}");
    assert!(
        said.contains("rerun on the cluster: sbatch --array=0,1 "),
        "{said}"
    );

    for t in 0..2 {
        assert!(
            run_task(&emit, t),
            "{}",
            read(&emit.join(format!("logs/runs-{t}.log")))
        );
        let log = read(&emit.join(format!("logs/runs-{t}.log")));
        assert!(log.contains(&format!("SLURM_ARRAY_TASK_ID={t} ")), "{log}");
        assert!(log.trim_end().ends_with("exit status: 0"), "{log}");
    }
    ok(&slope(&["study", "collect", &e, "-q"]));
    let files = [
        "rows.csv",
        "summary.json",
        "summary.md",
        "angles.svg",
        "index.html",
    ];
    let first: Vec<String> = files.iter().map(|f| read(&emit.join(f))).collect();
    ok(&slope(&["study", "collect", &e, "-q"]));
    for (f, before) in files.iter().zip(&first) {
        assert_eq!(
            &read(&emit.join(f)),
            before,
            "{f} changed on a second collect"
        );
    }

    let l = local.display().to_string();
    let mut args = vec![
        "study", "paper", "--from", &from, "--out", &l, "-q", "--jobs", "2",
    ];
    args.extend(STUDY);
    ok(&slope(&args));
    for f in ["rows.csv", "summary.json", "summary.md"] {
        assert_eq!(
            read(&emit.join(f)),
            read(&local.join(f)),
            "{f}: collected != local"
        );
    }
    assert_eq!(read(&local.join("rows.csv")).lines().count(), 3);

    // a broken manifest line: the job fails, collect lists it with the
    // command that reruns it, and no statistic holds it
    let broken = jobs.replacen(
        &format!(
            "--packing {}",
            std::fs::canonicalize(packed()).unwrap().display()
        ),
        "--packing /nonexistent/packed.mcap",
        1,
    );
    assert_ne!(broken, jobs);
    std::fs::write(emit.join("jobs.txt"), &broken).unwrap();
    std::fs::remove_dir_all(emit.join("runs/soil/B")).unwrap();
    assert!(
        !run_task(&emit, 0),
        "a run from a missing packing succeeded"
    );
    let c = slope(&["study", "collect", &e, "-q"]);
    assert_eq!(c.status.code(), Some(2));
    let said = String::from_utf8_lossy(&c.stderr);
    assert!(said.contains("missing: soil packing B: "), "{said}");
    assert!(
        said.contains("jobs.txt line 1 is not this job's command"),
        "{said}"
    );
    assert!(said.contains("the task exited with status 2"), "{said}");
    let rerun = jobs.lines().next().unwrap();
    assert!(said.contains(&format!("  rerun: {rerun}\n")), "{said}");
    assert!(
        said.contains("rerun on the cluster: sbatch --array=0 "),
        "{said}"
    );
    let rows = read(&emit.join("rows.csv"));
    assert_eq!(rows.lines().count(), 2, "{rows}");
    assert!(!rows.lines().skip(1).any(|r| r.contains(",B,")), "{rows}");
    let s: serde_json::Value = serde_json::from_str(&read(&emit.join("summary.json"))).unwrap();
    let missing = s["missing"].as_array().unwrap();
    assert_eq!(missing.len(), 1);
    assert!(
        missing[0].as_str().unwrap().starts_with("soil packing B: "),
        "{s}"
    );
    assert_eq!(
        s["summaries"][0]["runs"], 1,
        "the summary counts only the run it has"
    );
    let md = read(&emit.join("summary.md"));
    assert!(md.starts_with("Partial: 1 of 2 runs"), "{md}");
    assert!(md.contains("\nMissing: 1 of 2 planned runs"), "{md}");
    assert!(read(&emit.join("index.html")).contains("Missing runs"));
}

#[test]
fn collect_of_a_plain_directory_says_what_to_do() {
    let tmp = tempfile::tempdir().unwrap();
    let o = slope(&["study", "collect", &tmp.path().display().to_string()]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("study.json does not read") && e.contains("--emit-jobs DIR"),
        "{e}"
    );
}

/// A sweep through the same path: `study sensitivity --emit-jobs`, the
/// tasks, `study collect`, against the same sweep run locally.
#[test]
fn an_emitted_sweep_collects_to_the_local_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let (spec, packings) = common::tiny_sweep(tmp.path(), "");
    let (s, p) = (spec.to_str().unwrap(), packings.to_str().unwrap());
    let local = tmp.path().join("local");
    ok(&slope(&[
        "study",
        "sensitivity",
        "--spec",
        s,
        "--packings",
        p,
        "--out",
        local.to_str().unwrap(),
        "-q",
    ]));
    let dir = tmp.path().join("emitted");
    ok(&slope(&[
        "study",
        "sensitivity",
        "--spec",
        s,
        "--packings",
        p,
        "--emit-jobs",
        dir.to_str().unwrap(),
        "-q",
    ]));
    for task in 0..2 {
        assert!(run_task(&dir, task), "task {task}");
    }
    ok(&slope(&["study", "collect", dir.to_str().unwrap(), "-q"]));
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert_eq!(read(&dir, "rows.csv"), read(&local, "rows.csv"));
    assert_eq!(read(&dir, "rows.csv").lines().count(), 3);
    let levels = read(&dir, "levels.md");
    assert!(levels.contains("`damping-0.1`"), "{levels}");
    // collecting again writes the same bytes
    ok(&slope(&["study", "collect", dir.to_str().unwrap(), "-q"]));
    assert_eq!(read(&dir, "levels.md"), levels);
}

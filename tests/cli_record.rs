//! `slope-sim record` end to end, and logs that stay valid when a run is
//! interrupted or fails: the file is finished with what was recorded and the
//! reason in its `slope.run` metadata.
mod common;

use slope::config::{load, Scene};
use slope::record::{McapOptions, McapSink, Sink, Topic};
use slope::replay::{Log, Window};
use slope::runs::record::{record, RecordPlan};
use slope::sim::{World, WorldOptions};
use std::path::Path;
use std::process::Command;
use std::sync::atomic::AtomicBool;

fn scene_file() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/scenes/plate-on-pile.toml")
}

#[test]
fn record_command_writes_a_log_the_replay_reads() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("pile.mcap");
    let st = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(["record", "--scene"])
        .arg(scene_file())
        .args([
            "--duration",
            "20ms",
            "--frame-interval",
            "2ms",
            "--contact-events",
            "-q",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let log = Log::open(&out).unwrap();
    assert_eq!(log.scene().radius.len(), 300);
    assert_eq!(log.message_count(Topic::Particles), 11);
    assert!(
        log.message_count(Topic::Events) > 0,
        "contact events expected while the pile settles"
    );
    assert_eq!(log.run_status().unwrap()["status"], "complete");
    // Frames are in time order, 2 ms apart.
    let times = log.frame_times(Topic::Particles).unwrap();
    assert!(
        times
            .windows(2)
            .all(|w| (w[1] - w[0]) as f64 > 1.9e6 && ((w[1] - w[0]) as f64) < 2.1e6),
        "{times:?}"
    );
}

#[test]
fn bad_arguments_get_clear_errors() {
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
            .args(args)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (code, err) = run(&[
        "record",
        "--preset",
        "nope",
        "-q",
        "--out",
        "/nonexistent-dir/x.mcap",
    ]);
    assert_eq!(code, Some(2));
    assert!(
        err.contains("unknown preset `nope`") && err.contains("paper"),
        "{err}"
    );
    let (code, err) = run(&[
        "record",
        "--preset",
        "liggghts-slope",
        "--duration",
        "soon",
        "-q",
    ]);
    assert_eq!(code, Some(2));
    assert!(err.contains("--duration") && err.contains("600ms"), "{err}");
    let (code, err) = run(&["record", "--from", "/nonexistent.mcap", "-q"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("/nonexistent.mcap"), "{err}");
    // A typed 0 is refused with the spelling of "every step"; a bad
    // duration names the flag, from the library's check.
    let out = std::env::temp_dir().join("slope-cli-record-never-written.mcap");
    let out = out.to_str().unwrap();
    for (flag, value, says) in [
        ("--frame-interval", "0ms", "write `step`"),
        (
            "--duration",
            "0ms",
            "--duration 0 s must be a finite time > 0",
        ),
    ] {
        let (code, err) = run(&[
            "record",
            "--preset",
            "liggghts-slope",
            flag,
            value,
            "-q",
            "--out",
            out,
        ]);
        assert_eq!(code, Some(2), "{flag} {value}: {err}");
        assert!(err.contains(says), "{flag} {value}: {err}");
    }
    assert!(!std::path::Path::new(out).exists());
}

fn world(dt_fraction: f64) -> World {
    let mut raw = load(&scene_file()).unwrap().raw;
    raw.run.dt_fraction = Some(dt_fraction);
    World::new(
        Scene::resolve(raw).unwrap(),
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .unwrap()
}

#[test]
fn interrupted_run_finishes_a_valid_log() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("stop.mcap");
    let mut w = world(0.2);
    let mut sink = McapSink::create(&out, McapOptions::default()).unwrap();
    let plan = RecordPlan {
        end_time: 0.01,
        frame_interval: 1e-3,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    let r = record(
        &mut w,
        &mut sink as &mut dyn Sink,
        &plan,
        &AtomicBool::new(true),
    )
    .unwrap();
    assert_eq!(r.outcome.as_str(), "interrupted");
    let log = Log::open(&out).unwrap();
    assert_eq!(log.run_status().unwrap()["status"], "interrupted");
    assert_eq!(
        log.message_count(Topic::Checkpoint),
        1,
        "an interrupted run can be resumed"
    );
}

#[test]
fn failed_run_keeps_what_was_recorded_and_the_error() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("boom.mcap");
    let mut w = world(25.0);
    let mut sink = McapSink::create(&out, McapOptions::default()).unwrap();
    let plan = RecordPlan {
        end_time: 1.0,
        frame_interval: 0.0,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    let err = record(
        &mut w,
        &mut sink as &mut dyn Sink,
        &plan,
        &AtomicBool::new(false),
    )
    .unwrap_err();
    let log = Log::open(&out).unwrap();
    let status = log.run_status().unwrap();
    assert_eq!(status["status"], "failed");
    assert!(status["error"].contains("step"), "{}", status["error"]);
    assert!(format!("{err:#}").contains("step"));
    // Every recorded frame is finite (no NaN reaches the log) and the frames decode.
    let mut n = 0;
    for f in log.frames(Window::ALL).unwrap() {
        let f = f.unwrap();
        assert!(f
            .particles
            .x
            .iter()
            .chain(&f.particles.vy)
            .all(|v| v.is_finite()));
        n += 1;
    }
    assert!(n > 1, "frames before the failure are kept ({n})");
}

#[test]
fn record_phases_prints_one_row_whose_parts_add_up_to_the_step() {
    for threads in ["1", "2"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("pile.mcap");
        let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
            .args(["record", "--scene"])
            .arg(scene_file())
            .args(["--duration", "10ms", "--threads", threads, "--phases", "-q"])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{text}\n{}",
            String::from_utf8_lossy(&o.stderr)
        );
        let rows = common::table_rows(&text, "| threads | steps | step |");
        assert_eq!(rows.len(), 1, "one row for the run:\n{text}");
        let cells = &rows[0];
        assert_eq!(cells[0], threads, "{cells:?}");
        let steps: u64 = cells[1].parse().unwrap();
        let log = Log::open(&out).unwrap();
        let recorded: u64 = log.run_status().unwrap()["steps"].parse().unwrap();
        assert_eq!(recorded, steps, "the row counts the run's steps: {cells:?}");
        common::check_phases_cells(cells, threads.parse().unwrap());
        let outside: f64 = cells[9].parse().unwrap();
        assert!(outside >= 0.0, "{cells:?}");
    }
}

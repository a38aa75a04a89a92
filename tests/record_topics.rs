//! `slope-sim record --topics`: a log holds only the topics asked for. The
//! scene is always recorded (a log without it cannot be replayed); the
//! checkpoint is not mandatory, it is recorded only when asked for (or with
//! the default `all`), and a log without one cannot be resumed from.
use slope::record::Topic;
use slope::replay::{verify, Log};
use std::path::Path;
use std::process::Command;

fn record(out: &Path, topics: &str) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(["record", "-q", "--scene"])
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/scenes/plate-on-pile.toml"))
        .args([
            "--duration",
            "10ms",
            "--frame-interval",
            "2ms",
            "--contact-events",
        ])
        .args(["--topics", topics, "--out"])
        .arg(out)
        .output()
        .unwrap()
}

fn recorded(log: &Log) -> Vec<&'static str> {
    Topic::ALL
        .into_iter()
        .filter(|t| log.message_count(*t) > 0)
        .map(Topic::short_name)
        .collect()
}

#[test]
fn a_log_holds_only_the_topics_asked_for_plus_the_scene() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("some.mcap");
    let o = record(&out, "particles,stats");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(verify(&out).unwrap().ok());
    let log = Log::open(&out).unwrap();
    assert_eq!(recorded(&log), ["scene", "particles", "stats"]);
    // No channel at all for the others, not only no messages.
    let names: Vec<&str> = log.topics().iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["/dem/scene", "/dem/particles", "/dem/stats"]);
    // Frames at 0, 2, ..., 10 ms: the last step ends 0.6 us short of 10 ms,
    // within half a step, so it carries the 10 ms frame.
    assert_eq!(log.message_count(Topic::Particles), 6);
    assert_eq!(log.message_count(Topic::Stats), 6);
    // Without a checkpoint the log cannot be resumed from, and says so.
    let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(["record", "-q", "--from"])
        .arg(&out)
        .arg("--out")
        .arg(dir.path().join("resumed.mcap"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2));
    assert!(err.contains("holds no checkpoint"), "{err}");

    // The default records every topic this scene has (no bonds in it).
    let all = dir.path().join("all.mcap");
    assert!(record(&all, "all").status.success());
    let log = Log::open(&all).unwrap();
    assert_eq!(
        recorded(&log),
        [
            "scene",
            "particles",
            "contacts",
            "plate",
            "stats",
            "events",
            "checkpoint"
        ]
    );
    assert!(log.file_size() > Log::open(&out).unwrap().file_size());
}

#[test]
fn an_unknown_topic_is_refused_with_the_known_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.mcap");
    let o = record(&out, "particles,contact");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--topics: unknown topic `contact`"), "{err}");
    for t in Topic::ALL {
        assert!(err.contains(t.short_name()), "{err}");
    }
    assert!(!out.exists(), "no log is started for a bad command line");
}

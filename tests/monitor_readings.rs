//! Monitoring points in `/dem/stats`: a disc with no grain records no mean
//! (schema v3), so neither the analysis nor a viewer's plot reads a grain at
//! rest there; and older logs, which wrote 0 beside a count of 0, read the
//! same way.
use slope::record::{monitor, Record, Topic};
use slope::replay::{Log, Window};
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

fn stats(log: &Log) -> Vec<slope::record::pb::FrameStats> {
    log.messages(Window::ALL, &[Topic::Stats])
        .unwrap()
        .map(|m| match m.unwrap() {
            Record::Stats(s) => s,
            other => panic!("{other:?}"),
        })
        .collect()
}

#[test]
fn an_empty_disc_records_a_count_and_no_mean() {
    let dir = tempfile::tempdir().unwrap();
    // The example pile with a second monitor in the air above it.
    let mut toml = std::fs::read_to_string(repo("recordings/scenes/plate-on-pile.toml")).unwrap();
    toml.push_str("\n[[monitors]]\nname = \"air\"\nposition = [0.05, 0.08]\nradius = 0.005\n");
    let scene = dir.path().join("pile.toml");
    std::fs::write(&scene, toml).unwrap();
    let out = dir.path().join("pile.mcap");
    let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(["record", "-q", "--duration", "3ms", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = Log::open(&out).unwrap();
    assert_eq!(log.scene().schema_version, 3);
    let all = stats(&log);
    assert_eq!(all.len(), 4, "frames at 0, 1, 2, 3 ms");
    for s in &all {
        assert_eq!(s.monitors.len(), 2);
        let (e, air) = (s.monitors[0], s.monitors[1]);
        assert!(
            e.count > 0 && e.vx.is_some_and(f64::is_finite) && e.vy.is_some(),
            "{e:?}"
        );
        assert_eq!(
            (air.count, air.vx, air.vy),
            (0, None, None),
            "no mean, not a 0"
        );
        // Nothing else carries a monitor value.
        assert!(s.monitor_vx.is_empty() && s.monitor_vy.is_empty() && s.monitor_count.is_empty());
        assert_eq!(monitor::reading(s, 1), Some(air));
    }
}

#[test]
fn older_logs_read_their_monitors_through_the_same_reading() {
    // Schema v2: 50 ms at B as recorded by schema v2 (kept as a fixture); E
    // holds 6-7 grains throughout.
    let log = Log::open(repo("tests/data/paper_b_short_v2.mcap")).unwrap();
    assert_eq!(log.scene().schema_version, 2);
    let all = stats(&log);
    assert_eq!(all.len(), 11);
    for s in &all {
        let r = monitor::reading(s, 0).unwrap();
        assert_eq!(r.count, s.monitor_count[0]);
        assert!(r.count >= 6);
        assert_eq!((r.vx, r.vy), (Some(s.monitor_vx[0]), Some(s.monitor_vy[0])));
    }
    // Schema v1: the packed slope of the crest at x = 0, E holding 11 grains.
    let v1 = Log::open(repo("tests/data/schema_v1_packed.mcap")).unwrap();
    assert_eq!(v1.scene().schema_version, 1);
    let s = &stats(&v1)[0];
    let r = monitor::reading(s, 0).unwrap();
    assert_eq!((r.count, r.vy), (11, Some(s.monitor_vy[0])));
    assert_eq!(monitor::reading(s, 1), None, "one monitor");
}

//! The fault suite of issue 23: damaged logs are refused by every reader (or,
//! with damaged reads allowed, read exactly in their intact parts), `recover`
//! keeps every intact chunk, signals leave a resumable log and the right exit
//! code, and bad command-line input gets a one-line error that names it.

mod common;

use mcap::records::ChunkIndex;
use proptest::prelude::*;
use slope::record::{McapOptions, McapSink, Record, Topic};
use slope::replay::{verify, Log, OpenOptions, ReplayError, Window};
use slope::runs::recover;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

/// A small committed log (160 bonded grains under the plate, 4 ms, a frame
/// every 0.5 ms, two frames a chunk, a checkpoint every 1 ms); remade by
/// `cargo test --release --test reliability -- --ignored write_committed_log`.
const SMALL: &str = "tests/data/pile_chunked.mcap";

const ALLOW: OpenOptions = OpenOptions {
    allow_damaged: true,
};

fn sim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slope-sim"))
}

fn topo() -> Command {
    Command::new(env!("CARGO_BIN_EXE_slope-topo"))
}

fn run(cmd: &mut Command) -> (Option<i32>, String) {
    let out: Output = cmd.stdin(Stdio::null()).output().unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.code(), text)
}

/// `slope-sim record --scene SCENE EXTRA -q --out OUT`.
fn record_cmd(scene: &Path, out: &Path, extra: &[&str]) -> Command {
    let mut c = sim();
    c.args(["record", "--scene"])
        .arg(scene)
        .args(extra)
        .args(["-q", "--out"])
        .arg(out);
    c
}

fn small() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(SMALL)
}

fn flipped(dir: &Path, src: &Path, at: usize, mask: u8, name: &str) -> PathBuf {
    let mut bytes = std::fs::read(src).unwrap();
    bytes[at] ^= mask;
    let out = dir.join(name);
    std::fs::write(&out, bytes).unwrap();
    out
}

/// A copy of `src` with the byte at `back` bytes before the end of its chunk `k` flipped.
fn flipped_chunk(dir: &Path, src: &Path, k: usize, back: u64, mask: u8) -> (PathBuf, ChunkIndex) {
    let ci = Log::open(src).unwrap().summary().chunk_indexes[k].clone();
    let at = (ci.chunk_start_offset + ci.chunk_length - back) as usize;
    (flipped(dir, src, at, mask, &format!("chunk{k}.mcap")), ci)
}

fn stamped(log: &Log) -> Vec<(u64, Record)> {
    let mut it = log.messages(Window::ALL, &Topic::ALL).unwrap();
    let mut v = Vec::new();
    while let Some(m) = it.next_stamped() {
        v.push(m.unwrap());
    }
    v
}

/// Messages in each chunk of `path`, by chunk offset (from its intact message indexes).
fn chunk_message_counts(path: &Path) -> Vec<(u64, u64)> {
    let bytes = std::fs::read(path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    summary
        .chunk_indexes
        .iter()
        .map(|ci| {
            let n = summary
                .read_message_indexes(&bytes, ci)
                .unwrap()
                .values()
                .map(|v| v.len() as u64)
                .sum();
            (ci.chunk_start_offset, n)
        })
        .collect()
}

#[test]
#[ignore = "writes the committed log"]
fn write_committed_log() {
    use slope::config::Scene;
    use slope::runs::record::{record, RecordPlan};
    use slope::sim::{World, WorldOptions};
    let mut raw = common::pile_under_plate();
    raw.run.duration = 4e-3;
    let mut w = World::new(Scene::resolve(raw).unwrap(), WorldOptions::default()).unwrap();
    let mut sink = McapSink::create(
        small(),
        McapOptions {
            flush_every_frames: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let plan = RecordPlan {
        end_time: 4e-3,
        frame_interval: 5e-4,
        dense_start: None,
        checkpoint_every: Some(1e-3),
        progress: false,
    };
    let stop = std::sync::atomic::AtomicBool::new(false);
    record(&mut w, &mut sink, &plan, &stop).unwrap();
}

#[test]
fn the_committed_log_is_sound_and_has_many_chunks() {
    let r = verify(small()).unwrap();
    assert!(r.ok(), "{r}");
    assert!(r.chunks >= 5, "{r}");
}

// ---- Data integrity ----

#[test]
fn a_flipped_chunk_is_refused_with_its_offset_span_and_the_fix() {
    let dir = tempfile::tempdir().unwrap();
    let good = common::synthetic_log(dir.path(), 40);
    let log = Log::open(&good).unwrap();
    let n = log.summary().chunk_indexes[2].chunk_length;
    let (bad, chunk) = flipped_chunk(dir.path(), &good, 2, n - n / 2, 0x40);
    let e = Log::open(&bad)
        .err()
        .expect("a damaged log must be refused");
    assert!(matches!(e, ReplayError::DamagedLog { .. }), "{e}");
    let text = e.to_string();
    for needle in [
        format!("chunk at byte {}", chunk.chunk_start_offset),
        format!(
            "log time {:.6} s .. {:.6} s",
            chunk.message_start_time as f64 * 1e-9,
            chunk.message_end_time as f64 * 1e-9
        ),
        "slope-topo recover".into(),
        "--allow-damaged".into(),
    ] {
        assert!(text.contains(&needle), "`{needle}` missing from: {text}");
    }

    // Allowed: exactly the other chunks' messages, and the damage reported.
    let original = stamped(&log);
    let read = Log::open_with(&bad, &ALLOW).unwrap();
    assert_eq!(read.damage().len(), 1);
    assert_eq!(read.damage()[0].offset, chunk.chunk_start_offset);
    let got = stamped(&read);
    let lost: u64 = chunk_message_counts(&good)
        .iter()
        .filter(|(at, _)| *at == chunk.chunk_start_offset)
        .map(|(_, n)| n)
        .sum();
    assert!(lost > 0);
    assert_eq!(got.len() as u64 + lost, original.len() as u64);
    let kept: Vec<_> = original
        .iter()
        .filter(|(t, _)| !(chunk.message_start_time..=chunk.message_end_time).contains(t))
        .cloned()
        .collect();
    assert!(got == kept, "the intact chunks must read exactly as before");
    let frames = read.frame_times(Topic::Particles).unwrap();
    assert_eq!(frames.len() as u64, read.message_count(Topic::Particles));
}

#[test]
fn a_flipped_message_index_is_refused_not_a_dropped_frame() {
    let dir = tempfile::tempdir().unwrap();
    let good = common::synthetic_log(dir.path(), 30);
    let log = Log::open(&good).unwrap();
    let ci = &log.summary().chunk_indexes[1];
    let channel = log
        .topics()
        .iter()
        .find(|t| t.topic == Some(Topic::Particles))
        .unwrap()
        .channel_id;
    let at = ci.message_index_offsets[&channel];
    // The log time of the first entry: 9 (record head) + 2 (channel) + 4 (byte length).
    let bad = flipped(dir.path(), &good, at as usize + 15, 0x01, "bad.mcap");
    let e = Log::open(&bad).err().expect("refused");
    assert!(e.to_string().contains("is damaged"), "{e}");
    let read = Log::open_with(&bad, &ALLOW).unwrap();
    assert_eq!(
        read.damage().len(),
        1,
        "the chunk with the bad index is skipped"
    );
    assert!(
        read.damage()[0].to_string().contains("message ind"),
        "{}",
        read.damage()[0]
    );
    assert_eq!(
        read.frame_times(Topic::Particles).unwrap().len() as u64,
        read.message_count(Topic::Particles)
    );
}

#[test]
fn a_flip_outside_the_chunks_and_in_the_summary_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let good = common::synthetic_log(dir.path(), 20);
    let bytes = std::fs::read(&good).unwrap();
    let log = Log::open(&good).unwrap();
    // The header's library string (byte 8 + 9 + 4 + 4), and the last summary byte before the footer.
    let footer_at = bytes.len() - 8 - 29;
    for (k, at) in [8 + 9 + 8 + 2, footer_at - 3, footer_at + 12]
        .into_iter()
        .enumerate()
    {
        let bad = flipped(dir.path(), &good, at, 0x04, &format!("bad{k}.mcap"));
        let e = Log::open(&bad)
            .err()
            .unwrap_or_else(|| panic!("flip at {at} not refused"));
        assert!(e.to_string().contains("damaged"), "{e}");
    }
    drop(log);
}

#[test]
fn export_viz_refuses_a_damaged_log_and_allow_damaged_is_turned_away() {
    let dir = tempfile::tempdir().unwrap();
    let src = small();
    let (bad, _) = flipped_chunk(dir.path(), &src, 3, 20, 0x10);
    let out = dir.path().join("viz.mcap");
    let (code, text) = run(topo().arg("export-viz").arg(&bad).arg(&out));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("is damaged"), "{text}");
    assert!(!out.exists());
    let (code, text) = run(topo()
        .args(["--allow-damaged", "export-viz"])
        .arg(&bad)
        .arg(&out));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("recover"), "{text}");
    assert!(!out.exists());
}

#[test]
fn every_reader_refuses_a_damaged_log_and_reads_it_with_allow_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let src = small();
    let log = Log::open(&src).unwrap();
    let n = log.summary().chunk_indexes[2].chunk_length;
    let (bad, _) = flipped_chunk(dir.path(), &src, 2, n - n / 2, 0x02);
    let o = |n: &str| dir.path().join(n);
    let cases: Vec<(&str, Command)> = vec![
        ("info", {
            let mut c = topo();
            c.arg("info").arg(&bad);
            c
        }),
        ("analyze", {
            let mut c = topo();
            c.arg("analyze")
                .arg(&bad)
                .arg("--out")
                .arg(o("an"))
                .arg("-q");
            c
        }),
        ("kinematics", {
            let mut c = topo();
            c.arg("kinematics")
                .arg(&bad)
                .arg("--out")
                .arg(o("kin"))
                .arg("-q");
            c
        }),
        ("record --from", {
            let mut c = sim();
            c.args(["record", "--from"])
                .arg(&bad)
                .args(["--duration", "0.1ms", "-q", "--out"])
                .arg(o("rec.mcap"));
            c
        }),
    ];
    for (name, mut cmd) in cases {
        let (code, text) = run(&mut cmd);
        assert_eq!(code, Some(2), "{name} must refuse: {text}");
        assert!(text.contains("is damaged"), "{name}: {text}");
    }
    let (code, text) = run(topo().arg("--allow-damaged").arg("info").arg(&bad));
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("skipped chunk at byte"), "{text}");
    let (code, text) = run(topo()
        .arg("analyze")
        .arg(&bad)
        .arg("--allow-damaged")
        .arg("--out")
        .arg(o("an2"))
        .arg("-q"));
    assert_eq!(code, Some(0), "{text}");
    let summary = std::fs::read_to_string(o("an2").join("summary.json")).unwrap();
    assert!(summary.contains("damaged and skipped"), "{summary}");
}

#[test]
fn recover_keeps_every_chunk_after_a_damaged_one_and_reports_the_span() {
    let dir = tempfile::tempdir().unwrap();
    let good = common::synthetic_log(dir.path(), 60);
    let log = Log::open(&good).unwrap();
    let n_chunks = log.summary().chunk_indexes.len();
    assert!(n_chunks >= 6);
    let n = log.summary().chunk_indexes[3].chunk_length;
    let (bad, ci) = flipped_chunk(dir.path(), &good, 3, n - n / 3, 0x08);
    let fixed = dir.path().join("fixed.mcap");
    let r = recover(&bad, &fixed).unwrap();
    assert_eq!(r.chunks as usize, n_chunks - 1, "{r}");
    assert_eq!(r.lost.len(), 1, "{r}");
    assert_eq!(
        r.lost[0].span_ns,
        Some((ci.message_start_time, ci.message_end_time))
    );
    assert!(r.stopped.is_none(), "{r}");
    let text = r.to_string();
    assert!(text.contains("lost log time"), "{text}");
    let out = Log::open(&fixed).unwrap();
    assert_eq!(
        stamped(&out),
        stamped(&Log::open_with(&bad, &ALLOW).unwrap()),
        "recover keeps what a damaged read reads"
    );
    // Derived from a damaged log: never verifies clean.
    let v = verify(&fixed).unwrap();
    assert!(!v.ok(), "{v}");
    assert!(v.to_string().contains("rebuilt from a damaged log"), "{v}");
    // Nor does a copy of the copy.
    let again = dir.path().join("again.mcap");
    recover(&fixed, &again).unwrap();
    assert!(!verify(&again).unwrap().ok());
}

#[test]
fn recover_rebuilds_a_lost_scene_from_a_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let src = small();
    let log = Log::open(&src).unwrap();
    let (bad, _) = flipped_chunk(dir.path(), &src, 0, 30, 0x20);
    assert!(Log::open(&bad).is_err());
    let fixed = dir.path().join("fixed.mcap");
    let r = recover(&bad, &fixed).unwrap();
    assert!(r.scene_rebuilt_from.is_some(), "{r}");
    let out = Log::open(&fixed).unwrap();
    let (a, b) = (log.scene(), out.scene());
    assert_eq!(a.radius, b.radius);
    assert_eq!(a.mass, b.mass);
    assert_eq!(a.walls, b.walls);
    assert_eq!(a.plate, b.plate);
    assert_eq!(a.dt, b.dt);
    assert_eq!(a.start_time, b.start_time);
    assert_eq!(a.start_step, b.start_step);
    assert_eq!(
        out.message_count(Topic::Particles),
        log.message_count(Topic::Particles)
    );
    assert!(!verify(&fixed).unwrap().ok());
}

#[test]
fn recover_leaves_no_file_when_nothing_can_be_saved() {
    let dir = tempfile::tempdir().unwrap();
    let good = common::synthetic_log(dir.path(), 20);
    // Bad magic: not an MCAP file.
    let bad = flipped(dir.path(), &good, 1, 0xff, "magic.mcap");
    let out = dir.path().join("out.mcap");
    let (code, text) = run(topo().arg("recover").arg(&bad).arg(&out));
    assert_eq!(code, Some(2), "{text}");
    assert!(!out.exists(), "{text}");
    assert!(!text.contains("wrote"), "{text}");
    // The synthetic scene chunk damaged and its checkpoint cannot rebuild a scene.
    let (bad, _) = flipped_chunk(dir.path(), &good, 0, 30, 0x01);
    let (code, text) = run(topo().arg("recover").arg(&bad).arg(&out));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("nothing readable could be saved"), "{text}");
    assert!(!out.exists() && !dir.path().join("out.mcap.partial").exists());
}

// ---- Signals and resume ----

/// The small pile as a scene file, `duration` s, a frame every 0.5 ms.
fn pile_scene(dir: &Path, duration: f64) -> PathBuf {
    let mut raw = common::pile_under_plate();
    raw.run.duration = duration;
    raw.run.frame_interval = 5e-4;
    let path = dir.join("pile.toml");
    std::fs::write(&path, toml::to_string(&raw).unwrap()).unwrap();
    path
}

/// The frame topics of a log by step (stats hold the wall-clock rate: left out).
fn frames_by_step(path: &Path) -> std::collections::BTreeMap<u64, Vec<Record>> {
    let log = Log::open(path).unwrap();
    let mut by_step: std::collections::BTreeMap<u64, Vec<Record>> = Default::default();
    let topics = [
        Topic::Particles,
        Topic::Contacts,
        Topic::Bonds,
        Topic::Plate,
    ];
    for m in log.messages(Window::ALL, &topics).unwrap() {
        let m = m.unwrap();
        by_step.entry(m.step()).or_default().push(m);
    }
    by_step
}

/// `slope-sim record --from CUT --until UNTIL -q --out REST`.
fn resume(cut: &Path, until: &str, rest: &Path) -> (Option<i32>, String) {
    run(sim()
        .args(["record", "--from"])
        .arg(cut)
        .args(["--until", until, "-q", "--out"])
        .arg(rest))
}

fn kill_after(mut child: std::process::Child, wait: std::time::Duration, signal: i32) -> Output {
    std::thread::sleep(wait);
    // SAFETY: sending a signal to our own child process.
    unsafe { libc::kill(child.id() as i32, signal) };
    child.stdin.take();
    child.wait_with_output().unwrap()
}

/// Every frame of `straight` is in `cut` or `rest` (the interrupted log and
/// its resumption), equal; nothing else is there but the frame at the cut,
/// which both hold.
fn assert_same_frames(straight: &Path, cut: &Path, rest: &Path) {
    let want = frames_by_step(straight);
    let (a, b) = (frames_by_step(cut), frames_by_step(rest));
    let cut_step = *a.keys().last().unwrap();
    assert_eq!(
        b.keys().next(),
        Some(&cut_step),
        "the resumed log starts where the cut one ends"
    );
    // The same state at the cut. (Its contact frame may differ: a world
    // restored from a checkpoint has not yet evaluated its contacts' outputs;
    // the cut frame is off the grid, and no straight-run frame is compared to it.)
    assert!(
        a[&cut_step][0] == b[&cut_step][0],
        "the particles at the cut differ"
    );
    for (step, frame) in &want {
        let got = a.get(step).or_else(|| b.get(step));
        assert!(
            got == Some(frame),
            "frame at step {step} differs or is missing"
        );
    }
    let extra: Vec<_> = a
        .keys()
        .chain(b.keys())
        .filter(|s| !want.contains_key(s) && **s != cut_step)
        .collect();
    assert!(extra.is_empty(), "frames off the original grid: {extra:?}");
    assert_eq!(
        want.keys().last(),
        b.keys().last(),
        "the final frame is written"
    );
}

#[test]
fn sigterm_leaves_a_log_that_resumes_to_the_frames_of_a_straight_run() {
    let dir = tempfile::tempdir().unwrap();
    // Planned for far longer than the test waits: the signal lands mid-run.
    let scene = pile_scene(dir.path(), 1.0);
    let cut = dir.path().join("cut.mcap");
    let child = record_cmd(&scene, &cut, &[])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = kill_after(child, std::time::Duration::from_secs(2), libc::SIGTERM);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(143), "{stderr}");
    assert!(stderr.contains("--until end"), "{stderr}");
    let log = Log::open(&cut).unwrap();
    assert_eq!(log.run_status().unwrap()["status"], "interrupted");
    assert!(log.message_count(Topic::Checkpoint) >= 1);
    let (_, t_cut) = log.time_range_s();
    assert!(t_cut > 0.0 && t_cut < 1.0, "cut at {t_cut} s");
    let (code, text) = run(topo()
        .arg("analyze")
        .arg(&cut)
        .arg("--out")
        .arg(dir.path().join("an"))
        .arg("-q"));
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("is the log of an interrupted run"), "{text}");

    // Resume to a grid time a few frames past the cut; a straight run to it.
    let until = ((t_cut / 5e-4).ceil() + 4.0) * 5e-4;
    let rest = dir.path().join("rest.mcap");
    let (code, text) = resume(&cut, &format!("{until}s"), &rest);
    assert_eq!(code, Some(0), "{text}");
    let straight = dir.path().join("straight.mcap");
    let (code, text) = run(&mut record_cmd(
        &scene,
        &straight,
        &["--duration", &format!("{until}s")],
    ));
    assert_eq!(code, Some(0), "{text}");
    assert_same_frames(&straight, &cut, &rest);
}

/// The acceptance run of issue 23 on the paper slope at B: SIGTERM at 5 s of
/// wall time, resume to the planned end, compare with a straight run frame
/// for frame. 0.2 s of loading take about 17 s on a quiet core, so the signal
/// lands mid-run on any machine up to three times faster. About a minute of
/// CPU, so `.ci/run` runs it apart: `cargo test --release --test reliability
/// -- --ignored sigterm_at_5s`.
#[test]
#[ignore = "a minute of CPU on the paper slope"]
fn sigterm_at_5s_on_the_paper_slope_resumes_to_a_straight_run() {
    let dir = tempfile::tempdir().unwrap();
    let packed = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap");
    let at_b = |out: &Path| {
        let mut c = sim();
        c.args(["record", "--from"])
            .arg(&packed)
            .args(["--load-position", "B", "--duration", "200ms", "-q", "--out"])
            .arg(out);
        c
    };
    let cut = dir.path().join("cut.mcap");
    let child = at_b(&cut)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let out = kill_after(child, std::time::Duration::from_secs(5), libc::SIGTERM);
    assert_eq!(
        out.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (_, t_cut) = Log::open(&cut).unwrap().time_range_s();
    eprintln!("cut at t = {t_cut} s of 0.2 s");
    assert!(t_cut < 0.2);
    let rest = dir.path().join("rest.mcap");
    let (code, text) = resume(&cut, "end", &rest);
    assert_eq!(code, Some(0), "{text}");
    let straight = dir.path().join("straight.mcap");
    let (code, text) = run(&mut at_b(&straight));
    assert_eq!(code, Some(0), "{text}");
    assert_same_frames(&straight, &cut, &rest);
}

/// `--until end` goes to the end the interrupted log planned, on its grid
/// (the interruption here is raised after a fixed number of steps).
#[test]
fn until_end_resumes_to_the_planned_end() {
    use slope::config::Scene;
    use slope::runs::record::{record_with_progress, RecordPlan};
    use slope::sim::{World, WorldOptions};
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = tempfile::tempdir().unwrap();
    let scene = pile_scene(dir.path(), 3e-3);
    let raw = slope::config::parse_toml(&std::fs::read_to_string(&scene).unwrap(), "pile").unwrap();
    let mut w = World::new(Scene::resolve(raw).unwrap(), WorldOptions::default()).unwrap();
    let cut = dir.path().join("cut.mcap");
    let mut sink = McapSink::create(&cut, McapOptions::default()).unwrap();
    let plan = RecordPlan {
        end_time: 3e-3,
        frame_interval: 5e-4,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    let stop = AtomicBool::new(false);
    // 1536 steps: between two frames (a frame is ~739 steps).
    let r = record_with_progress(&mut w, &mut sink, &plan, &stop, &mut |w| {
        if w.step >= 1536 {
            stop.store(true, Ordering::SeqCst)
        }
    })
    .unwrap();
    drop(sink);
    assert_eq!(r.outcome.as_str(), "interrupted");
    let rest = dir.path().join("rest.mcap");
    let (code, text) = resume(&cut, "end", &rest);
    assert_eq!(code, Some(0), "{text}");
    let straight = dir.path().join("straight.mcap");
    let (code, text) = run(&mut record_cmd(&scene, &straight, &[]));
    assert_eq!(code, Some(0), "{text}");
    assert_same_frames(&straight, &cut, &rest);
}

#[test]
fn sigint_and_sighup_exit_with_130_and_129() {
    let dir = tempfile::tempdir().unwrap();
    let scene = pile_scene(dir.path(), 1.0);
    for (signal, code) in [(libc::SIGINT, 130), (libc::SIGHUP, 129)] {
        let out_path = dir.path().join(format!("s{signal}.mcap"));
        let child = record_cmd(&scene, &out_path, &[])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let out = kill_after(child, std::time::Duration::from_millis(1500), signal);
        assert_eq!(
            out.status.code(),
            Some(code),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let log = Log::open(&out_path).unwrap();
        assert_eq!(log.run_status().unwrap()["status"], "interrupted");
    }
}

// ---- Inputs ----

fn record_scene(dir: &Path, toml: &str, extra: &[&str]) -> (Option<i32>, String, PathBuf) {
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, toml).unwrap();
    let out = dir.join("out.mcap");
    let _ = std::fs::remove_file(&out);
    let (code, text) = run(&mut record_cmd(&scene, &out, extra));
    (code, text, out)
}

fn pile_toml(edit: impl FnOnce(&mut slope::config::RawScene)) -> String {
    let mut raw = common::pile_under_plate();
    raw.run.duration = 2e-3;
    edit(&mut raw);
    toml::to_string(&raw).unwrap()
}

#[test]
fn the_scene_frame_interval_holds_unless_the_flag_is_given() {
    let dir = tempfile::tempdir().unwrap();
    let toml = pile_toml(|r| {
        r.run.duration = 0.01;
        r.run.frame_interval = 5e-3;
    });
    let (code, text, out) = record_scene(dir.path(), &toml, &[]);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(Log::open(&out).unwrap().message_count(Topic::Particles), 3);
    let (code, text, out) = record_scene(dir.path(), &toml, &["--frame-interval", "1ms"]);
    assert_eq!(code, Some(0), "{text}");
    assert_eq!(Log::open(&out).unwrap().message_count(Topic::Particles), 11);
}

#[test]
fn scenes_without_particles_are_errors_and_one_particle_is_a_noted_feature() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text, out) = record_scene(dir.path(), "", &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("defines no particles"), "{text}");
    assert!(!out.exists());
    let (code, text, _) = record_scene(dir.path(), &pile_toml(|r| r.particles.clear()), &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("[[particles]]"), "{text}");
    let one = pile_toml(|r| {
        r.particles = vec![slope::config::raw::RawParticles::HexLattice {
            material: "soil".into(),
            radius: 1.5e-3,
            spacing: 3.0e-3,
            origin: [-0.03, 1.5e-3],
            columns: 1,
            rows: 1,
        }];
    });
    let (code, text, _) = record_scene(dir.path(), &one, &[]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("note: the scene has one particle"), "{text}");
}

#[test]
fn particles_with_no_wall_below_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let toml = pile_toml(|r| {
        if let slope::config::raw::RawParticles::HexLattice { origin, .. } = &mut r.particles[0] {
            origin[0] = 5.0;
        }
        r.plate = None;
    });
    let (code, text, _) = record_scene(dir.path(), &toml, &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(
        text.contains("scene key `particles`") && text.contains("fall past every wall"),
        "{text}"
    );
}

#[test]
fn wrong_types_name_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let toml = pile_toml(|_| {}).replace("columns = 20", "columns = \"thirty\"");
    assert!(toml.contains("thirty"));
    let (code, text, _) = record_scene(dir.path(), &toml, &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("key `particles[0].columns`"), "{text}");
    assert_eq!(text.trim().lines().count(), 1, "one line: {text}");
}

#[test]
fn bad_cli_values_name_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let toml = pile_toml(|_| {});
    for (args, needle) in [
        (&["--duration", "0s"][..], "--duration"),
        (&["--frame-interval=-1ms"][..], "--frame-interval"),
        (&["--checkpoint-every", "0"][..], "--checkpoint-every"),
        (&["--at", "1ms"][..], "--from"),
        (&["--dt-fraction", "0"][..], "--dt-fraction"),
    ] {
        let (code, text, out) = record_scene(dir.path(), &toml, args);
        assert_eq!(code, Some(2), "{args:?}: {text}");
        assert!(text.contains(needle), "{args:?}: {text}");
        assert!(
            !text.contains("scene key"),
            "{args:?} blames the scene: {text}"
        );
        assert!(!out.exists(), "{args:?}");
    }
    // A duration in the scene itself is the scene's key.
    let (code, text, _) = record_scene(dir.path(), &pile_toml(|r| r.run.duration = 0.0), &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("scene key `run.duration`"), "{text}");
}

#[test]
fn a_run_larger_than_the_disk_is_refused_before_it_starts() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text, out) = record_scene(dir.path(), &pile_toml(|r| r.run.duration = 1e9), &[]);
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("MB are free"), "{text}");
    assert!(!out.exists());
}

#[test]
fn load_position_off_the_slope_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let packed = Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap");
    let (code, text) = run(sim()
        .args(["record", "--from"])
        .arg(&packed)
        .args(["--load-position", "5m", "-q", "--out"])
        .arg(dir.path().join("o.mcap")));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("puts the plate over no particle"), "{text}");
}

#[test]
fn threads_are_capped_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let (code, text, _) = record_scene(
        dir.path(),
        &pile_toml(|r| r.run.duration = 1e-4),
        &["--threads", "99999999999"],
    );
    assert_eq!(code, Some(0), "{text}");
    assert!(
        text.contains("note: --threads 99999999999 capped at"),
        "{text}"
    );
}

#[test]
fn record_refuses_to_overwrite_its_input() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.mcap");
    std::fs::copy(small(), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let (code, text) = run(sim()
        .args(["record", "--from"])
        .arg(&input)
        .args(["--duration", "1ms", "-q", "--out"])
        .arg(&input));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("is the input of the run"), "{text}");
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

#[test]
fn a_closed_pipe_ends_the_readers_quietly() {
    use std::os::unix::process::ExitStatusExt;
    for args in [&["info", "--json"][..], &["verify"][..]] {
        // The reader is gone before the first write, like `| head -c 0`.
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let out = topo()
            .args(args)
            .arg(small())
            .stdout(writer)
            .stderr(Stdio::piped())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.is_empty(), "{args:?}: {stderr}");
        assert_eq!(
            out.status.signal(),
            Some(libc::SIGPIPE),
            "{args:?}: {:?}",
            out.status
        );
    }
}

#[test]
fn analyze_notes_an_interrupted_log_and_handles_a_stale_out() {
    let dir = tempfile::tempdir().unwrap();
    // An interrupted log: the status rewritten by a recovery of a cut copy.
    let bytes = std::fs::read(small()).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 3 / 4]).unwrap();
    let fixed = dir.path().join("fixed.mcap");
    recover(&cut, &fixed).unwrap();
    let out = dir.path().join("an");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("barcode_99999ms.svg"), "stale").unwrap();
    let (code, text) = run(topo()
        .arg("analyze")
        .arg(&fixed)
        .arg("--out")
        .arg(&out)
        .arg("-q"));
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("rebuilt by `slope-topo recover`"), "{text}");
    assert!(
        text.contains("removed 1 outputs of an earlier analysis"),
        "{text}"
    );
    assert!(!out.join("barcode_99999ms.svg").exists());
    // A directory with files of others is refused, and left alone.
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    let (code, text) = run(topo()
        .arg("analyze")
        .arg(&fixed)
        .arg("--out")
        .arg(&out)
        .arg("-q"));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("notes.txt"), "{text}");
    assert!(out.join("summary.json").exists());
}

#[test]
fn analyze_refuses_a_negative_window() {
    let (code, text) = run(topo().arg("analyze").arg(small()).args([
        "--window=-1s..",
        "--out",
        "/nonexistent/never",
    ]));
    assert_eq!(code, Some(2), "{text}");
    assert!(text.contains("times start at 0 s"), "{text}");
}

// ---- Property: random flips ----

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Any one to three flipped bytes in the committed log: a strict open
    /// refuses; a damaged read either refuses or yields exactly the messages
    /// of the chunks it keeps; verify reports a problem; recover never
    /// yields a log that verifies clean.
    #[test]
    fn random_flips_are_refused_or_read_exactly(
        flips in prop::collection::vec((0.0f64..1.0, 1u8..=255), 1..=3)
    ) {
        let src = small();
        let bytes = std::fs::read(&src).unwrap();
        let mut bad = bytes.clone();
        for (where_, mask) in &flips {
            let at = ((bytes.len() as f64 * where_) as usize).min(bytes.len() - 1);
            bad[at] ^= mask;
        }
        prop_assume!(bad != bytes);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.mcap");
        std::fs::write(&path, &bad).unwrap();

        prop_assert!(Log::open(&path).is_err(), "a damaged log was opened");
        prop_assert!(!verify(&path).map(|r| r.ok()).unwrap_or(false));
        if let Ok(read) = Log::open_with(&path, &ALLOW) {
            prop_assert!(!read.damage().is_empty());
            let original = stamped(&Log::open(&src).unwrap());
            let mut pool = original.clone();
            if let Ok(mut it) = read.messages(Window::ALL, &Topic::ALL) {
                // An error part-way (e.g. a bond frame whose key frame was
                // lost) is a refusal; what came before must still be exact.
                while let Some(Ok(m)) = it.next_stamped() {
                    let k = pool.iter().position(|o| *o == m);
                    prop_assert!(k.is_some(), "a message that is not in the original");
                    pool.swap_remove(k.unwrap());
                }
            }
        }
        let fixed = dir.path().join("fixed.mcap");
        if recover(&path, &fixed).is_ok() {
            prop_assert!(!verify(&fixed).unwrap().ok(), "a recovered copy of a damaged log verified clean");
        }
    }
}

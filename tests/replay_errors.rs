//! Bad input: each error names the problem and the fix; truncated and
//! unfinished logs are recovered from their complete chunks.

mod common;

use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink, Record, Sink, Topic};
use slope::replay::{verify, Log, ReplayError, Window};
use slope::runs::recover;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

fn synthetic(frames: usize) -> Synthetic {
    Synthetic::new(SyntheticRun {
        frames,
        ..Default::default()
    })
}

/// A finished log of `frames` frames, chunks ended every 10 frames.
fn good_log(dir: &Path, frames: usize) -> PathBuf {
    common::synthetic_log(dir, frames)
}

fn all_messages(path: &Path) -> Vec<Record> {
    Log::open(path)
        .unwrap()
        .messages(Window::ALL, &Topic::ALL)
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap()
}

#[test]
fn not_an_mcap_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, "[scene]\nname = 'not a log'\n").unwrap();
    let e = Log::open(&path).err().unwrap();
    assert!(matches!(e, ReplayError::NotMcap { .. }), "{e}");
    assert!(e.to_string().contains("not an MCAP file"), "{e}");
    assert!(matches!(verify(&path), Err(ReplayError::NotMcap { .. })));
    assert!(matches!(
        recover(&path, dir.path().join("out.mcap")),
        Err(ReplayError::NotMcap { .. })
    ));
    let e = Log::open(dir.path().join("missing.mcap")).err().unwrap();
    assert!(matches!(e, ReplayError::File(_)), "{e}");
}

#[test]
fn an_mcap_that_is_not_a_slope_log() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("robot.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    let s = w.add_schema("robot.Pose", "jsonschema", b"{}").unwrap();
    let c = w.add_channel(s, "/pose", "json", &BTreeMap::new()).unwrap();
    let header = mcap::records::MessageHeader {
        channel_id: c,
        sequence: 0,
        log_time: 5,
        publish_time: 5,
    };
    w.write_to_known_channel(&header, b"{\"x\": 1}").unwrap();
    w.finish().unwrap();
    drop(w);
    let e = Log::open(&path).err().unwrap();
    assert!(matches!(e, ReplayError::NotSlopeLog { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("no /dem/scene") && msg.contains("/pose (robot.Pose)"),
        "{msg}"
    );

    // A slope topic name with a foreign schema is refused too.
    let path = dir.path().join("impostor.mcap");
    let mut w = mcap::Writer::new(std::io::BufWriter::new(
        std::fs::File::create(&path).unwrap(),
    ))
    .unwrap();
    let s = w.add_schema("other.Frame", "protobuf", b"").unwrap();
    let c = w
        .add_channel(s, "/dem/particles", "protobuf", &BTreeMap::new())
        .unwrap();
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: c,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        },
        b"",
    )
    .unwrap();
    w.finish().unwrap();
    drop(w);
    let msg = Log::open(&path).err().unwrap().to_string();
    assert!(
        msg.contains("other.Frame") && msg.contains("slope.v1.ParticleFrame"),
        "{msg}"
    );
}

#[test]
fn a_newer_schema_version_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("future.mcap");
    let syn = synthetic(2);
    let mut sink = McapSink::create(&path, McapOptions::default()).unwrap();
    sink.scene(&slope::record::pb::Scene {
        schema_version: 99,
        ..syn.scene()
    })
    .unwrap();
    sink.particles(&syn.particles(0)).unwrap();
    sink.finish(&slope::record::RunStatus::complete(1, 0.0))
        .unwrap();
    let e = Log::open(&path).err().unwrap();
    assert!(
        matches!(
            e,
            ReplayError::NewerSchema {
                found: 99,
                supported: slope::record::SCHEMA_VERSION,
                ..
            }
        ),
        "{e}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("99")
            && msg.contains(&format!("up to {}", slope::record::SCHEMA_VERSION))
            && msg.contains("upgrade slope"),
        "{msg}"
    );
}

#[test]
fn a_truncated_log_suggests_recover_and_recovers_its_complete_chunks() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_log(dir.path(), 100);
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();

    let e = Log::open(&cut).err().unwrap();
    assert!(matches!(e, ReplayError::Unfinished { .. }), "{e}");
    assert!(e.to_string().contains("slope-topo recover"), "{e}");
    let report = verify(&cut).unwrap();
    assert!(!report.ok());

    let fixed = dir.path().join("fixed.mcap");
    let r = recover(&cut, &fixed).unwrap();
    let original = all_messages(&good);
    assert!(
        r.messages > 0 && (r.messages as usize) < original.len(),
        "{r}"
    );
    assert!(
        r.stopped.as_deref().unwrap_or("").contains("ends inside"),
        "{r}"
    );
    // The recovered log is valid, finished, and holds a prefix of the original.
    assert!(verify(&fixed).unwrap().ok(), "{}", verify(&fixed).unwrap());
    let log = Log::open(&fixed).unwrap();
    let status = log.run_status().unwrap();
    assert_eq!(status["status"], "recovered");
    assert_eq!(
        status.get("original_status"),
        None,
        "the original metadata was in the lost half"
    );
    let got = all_messages(&fixed);
    assert_eq!(got.len() as u64, r.messages);
    assert!(
        got == original[..got.len()],
        "recovered messages are a prefix of the original"
    );
    // Chunks end at frame boundaries: no frame is cut in half.
    assert_eq!(
        log.message_count(Topic::Particles),
        log.message_count(Topic::Stats)
    );
    assert!(matches!(
        recover(&fixed, &fixed),
        Err(ReplayError::SameFile { .. })
    ));
}

#[test]
fn a_flipped_byte_in_a_chunk_fails_verify() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_log(dir.path(), 40);
    let report = verify(&good).unwrap();
    assert!(report.ok(), "{report}");
    assert_eq!(report.messages, 40 * 5 + 80 + 2);

    let log = Log::open(&good).unwrap();
    let chunk = &log.summary().chunk_indexes[1];
    let at = (chunk.chunk_start_offset + chunk.chunk_length / 2) as usize;
    let mut bytes = std::fs::read(&good).unwrap();
    bytes[at] ^= 0x40;
    let bad = dir.path().join("bad.mcap");
    std::fs::write(&bad, &bytes).unwrap();
    let report = verify(&bad).unwrap();
    assert!(!report.ok());
    let text = report.to_string();
    assert!(
        text.contains(&format!("chunk at byte {}", chunk.chunk_start_offset)),
        "{text}"
    );

    // Every read refuses it, naming the chunk and the fix.
    let e = Log::open(&bad).err().unwrap();
    assert!(matches!(e, ReplayError::DamagedLog { .. }), "{e}");
    assert!(e.to_string().contains("slope-topo recover"), "{e}");

    // Recover keeps every chunk but the damaged one.
    let r = recover(&bad, dir.path().join("fixed.mcap")).unwrap();
    let total = log.summary().chunk_indexes.len() as u64;
    assert!(r.chunks == total - 1 && r.messages > 0, "{r}");
}

#[test]
fn an_unfinished_log_from_a_crash_is_recovered() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("crash.mcap");
    let syn = synthetic(55);
    let mut sink = McapSink::create(
        &path,
        McapOptions {
            flush_every_frames: 10,
            ..Default::default()
        },
    )
    .unwrap();
    sink.scene(&syn.scene()).unwrap();
    for k in 0..55 {
        sink.particles(&syn.particles(k)).unwrap();
        sink.contacts(&syn.contacts(k)).unwrap();
    }
    // A crash: no finish, no Drop, unflushed buffers lost.
    std::mem::forget(sink);

    let e = Log::open(&path).err().unwrap();
    assert!(matches!(e, ReplayError::Unfinished { .. }), "{e}");
    let fixed = dir.path().join("fixed.mcap");
    let r = recover(&path, &fixed).unwrap();
    let log = Log::open(&fixed).unwrap();
    // Chunks were ended every 10 frames, so at least 50 frames survive.
    let frames = log.message_count(Topic::Particles);
    assert!((50..=55).contains(&frames), "{frames} frames; {r}");
    assert_eq!(log.message_count(Topic::Contacts), frames);
    let first: Vec<_> = log
        .frames(Window::ALL)
        .unwrap()
        .take(3)
        .collect::<Result<_, _>>()
        .unwrap();
    // Written without theta (McapOptions::full_frames off).
    let want = slope::record::pb::ParticleFrame {
        theta: vec![],
        ..syn.particles(2)
    };
    assert!(first[2].particles == want, "frame 2 differs");
    assert_eq!(log.run_status().unwrap()["status"], "recovered");
}

#[test]
fn the_cli_reports_and_exits_non_zero_on_problems() {
    let dir = tempfile::tempdir().unwrap();
    let good = good_log(dir.path(), 20);
    let exe = env!("CARGO_BIN_EXE_slope-topo");
    let out = std::process::Command::new(exe)
        .args(["info", "--json"])
        .arg(&good)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(j["frames"], 20);
    assert_eq!(j["scene"]["particles"], 1637);
    assert_eq!(j["run"]["status"], "complete");

    let out = std::process::Command::new(exe)
        .arg("verify")
        .arg(&good)
        .output()
        .unwrap();
    assert!(out.status.success());
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = std::process::Command::new(exe)
        .arg("verify")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let out = std::process::Command::new(exe)
        .arg("info")
        .arg(&cut)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("slope-topo recover"));
    let out = std::process::Command::new(exe)
        .arg("recover")
        .arg(&cut)
        .arg(dir.path().join("fixed.mcap"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("saved"));
}

/// A schema-v2 bond frame without pairs whose key frame is not in the log
/// (e.g. a log cut by a generic tool), or whose bitmap does not fit it, is
/// reported as damage by the replay and by `verify`, not read as other bonds.
#[test]
fn a_bond_frame_without_its_key_frame_is_damage() {
    use slope::record::pb;
    let dir = tempfile::tempdir().unwrap();
    let syn = synthetic(3);
    let key = pb::BondFrame {
        step: 500,
        time: 0.001,
        i: vec![1, 2, 3],
        j: vec![2, 3, 4],
        force_n: vec![1.0, 2.0, 3.0],
        force_t: vec![0.0; 3],
        moment: vec![0.0; 3],
        bond_set_step: 500,
        bond_set_time: 0.001,
        ..Default::default()
    };
    let later = |bits: u8| pb::BondFrame {
        step: 1000,
        time: 0.002,
        i: vec![],
        j: vec![],
        force_n: vec![1.0, 3.0],
        force_t: vec![0.0; 2],
        moment: vec![0.0; 2],
        intact: vec![bits],
        bond_set_step: 500,
        bond_set_time: 0.001,
        ..Default::default()
    };
    let cases: [(&str, Vec<pb::BondFrame>, &str); 3] = [
        ("good", vec![key.clone(), later(0b101)], ""),
        ("no-key", vec![later(0b101)], "key frame at step 500"),
        ("bad-bitmap", vec![key.clone(), later(0b111)], "bitmap"),
    ];
    for (name, frames, problem) in cases {
        let path = dir.path().join(format!("{name}.mcap"));
        let mut w = mcap::WriteOptions::new()
            .compression(None)
            .create(std::io::BufWriter::new(
                std::fs::File::create(&path).unwrap(),
            ))
            .unwrap();
        let mut put = |topic: Topic, time: f64, bytes: Vec<u8>| {
            let s = w
                .add_schema(topic.schema_name(), "protobuf", slope::record::SLOPE_FDS)
                .unwrap();
            let c = w
                .add_channel(s, topic.name(), "protobuf", &BTreeMap::new())
                .unwrap();
            let t = slope::record::time_to_ns(time).unwrap();
            let header = mcap::records::MessageHeader {
                channel_id: c,
                sequence: 0,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, &bytes).unwrap();
        };
        let scene = pb::Scene {
            schema_version: 2,
            ..syn.scene()
        };
        put(Topic::Scene, 0.0, prost::Message::encode_to_vec(&scene));
        for f in &frames {
            put(Topic::Bonds, f.time, prost::Message::encode_to_vec(f));
        }
        w.finish().unwrap();
        drop(w);
        let read: Result<Vec<Record>, ReplayError> = Log::open(&path)
            .unwrap()
            .messages(Window::ALL, &[Topic::Bonds])
            .unwrap()
            .collect();
        let report = verify(&path).unwrap();
        if problem.is_empty() {
            let read = read.unwrap();
            assert!(
                matches!(&read[1], Record::Bonds(b) if b.i == [1, 3] && b.j == [2, 4]),
                "{read:?}"
            );
            assert!(report.ok(), "{report}");
        } else {
            let e = read.err().unwrap();
            assert!(
                matches!(e, ReplayError::Damaged { .. }) && e.to_string().contains(problem),
                "{name}: {e}"
            );
            assert!(
                !report.ok() && report.to_string().contains(problem),
                "{name}: {report}"
            );
        }
    }
}

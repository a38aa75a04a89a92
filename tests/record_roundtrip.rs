//! Round trip: a synthetic run written through `McapSink` reads back through
//! `replay::Log` exactly as written, message by message, and by window.

use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{time_to_ns, McapOptions, McapSink, MemorySink, Record, Topic, TopicSet};
use slope::replay::{Log, ReplayError, Window};

fn write(path: &std::path::Path, run: &Synthetic, opts: McapOptions) -> MemorySink {
    let mut mem = MemorySink::new(opts.topics);
    run.record(&mut mem).unwrap();
    let mut sink = McapSink::create(path, opts).unwrap();
    run.record(&mut sink).unwrap();
    mem
}

fn run(frames: usize) -> Synthetic {
    Synthetic::new(SyntheticRun {
        frames,
        events_per_frame: 3,
        ..Default::default()
    })
}

fn stamped(mem: &MemorySink) -> Vec<(u64, Record)> {
    mem.records
        .iter()
        .map(|r| (time_to_ns(r.time()).unwrap(), r.clone()))
        .collect()
}

#[test]
fn everything_written_reads_back_in_log_time_order() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let syn = run(300);
    let mem = write(
        &path,
        &syn,
        McapOptions {
            flush_every_frames: 20,
            ..Default::default()
        },
    );
    let log = Log::open(&path).unwrap();

    assert_eq!(log.scene().radius.len(), 1637);
    assert_eq!(log.scene(), &syn.scene());
    assert_eq!(log.message_count(Topic::Particles), 300);
    assert_eq!(log.message_count(Topic::Events), 900);
    assert_eq!(log.run_status().unwrap()["status"], "complete");
    assert_eq!(log.run_status().unwrap()["schema_version"], "1");

    let mut it = log.messages(Window::ALL, &Topic::ALL).unwrap();
    let mut got = vec![];
    while let Some(m) = it.next_stamped() {
        got.push(m.unwrap());
    }
    let want = stamped(&mem);
    assert_eq!(got.len(), want.len());
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        assert!(
            g == w,
            "message {k} differs: {:?} vs {:?}",
            (g.0, g.1.topic()),
            (w.0, w.1.topic())
        );
    }
    // Events carry their exact step and time, between frames.
    let events: Vec<_> = mem.events().collect();
    assert!(events.iter().all(|e| e.step % syn.run.steps_per_frame != 0));
    assert!(got
        .iter()
        .filter(|(_, r)| r.topic() == Topic::Events)
        .zip(&events)
        .all(|((t, r), e)| {
            *t == time_to_ns(e.time).unwrap() && matches!(r, Record::Event(x) if x == *e)
        }));
    assert!(it.bytes_read() <= log.file_size());
}

#[test]
fn a_window_returns_exactly_its_messages_and_reads_little() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let syn = run(300);
    let mem = write(&path, &syn, McapOptions::default());
    let log = Log::open(&path).unwrap();
    let (a, b) = log.time_range();
    assert_eq!(a, 0);
    // A 10% window that starts and ends between frames.
    let w = Window {
        start_ns: a + (b - a) * 45 / 100 + 1,
        end_ns: a + (b - a) * 55 / 100 + 7,
    };
    let topics = [Topic::Particles, Topic::Contacts, Topic::Events];
    let mut it = log.messages(w, &topics).unwrap();
    let mut got = vec![];
    while let Some(m) = it.next_stamped() {
        got.push(m.unwrap());
    }
    let want: Vec<_> = stamped(&mem)
        .into_iter()
        .filter(|(t, r)| w.contains(*t) && topics.contains(&r.topic()))
        .collect();
    assert!(want.len() > 50, "{}", want.len());
    assert_eq!(got.len(), want.len());
    assert!(got == want, "window messages differ");
    assert!(got.windows(2).all(|p| p[0].0 <= p[1].0), "log-time order");
    let read = it.bytes_read();
    eprintln!(
        "10% window: read {read} of {} bytes in {} chunks; open read {} bytes",
        log.file_size(),
        it.chunks_read(),
        log.open_bytes_read()
    );
    assert!(
        read * 5 < log.file_size(),
        "a 10% window read {read} of {} bytes",
        log.file_size()
    );
    assert!(
        log.open_bytes_read() * 10 < log.file_size(),
        "open read {} bytes",
        log.open_bytes_read()
    );

    // Bounds: start inclusive, end exclusive.
    let t10 = time_to_ns(syn.time(syn.step(10))).unwrap();
    let t11 = time_to_ns(syn.time(syn.step(11))).unwrap();
    let frames: Vec<_> = log
        .messages(
            Window {
                start_ns: t10,
                end_ns: t11,
            },
            &[Topic::Particles],
        )
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames, vec![Record::Particles(syn.particles(10))]);

    // Windows outside the log name its range.
    let e = log
        .messages(
            Window {
                start_ns: b + 1,
                end_ns: b + 1000,
            },
            &topics,
        )
        .err()
        .unwrap();
    assert!(matches!(e, ReplayError::WindowOutside { .. }), "{e}");
    assert!(e.to_string().contains("0.299"), "{e}");
    assert!(matches!(
        log.messages(
            Window {
                start_ns: 5,
                end_ns: 5
            },
            &topics
        ),
        Err(ReplayError::EmptyWindow { .. })
    ));
}

#[test]
fn joined_frames_frame_times_and_nearest_frame() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let syn = run(60);
    let opts = McapOptions {
        topics: "particles,contacts,stats,events".parse().unwrap(),
        chunk_size: 1 << 18,
        ..Default::default()
    };
    write(&path, &syn, opts);
    let log = Log::open(&path).unwrap();

    let frames: Vec<_> = log
        .frames(Window::seconds(0.010, 0.020))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 10);
    for f in &frames {
        let k = (f.step / syn.run.steps_per_frame) as usize;
        assert_eq!(f.particles, syn.particles(k));
        assert_eq!(f.contacts.as_ref(), Some(&syn.contacts(k)));
        assert_eq!(f.stats.as_ref(), Some(&syn.stats(k)));
        assert_eq!(
            (f.bonds.as_ref(), f.plate.as_ref()),
            (None, None),
            "not recorded"
        );
        assert_eq!(f.time, syn.time(f.step));
    }

    let times = log.frame_times(Topic::Particles).unwrap();
    let want: Vec<_> = (0..60)
        .map(|k| time_to_ns(syn.time(syn.step(k))).unwrap())
        .collect();
    assert_eq!(times, want);
    assert_eq!(log.frame_times(Topic::Bonds).unwrap(), Vec::<u64>::new());
    let near = log
        .nearest_frame(Topic::Particles, 0.0204)
        .unwrap()
        .unwrap();
    assert_eq!(near, Record::Particles(syn.particles(20)));
    let near = log.nearest_frame(Topic::Particles, 1e3).unwrap().unwrap();
    assert_eq!(near.step(), syn.step(59));
    assert!(log.nearest_frame(Topic::Bonds, 0.01).unwrap().is_none());
}

#[test]
fn a_dropped_sink_finishes_the_log_as_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let syn = run(5);
    {
        let mut sink = McapSink::create(
            &path,
            McapOptions {
                topics: TopicSet::all(),
                ..Default::default()
            },
        )
        .unwrap();
        syn.write_to(&mut sink).unwrap();
    }
    let log = Log::open(&path).unwrap();
    assert_eq!(log.run_status().unwrap()["status"], "interrupted");
    assert_eq!(log.message_count(Topic::Particles), 5);
    assert!(slope::replay::verify(&path).unwrap().ok());
}

/// The independent Python reader (tools/check_log.sh: upstream `mcap` +
/// `mcap-protobuf-support`) reads our log and decodes every topic with only
/// the embedded schemas. Needs `.venv` at the repo root (CI creates it);
/// skipped without it, except under CI.
#[test]
fn the_independent_python_reader_decodes_every_topic() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    if !root.join(".venv/bin/python").exists() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI must create .venv (pip install -r tools/requirements-mcap.txt)"
        );
        eprintln!("skipped: no .venv at the repo root");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    write(
        &path,
        &run(30),
        McapOptions {
            flush_every_frames: 7,
            ..Default::default()
        },
    );
    let out = std::process::Command::new(root.join("tools/check_log.sh"))
        .arg(&path)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for t in Topic::ALL {
        assert!(text.contains(t.schema_name()), "{t} missing: {text}");
    }
}

#[test]
fn plain_floats_and_stored_bond_ratios_round_trip_too() {
    let dir = tempfile::tempdir().unwrap();
    let syn = run(12);
    for (shuffle_floats, bond_ratios) in [(false, false), (false, true), (true, true)] {
        let path = dir
            .path()
            .join(format!("run-{shuffle_floats}-{bond_ratios}.mcap"));
        let mem = write(
            &path,
            &syn,
            McapOptions {
                shuffle_floats,
                bond_ratios,
                ..Default::default()
            },
        );
        let got: Vec<Record> = Log::open(&path)
            .unwrap()
            .messages(Window::ALL, &Topic::ALL)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert!(
            got == mem.records,
            "shuffle_floats {shuffle_floats}, bond_ratios {bond_ratios}"
        );
    }
}

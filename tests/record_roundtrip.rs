//! Round trip: a synthetic run written through `McapSink` reads back through
//! `replay::Log` exactly as written, message by message, and by window.

use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{
    pb, time_to_ns, McapOptions, McapSink, MemorySink, Record, RecordError, RunStatus, Sink, Topic,
    TopicSet,
};
use slope::replay::{Log, ReplayError, Window};

fn write(path: &std::path::Path, run: &Synthetic, opts: McapOptions) -> MemorySink {
    let mut mem = MemorySink::new(opts.topics);
    run.record(&mut mem).unwrap();
    let mut sink = McapSink::create(path, opts.clone()).unwrap();
    run.record(&mut sink).unwrap();
    // What the log keeps of each message (no theta and overlap by default).
    mem.records = mem.records.iter().map(|r| opts.as_recorded(r)).collect();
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
    assert_eq!(log.run_status().unwrap()["schema_version"], "3");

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
    // 1 MiB chunks (the default is 4 MiB): about 14 frames each, so a
    // 30-frame window is a few chunks of the 300 frames.
    let opts = McapOptions {
        chunk_size: 1 << 20,
        ..Default::default()
    };
    let mem = write(&path, &syn, opts);
    let log = Log::open(&path).unwrap();
    let (a, b) = log.time_range();
    assert_eq!(a, 0);
    // A 10% window that starts and ends between frames.
    let w = Window {
        start_ns: a + (b - a) * 45 / 100 + 1,
        end_ns: a + (b - a) * 55 / 100 + 7,
    };
    // Bonds: the window starts after the key frame, which the reader looks up.
    let topics = [
        Topic::Particles,
        Topic::Contacts,
        Topic::Bonds,
        Topic::Events,
    ];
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
    assert_eq!(
        frames,
        vec![McapOptions::default().as_recorded(&Record::Particles(syn.particles(10)))]
    );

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
    write(&path, &syn, opts.clone());
    let log = Log::open(&path).unwrap();
    let particles = |k| match opts.as_recorded(&Record::Particles(syn.particles(k))) {
        Record::Particles(p) => p,
        _ => unreachable!(),
    };
    let contacts = |k| match opts.as_recorded(&Record::Contacts(syn.contacts(k))) {
        Record::Contacts(c) => c,
        _ => unreachable!(),
    };

    let frames: Vec<_> = log
        .frames(Window::seconds(0.010, 0.020))
        .unwrap()
        .collect::<Result<_, _>>()
        .unwrap();
    assert_eq!(frames.len(), 10);
    for f in &frames {
        let k = (f.step / syn.run.steps_per_frame) as usize;
        assert_eq!(f.particles, particles(k));
        assert_eq!(f.contacts.as_ref(), Some(&contacts(k)));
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
    assert_eq!(near, Record::Particles(particles(20)));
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

/// The default log stores plain repeated floats: the Python reader, with
/// only the embedded schema and no unshuffling code, gets every value of
/// every frame (`--require-plain`); a `--compact` log and a frame with a
/// short array are both reported.
#[test]
fn a_default_log_gives_the_python_reader_full_float_arrays() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    if !root.join(".venv/bin/python").exists() {
        assert!(std::env::var_os("CI").is_none(), "CI must create .venv");
        eprintln!("skipped: no .venv at the repo root");
        return;
    }
    let check = |path: &std::path::Path| {
        let out = std::process::Command::new(root.join("tools/check_log.sh"))
            .arg(path)
            .arg("--require-plain")
            .output()
            .unwrap();
        (
            out.status.success(),
            String::from_utf8_lossy(&out.stdout).into_owned(),
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let syn = run(6);
    let plain = dir.path().join("plain.mcap");
    write(&plain, &syn, McapOptions::default());
    let (ok, text) = check(&plain);
    assert!(ok, "{text}");

    let compact = dir.path().join("compact.mcap");
    let opts = McapOptions {
        shuffle_floats: true,
        ..Default::default()
    };
    write(&compact, &syn, opts);
    let (ok, text) = check(&compact);
    assert!(!ok && text.contains("compact shuffled_f32"), "{text}");

    let short = dir.path().join("short.mcap");
    let mut sink = McapSink::create(&short, McapOptions::default()).unwrap();
    sink.scene(&syn.scene()).unwrap();
    let mut f = syn.particles(1);
    f.omega.pop();
    sink.particles(&f).unwrap();
    sink.finish(&RunStatus::complete(1, 0.0)).unwrap();
    let (ok, text) = check(&short);
    assert!(
        !ok && text.contains("1636 values of omega, expected 1637"),
        "{text}"
    );
}

#[test]
fn plain_floats_stored_bond_ratios_and_full_frames_round_trip_too() {
    let dir = tempfile::tempdir().unwrap();
    let syn = run(12);
    for (shuffle_floats, bond_ratios, full_frames) in [
        (false, false, false),
        (false, true, true),
        (true, true, false),
        (true, false, true),
    ] {
        let path = dir.path().join(format!(
            "run-{shuffle_floats}-{bond_ratios}-{full_frames}.mcap"
        ));
        let mem = write(
            &path,
            &syn,
            McapOptions {
                shuffle_floats,
                bond_ratios,
                full_frames,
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
            "shuffle_floats {shuffle_floats}, bond_ratios {bond_ratios}, full_frames {full_frames}"
        );
        if full_frames {
            // Nothing dropped: the log gives back the simulation's frames.
            assert!(mem
                .records
                .iter()
                .any(|r| matches!(r, Record::Particles(p) if !p.theta.is_empty())));
        }
    }
}

/// Sends every message to all its sinks.
struct Tee<'a>(Vec<&'a mut dyn Sink>);

impl Sink for Tee<'_> {
    fn wants(&self, topic: Topic) -> bool {
        self.0.iter().any(|s| s.wants(topic))
    }
    fn scene(&mut self, s: &pb::Scene) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.scene(s))
    }
    fn particles(&mut self, f: &pb::ParticleFrame) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.particles(f))
    }
    fn contacts(&mut self, f: &pb::ContactFrame) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.contacts(f))
    }
    fn bonds(&mut self, f: &pb::BondFrame) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.bonds(f))
    }
    fn plate(&mut self, f: &pb::PlateFrame) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.plate(f))
    }
    fn stats(&mut self, f: &pb::FrameStats) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.stats(f))
    }
    fn event(&mut self, e: &pb::Event) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.event(e))
    }
    fn checkpoint(&mut self, c: &pb::Checkpoint) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.checkpoint(c))
    }
    fn end_frame(&mut self) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.end_frame())
    }
    fn finish(&mut self, status: &RunStatus) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|k| k.finish(status))
    }
    fn bytes_written(&self) -> u64 {
        self.0.iter().map(|s| s.bytes_written()).max().unwrap_or(0)
    }
}

/// The committed paper slope loaded at B for 12 ms (bonds break from about
/// 11 ms on), recorded at once into memory, a default log and a
/// `--full-frames` log: every message read back from either log, frame by
/// frame, equals what the simulation handed the sink, bit for bit (the
/// default log without theta and overlap), events at their exact step, and
/// bond frames after the breaks carry the pairs of the intact bonds.
#[test]
fn a_real_bonded_run_reads_back_frame_by_frame() {
    use slope::runs::record::{record, RecordPlan};
    use slope::runs::start::{start_world, RunSetup, Source};
    use slope::sim::WorldOptions;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let src = Source {
        scene: None,
        preset: None,
        from: Some(root.join("recordings/paper-packed/packed.mcap")),
        at: None,
    };
    // The committed packing's first bond breaks at B at 12.7 ms.
    let setup = RunSetup {
        load_x_m: slope::presets::paper::load_position("B"),
        duration_s: Some(0.016),
        ..RunSetup::default()
    };
    let mut w = start_world(&src, &setup, WorldOptions::default(), false).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (lean_path, full_path) = (dir.path().join("lean.mcap"), dir.path().join("full.mcap"));
    let lean_opts = McapOptions::default();
    let full_opts = McapOptions {
        full_frames: true,
        ..Default::default()
    };
    let mut mem = MemorySink::new(TopicSet::all());
    let mut lean = McapSink::create(&lean_path, lean_opts.clone()).unwrap();
    let mut full = McapSink::create(&full_path, full_opts.clone()).unwrap();
    let plan = RecordPlan {
        end_time: w.time + 0.016,
        frame_interval: 0.5e-3,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    let report = record(
        &mut w,
        &mut Tee(vec![&mut mem, &mut lean, &mut full]),
        &plan,
        &std::sync::atomic::AtomicBool::new(false),
    )
    .unwrap();
    assert!(report.bonds_broken > 0, "no bond broke: {report:?}");
    for (path, opts) in [(&lean_path, &lean_opts), (&full_path, &full_opts)] {
        let log = Log::open(path).unwrap();
        assert_eq!(log.scene().schema_version, slope::record::SCHEMA_VERSION);
        let mut it = log.messages(Window::ALL, &Topic::ALL).unwrap();
        let mut n = 0;
        while let Some(m) = it.next_stamped() {
            let (t, got) = m.unwrap();
            let mut want = opts.as_recorded(&mem.records[n]);
            // The simulation leaves the bond ratios to the replay, which
            // derives them from the forces (record::bond_ratios).
            if let (Record::Bonds(b), Some(model)) = (&mut want, &log.scene().bonds) {
                slope::record::bond_ratios::fill_bond_ratios(model, b);
            }
            assert_eq!(t, time_to_ns(want.time()).unwrap(), "message {n}");
            assert!(
                got == want,
                "{}: message {n} ({}, step {}) differs",
                path.display(),
                want.topic(),
                want.step()
            );
            n += 1;
        }
        assert_eq!(n, mem.records.len());
    }
    // Events sit at their exact (non-frame) steps, and the bonds they break
    // are gone from the next bond frame.
    let broken: Vec<(u64, u32, u32)> = mem
        .events()
        .filter(|e| e.kind == pb::EventKind::BondBroken as i32)
        .map(|e| (e.step, e.i, e.j))
        .collect();
    assert_eq!(broken.len() as u64, report.bonds_broken);
    let bonds: Vec<&pb::BondFrame> = mem
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Bonds(b) => Some(b),
            _ => None,
        })
        .collect();
    for (step, i, j) in &broken {
        let next = bonds.iter().find(|b| b.step > *step).unwrap();
        let prev = bonds.iter().rev().find(|b| b.step < *step).unwrap();
        let has = |b: &pb::BondFrame| b.i.iter().zip(&b.j).any(|p| p == (i, j));
        assert!(
            has(prev) && !has(next),
            "bond ({i}, {j}) broken at step {step}"
        );
    }
    // Only the first bond frame of each log carries the pairs.
    let raw_keys = |path: &std::path::Path| {
        let bytes = std::fs::read(path).unwrap();
        let mut keys = 0;
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic == "/dem/bonds" {
                let f = <pb::BondFrame as prost::Message>::decode(&m.data[..]).unwrap();
                keys += usize::from(!f.i.is_empty());
            }
        }
        keys
    };
    assert_eq!((raw_keys(&lean_path), raw_keys(&full_path)), (1, 1));
}

/// Logs of schema v1 (every bond frame with its pairs, shuffled blocks of a
/// fixed layout, theta and overlap always recorded) stay readable;
/// `tests/data/schema_v1_packed.mcap` is one (the prepared slope committed
/// by an earlier preparation, with the crest at x = 0). Its frame is the f32 of its checkpoint.
#[test]
fn a_schema_v1_log_still_reads() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/schema_v1_packed.mcap");
    let log = Log::open(&path).unwrap();
    assert_eq!(log.scene().schema_version, 1);
    let f = log.frames(Window::ALL).unwrap().next().unwrap().unwrap();
    let ck = slope::runs::start::read_checkpoint(&path, None).unwrap();
    let f32s = |v: &[f64]| v.iter().map(|x| *x as f32).collect::<Vec<_>>();
    let p = &f.particles;
    assert_eq!(p.x.len(), 1637);
    assert_eq!(
        (&p.x, &p.y, &p.vx, &p.vy, &p.theta, &p.omega),
        (
            &f32s(&ck.x),
            &f32s(&ck.y),
            &f32s(&ck.vx),
            &f32s(&ck.vy),
            &f32s(&ck.theta),
            &f32s(&ck.omega)
        )
    );
    let b = f.bonds.as_ref().unwrap();
    assert_eq!((&b.i, &b.j), (&ck.bond_i, &ck.bond_j));
    assert_eq!(
        (&b.force_n, &b.force_t, &b.moment),
        (
            &f32s(&ck.bond_force_n),
            &f32s(&ck.bond_force_t),
            &f32s(&ck.bond_moment)
        )
    );
    assert_eq!(b.tensile_ratio.len(), b.i.len(), "derived by the replay");
    let c = f.contacts.as_ref().unwrap();
    assert!(!c.i.is_empty() && c.overlap.len() == c.i.len() && c.force_t.len() == c.i.len());
}

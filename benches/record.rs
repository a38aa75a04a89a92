//! Writer benchmark: encode + write time per frame (1637 particles, ~3000
//! contacts, ~3000 bonds, smooth synthetic data) and the bytes per frame
//! with zstd, per topic.
//!
//! `cargo bench --bench record` (sizes are printed first, then divan's timings).
use divan::Bencher;
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink, Sink, TopicSet};

const FRAMES: usize = 200;

fn run() -> Synthetic {
    Synthetic::new(SyntheticRun {
        frames: FRAMES,
        ..Default::default()
    })
}

/// Writes FRAMES frames of `topics`; returns the file bytes per frame.
fn bytes_per_frame(run: &Synthetic, topics: &str, level: u32, shuffle_floats: bool) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    let topics: TopicSet = topics.parse().unwrap();
    let mut sink = McapSink::create(
        &path,
        McapOptions {
            topics,
            compression_level: level,
            shuffle_floats,
            ..Default::default()
        },
    )
    .unwrap();
    run.record(&mut sink).unwrap();
    std::fs::metadata(&path).unwrap().len() as f64 / FRAMES as f64
}

fn main() {
    let run = run();
    let raw = |k: usize| {
        use prost::Message;
        (
            run.particles(k).encoded_len(),
            run.contacts(k).encoded_len(),
            run.bonds(k).encoded_len(),
        )
    };
    let (p, c, b) = raw(FRAMES / 2);
    println!(
        "frame: {} particles, {} contacts, {} bonds; raw protobuf {:.1} + {:.1} + {:.1} = {:.1} kB",
        run.radius.len(),
        run.contacts(FRAMES / 2).i.len(),
        run.bonds(FRAMES / 2).i.len(),
        p as f64 / 1e3,
        c as f64 / 1e3,
        b as f64 / 1e3,
        (p + c + b) as f64 / 1e3
    );
    // 6 is the default level (McapOptions).
    for (level, shuffle) in [(6, false), (6, true), (3, true), (9, true)] {
        let label = format!(
            "zstd {}{}",
            level,
            if shuffle {
                ", shuffled"
            } else {
                ", plain floats"
            }
        );
        let sizes: Vec<String> = [
            "particles",
            "contacts",
            "bonds",
            "particles,contacts,bonds,plate,stats,events",
        ]
        .iter()
        .map(|t| {
            let name = if t.contains(',') { "all" } else { t };
            format!(
                "{name}: {:.1} kB",
                bytes_per_frame(&run, t, level, shuffle) / 1e3
            )
        })
        .collect();
        println!("{label:>26} file bytes/frame: {}", sizes.join(", "));
    }
    divan::main();
}

/// One frame (particles + contacts + bonds + plate + stats) encoded and
/// written to an MCAP file on disk with the default options (zstd level 6,
/// one thread, 4 MiB chunks).
#[divan::bench(sample_count = 30, sample_size = 20)]
fn write_frame(bencher: Bencher) {
    let run = run();
    let frames: Vec<_> = (0..FRAMES)
        .map(|k| {
            (
                run.particles(k),
                run.contacts(k),
                run.bonds(k),
                run.plate(k),
                run.stats(k),
            )
        })
        .collect();
    let dir = tempfile::tempdir().unwrap();
    let mut sink = McapSink::create(dir.path().join("bench.mcap"), McapOptions::default()).unwrap();
    sink.scene(&run.scene()).unwrap();
    let mut k = 0usize;
    bencher.bench_local(|| {
        let (p, c, b, pl, s) = &frames[k % FRAMES];
        // Steps must advance for the chunk logic to see new frames.
        let step = k as u64 * 500;
        let t = step as f64 * 2e-6;
        sink.particles(&slope::record::pb::ParticleFrame {
            step,
            time: t,
            ..p.clone()
        })
        .unwrap();
        sink.contacts(&slope::record::pb::ContactFrame {
            step,
            time: t,
            ..c.clone()
        })
        .unwrap();
        sink.bonds(&slope::record::pb::BondFrame {
            step,
            time: t,
            ..b.clone()
        })
        .unwrap();
        sink.plate(&slope::record::pb::PlateFrame {
            step,
            time: t,
            ..*pl
        })
        .unwrap();
        sink.stats(&slope::record::pb::FrameStats {
            step,
            time: t,
            ..s.clone()
        })
        .unwrap();
        k += 1;
    });
}

/// Building the frames only (clone cost included in `write_frame`), to subtract.
#[divan::bench(sample_count = 30, sample_size = 20)]
fn clone_frame(bencher: Bencher) {
    let run = run();
    let f = (run.particles(1), run.contacts(1), run.bonds(1));
    bencher.bench_local(|| divan::black_box((f.0.clone(), f.1.clone(), f.2.clone())));
}

//! The size and write cost of a log's float encodings and zstd levels, on
//! the frames of a real log: every message of LOG is read into memory, then
//! written through `McapSink` once per variant (plain or compact floats,
//! zstd level), timing the writer's CPU time (encode, shuffle, compress,
//! write; Linux thread CPU clock) per frame. docs/log-format.md has the table.
//!
//! `cargo run --release --example log_encoding -- LOG [REPEATS]`

use slope::record::{McapOptions, McapSink, Record, RunStatus, Sink, Topic};
use slope::replay::{Log, Window};
use std::time::Instant;

/// CPU time of this thread, s (utime + stime of /proc/thread-self/stat);
/// `None` where that file does not exist.
fn thread_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/thread-self/stat").ok()?;
    // Fields after the command name, which is in parentheses and may hold spaces.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux
}

fn write(records: &[Record], path: &std::path::Path, opts: McapOptions) -> anyhow::Result<()> {
    let mut sink = McapSink::create(path, opts)?;
    for r in records {
        match r {
            Record::Scene(m) => sink.scene(m)?,
            Record::Particles(m) => sink.particles(m)?,
            Record::Contacts(m) => sink.contacts(m)?,
            Record::Bonds(m) => sink.bonds(m)?,
            Record::Plate(m) => sink.plate(m)?,
            Record::Stats(m) => sink.stats(m)?,
            Record::Event(m) => sink.event(m)?,
            Record::Checkpoint(m) => sink.checkpoint(m)?,
        }
    }
    sink.finish(&RunStatus::complete(0, 0.0))?;
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(log_path) = args.first() else {
        anyhow::bail!("usage: log_encoding LOG [REPEATS]");
    };
    let repeats: usize = args.get(1).map_or(Ok(2), |r| r.parse())?;
    let log = Log::open(log_path)?;
    let records: Vec<Record> = log
        .messages(Window::ALL, &Topic::ALL)?
        .collect::<Result<_, _>>()?;
    let frames = records
        .iter()
        .filter(|r| matches!(r, Record::Particles(_)))
        .count();
    println!(
        "{log_path}: {frames} frames, {} messages, {:.1} MB as written",
        records.len(),
        log.file_size() as f64 / 1e6
    );
    println!("| floats | zstd level | MB | kB/frame | writer CPU ms/frame (each run) |");
    println!("| --- | --- | --- | --- | --- |");
    let dir = tempfile::tempdir()?;
    for (compact, level) in [
        (false, 6),
        (true, 6),
        (false, 3),
        (false, 9),
        (false, 12),
        (false, 15),
        (false, 19),
        (true, 19),
    ] {
        let path = dir.path().join("rewrite.mcap");
        let mut cost = Vec::new();
        for _ in 0..repeats {
            let opts = McapOptions {
                shuffle_floats: compact,
                compression_level: level,
                ..McapOptions::default()
            };
            let (cpu0, wall0) = (thread_cpu_s(), Instant::now());
            write(&records, &path, opts)?;
            let s = match (cpu0, thread_cpu_s()) {
                (Some(a), Some(b)) => b - a,
                _ => wall0.elapsed().as_secs_f64(),
            };
            cost.push(format!("{:.2}", 1e3 * s / frames as f64));
        }
        let bytes = std::fs::metadata(&path)?.len() as f64;
        println!(
            "| {} | {level} | {:.1} | {:.1} | {} |",
            if compact { "compact" } else { "plain" },
            bytes / 1e6,
            bytes / frames as f64 / 1e3,
            cost.join(", ")
        );
    }
    Ok(())
}

//! Writes a synthetic slope log (no simulation) for checks of the log
//! machinery, e.g. `tools/check_log.sh`:
//!
//! `cargo run --release --example synthetic_log -- OUT.mcap [FRAMES]`
use slope::record::synthetic::{Synthetic, SyntheticRun};
use slope::record::{McapOptions, McapSink, Sink};
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(out) = args.next() else {
        eprintln!("usage: synthetic_log OUT.mcap [FRAMES]");
        return ExitCode::from(2);
    };
    let frames = args.next().and_then(|f| f.parse().ok()).unwrap_or(300);
    let run = Synthetic::new(SyntheticRun {
        frames,
        ..Default::default()
    });
    let result = McapSink::create(&out, McapOptions::default()).and_then(|mut sink| {
        run.record(&mut sink)?;
        Ok(sink.bytes_written())
    });
    match result {
        Ok(bytes) => {
            println!(
                "wrote {out}: {frames} frames, {bytes} bytes ({:.1} kB/frame)",
                bytes as f64 / frames as f64 / 1e3
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

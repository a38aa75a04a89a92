//! Log reader: arbitrary bytes as a log file → `Log::open`, every message of
//! every topic, the joined frames, `verify` and `recover`. Any input must
//! give data or a `ReplayError`, never a panic, a hang or an unbounded
//! allocation. The replay layer reads files, so the bytes go to a temp file.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slope::record::Topic;
use slope::replay::{verify, Log, Window};
use slope::runs::recover;
use std::path::PathBuf;
use std::sync::OnceLock;

fn paths() -> &'static (PathBuf, PathBuf) {
    static P: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    P.get_or_init(|| {
        let dir = std::env::temp_dir();
        let id = std::process::id();
        (
            dir.join(format!("slope-fuzz-{id}.mcap")),
            dir.join(format!("slope-fuzz-{id}-recovered.mcap")),
        )
    })
}

fuzz_target!(|data: &[u8]| {
    let (input, output) = paths();
    std::fs::write(input, data).expect("write the temp log");
    if let Ok(log) = Log::open(input) {
        let _ = log.time_range_s();
        if let Ok(mut msgs) = log.messages(Window::ALL, &Topic::ALL) {
            while let Some(m) = msgs.next_stamped() {
                if m.is_err() {
                    break;
                }
            }
        }
        if let Ok(frames) = log.frames(Window::ALL) {
            for f in frames {
                if f.is_err() {
                    break;
                }
            }
        }
    }
    let _ = verify(input);
    let _ = recover(input, output);
});

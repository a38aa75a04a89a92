//! Inputs the fuzzers found (`fuzz/`, `tools/fuzz.sh`), kept as regressions.
//!
//! `tests/data/fuzz/log-oom-*.bin`: damaged logs whose string, byte-array or
//! chunk length fields claim up to 4 GB. The MCAP parser reserved that much
//! before finding the record shorter, so opening, verifying or recovering
//! such a file could abort on the allocation. The replay layer now checks
//! every length-prefixed field against its record first and reports the
//! damage ("… claims N bytes, but only M remain in the record"). One more
//! (`log-oom-8.bin`) had a chunk index claiming 2^56 bytes: reading the
//! chunk allocated that much; the length is now checked against the file.
//! Opening a log now checks its CRCs before it parses a length, so most of
//! these are refused as damaged before a length is read; a damaged read
//! (`--allow-damaged`) and `recover` still parse them.
use slope::record::Topic;
use slope::replay::{verify, Log, OpenOptions, Window};
use slope::runs::recover;
use std::path::Path;

#[test]
fn damaged_length_fields_are_reported_not_allocated() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/fuzz");
    let out = tempfile::tempdir().unwrap();
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("log-oom-")
        })
        .collect();
    files.sort();
    assert!(files.len() >= 6);
    for path in files {
        // Everything the log_reader fuzz target does, collecting the errors.
        let mut errors = Vec::new();
        for allow_damaged in [false, true] {
            match Log::open_with(&path, &OpenOptions { allow_damaged }) {
                Err(e) => errors.push(e.to_string()),
                Ok(log) => {
                    if let Ok(msgs) = log.messages(Window::ALL, &Topic::ALL) {
                        errors.extend(msgs.filter_map(|m| m.err()).map(|e| e.to_string()));
                    }
                }
            }
        }
        match verify(&path) {
            Err(e) => errors.push(e.to_string()),
            Ok(r) => errors.extend(r.problems),
        }
        if let Err(e) = recover(&path, out.path().join("recovered.mcap")) {
            errors.push(e.to_string());
        }
        assert!(
            errors
                .iter()
                .any(|e| (e.contains("claims") && e.contains("remain in the"))
                    || e.contains("is damaged")),
            "{}: the damage is not named: {errors:#?}",
            path.display()
        );
    }
}

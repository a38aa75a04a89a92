//! The house's rules, read from the source (docs/design.md, "Source layout"):
//! modules import only downward in one declared order, clap stays at the
//! command-line edge, and files stay small enough to read whole.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The crate's top-level modules from the bottom up: a module may use only
/// the modules before it. Two modules on one line are peers that use
/// neither each other.
const LAYERS: &[&[&str]] = &[
    &[
        "units",
        "error_chain",
        "signals",
        "build_info",
        "files",
        "geom",
    ],
    &["config", "record", "topo"],
    &["presets", "plot", "sim", "replay"],
    &["verification", "bench"],
    &["runs"],
    &["kinematics", "analysis"],
    &["export", "viz"],
    &["accuracy"],
    &["study"],
    &["cli"],
];

/// Files allowed over [`MAX_LINES`], each with why it stays whole.
const LONG_FILES: &[(&str, &str)] = &[(
    "topo/reduce.rs",
    "the persistence engine's reduction loop, one algorithm; its key encoding, heap, \
     pivot map and cofacet iterator are private to it",
)];

const MAX_LINES: usize = 800;

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Each module's layer in [`LAYERS`].
fn layers() -> BTreeMap<&'static str, usize> {
    LAYERS
        .iter()
        .enumerate()
        .flat_map(|(k, l)| l.iter().map(move |m| (*m, k)))
        .collect()
}

/// `(file, top-level module)` for every file under `src/` but `bin/`,
/// `lib.rs` and `main.rs`.
fn modules() -> Vec<(PathBuf, String)> {
    let mut files = vec![];
    rust_files(&src(), &mut files);
    files.sort();
    files
        .into_iter()
        .filter_map(|f| {
            let rel = f.strip_prefix(src()).unwrap().to_path_buf();
            let first = rel.components().next()?.as_os_str().to_str()?.to_string();
            let m = first.trim_end_matches(".rs").to_string();
            (!["bin", "lib"].contains(&m.as_str())).then_some((f, m))
        })
        .collect()
}

/// The first identifier of `s`.
fn ident(s: &str) -> String {
    s.trim_start()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// The top-level modules a file names as `crate::m` or in a group
/// `crate::{m::X, n}`, outside comments.
fn uses(text: &str) -> Vec<String> {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = vec![];
    for (k, _) in code.match_indices("crate::") {
        let tail = &code[k + 7..];
        let Some(group) = tail.strip_prefix('{') else {
            out.push(ident(tail));
            continue;
        };
        // the group's items at its first depth
        let (mut depth, mut item) = (0usize, String::new());
        for c in group.chars() {
            match c {
                '{' => depth += 1,
                '}' if depth == 0 => break,
                '}' => depth -= 1,
                ',' if depth == 0 => out.push(ident(&std::mem::take(&mut item))),
                _ => item.push(c),
            }
        }
        out.push(ident(&item));
    }
    out.retain(|m| !m.is_empty());
    out
}

#[test]
fn every_module_is_in_the_layer_table() {
    let layer = layers();
    let missing: std::collections::BTreeSet<String> = modules()
        .into_iter()
        .map(|(_, m)| m)
        .filter(|m| !layer.contains_key(m.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "modules not in LAYERS: {missing:?}; place each on the lowest layer above what it uses"
    );
}

#[test]
fn modules_import_only_downward() {
    let layer = layers();
    let mut wrong = vec![];
    for (f, m) in modules() {
        let Some(&lm) = layer.get(m.as_str()) else {
            continue;
        };
        let text = std::fs::read_to_string(&f).unwrap();
        for u in uses(&text) {
            if u == m {
                continue;
            }
            match layer.get(u.as_str()) {
                Some(&lu) if lu < lm => {}
                Some(_) => wrong.push(format!("{} ({m}) uses {u}", f.display())),
                None => {}
            }
        }
    }
    wrong.sort();
    wrong.dedup();
    assert!(
        wrong.is_empty(),
        "imports that do not run downward:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_import_reader_finds_paths_and_groups() {
    assert_eq!(
        uses("use crate::study::x; // crate::cli\nlet a = crate::sim::World::new();\nuse crate::{\n    geom::{grid, rng},\n    topo,\n};"),
        ["study", "sim", "geom", "topo"]
    );
}

#[test]
fn clap_stays_at_the_command_line_edge() {
    let mut wrong = vec![];
    for (f, m) in modules() {
        if m == "cli" {
            continue;
        }
        let text = std::fs::read_to_string(&f).unwrap();
        if text
            .lines()
            .any(|l| l.split("//").next().unwrap_or("").contains("clap"))
        {
            wrong.push(f.display().to_string());
        }
    }
    assert!(
        wrong.is_empty(),
        "clap outside src/cli and src/bin: {wrong:?}"
    );
}

#[test]
fn files_stay_readable_whole() {
    let mut files = vec![];
    rust_files(&src(), &mut files);
    let mut long = vec![];
    for f in files {
        let rel = f.strip_prefix(src()).unwrap().display().to_string();
        let n = std::fs::read_to_string(&f).unwrap().lines().count();
        if n > MAX_LINES && !LONG_FILES.iter().any(|(p, _)| *p == rel) {
            long.push(format!("src/{rel}: {n} lines"));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines (split them, or list them in LONG_FILES with why): {long:?}"
    );
}

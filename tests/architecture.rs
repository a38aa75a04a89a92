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
        "progress",
        "geom",
    ],
    &["config", "record", "topo"],
    &["presets", "plot", "sim", "replay"],
    &["verification", "bench"],
    &["runs"],
    &["kinematics", "analysis"],
    &["export", "viz"],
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

/// The layer table as docs/design.md (Source layout) writes it: each row
/// `| k | `m`, `m` | … |`.
fn design_layers(text: &str) -> Vec<(usize, Vec<String>)> {
    text.lines()
        .filter_map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let k = cells.get(1)?.parse::<usize>().ok()?;
            let mods = cells
                .get(2)?
                .split(',')
                .map(|m| m.trim().trim_matches('`').to_string())
                .collect();
            Some((k, mods))
        })
        .collect()
}

/// The crate map of src/lib.rs: the modules each bullet opens with (the
/// links before its first colon), in the map's order.
fn crate_map(text: &str) -> Vec<Vec<String>> {
    text.lines()
        .filter_map(|l| l.strip_prefix("//! - "))
        .map(|b| {
            let head = b.split(':').next().unwrap_or("");
            head.split("[`")
                .skip(1)
                .filter_map(|x| x.split('`').next())
                .map(|m| m.trim_start_matches("mod@").to_string())
                .collect()
        })
        .collect()
}

/// The layer table is written once, in [`LAYERS`]: docs/design.md's table
/// must be the same rows, and lib.rs's crate map must name every module
/// once, from the bottom up.
#[test]
fn the_layer_table_is_written_once() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let design = design_layers(&std::fs::read_to_string(root.join("docs/design.md")).unwrap());
    let want: Vec<(usize, Vec<String>)> = LAYERS
        .iter()
        .enumerate()
        .map(|(k, l)| (k, l.iter().map(|m| m.to_string()).collect()))
        .collect();
    assert_eq!(
        design, want,
        "docs/design.md's layer table differs from LAYERS"
    );
    let map = crate_map(&std::fs::read_to_string(src().join("lib.rs")).unwrap());
    let layer = layers();
    let named: Vec<&String> = map.iter().flatten().collect();
    let mut seen = std::collections::BTreeSet::new();
    for m in &named {
        assert!(
            layer.contains_key(m.as_str()),
            "lib.rs's crate map names {m}, which LAYERS lacks"
        );
        assert!(
            seen.insert(m.as_str()),
            "lib.rs's crate map names {m} twice"
        );
    }
    for m in layer.keys() {
        assert!(seen.contains(m), "lib.rs's crate map leaves out {m}");
    }
    let order: Vec<usize> = named.iter().map(|m| layer[m.as_str()]).collect();
    assert!(
        order.windows(2).all(|w| w[0] <= w[1]),
        "lib.rs's crate map is not from the bottom up: {named:?}"
    );
}

#[test]
fn the_layer_readers_read_known_text() {
    let design =
        "| layer | modules | what |\n|---|---|---|\n| 0 | `a`, `b` | x, y |\n| 1 | `c` | z |\n";
    assert_eq!(
        design_layers(design),
        vec![(0, vec!["a".into(), "b".into()]), (1, vec!["c".into()])]
    );
    let lib = "//! intro\n//! - [`a`], [`mod@b`]: things: more\n//!   [`d`] on a follow-on line\n//! - [`c`]: see [`a`]\n";
    assert_eq!(
        crate_map(lib),
        vec![vec!["a".to_string(), "b".into()], vec!["c".into()]]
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

/// The longest function body allowed, in lines from its opening brace's
/// line to its closing brace's.
const MAX_FN_LINES: usize = 120;

/// Functions allowed over [`MAX_FN_LINES`] (`file::name`, every function of
/// that name in the file), each with why it stays long.
const LONG_FNS: &[(&str, &str)] = &[
    ("sim/world/force_pass.rs::force_pass", "the step's hot parallel region: one closure per team member over thirteen disjoint column splits (Split) and the shared inputs, which only this scope can hand out together; a phase function would take them all as one struct of borrows, for a single call, on the path the step's speed is measured on"),
    ("analysis/network_simplex.rs::update_tree", "LEMON's updateTreeStructure, one tree update of the network simplex, kept whole to be read against it line by line"),
];

/// `text` with the contents of comments, strings and character literals
/// blanked to spaces (newlines kept), so that only code braces remain.
fn code_only(text: &str) -> Vec<char> {
    let c: Vec<char> = text.chars().collect();
    let mut out = c.clone();
    let blank = |out: &mut Vec<char>, from: usize, to: usize| {
        for x in &mut out[from..to.min(c.len())] {
            if *x != '\n' {
                *x = ' ';
            }
        }
    };
    let ident = |k: usize| k < c.len() && (c[k].is_alphanumeric() || c[k] == '_');
    let mut i = 0;
    while i < c.len() {
        let start = i;
        if c[i] == '/' && c.get(i + 1) == Some(&'/') {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
            blank(&mut out, start, i);
        } else if c[i] == '/' && c.get(i + 1) == Some(&'*') {
            // block comments nest
            let mut depth = 0usize;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            blank(&mut out, start, i);
        } else if c[i] == 'r'
            && !(i > 0 && ident(i - 1) && !(c[i - 1] == 'b' && !(i > 1 && ident(i - 2))))
            && matches!(c.get(i + 1), Some('"' | '#'))
        {
            // a raw string r"…", r#"…"# (also br…): ends at `"` and as many `#`
            let mut j = i + 1;
            while c.get(j) == Some(&'#') {
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                i += 1; // `r#ident`
                continue;
            }
            let hashes = j - i - 1;
            j += 1;
            while j < c.len() && !(c[j] == '"' && (1..=hashes).all(|h| c.get(j + h) == Some(&'#')))
            {
                j += 1;
            }
            i = j + 1 + hashes;
            blank(&mut out, start + 1, i);
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            blank(&mut out, start + 1, i - 1);
        } else if c[i] == '\'' {
            // a character literal ('x', '\n', '\u{7b}'), or a lifetime ('a)
            if c.get(i + 1) == Some(&'\\') {
                let mut j = i + 3; // past the escaped character, which may be `'`
                while j < c.len() && c[j] != '\'' {
                    j += 1;
                }
                i = j + 1;
                blank(&mut out, start + 1, i - 1);
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
                blank(&mut out, start + 1, i - 1);
            } else {
                i += 1;
            }
        } else {
            i += 1;
        }
    }
    out
}

/// `(name, body lines)` of every `fn` with a body in `text`, in order
/// (nested functions too; declarations without a body are skipped).
fn fn_lengths(text: &str) -> Vec<(String, usize)> {
    let c = code_only(text);
    let is_ident = |x: char| x.is_alphanumeric() || x == '_';
    let line_at = |k: usize| c[..k].iter().filter(|&&x| x == '\n').count();
    let mut out = vec![];
    let mut i = 0;
    while i + 2 <= c.len() {
        let word = c[i] == 'f'
            && c[i + 1] == 'n'
            && !(i > 0 && is_ident(c[i - 1]))
            && !c.get(i + 2).is_some_and(|&x| is_ident(x));
        if !word {
            i += 1;
            continue;
        }
        let mut j = i + 2;
        while j < c.len() && c[j].is_whitespace() {
            j += 1;
        }
        let name: String = c[j..].iter().take_while(|&&x| is_ident(x)).collect();
        if name.is_empty() || !name.starts_with(|x: char| x.is_alphabetic() || x == '_') {
            i += 2; // a `fn(…)` pointer type, or a macro's `fn $name`
            continue;
        }
        // the body's `{`, or the `;` of a declaration, outside () and []
        let mut depth = 0i64;
        let mut open = None;
        while j < c.len() {
            match c[j] {
                '(' | '[' => depth += 1,
                ')' | ']' => depth -= 1,
                '{' if depth == 0 => {
                    open = Some(j);
                    break;
                }
                ';' if depth == 0 => break,
                _ => {}
            }
            j += 1;
        }
        if let Some(open) = open {
            let mut depth = 0usize;
            let mut close = open;
            for (k, &x) in c.iter().enumerate().skip(open) {
                match x {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            close = k;
                            break;
                        }
                    }
                    _ => {}
                }
            }
            out.push((name, line_at(close) - line_at(open) + 1));
        }
        i += 2;
    }
    out
}

#[test]
fn the_function_measure_counts_body_lines_past_strings_and_comments() {
    let long_body: String = (0..128).map(|k| format!("    let x{k} = {k};\n")).collect();
    let src = format!(
        "/// fn in_a_doc() {{\n\
         fn short<'a>(s: &'a str, f: fn(u8) -> u8, a: [u8; 2]) -> &'a str {{\n\
         \x20   let open = \"{{{{ {{\"; let c = '{{'; let e = '\\''; let u = '\\u{{7b}}'; let q = \"\\\"{{\";\n\
         \x20   /* }} /* nested }} */ still a comment }} */ // }}}}\n\
         \x20   let r = r#\"}}\"\"}}\"#; if a[0] > 0 {{ {{ }} }}\n\
         \x20   s\n\
         }}\n\
         trait T {{ fn declared(&self) -> u8; }}\n\
         fn long() {{\n\
         {long_body}\
         \x20   fn inner() {{ let _ = \"}}\"; }}\n\
         }}\n"
    );
    assert_eq!(
        fn_lengths(&src),
        [
            ("short".to_string(), 6),
            ("long".to_string(), 131),
            ("inner".to_string(), 1)
        ]
    );
}

#[test]
fn functions_stay_readable_whole() {
    let mut files = vec![];
    rust_files(&src(), &mut files);
    files.sort();
    let mut long = vec![];
    let mut seen = std::collections::BTreeSet::new();
    for f in files {
        let rel = f.strip_prefix(src()).unwrap().display().to_string();
        for (name, n) in fn_lengths(&std::fs::read_to_string(&f).unwrap()) {
            let key = format!("{rel}::{name}");
            if n <= MAX_FN_LINES {
                continue;
            }
            if LONG_FNS.iter().any(|(k, _)| *k == key) {
                seen.insert(key);
            } else {
                long.push(format!("src/{key}: {n} lines"));
            }
        }
    }
    let stale: Vec<&str> = LONG_FNS
        .iter()
        .map(|(k, _)| *k)
        .filter(|k| !seen.contains(*k))
        .collect();
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines (split them into named phases, or list them in LONG_FNS with why):\n{}",
        long.join("\n")
    );
    assert!(
        stale.is_empty(),
        "LONG_FNS lists functions that are no longer over {MAX_FN_LINES} lines (or no longer exist); remove them: {stale:?}"
    );
}

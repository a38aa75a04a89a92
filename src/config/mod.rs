//! Scene files: TOML (`raw`, a serde mirror that rejects unknown keys) →
//! a validated, resolved [`Scene`] (`resolve`). Values are SI inside.
//!
//! One concept per file: [`raw`] (what the user writes), `model` (the
//! resolved types), `check` (value and placement checks), `resolve` (raw →
//! resolved), `generate` (particle groups → particles).
//!
//! The scene has three forms, each needed and each converted once:
//! - raw ([`RawScene`]): the TOML schema as written, serde with
//!   `deny_unknown_fields`, so a typo is an error; defaults and generators
//!   are still unexpanded. The log keeps it as `scene_toml`
//!   ([`Scene::to_toml`]), read back by [`parse_toml`] on resume.
//! - resolved ([`Scene`]): validated SI values, names turned into indices,
//!   particles generated, pair coefficients mixed. Raw → resolved is
//!   [`Scene::resolve`], the only conversion.
//! - wire (`schemas/slope/v1/scene.proto`, `record::pb::Scene`): what the
//!   analysis stage reads from a log, with the step limits and per-particle
//!   masses of the running world. Resolved → wire is `sim::scene_message`
//!   only; no wire → resolved copy exists (docs/design.md).

mod check;
mod generate;
mod model;
pub mod raw;
mod resolve;

pub use generate::MAX_PARTICLES;
pub use model::*;
pub use raw::RawScene;

/// What is wrong with a scene, with the key, the value and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Cause.
        source: std::io::Error,
    },
    /// TOML syntax error or a key/type the schema does not know.
    #[error("scene file {path}: {message}")]
    Parse {
        /// File path (or `<inline>`).
        path: String,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("scene key `{key}` = {value}: {allowed}")]
    Invalid {
        /// Dotted key path, e.g. `material[0].density`.
        key: String,
        /// The offending value as written.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl ConfigError {
    pub(crate) fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError::Invalid {
            key: key.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// Parse a scene from TOML text (`path` is used in messages only).
pub fn parse_toml(text: &str, path: &str) -> Result<RawScene, ConfigError> {
    toml::from_str(text).map_err(|e| ConfigError::Parse {
        path: path.to_string(),
        message: match e
            .span()
            .and_then(|span| key_at(text, span.start, e.message()))
        {
            Some((key, line)) => format!("key `{key}` (line {line}): {}", e.message()),
            None => e.to_string(),
        },
    })
}

/// The dotted key (e.g. `particles[0].columns`) and line of a TOML error at
/// byte `at`. An error inside a tagged table (particles, contact models) is
/// placed at the table's header; its key is then the one whose value the
/// message quotes (`invalid type: string "thirty", expected usize`).
fn key_at(text: &str, at: usize, message: &str) -> Option<(String, usize)> {
    let lines: Vec<(usize, &str)> = text
        .split_inclusive('\n')
        .scan(0, |pos, l| {
            let start = *pos;
            *pos += l.len();
            Some((start, l))
        })
        .collect();
    let here = lines.iter().rposition(|(start, _)| *start <= at)?;
    // The table that holds line `here`, with [[array]] indices counted.
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    let mut table = String::new();
    let mut header = None;
    for (k, (_, l)) in lines.iter().enumerate().take(here + 1) {
        let t = l.trim();
        if let Some(name) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let n = counts.entry(name.trim().to_string()).or_insert(0);
            table = format!("{}[{}]", name.trim(), *n);
            *n += 1;
            header = Some(k);
        } else if let Some(name) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = name.trim().to_string();
            header = Some(k);
        }
    }
    let key_of = |l: &str| {
        let (k, v) = l.split_once('=')?;
        let k = k.trim();
        (!k.is_empty() && !k.starts_with('[') && !k.starts_with('#')).then(|| {
            (
                k.to_string(),
                v.split('#').next().unwrap_or("").trim().to_string(),
            )
        })
    };
    let dotted = |k: &str| {
        if table.is_empty() {
            k.to_string()
        } else {
            format!("{table}.{k}")
        }
    };
    if header != Some(here) {
        let (k, _) = key_of(lines[here].1)?;
        return Some((dotted(&k), here + 1));
    }
    // At a header: find the key whose value the message quotes.
    let quoted = message.strip_prefix("invalid type: ").and_then(|m| {
        let m = m.split(", expected").next()?;
        let (_, v) = m.split_once(' ')?;
        Some(v.trim_matches('`').to_string())
    })?;
    for (k, (_, l)) in lines.iter().enumerate().skip(here + 1) {
        let t = l.trim();
        if t.starts_with('[') {
            break;
        }
        if let Some((key, v)) = key_of(t) {
            if v == quoted || v.trim_matches(['"', '\'']) == quoted.trim_matches('"') {
                return Some((dotted(&key), k + 1));
            }
        }
    }
    None
}

/// Read, parse and resolve a scene file.
pub fn load(path: &std::path::Path) -> Result<Scene, ConfigError> {
    let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
        path: path.display().to_string(),
        source,
    })?;
    let raw = parse_toml(&text, &path.display().to_string())?;
    Scene::resolve(raw)
}

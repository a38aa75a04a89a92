//! Scene files: TOML (`raw`, a serde mirror that rejects unknown keys) →
//! a validated, resolved [`Scene`] (`resolve`). Values are SI inside.

pub mod raw;
mod resolve;

pub use raw::RawScene;
pub use resolve::*;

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
        message: e.to_string(),
    })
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

//! What `slope-sim --version` and `slope-topo --version` print.

/// The git commit the binaries were built from (12 hex digits), or
/// `unknown: …` outside a git checkout; `SLOPE_GIT_COMMIT` at build time
/// overrides it (build.rs).
pub const GIT_COMMIT: &str = env!("SLOPE_GIT_COMMIT");

/// The crate version and the commit, e.g. `0.1.0 (commit 0123456789ab)`.
pub const VERSION: &str = concat!(
    env!("CARGO_PKG_VERSION"),
    " (commit ",
    env!("SLOPE_GIT_COMMIT"),
    ")"
);

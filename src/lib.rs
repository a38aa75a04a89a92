//! # slope: record-and-analyze pipeline for granular slope science
//!
//! Two stages joined by one durable file format (docs/design.md):
//!
//! ```text
//! scene.toml ──► slope-sim ──► run.mcap ──► slope-topo ──► barcodes, indicators, figures
//! ```
//!
//! Crate map, from the bottom up: a module uses only the modules above it
//! in this list (`tests/architecture.rs` holds the code to it; docs/design.md,
//! Source layout).
//! - [`units`], [`error_chain`], [`signals`], [`build_info`], [`files`], [`progress`], [`geom`]:
//!   quantities with units, error text, Ctrl-C, the version line, files that name their
//!   path in errors, progress bars; one cell grid, the seedable generators and segment geometry.
//! - [`config`]: scene files (TOML) → a resolved, validated [`config::Scene`].
//! - [`record`]: the log's protobuf types (`schemas/`) and the sinks that write them.
//! - [`topo`]: the persistence engine (Vietoris–Rips and flag complexes, Ripser-class).
//! - [`presets`]: the built-in scenes; the paper's Tab. 1 and Tab. 2, once.
//! - [`plot`]: hand-written SVG figures (axes, colour maps, barcodes).
//! - [`sim`]: the planar DEM engine (spheres with 3 DOF, Hertz–Mindlin slots, walls, plate).
//! - [`replay`]: reading logs back: frames, windows, integrity, recovery (beside
//!   [`sim`]: it knows the log, not the engine).
//! - [`verification`]: the built-in verification suite (Chung & Ooi 2011 and more).
//! - [`mod@bench`]: the particle-steps benchmark of `slope-sim bench`.
//! - [`runs`]: where a run starts (scene, preset or a log's checkpoint), the
//!   recording loop into a log, the paper slope's preparation, and recovery
//!   with a lost scene rebuilt from a checkpoint.
//! - [`kinematics`]: velocity fields, the monitoring point, broken bonds and the slip surface.
//! - [`analysis`]: force-chain networks, filtrations, indicators and the early warning (`slope-topo analyze`).
//! - [`export`]: a log's frames as VTK PolyData (ParaView) or long CSV tables (pandas) (`slope-topo export`).
//! - [`viz`]: viewer topics with Foxglove's schemas (export, while recording, live).
//! - [`study`]: the paper's study as ensembles, the sweeps, the cluster jobs and the HTML report (`slope-sim study`); its `trajectory` the single-trajectory speed–accuracy study (`slope-sim study trajectory`).
//! - [`cli`]: the command line (the only module that knows clap): arguments → option structs
//!   → the modules above.
#![warn(missing_docs)]

pub mod analysis;
pub mod bench;
pub mod build_info;
pub mod cli;
pub mod config;
pub mod error_chain;
pub mod export;
pub mod files;
pub mod geom;
pub mod kinematics;
pub mod plot;
pub mod presets;
pub mod progress;
pub mod record;
pub mod replay;
pub mod runs;
pub mod signals;
pub mod sim;
pub mod study;
pub mod topo;
pub mod units;
pub mod verification;
pub mod viz;

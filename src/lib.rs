//! # slope: record-and-analyze pipeline for granular slope science
//!
//! Two stages joined by one durable file format (docs/design.md):
//!
//! ```text
//! scene.toml ──► slope-sim ──► run.mcap ──► slope-topo ──► barcodes, indicators, figures
//! ```
//!
//! Crate map:
//! - [`config`]: scene files (TOML) → a resolved, validated [`config::Scene`].
//! - [`sim`]: the planar DEM engine (spheres with 3 DOF, Hertz–Mindlin slots, walls, plate).
//! - [`verification`]: the built-in verification suite (Chung & Ooi 2011 and more).
//! - [`topo`]: the persistence engine (Vietoris–Rips and flag complexes, Ripser-class).
//! - [`kinematics`]: velocity fields, the monitoring point, broken bonds and the slip surface.
//! - [`export`]: a log's frames as VTK PolyData (ParaView) or long CSV tables (pandas) (`slope-topo export`).
//! - [`analysis`]: force-chain networks, filtrations, indicators and the early warning (`slope-topo analyze`).
//! - [`accuracy`]: the speed–accuracy study (`slope-sim study accuracy`).
//! - [`plot`]: hand-written SVG figures (axes, colour maps, barcodes).
//! - [`viz`]: viewer topics with Foxglove's schemas (export, while recording, live).
//! - [`study`]: the paper's A–D study in one command, with an HTML report (`slope-sim study`).
//! - [`runs`]: the recording loop into a log, and the paper slope's preparation (`slope-sim prepare`).
//! - [`start`]: where a run starts: a scene file, a preset, or a log's checkpoint (`slope-sim record`).
//! - [`cli`]: the command line (the only module that knows clap): arguments → option structs
//!   → the modules above.
#![warn(missing_docs)]

pub mod accuracy;
pub mod analysis;
pub mod bench;
pub mod build_info;
pub mod cli;
pub mod config;
pub mod error_chain;
pub mod export;
pub mod geom;
pub mod kinematics;
pub mod plot;
pub mod presets;
pub mod record;
pub mod replay;
pub mod runs;
pub mod signals;
pub mod sim;
pub mod start;
pub mod study;
pub mod topo;
pub mod units;
pub mod verification;
pub mod viz;

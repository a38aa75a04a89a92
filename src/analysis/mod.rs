//! Force-chain topology of a recorded run (`slope-topo analyze`, docs/design.md, Analysis).
//!
//! Pipeline, one concept per module:
//! - [`region`]: which part of the slope (a named scene region or a box in mm).
//! - [`network`]: the force-chain network of one frame over the region.
//! - [`filtration`]: `rips` (node centres, ε in mean diameters) or `force`
//!   (flag complex by decreasing normal force) → a barcode.
//! - [`places`]: where the H1 bars lie, in particle ids and mm (`h1_bars`).
//! - [`distance`]: exact bottleneck and 1-Wasserstein distances between diagrams.
//! - [`indicators`]: per-frame summaries (counts, total persistence, entropy,
//!   Betti curves, distance to the previous frame).
//! - [`baseline`]: when the slope starts to fail, which ends the warning's baseline.
//! - [`levels`]: how many separate groups an H0 barcode's deaths form (Fig. 6).
//! - [`warning`]: the early-warning rule over the indicator time series.
//! - [`figures`]: SVG figures (barcodes, Betti heat map, network, time series).
//! - [`run`]: streaming, parallel analysis of a window into an output directory,
//!   asked for by an [`AnalyzeOptions`](run::AnalyzeOptions) that checks itself.
//!
//! The `analyze` subcommand's arguments are in `crate::cli::analyze`.

pub mod baseline;
pub mod distance;
mod error;
pub mod figures;
pub mod filtration;
pub mod indicators;
pub mod levels;
pub mod network;
mod network_simplex;
mod options;
pub mod places;
pub mod region;
pub mod run;
pub mod warning;

pub use error::AnalysisError;

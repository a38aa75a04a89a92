//! Filtrations of a force-chain network, each giving a barcode.
//!
//! - `rips` (default, the paper's ε): Vietoris–Rips on the node centres with
//!   distances divided by the mean particle diameter of the nodes, so ε = 1 is
//!   touching; edges with ε ≤ threshold (default 3).
//! - `force`: the flag complex of the network filtered by *decreasing* normal
//!   force (superlevel sets, Kramár et al. PRE 87, 042207, 2013), computed as
//!   the sublevel filtration of `−f/⟨f⟩` with `⟨f⟩` the frame's mean edge
//!   force: an edge enters at `−f/⟨f⟩`, a node at `−f_max/⟨f⟩` of its
//!   strongest link (so a value of −2 means "links twice the mean force").

use super::network::Network;
use super::AnalysisError;
use crate::topo::{self, Barcode, FilteredGraph, Located, RipsOptions, TopoError};

/// Which filtration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Filtration {
    /// Vietoris–Rips on node centres, ε in mean diameters.
    #[default]
    Rips,
    /// Flag complex of the network by decreasing normal force (−f/⟨f⟩).
    Force,
}

impl Filtration {
    /// The name written to outputs.
    pub fn name(self) -> &'static str {
        match self {
            Filtration::Rips => "rips",
            Filtration::Force => "force",
        }
    }
}

/// Options of [`barcode`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FiltrationOptions {
    /// Which filtration.
    pub kind: Filtration,
    /// Highest homology dimension (0–2).
    pub max_dim: usize,
    /// Rips threshold in mean diameters.
    pub threshold: f64,
}

impl FiltrationOptions {
    /// A positive threshold and a dimension the engine computes (0–2).
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(AnalysisError::BadOption {
                option: "--threshold",
                text: self.threshold.to_string(),
                reason: "must be a positive number of diameters, e.g. 3".into(),
            });
        }
        if self.max_dim > 2 {
            return Err(AnalysisError::BadOption {
                option: "--max-dim",
                text: self.max_dim.to_string(),
                reason: "use 0, 1 or 2".into(),
            });
        }
        Ok(())
    }
}

impl Default for FiltrationOptions {
    fn default() -> Self {
        FiltrationOptions {
            kind: Filtration::Rips,
            max_dim: 1,
            threshold: 3.0,
        }
    }
}

/// The Rips input: node centres in units of the mean node diameter.
pub fn scaled_points(net: &Network) -> Vec<[f64; 2]> {
    let d = net.mean_diameter();
    if d <= 0.0 {
        return net.pos.clone();
    }
    net.pos.iter().map(|p| [p[0] / d, p[1] / d]).collect()
}

/// The force-filtration graph: values `−f/⟨f⟩` (see the module docs).
pub fn force_graph(net: &Network) -> FilteredGraph {
    let mean = net.mean_force();
    // a network without edges has only isolated nodes; any positive scale works
    let scale = if mean > 0.0 {
        mean
    } else {
        net.strongest
            .iter()
            .cloned()
            .fold(0.0, f64::max)
            .max(1e-300)
    };
    FilteredGraph {
        vertex_birth: net.strongest.iter().map(|f| -f / scale).collect(),
        edges: net
            .edges
            .iter()
            .map(|&(u, v, f)| (u, v, -f / scale))
            .collect(),
    }
}

/// The barcode of `net`. Fewer than 2 nodes give the (near) empty barcode:
/// one infinite H0 bar for a single node, nothing for none.
pub fn barcode(net: &Network, o: &FiltrationOptions) -> Result<Barcode, TopoError> {
    match o.kind {
        Filtration::Rips => topo::rips::barcodes(&scaled_points(net), &rips_options(o)),
        Filtration::Force => topo::flag::barcodes(&force_graph(net), o.max_dim),
    }
}

/// [`barcode`] with the H1 bars located; vertex ids are node indices.
pub fn located(net: &Network, o: &FiltrationOptions) -> Result<Located, TopoError> {
    match o.kind {
        Filtration::Rips => topo::rips::barcodes_located(&scaled_points(net), &rips_options(o)),
        Filtration::Force => topo::flag::barcodes_located(&force_graph(net), o.max_dim),
    }
}

fn rips_options(o: &FiltrationOptions) -> RipsOptions {
    RipsOptions {
        max_dim: o.max_dim,
        threshold: Some(o.threshold),
    }
}

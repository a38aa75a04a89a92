//! Per-frame indicators of a barcode (notes/topology.md §3).
//!
//! Conventions: total persistence, entropy and the "longest" bars use the
//! finite bars only (infinite bars are counted separately); persistence
//! entropy is `−Σ p ln p` with `p = ℓ/Σℓ` over the finite bars; Betti curves
//! count bars alive at ε (`birth ≤ ε < death`) on a fixed grid.

use super::distance;
use crate::topo::{Bar, Barcode};

/// The H1 cut of the paper's reading ("ε beyond 1.5").
pub const H1_CUT: f64 = 1.5;

/// A fixed ε grid for Betti curves.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The ε values, ascending.
    pub eps: Vec<f64>,
}

impl Grid {
    /// `n` evenly spaced values from `lo` to `hi` inclusive.
    pub fn linspace(lo: f64, hi: f64, n: usize) -> Self {
        let n = n.max(2);
        Grid {
            eps: (0..n)
                .map(|k| lo + (hi - lo) * k as f64 / (n - 1) as f64)
                .collect(),
        }
    }
}

/// Summaries of one homology dimension.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DimStats {
    /// All bars.
    pub bars: usize,
    /// Infinite bars.
    pub infinite: usize,
    /// Σ (death − birth) over finite bars.
    pub total_persistence: f64,
    /// Persistence entropy of the finite bars.
    pub entropy: f64,
    /// Longest finite bar's length (0 without finite bars).
    pub max_length: f64,
    /// Death of that longest bar.
    pub max_length_death: f64,
    /// Largest finite death.
    pub max_death: f64,
    /// Mean finite death.
    pub mean_death: f64,
    /// Standard deviation of finite deaths (the "spread").
    pub sd_death: f64,
    /// Finite bars with death > [`H1_CUT`].
    pub death_gt_cut: usize,
    /// Bars (finite or not) with length > [`H1_CUT`].
    pub length_gt_cut: usize,
    /// Betti numbers on the grid.
    pub betti: Vec<u32>,
}

/// Computes [`DimStats`] of `bars` on `grid`.
pub fn dim_stats(bars: &[Bar], grid: &Grid) -> DimStats {
    let finite: Vec<&Bar> = bars.iter().filter(|b| !b.is_infinite()).collect();
    let tp: f64 = finite.iter().map(|b| b.length()).sum();
    let entropy = if tp > 0.0 {
        -finite
            .iter()
            .map(|b| b.length() / tp)
            .filter(|&p| p > 0.0)
            .map(|p| p * p.ln())
            .sum::<f64>()
    } else {
        0.0
    };
    let longest = finite.iter().max_by(|a, b| {
        a.length()
            .total_cmp(&b.length())
            .then(b.death.total_cmp(&a.death))
    });
    let n = finite.len() as f64;
    let mean = if n > 0.0 {
        finite.iter().map(|b| b.death).sum::<f64>() / n
    } else {
        0.0
    };
    let var = if n > 0.0 {
        finite.iter().map(|b| (b.death - mean).powi(2)).sum::<f64>() / n
    } else {
        0.0
    };
    DimStats {
        bars: bars.len(),
        infinite: bars.len() - finite.len(),
        total_persistence: tp,
        entropy,
        max_length: longest.map_or(0.0, |b| b.length()),
        max_length_death: longest.map_or(0.0, |b| b.death),
        max_death: finite.iter().map(|b| b.death).fold(0.0, f64::max),
        mean_death: mean,
        sd_death: var.sqrt(),
        death_gt_cut: finite.iter().filter(|b| b.death > H1_CUT).count(),
        length_gt_cut: bars.iter().filter(|b| b.length() > H1_CUT).count(),
        betti: grid
            .eps
            .iter()
            .map(|&e| bars.iter().filter(|b| b.birth <= e && e < b.death).count() as u32)
            .collect(),
    }
}

/// Distances of one dimension to the previous frame's diagram.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Change {
    /// Bottleneck distance.
    pub bottleneck: f64,
    /// 1-Wasserstein distance.
    pub w1: f64,
}

/// The indicators of one frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Indicators {
    /// Frame time, s.
    pub time: f64,
    /// Simulation step.
    pub step: u64,
    /// Nodes of the network.
    pub nodes: usize,
    /// Edges of the network.
    pub edges: usize,
    /// Mean edge force, N.
    pub mean_force: f64,
    /// Per dimension.
    pub dims: Vec<DimStats>,
    /// Per dimension, distances to the previous analysed frame (`None` for the first).
    pub change: Vec<Option<Change>>,
}

/// Indicators of one frame; `prev` is the previous analysed frame's barcode.
#[allow(clippy::too_many_arguments)]
pub fn compute(
    time: f64,
    step: u64,
    nodes: usize,
    edges: usize,
    mean_force: f64,
    barcode: &Barcode,
    prev: Option<&Barcode>,
    grid: &Grid,
) -> Indicators {
    let empty = Vec::new();
    let dims = barcode.dims.iter().map(|b| dim_stats(b, grid)).collect();
    let change = (0..barcode.dims.len())
        .map(|k| {
            prev.map(|p| {
                let (a, b) = (p.dims.get(k).unwrap_or(&empty), &barcode.dims[k]);
                Change {
                    bottleneck: distance::bottleneck(a, b),
                    w1: distance::wasserstein1(a, b),
                }
            })
        })
        .collect();
    Indicators {
        time,
        step,
        nodes,
        edges,
        mean_force,
        dims,
        change,
    }
}

/// The CSV header for `max_dim` and `grid`.
pub fn csv_header(max_dim: usize, grid: &Grid) -> String {
    let mut h = vec!["time_s", "step", "nodes", "edges", "mean_force_n"]
        .into_iter()
        .map(String::from)
        .collect::<Vec<_>>();
    for k in 0..=max_dim {
        for f in [
            "bars",
            "inf",
            "tp",
            "entropy",
            "max_len",
            "max_len_death",
            "max_death",
            "mean_death",
            "sd_death",
            "death_gt_1.5",
            "len_gt_1.5",
            "bottleneck_prev",
            "w1_prev",
        ] {
            h.push(format!("h{k}_{f}"));
        }
    }
    for k in 0..=max_dim {
        for e in &grid.eps {
            h.push(format!("betti{k}@{e:.3}"));
        }
    }
    h.join(",")
}

/// One CSV row (see [`csv_header`]); distances are empty for the first frame.
pub fn csv_row(ind: &Indicators) -> String {
    let mut r = vec![
        format!("{:.9}", ind.time),
        ind.step.to_string(),
        ind.nodes.to_string(),
        ind.edges.to_string(),
        format!("{}", ind.mean_force),
    ];
    for (k, d) in ind.dims.iter().enumerate() {
        r.extend([
            d.bars.to_string(),
            d.infinite.to_string(),
            d.total_persistence.to_string(),
            d.entropy.to_string(),
            d.max_length.to_string(),
            d.max_length_death.to_string(),
            d.max_death.to_string(),
            d.mean_death.to_string(),
            d.sd_death.to_string(),
            d.death_gt_cut.to_string(),
            d.length_gt_cut.to_string(),
        ]);
        match ind.change.get(k).copied().flatten() {
            Some(c) => r.extend([c.bottleneck.to_string(), c.w1.to_string()]),
            None => r.extend([String::new(), String::new()]),
        }
    }
    for d in &ind.dims {
        r.extend(d.betti.iter().map(|b| b.to_string()));
    }
    r.join(",")
}

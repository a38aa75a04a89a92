//! Where a frame's H1 bars lie, in particle terms: the engine's located bars
//! ([`crate::topo::located`]) with node indices turned into particle ids and
//! the birth edge's midpoint in mm, as `analyze` writes them to
//! `barcodes.json` (`h1_bars` of each frame) and the viewer reads them back.
//! Also which bars a figure draws ([`H1Filter`]).

use super::network::Network;
use super::AnalysisError;
use crate::topo::LocatedBar;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One located H1 bar of a frame (particle ids; see [`LocatedBar`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlacedBar {
    /// The bar, its edges, triangle and cycle as particle ids.
    #[serde(flatten)]
    pub bar: LocatedBar,
    /// Midpoint of the birth edge's two particle centres at the frame, mm.
    pub birth_midpoint_mm: [f64; 2],
}

/// The bars of `h1` (vertex ids = node indices of `net`) in particle terms.
pub fn placed(h1: &[LocatedBar], net: &Network) -> Vec<PlacedBar> {
    h1.iter()
        .map(|b| {
            let [u, v] = b.birth_edge.map(|k| net.pos[k as usize]);
            PlacedBar {
                bar: b.relabel(|k| net.ids[k as usize]),
                birth_midpoint_mm: [0.5e3 * (u[0] + v[0]), 0.5e3 * (u[1] + v[1])],
            }
        })
        .collect()
}

/// Which located bars are drawn: finite bars that die beyond `beyond` (the
/// study's "H1 bars beyond ε"), and bars at least `min_persistence` long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct H1Filter {
    /// Only bars with a finite death `> beyond`; `None`: no cut on the death.
    pub beyond: Option<f64>,
    /// Only bars with `death − birth ≥ min_persistence` (infinite bars pass).
    pub min_persistence: f64,
}

impl H1Filter {
    /// Every bar.
    pub const ALL: H1Filter = H1Filter {
        beyond: None,
        min_persistence: 0.0,
    };

    /// A finite cut and a length ≥ 0.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        if let Some(b) = self.beyond.filter(|b| !b.is_finite()) {
            return Err(AnalysisError::BadOption {
                option: "--h1-beyond",
                text: b.to_string(),
                reason: "must be a finite filtration value, e.g. 1.5".into(),
            });
        }
        if !(self.min_persistence.is_finite() && self.min_persistence >= 0.0) {
            return Err(AnalysisError::BadOption {
                option: "--h1-min-persistence",
                text: self.min_persistence.to_string(),
                reason: "must be a length ≥ 0 in the filtration's units, e.g. 0.5".into(),
            });
        }
        Ok(())
    }

    /// Whether `b` is drawn.
    pub fn keeps(&self, b: &LocatedBar) -> bool {
        let dies_beyond = match (self.beyond, b.death) {
            (None, _) => true,
            (Some(e), Some(d)) => d > e,
            (Some(_), None) => false,
        };
        dies_beyond && b.persistence() >= self.min_persistence
    }

    /// The rule in words, for figure captions and metadata.
    pub fn describe(&self) -> String {
        let mut parts = Vec::new();
        if let Some(e) = self.beyond {
            parts.push(format!("dying beyond {e}"));
        }
        if self.min_persistence > 0.0 {
            parts.push(format!("persistence ≥ {}", self.min_persistence));
        }
        if parts.is_empty() {
            "every H1 bar".into()
        } else {
            format!("H1 bars {}", parts.join(", "))
        }
    }
}

/// The located bars of one analysed frame, read back from `barcodes.json`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct FrameBars {
    /// Frame time, s.
    pub time: f64,
    /// Its located H1 bars (`None` in the output of an analyze that did not locate them).
    #[serde(default)]
    pub h1_bars: Option<Vec<PlacedBar>>,
}

/// What the viewer needs of an analysis: its filtration and its frames' bars.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct AnalysedBars {
    /// `rips` or `force`.
    pub filtration: String,
    /// The analysed frames, in time order.
    pub frames: Vec<FrameBars>,
}

/// Reads the located bars of every frame of an `analyze` output directory
/// (its `barcodes.json`) or of that file itself.
pub fn read(path: &Path) -> Result<AnalysedBars, AnalysisError> {
    let file = if path.is_dir() {
        path.join("barcodes.json")
    } else {
        path.to_path_buf()
    };
    let bad = |reason: String| AnalysisError::ReadResults {
        path: file.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(&file).map_err(|e| bad(e.to_string()))?;
    let bars: AnalysedBars = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if let Some(f) = bars.frames.iter().find(|f| f.h1_bars.is_none()) {
        return Err(bad(format!(
            "the frame at {} s has no located H1 bars (`h1_bars`): an analysis made before analyze located them; run slope-topo analyze again",
            f.time
        )));
    }
    Ok(bars)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bar(birth: f64, death: Option<f64>) -> LocatedBar {
        LocatedBar {
            birth,
            death,
            birth_edge: [0, 1],
            death_triangle: death.map(|_| [0, 1, 2]),
            death_edge: death.map(|_| [0, 1]),
            cycle: vec![0, 2, 1],
        }
    }

    #[test]
    fn particle_ids_and_midpoints() {
        let net = Network {
            ids: vec![7, 9, 12],
            pos: vec![[0.001, 0.002], [0.003, 0.004], [0.0, 0.0]],
            radius: vec![0.0015; 3],
            ..Default::default()
        };
        let p = placed(&[bar(1.0, Some(2.0))], &net);
        assert_eq!(p[0].bar.birth_edge, [7, 9]);
        assert_eq!(p[0].bar.death_triangle, Some([7, 9, 12]));
        assert_eq!(p[0].bar.cycle, [7, 12, 9]);
        assert!((p[0].birth_midpoint_mm[0] - 2.0).abs() < 1e-12);
        assert!((p[0].birth_midpoint_mm[1] - 3.0).abs() < 1e-12);
        // the JSON form: flat fields, null for an infinite death, read back the same
        let j = serde_json::to_value(&p[0]).unwrap();
        assert_eq!(j["birth_edge"], serde_json::json!([7, 9]));
        let back: PlacedBar = serde_json::from_value(j).unwrap();
        assert_eq!(back, p[0]);
        let inf = serde_json::to_value(placed(&[bar(1.0, None)], &net)).unwrap();
        assert!(inf[0]["death"].is_null() && inf[0]["death_triangle"].is_null());
    }

    #[test]
    fn the_filter_cuts_on_death_and_persistence() {
        let beyond = H1Filter {
            beyond: Some(1.5),
            min_persistence: 0.0,
        };
        assert!(beyond.keeps(&bar(1.0, Some(1.6))));
        assert!(!beyond.keeps(&bar(1.0, Some(1.5))), "beyond: strictly");
        assert!(
            !beyond.keeps(&bar(1.0, None)),
            "the study counts finite bars"
        );
        let long = H1Filter {
            beyond: None,
            min_persistence: 0.5,
        };
        assert!(long.keeps(&bar(1.0, Some(1.5))) && long.keeps(&bar(1.0, None)));
        assert!(!long.keeps(&bar(1.0, Some(1.4))));
        assert!(H1Filter::ALL.keeps(&bar(1.0, Some(1.0 + 1e-6))));
        assert_eq!(beyond.describe(), "H1 bars dying beyond 1.5");
    }
}

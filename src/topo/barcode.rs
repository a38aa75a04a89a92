//! Barcodes: the output type, its JSON/CSV/text forms and JavaPlex quantisation.
//!
//! A bar is `[birth, death)`; an infinite bar has `death == f64::INFINITY` (written as
//! JSON `null`, CSV `inf`). Bars of zero length, and floating-point noise bars of
//! length `≤ 1e-9·max(1, |death|)` (exact ties turn into near-ties in f64), are
//! dropped by [`Barcode::cleaned`], which every engine entry point applies.

use serde_json::{Map, Value};
use std::fmt::Write as _;

/// One persistence interval `[birth, death)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    /// Filtration value at which the class appears.
    pub birth: f64,
    /// Filtration value at which it dies; `f64::INFINITY` if it never dies.
    pub death: f64,
}

impl Bar {
    /// A bar `[birth, death)`.
    pub fn new(birth: f64, death: f64) -> Self {
        Bar { birth, death }
    }

    /// True for a bar that never dies (within the threshold).
    pub fn is_infinite(&self) -> bool {
        self.death.is_infinite()
    }

    /// `death − birth` (infinite for infinite bars).
    pub fn length(&self) -> f64 {
        self.death - self.birth
    }

    /// The order of a cleaned barcode: by birth, then death.
    pub fn order(a: &Bar, b: &Bar) -> std::cmp::Ordering {
        a.birth
            .total_cmp(&b.birth)
            .then(a.death.total_cmp(&b.death))
    }

    /// Zero length up to f64 noise: `death − birth ≤ 1e-9·max(1, |death|)`.
    pub fn is_noise(&self) -> bool {
        !self.is_infinite() && self.length() <= NOISE_RTOL * self.death.abs().max(1.0)
    }
}

/// Relative length below which a finite bar counts as zero (notes §2).
pub const NOISE_RTOL: f64 = 1e-9;

/// Persistence barcodes by homology dimension: `dims[k]` holds the H_k bars.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Barcode {
    /// `dims[k]` are the bars of H_k, for `k = 0..=max_dim`.
    pub dims: Vec<Vec<Bar>>,
}

impl Barcode {
    /// An empty barcode with dimensions `0..=max_dim`.
    pub fn empty(max_dim: usize) -> Self {
        Barcode {
            dims: vec![Vec::new(); max_dim + 1],
        }
    }

    /// Highest dimension held.
    pub fn max_dim(&self) -> usize {
        self.dims.len().saturating_sub(1)
    }

    /// Drops noise bars and sorts each dimension by (birth, death) (a stable
    /// sort: equal bars keep the engine's order).
    pub fn cleaned(mut self) -> Self {
        for bars in &mut self.dims {
            bars.retain(|b| !b.is_noise());
            bars.sort_by(Bar::order);
        }
        self
    }

    /// Number of bars in dimension `k` (0 if absent).
    pub fn count(&self, k: usize) -> usize {
        self.dims.get(k).map_or(0, Vec::len)
    }

    /// JavaPlex's quantisation (notes §2, from `IncreasingLinearConverter`):
    /// `δ = max_f / divisions`, each value becomes `floor(v/δ)·δ`, and a finite bar
    /// survives only if its end index exceeds its start index.
    pub fn javaplex(&self, q: JavaPlex) -> Barcode {
        let delta = q.max_filtration / q.divisions as f64;
        let idx = |v: f64| (v / delta).floor();
        // idx·maxF/div rather than idx·δ: the same number, without δ's rounding
        // error (6·0.15 = 0.8999999999999999, but 6·3/20 = 0.9)
        let val = |i: f64| i * q.max_filtration / q.divisions as f64;
        let dims = self
            .dims
            .iter()
            .map(|bars| {
                bars.iter()
                    .filter_map(|b| {
                        let s = idx(b.birth);
                        if b.is_infinite() {
                            return Some(Bar::new(val(s), f64::INFINITY));
                        }
                        let e = idx(b.death);
                        (e > s).then(|| Bar::new(val(s), val(e)))
                    })
                    .collect()
            })
            .collect();
        Barcode { dims }
    }

    /// `{"dim0": [[b, d|null], …], "dim1": …}`, the format of `compare.py`.
    pub fn to_json(&self) -> Value {
        let mut m = Map::new();
        for (k, bars) in self.dims.iter().enumerate() {
            let arr = bars
                .iter()
                .map(|b| {
                    let d = if b.is_infinite() {
                        Value::Null
                    } else {
                        Value::from(b.death)
                    };
                    Value::Array(vec![Value::from(b.birth), d])
                })
                .collect();
            m.insert(format!("dim{k}"), Value::Array(arr));
        }
        Value::Object(m)
    }

    /// Reads the JSON form written by [`Barcode::to_json`] (also `"inf"` deaths).
    pub fn from_json(v: &Value) -> Option<Barcode> {
        let obj = v.as_object()?;
        let mut dims: Vec<Vec<Bar>> = Vec::new();
        for (key, val) in obj {
            let Some(k) = key
                .strip_prefix("dim")
                .and_then(|s| s.parse::<usize>().ok())
            else {
                continue;
            };
            if dims.len() <= k {
                dims.resize(k + 1, Vec::new());
            }
            for bar in val.as_array()? {
                let pair = bar.as_array()?;
                if pair.len() != 2 {
                    return None;
                }
                let birth = pair[0].as_f64()?;
                let death = match &pair[1] {
                    Value::Null => f64::INFINITY,
                    Value::String(s) if s.to_ascii_lowercase().contains("inf") => f64::INFINITY,
                    d => d.as_f64()?,
                };
                dims[k].push(Bar::new(birth, death));
            }
        }
        Some(Barcode { dims })
    }

    /// CSV with header `dim,birth,death`; infinite deaths are `inf`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("dim,birth,death\n");
        for (k, bars) in self.dims.iter().enumerate() {
            for b in bars {
                let _ = writeln!(s, "{k},{},{}", b.birth, fmt_death(b.death));
            }
        }
        s
    }

    /// A human-readable listing with per-dimension counts.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for (k, bars) in self.dims.iter().enumerate() {
            let inf = bars.iter().filter(|b| b.is_infinite()).count();
            let _ = writeln!(
                s,
                "H{k}: {} bars ({} finite, {inf} infinite)",
                bars.len(),
                bars.len() - inf
            );
            for b in bars {
                let _ = writeln!(s, "  [{:.6}, {})", b.birth, fmt_death_text(b.death));
            }
        }
        s
    }
}

fn fmt_death(d: f64) -> String {
    if d.is_infinite() {
        "inf".into()
    } else {
        format!("{d}")
    }
}

fn fmt_death_text(d: f64) -> String {
    if d.is_infinite() {
        "inf".into()
    } else {
        format!("{d:.6}")
    }
}

/// JavaPlex resolution: `max_filtration` (maxF) split into `divisions` steps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JavaPlex {
    /// JavaPlex's `maxFiltrationValue`.
    pub max_filtration: f64,
    /// JavaPlex's `numDivisions` (its default is 20).
    pub divisions: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_square() -> Barcode {
        let s = 2f64.sqrt();
        Barcode {
            dims: vec![
                vec![
                    Bar::new(0.0, 1.0),
                    Bar::new(0.0, 1.0),
                    Bar::new(0.0, 1.0),
                    Bar::new(0.0, f64::INFINITY),
                ],
                vec![Bar::new(1.0, s)],
            ],
        }
    }

    #[test]
    fn javaplex_fine_resolution() {
        let q = unit_square().javaplex(JavaPlex {
            max_filtration: 3.0,
            divisions: 1000,
        });
        for b in &q.dims[0][..3] {
            assert!((b.death - 0.999).abs() < 1e-12, "{b:?}");
        }
        assert!(q.dims[0][3].is_infinite());
        assert_eq!(q.dims[1].len(), 1);
        assert!((q.dims[1][0].birth - 0.999).abs() < 1e-12);
        assert!((q.dims[1][0].death - 1.413).abs() < 1e-12);
    }

    #[test]
    fn javaplex_default_resolution() {
        let q = unit_square().javaplex(JavaPlex {
            max_filtration: 3.0,
            divisions: 20,
        });
        assert!((q.dims[0][0].death - 0.9).abs() < 1e-12);
        assert!((q.dims[1][0].birth - 0.9).abs() < 1e-12);
        assert!((q.dims[1][0].death - 1.35).abs() < 1e-12);
    }

    #[test]
    fn javaplex_drops_short_bars() {
        let b = Barcode {
            dims: vec![vec![Bar::new(1.0, 1.04), Bar::new(0.0, 0.2)]],
        };
        let q = b.javaplex(JavaPlex {
            max_filtration: 3.0,
            divisions: 20,
        });
        assert_eq!(q.dims[0], vec![Bar::new(0.0, 0.15)]);
    }

    #[test]
    fn noise_bars_dropped_and_json_round_trip() {
        let b = Barcode {
            dims: vec![
                vec![Bar::new(0.0, 2.0), Bar::new(0.0, f64::INFINITY)],
                vec![Bar::new(1.0, 1.0 + 1e-16)],
            ],
        }
        .cleaned();
        assert_eq!(b.count(1), 0);
        let j = b.to_json();
        assert_eq!(
            j.to_string(),
            r#"{"dim0":[[0.0,2.0],[0.0,null]],"dim1":[]}"#
        );
        assert_eq!(Barcode::from_json(&j).unwrap(), b);
        assert!(b.to_csv().contains("0,0,inf"));
    }
}

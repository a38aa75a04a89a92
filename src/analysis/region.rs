//! The region a network is built over: a named region of the scene (e.g.
//! `slope-top`) or a box `x0:x1,y0:y1` given in mm.

use super::AnalysisError;
use crate::record::pb;

/// An axis-aligned box in metres, with the name it is reported under.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    /// The scene's name, or `box` for a box given on the command line.
    pub name: String,
    /// Left edge, m.
    pub x_min: f64,
    /// Right edge, m.
    pub x_max: f64,
    /// Bottom edge, m.
    pub y_min: f64,
    /// Top edge, m.
    pub y_max: f64,
}

impl Region {
    /// Whether the point `(x, y)` (m) lies in the closed box.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        self.x_min <= x && x <= self.x_max && self.y_min <= y && y <= self.y_max
    }

    /// A region covering everything (used when no region is asked for).
    pub fn everything() -> Self {
        Region {
            name: "all".into(),
            x_min: f64::NEG_INFINITY,
            x_max: f64::INFINITY,
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
        }
    }

    /// Resolves `--region TEXT` against the scene: a box `x0:x1,y0:y1` in mm,
    /// else a region name of the scene.
    pub fn resolve(text: &str, scene: &pb::Scene) -> Result<Region, AnalysisError> {
        let t = text.trim();
        if t.contains(':') {
            return parse_box(t);
        }
        if let Some(r) = scene.regions.iter().find(|r| r.name == t) {
            return Ok(Region {
                name: r.name.clone(),
                x_min: r.x_min,
                x_max: r.x_max,
                y_min: r.y_min,
                y_max: r.y_max,
            });
        }
        let known = if scene.regions.is_empty() {
            "none (the scene defines no [[regions]])".to_string()
        } else {
            scene
                .regions
                .iter()
                .map(|r| {
                    format!(
                        "{} ({:.1}:{:.1},{:.1}:{:.1} mm)",
                        r.name,
                        r.x_min * 1e3,
                        r.x_max * 1e3,
                        r.y_min * 1e3,
                        r.y_max * 1e3
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        Err(AnalysisError::UnknownRegion {
            name: t.to_string(),
            known,
        })
    }
}

fn parse_box(t: &str) -> Result<Region, AnalysisError> {
    let bad = |reason: &str| AnalysisError::BadRegion {
        text: t.to_string(),
        reason: reason.to_string(),
    };
    let (xs, ys) = t
        .split_once(',')
        .ok_or_else(|| bad("no comma between the x and y ranges"))?;
    let range = |s: &str| -> Result<(f64, f64), AnalysisError> {
        let (a, b) = s
            .split_once(':')
            .ok_or_else(|| bad("a range needs lo:hi"))?;
        let num = |v: &str| -> Result<f64, AnalysisError> {
            let v = v.trim().trim_end_matches("mm");
            v.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .map(|x| x * 1e-3)
                .ok_or_else(|| bad(&format!("`{v}` is not a number of mm")))
        };
        let (lo, hi) = (num(a)?, num(b)?);
        if hi <= lo {
            return Err(bad(&format!("empty range {a}:{b}: hi must exceed lo")));
        }
        Ok((lo, hi))
    };
    let (x_min, x_max) = range(xs)?;
    let (y_min, y_max) = range(ys)?;
    Ok(Region {
        name: "box".into(),
        x_min,
        x_max,
        y_min,
        y_max,
    })
}

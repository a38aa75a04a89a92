//! Barcode figures in the paper's style (JavaPlex `plot_barcodes`): one panel per
//! dimension, bars stacked by birth then length, infinite bars running to the axis
//! end with an arrow, x axis labelled ε.

use super::axes::{Axes, Rect};
use super::svg::{Color, Document, Style, TextAnchor, TextStyle};
use crate::topo::{Bar, Barcode};

/// Options of [`barcode_svg`].
#[derive(Debug, Clone, PartialEq)]
pub struct BarcodePlot {
    /// Figure title.
    pub title: Option<String>,
    /// Right end of the ε axis; default 1.2 × the largest finite value (JavaPlex).
    pub x_max: Option<f64>,
    /// Figure width in pixels.
    pub width: f64,
    /// X axis label.
    pub x_label: String,
}

impl Default for BarcodePlot {
    fn default() -> Self {
        BarcodePlot {
            title: None,
            x_max: None,
            width: 720.0,
            x_label: "ε".into(),
        }
    }
}

const COLORS: [Color; 3] = [Color::BLUE, Color::RED, Color::GREEN];

/// Draws `b` as an SVG document.
pub fn barcode_svg(b: &Barcode, o: &BarcodePlot) -> String {
    let finite = b
        .dims
        .iter()
        .flatten()
        .flat_map(|x| [x.birth, x.death])
        .filter(|v| v.is_finite());
    let (lo, hi) = finite.fold((0.0f64, f64::NEG_INFINITY), |(a, c), v| {
        (a.min(v), c.max(v))
    });
    let last_birth = b.dims.iter().flatten().map(|x| x.birth).fold(lo, f64::max);
    let x_max = o.x_max.unwrap_or(if hi.is_finite() && hi > lo {
        lo + 1.2 * (hi - lo)
    } else {
        lo + 1.0
    });
    // bars born at the axis end (e.g. loops alive at the threshold) need room to show
    let x_max = if last_birth >= x_max - 0.02 * (x_max - lo) {
        last_birth + 0.1 * (last_birth - lo).max(1.0)
    } else {
        x_max
    };
    let (left, right, top) = (70.0, 30.0, if o.title.is_some() { 34.0 } else { 14.0 });
    let heights: Vec<f64> = b
        .dims
        .iter()
        .map(|bars| (bars.len() as f64 * 3.0).clamp(60.0, 420.0))
        .collect();
    let gap = 52.0;
    let total = top + heights.iter().sum::<f64>() + gap * b.dims.len() as f64;
    let mut doc = Document::new(o.width, total.max(80.0));
    doc.arrow_marker();
    if let Some(t) = &o.title {
        let ts = TextStyle {
            size: 13.0,
            anchor: TextAnchor::Middle,
            ..Default::default()
        };
        doc.text(o.width / 2.0, 20.0, t, &ts);
    }
    let mut y = top;
    for (k, bars) in b.dims.iter().enumerate() {
        let mut sorted: Vec<Bar> = bars.clone();
        sorted.sort_by(|a, c| {
            a.birth
                .total_cmp(&c.birth)
                .then(a.length().total_cmp(&c.length()))
        });
        let h = heights[k];
        let ax = Axes::new(
            Rect {
                x: left,
                y,
                w: o.width - left - right,
                h,
            },
            (lo, x_max),
            (0.0, sorted.len().max(1) as f64),
        );
        ax.x_grid(&mut doc);
        let row = h / sorted.len().max(1) as f64;
        let color = COLORS[k % COLORS.len()];
        let width = (0.7 * row).clamp(0.4, 3.0);
        for (i, bar) in sorted.iter().enumerate() {
            let yy = ax.py(sorted.len() as f64 - i as f64 - 0.5);
            let x0 = ax.px(bar.birth.min(x_max));
            if bar.is_infinite() || bar.death > x_max {
                let st = Style {
                    arrow_end: true,
                    ..Style::stroke(color, width.max(1.0))
                };
                doc.line(x0, yy, ax.px(x_max) - 1.0, yy, &st);
            } else if bar.length() < 1e-6 {
                doc.circle(x0, yy, width.max(1.0), &Style::fill(color));
            } else {
                doc.line(x0, yy, ax.px(bar.death), yy, &Style::stroke(color, width));
            }
        }
        ax.frame(&mut doc);
        ax.x_axis(
            &mut doc,
            if k + 1 == b.dims.len() {
                &o.x_label
            } else {
                ""
            },
        );
        let label = format!("H{k} ({} bars)", bars.len());
        let ts = TextStyle {
            size: 12.0,
            anchor: TextAnchor::Middle,
            rotate: -90.0,
            ..Default::default()
        };
        doc.text(left - 20.0, y + h / 2.0, &label, &ts);
        y += h + gap;
    }
    doc.finish()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panels_and_arrows() {
        let b = Barcode {
            dims: vec![
                vec![Bar::new(0.0, 1.0), Bar::new(0.0, f64::INFINITY)],
                vec![Bar::new(1.0, 1.5)],
            ],
        };
        let s = barcode_svg(&b, &BarcodePlot::default());
        assert!(s.contains("H0 (2 bars)") && s.contains("H1 (1 bars)"));
        assert_eq!(s.matches("marker-end").count(), 1);
        assert!(s.contains(">ε</text>"));
    }
}

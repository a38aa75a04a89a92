//! Axes: a pixel rectangle with data limits, data→pixel transforms, and drawing of
//! the frame, ticks and labels.

use super::svg::{Color, Document, Style, TextAnchor, TextStyle};

/// A rectangle in pixels (top-left origin, y down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rect {
    /// Left edge.
    pub x: f64,
    /// Top edge.
    pub y: f64,
    /// Width.
    pub w: f64,
    /// Height.
    pub h: f64,
}

/// A plotting area: data limits `[x0, x1] × [y0, y1]` mapped onto `rect`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axes {
    /// Pixel area of the plot (inside the frame).
    pub rect: Rect,
    /// Data x range (left, right).
    pub xlim: (f64, f64),
    /// Data y range (bottom, top).
    pub ylim: (f64, f64),
}

impl Axes {
    /// Axes on `rect` with the given data limits (degenerate ranges are widened).
    pub fn new(rect: Rect, xlim: (f64, f64), ylim: (f64, f64)) -> Self {
        let widen = |(a, b): (f64, f64)| if b > a { (a, b) } else { (a - 0.5, a + 0.5) };
        Axes {
            rect,
            xlim: widen(xlim),
            ylim: widen(ylim),
        }
    }

    /// Pixel x of data x.
    pub fn px(&self, x: f64) -> f64 {
        self.rect.x + (x - self.xlim.0) / (self.xlim.1 - self.xlim.0) * self.rect.w
    }

    /// Pixel y of data y (data y grows upwards).
    pub fn py(&self, y: f64) -> f64 {
        self.rect.y + self.rect.h - (y - self.ylim.0) / (self.ylim.1 - self.ylim.0) * self.rect.h
    }

    /// Draws the frame.
    pub fn frame(&self, doc: &mut Document) {
        let r = self.rect;
        doc.rect(r.x, r.y, r.w, r.h, &Style::stroke(Color::BLACK, 1.0));
    }

    /// Ticks and numbers on the bottom edge, and an axis label below them.
    pub fn x_axis(&self, doc: &mut Document, label: &str) {
        let r = self.rect;
        let ts = TextStyle {
            size: 11.0,
            anchor: TextAnchor::Middle,
            ..Default::default()
        };
        for t in nice_ticks(self.xlim.0, self.xlim.1, 6) {
            let x = self.px(t);
            doc.line(
                x,
                r.y + r.h,
                x,
                r.y + r.h + 4.0,
                &Style::stroke(Color::BLACK, 1.0),
            );
            doc.text(x, r.y + r.h + 16.0, &fmt_tick(t), &ts);
        }
        if !label.is_empty() {
            let ls = TextStyle {
                size: 13.0,
                italic: true,
                ..ts
            };
            doc.text(r.x + r.w / 2.0, r.y + r.h + 32.0, label, &ls);
        }
    }

    /// Ticks and numbers on the left edge, and a rotated axis label.
    pub fn y_axis(&self, doc: &mut Document, label: &str) {
        let r = self.rect;
        let ts = TextStyle {
            size: 11.0,
            anchor: TextAnchor::End,
            ..Default::default()
        };
        for t in nice_ticks(self.ylim.0, self.ylim.1, 5) {
            let y = self.py(t);
            doc.line(r.x - 4.0, y, r.x, y, &Style::stroke(Color::BLACK, 1.0));
            doc.text(r.x - 6.0, y + 4.0, &fmt_tick(t), &ts);
        }
        if !label.is_empty() {
            let ls = TextStyle {
                size: 13.0,
                anchor: TextAnchor::Middle,
                rotate: -90.0,
                ..Default::default()
            };
            doc.text(r.x - 40.0, r.y + r.h / 2.0, label, &ls);
        }
    }

    /// Light vertical grid lines at the x ticks.
    pub fn x_grid(&self, doc: &mut Document) {
        let st = Style {
            dash: Some("2 3".into()),
            ..Style::stroke(Color::GREY, 0.5)
        };
        for t in nice_ticks(self.xlim.0, self.xlim.1, 6) {
            let x = self.px(t);
            doc.line(x, self.rect.y, x, self.rect.y + self.rect.h, &st);
        }
    }
}

/// About `target` round tick values (1, 2, 5 × 10^k steps) inside `[lo, hi]`.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.into()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms() {
        let a = Axes::new(
            Rect {
                x: 10.0,
                y: 20.0,
                w: 100.0,
                h: 50.0,
            },
            (0.0, 2.0),
            (0.0, 1.0),
        );
        assert_eq!(a.px(0.0), 10.0);
        assert_eq!(a.px(2.0), 110.0);
        assert_eq!(a.py(0.0), 70.0);
        assert_eq!(a.py(1.0), 20.0);
    }

    #[test]
    fn ticks_are_round() {
        assert_eq!(
            nice_ticks(0.0, 3.0, 6),
            vec![0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0]
        );
        assert_eq!(
            nice_ticks(0.0, 1.0, 5),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert!(nice_ticks(1.0, 1.0, 5).is_empty());
    }
}

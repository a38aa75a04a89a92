//! Building blocks shared by field and series figures: a title, a vertical
//! colour bar, multi-series line plots, and segment clipping for drawing walls.

use super::axes::{Axes, Rect};
use super::colormap::viridis;
use super::svg::{Color, Document, Style, TextAnchor, TextStyle};

/// A figure's title: 14 px, centred on `x_center` at height `y`.
pub fn title(doc: &mut Document, x_center: f64, y: f64, text: &str) {
    let ts = TextStyle {
        size: 14.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    doc.text(x_center, y, text, &ts);
}

/// Draws a vertical viridis colour bar in `r` for values `[lo, hi]`, with
/// ticks on its right and a rotated label.
pub fn colorbar(doc: &mut Document, r: Rect, lo: f64, hi: f64, label: &str) {
    let n = 64;
    for k in 0..n {
        let f = k as f64 / n as f64;
        let y = r.y + r.h * (1.0 - f - 1.0 / n as f64);
        doc.rect(
            r.x,
            y,
            r.w,
            r.h / n as f64 + 0.5,
            &Style::fill(viridis(f + 0.5 / n as f64)),
        );
    }
    doc.rect(r.x, r.y, r.w, r.h, &Style::stroke(Color::BLACK, 0.8));
    let a = Axes::new(
        Rect {
            x: r.x,
            y: r.y,
            w: r.w,
            h: r.h,
        },
        (0.0, 1.0),
        (lo, hi),
    );
    let ts = TextStyle {
        size: 10.0,
        ..Default::default()
    };
    for t in super::axes::nice_ticks(a.ylim.0, a.ylim.1, 5) {
        let y = a.py(t);
        doc.line(
            r.x + r.w,
            y,
            r.x + r.w + 3.0,
            y,
            &Style::stroke(Color::BLACK, 0.8),
        );
        doc.text(
            r.x + r.w + 5.0,
            y + 3.5,
            &format!("{}", (t * 1e6).round() / 1e6),
            &ts,
        );
    }
    let ls = TextStyle {
        size: 11.0,
        anchor: TextAnchor::Middle,
        rotate: -90.0,
        ..Default::default()
    };
    doc.text(r.x + r.w + 48.0, r.y + r.h / 2.0, label, &ls);
}

/// An arrow from `(x1, y1)` to `(x2, y2)` in pixels with a filled head
/// scaled to its length (short arrows get small heads, not a sea of markers).
pub fn arrow(
    doc: &mut Document,
    (x1, y1): (f64, f64),
    (x2, y2): (f64, f64),
    color: Color,
    width: f64,
) {
    let (dx, dy) = (x2 - x1, y2 - y1);
    let len = dx.hypot(dy);
    if len <= 0.0 {
        return;
    }
    let head = (0.35 * len).min(6.0);
    let (ux, uy) = (dx / len, dy / len);
    let (bx, by) = (x2 - head * ux, y2 - head * uy);
    doc.line(x1, y1, bx, by, &Style::stroke(color, width));
    let h = 0.45 * head;
    doc.raw(&format!(
        r#"<path d="M{:.2},{:.2}L{:.2},{:.2}L{:.2},{:.2}z" fill="{}"/>"#,
        x2,
        y2,
        bx - h * uy,
        by + h * ux,
        bx + h * uy,
        by - h * ux,
        color.hex()
    ));
}

/// One series of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Line colour.
    pub color: Color,
    /// Points (x, y); non-finite points break the line.
    pub points: Vec<(f64, f64)>,
    /// Draw as a step function (counts) instead of straight segments.
    pub steps: bool,
}

/// A vertical or point annotation of a line plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Data x.
    pub x: f64,
    /// Data y; `None` for a vertical dashed line.
    pub y: Option<f64>,
    /// Text next to it.
    pub label: String,
}

/// A line plot of `series` with axis labels, legend and marks.
pub fn line_plot(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    marks: &[Mark],
) -> String {
    let (w, h) = (760.0, 440.0);
    let mut doc = Document::new(w, h);
    let a = line_axes(series, w, h);
    a.x_grid(&mut doc);
    zero_line(&mut doc, &a);
    for s in series {
        draw_series(&mut doc, &a, s);
    }
    for m in marks {
        draw_mark(&mut doc, &a, m);
    }
    a.frame(&mut doc);
    a.x_axis(&mut doc, x_label);
    a.y_axis(&mut doc, y_label);
    let ts = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    doc.text(w / 2.0, 22.0, title, &ts);
    if series.len() > 1 {
        legend(&mut doc, &a, series);
    }
    doc.finish()
}

/// Axes spanning every finite point of `series`, y padded by 6 %.
fn line_axes(series: &[Series], w: f64, h: f64) -> Axes {
    let pts = || {
        series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| p.0.is_finite() && p.1.is_finite())
    };
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in pts() {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if !x0.is_finite() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = 0.06 * (y1 - y0).max(1e-12);
    Axes::new(
        Rect {
            x: 80.0,
            y: 40.0,
            w: w - 110.0,
            h: h - 100.0,
        },
        (x0, x1),
        (y0 - pad, y1 + pad),
    )
}

/// A grey line at y = 0 when the y range crosses it.
fn zero_line(doc: &mut Document, a: &Axes) {
    if a.ylim.0 < 0.0 && a.ylim.1 > 0.0 {
        doc.line(
            a.rect.x,
            a.py(0.0),
            a.rect.x + a.rect.w,
            a.py(0.0),
            &Style::stroke(Color::GREY, 0.8),
        );
    }
}

/// One series: polylines broken at non-finite points, a dot for a lone point.
fn draw_series(doc: &mut Document, a: &Axes, s: &Series) {
    let mut run: Vec<(f64, f64)> = Vec::new();
    let st = Style::stroke(s.color, 1.6);
    let mut prev: Option<(f64, f64)> = None;
    for &(x, y) in &s.points {
        if !(x.is_finite() && y.is_finite()) {
            if run.len() > 1 {
                doc.polyline(&run, &st);
            }
            run.clear();
            prev = None;
            continue;
        }
        if s.steps {
            if let Some((_, py)) = prev {
                run.push((a.px(x), a.py(py)));
            }
        }
        run.push((a.px(x), a.py(y)));
        prev = Some((x, y));
    }
    if run.len() > 1 {
        doc.polyline(&run, &st);
    } else if let Some(&(x, y)) = run.first() {
        doc.circle(x, y, 2.5, &Style::fill(s.color));
    }
}

/// A mark: a dashed vertical line, or a ring at a point, with its label.
fn draw_mark(doc: &mut Document, a: &Axes, m: &Mark) {
    let x = a.px(m.x);
    let ts = TextStyle {
        size: 10.5,
        ..Default::default()
    };
    match m.y {
        None => {
            let st = Style {
                dash: Some("4 3".into()),
                ..Style::stroke(Color::BLACK, 0.8)
            };
            doc.line(x, a.rect.y, x, a.rect.y + a.rect.h, &st);
            doc.text(x + 3.0, a.rect.y + 12.0, &m.label, &ts);
        }
        Some(y) => {
            let y = a.py(y);
            doc.circle(x, y, 3.5, &Style::stroke(Color::BLACK, 1.2));
            doc.text(x + 6.0, y - 5.0, &m.label, &ts);
        }
    }
}

/// The legend, top right inside the frame: a swatch and a label per series.
fn legend(doc: &mut Document, a: &Axes, series: &[Series]) {
    for (k, s) in series.iter().enumerate() {
        let y = a.rect.y + 14.0 + 16.0 * k as f64;
        let x = a.rect.x + a.rect.w - 130.0;
        doc.line(x, y - 4.0, x + 20.0, y - 4.0, &Style::stroke(s.color, 2.0));
        doc.text(
            x + 26.0,
            y,
            &s.label,
            &TextStyle {
                size: 11.0,
                ..Default::default()
            },
        );
    }
}

/// Clips the segment `a`–`b` to the rectangle `[x0, x1] × [y0, y1]`
/// (Liang–Barsky); `None` when it lies outside.
pub fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    x: (f64, f64),
    y: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x.0),
        (dx, x.1 - a.0),
        (-dy, a.1 - y.0),
        (dy, y.1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some({
        (
            (a.0 + t0 * dx, a.1 + t0 * dy),
            (a.0 + t1 * dx, a.1 + t1 * dy),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping() {
        let c = clip_segment((0.0, -1.0), (0.0, 5.0), (-1.0, 1.0), (0.0, 2.0)).unwrap();
        assert_eq!(c, ((0.0, 0.0), (0.0, 2.0)));
        assert!(clip_segment((3.0, 0.0), (3.0, 1.0), (-1.0, 1.0), (0.0, 2.0)).is_none());
    }

    #[test]
    fn line_plot_is_an_svg() {
        let s = Series {
            label: "a".into(),
            color: Color::BLUE,
            points: vec![(0.0, 1.0), (1.0, f64::NAN), (2.0, 3.0), (3.0, 2.0)],
            steps: false,
        };
        let svg = line_plot(
            "t",
            "x",
            "y",
            &[s],
            &[Mark {
                x: 1.0,
                y: None,
                label: "m".into(),
            }],
        );
        assert!(svg.starts_with("<svg") && svg.contains("polyline"));
    }
}

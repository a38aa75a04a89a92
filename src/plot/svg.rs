//! A minimal SVG document builder: elements are appended as text in paint order.

use std::fmt::Write as _;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Color(pub u8, pub u8, pub u8);

impl Color {
    /// Black.
    pub const BLACK: Color = Color(0, 0, 0);
    /// White.
    pub const WHITE: Color = Color(255, 255, 255);
    /// Mid grey, for grid lines.
    pub const GREY: Color = Color(160, 160, 160);
    /// Matplotlib's default blue.
    pub const BLUE: Color = Color(31, 119, 180);
    /// Matplotlib's default red.
    pub const RED: Color = Color(214, 39, 40);
    /// Matplotlib's default green.
    pub const GREEN: Color = Color(44, 160, 44);

    /// `#rrggbb`.
    pub fn hex(&self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Stroke and fill of a shape.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Outline colour; `None` for no outline.
    pub stroke: Option<Color>,
    /// Outline width in pixels.
    pub stroke_width: f64,
    /// Fill colour; `None` for no fill.
    pub fill: Option<Color>,
    /// Opacity in `[0, 1]`.
    pub opacity: f64,
    /// Dash pattern, e.g. `"4 2"`.
    pub dash: Option<String>,
    /// Put the arrow marker (see [`Document::arrow_marker`]) at the line end.
    pub arrow_end: bool,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            stroke: Some(Color::BLACK),
            stroke_width: 1.0,
            fill: None,
            opacity: 1.0,
            dash: None,
            arrow_end: false,
        }
    }
}

impl Style {
    /// A stroke of the given colour and width.
    pub fn stroke(c: Color, width: f64) -> Self {
        Style {
            stroke: Some(c),
            stroke_width: width,
            ..Default::default()
        }
    }

    /// A fill without outline.
    pub fn fill(c: Color) -> Self {
        Style {
            stroke: None,
            fill: Some(c),
            ..Default::default()
        }
    }

    fn attrs(&self) -> String {
        let mut s = String::new();
        match self.stroke {
            Some(c) => {
                let _ = write!(
                    s,
                    r#" stroke="{}" stroke-width="{}""#,
                    c.hex(),
                    num(self.stroke_width)
                );
            }
            None => s.push_str(r#" stroke="none""#),
        }
        match self.fill {
            Some(c) => {
                let _ = write!(s, r#" fill="{}""#, c.hex());
            }
            None => s.push_str(r#" fill="none""#),
        }
        if self.opacity < 1.0 {
            let _ = write!(s, r#" opacity="{}""#, num(self.opacity));
        }
        if let Some(d) = &self.dash {
            let _ = write!(s, r#" stroke-dasharray="{}""#, escape(d));
        }
        if self.arrow_end {
            s.push_str(r#" marker-end="url(#arrow)""#);
        }
        s
    }
}

/// Horizontal text alignment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TextAnchor {
    /// Left-aligned at x.
    Start,
    /// Centred on x.
    Middle,
    /// Right-aligned at x.
    End,
}

/// Font settings of a text element.
#[derive(Debug, Clone, PartialEq)]
pub struct TextStyle {
    /// Font size in pixels.
    pub size: f64,
    /// Alignment.
    pub anchor: TextAnchor,
    /// Colour.
    pub color: Color,
    /// Rotation in degrees about the anchor point.
    pub rotate: f64,
    /// Italic (for symbols such as ε).
    pub italic: bool,
}

impl Default for TextStyle {
    fn default() -> Self {
        TextStyle {
            size: 12.0,
            anchor: TextAnchor::Start,
            color: Color::BLACK,
            rotate: 0.0,
            italic: false,
        }
    }
}

/// An SVG document of fixed pixel size.
#[derive(Debug, Clone)]
pub struct Document {
    width: f64,
    height: f64,
    defs: String,
    body: String,
}

/// Formats a coordinate compactly (2 decimals, no trailing zeros).
fn num(v: f64) -> String {
    let s = format!("{v:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Escapes text for XML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Document {
    /// An empty white canvas.
    pub fn new(width: f64, height: f64) -> Self {
        let mut d = Document {
            width,
            height,
            defs: String::new(),
            body: String::new(),
        };
        d.rect(0.0, 0.0, width, height, &Style::fill(Color::WHITE));
        d
    }

    /// Width in pixels.
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// Defines the `#arrow` marker used by [`Style::arrow_end`] (idempotent).
    pub fn arrow_marker(&mut self) {
        if !self.defs.contains(r#"id="arrow""#) {
            self.defs.push_str(concat!(
                r#"<marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerUnits="userSpaceOnUse" markerWidth="9" "#,
                r#"markerHeight="9" orient="auto-start-reverse"><path d="M0,0L10,5L0,10z" "#,
                r#"fill="context-stroke"/></marker>"#
            ));
        }
    }

    /// A line segment.
    pub fn line(&mut self, x1: f64, y1: f64, x2: f64, y2: f64, st: &Style) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}"{}/>"#,
            num(x1),
            num(y1),
            num(x2),
            num(y2),
            st.attrs()
        );
    }

    /// An axis-aligned rectangle with top-left corner `(x, y)`.
    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, st: &Style) {
        let _ = writeln!(
            self.body,
            r#"<rect x="{}" y="{}" width="{}" height="{}"{}/>"#,
            num(x),
            num(y),
            num(w.max(0.0)),
            num(h.max(0.0)),
            st.attrs()
        );
    }

    /// A circle.
    pub fn circle(&mut self, cx: f64, cy: f64, r: f64, st: &Style) {
        let _ = writeln!(
            self.body,
            r#"<circle cx="{}" cy="{}" r="{}"{}/>"#,
            num(cx),
            num(cy),
            num(r),
            st.attrs()
        );
    }

    /// An open polyline through the points.
    pub fn polyline(&mut self, pts: &[(f64, f64)], st: &Style) {
        let p: Vec<String> = pts
            .iter()
            .map(|&(x, y)| format!("{},{}", num(x), num(y)))
            .collect();
        let _ = writeln!(
            self.body,
            r#"<polyline points="{}"{}/>"#,
            p.join(" "),
            st.attrs()
        );
    }

    /// Text anchored at `(x, y)` (baseline).
    pub fn text(&mut self, x: f64, y: f64, s: &str, ts: &TextStyle) {
        let anchor = match ts.anchor {
            TextAnchor::Start => "start",
            TextAnchor::Middle => "middle",
            TextAnchor::End => "end",
        };
        let rot = if ts.rotate != 0.0 {
            format!(
                r#" transform="rotate({} {} {})""#,
                num(ts.rotate),
                num(x),
                num(y)
            )
        } else {
            String::new()
        };
        let style = if ts.italic {
            r#" font-style="italic""#
        } else {
            ""
        };
        let _ = writeln!(
            self.body,
            r#"<text x="{}" y="{}" font-family="sans-serif" font-size="{}" text-anchor="{anchor}" fill="{}"{style}{rot}>{}</text>"#,
            num(x),
            num(y),
            num(ts.size),
            ts.color.hex(),
            escape(s)
        );
    }

    /// Raw SVG appended as is (for elements not covered here).
    pub fn raw(&mut self, svg: &str) {
        self.body.push_str(svg);
        self.body.push('\n');
    }

    /// The finished SVG text.
    pub fn finish(&self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n<defs>{}</defs>\n{}</svg>\n",
            self.defs,
            self.body,
            w = num(self.width),
            h = num(self.height)
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builds_wellformed_elements() {
        let mut d = Document::new(100.0, 50.0);
        d.arrow_marker();
        d.arrow_marker();
        d.line(
            0.0,
            0.0,
            10.5,
            3.333,
            &Style {
                arrow_end: true,
                ..Style::stroke(Color::RED, 2.0)
            },
        );
        d.text(5.0, 5.0, "a<b & ε", &TextStyle::default());
        d.circle(1.0, 1.0, 0.5, &Style::fill(Color::BLUE));
        let s = d.finish();
        assert!(s.starts_with("<svg") && s.trim_end().ends_with("</svg>"));
        assert_eq!(s.matches("id=\"arrow\"").count(), 1);
        assert!(s.contains(r#"x2="10.5" y2="3.33""#));
        assert!(s.contains("a&lt;b &amp; ε"));
        assert!(s.contains("marker-end"));
    }
}

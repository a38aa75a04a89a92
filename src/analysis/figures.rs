//! SVG figures of an analysis: barcodes in the paper's style (Fig. 6–8, via
//! [`crate::plot::barcode`]), Betti curves over time as a heat map, the
//! network over the particles (Fig. 5) and indicator time series.

use super::indicators::{Grid, Indicators};
use super::network::Network;
use super::region::Region;
use crate::plot::{viridis, Axes, Color, Document, Rect, Style, TextAnchor, TextStyle};
use crate::topo::LocatedBar;

fn title(doc: &mut Document, x: f64, s: &str) {
    let ts = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    doc.text(x, 20.0, s, &ts);
}

/// Betti numbers over time × ε, one panel per dimension (colour = β).
pub fn betti_heatmap(series: &[Indicators], grid: &Grid, eps_label: &str) -> String {
    let dims = series.first().map_or(0, |s| s.dims.len());
    let (w, ph, gap, left) = (760.0, 220.0, 60.0, 70.0);
    let mut doc = Document::new(w, 40.0 + dims as f64 * (ph + gap));
    title(&mut doc, w / 2.0, "Betti curves over time (colour = β)");
    let t0 = series.first().map_or(0.0, |s| s.time);
    let t1 = series.last().map_or(1.0, |s| s.time);
    let dt = if series.len() > 1 {
        (t1 - t0) / (series.len() - 1) as f64
    } else {
        1.0
    };
    let (e0, e1) = (grid.eps[0], *grid.eps.last().unwrap_or(&1.0));
    let de = (e1 - e0) / (grid.eps.len().max(2) - 1) as f64;
    for k in 0..dims {
        let y = 34.0 + k as f64 * (ph + gap);
        let ax = Axes::new(
            Rect {
                x: left,
                y,
                w: w - left - 110.0,
                h: ph,
            },
            (t0 - dt / 2.0, t1 + dt / 2.0),
            (e0 - de / 2.0, e1 + de / 2.0),
        );
        let bmax = series
            .iter()
            .flat_map(|s| s.dims[k].betti.iter())
            .copied()
            .max()
            .unwrap_or(0)
            .max(1) as f64;
        for s in series {
            for (g, &b) in s.dims[k].betti.iter().enumerate() {
                let e = grid.eps[g];
                let (x0, x1) = (ax.px(s.time - dt / 2.0), ax.px(s.time + dt / 2.0));
                let (y0, y1) = (ax.py(e + de / 2.0), ax.py(e - de / 2.0));
                let st = Style::fill(viridis(b as f64 / bmax));
                doc.rect(x0, y0, (x1 - x0).max(0.5), (y1 - y0).max(0.5), &st);
            }
        }
        ax.frame(&mut doc);
        ax.x_axis(&mut doc, "time (s)");
        ax.y_axis(&mut doc, &format!("{eps_label}  (β{k})"));
        // colour bar
        let cx = w - 90.0;
        for i in 0..50 {
            let f = i as f64 / 49.0;
            doc.rect(
                cx,
                y + ph - (i + 1) as f64 * ph / 50.0,
                14.0,
                ph / 50.0 + 0.5,
                &Style::fill(viridis(f)),
            );
        }
        let ts = TextStyle {
            size: 10.0,
            ..Default::default()
        };
        doc.text(cx + 18.0, y + ph, "0", &ts);
        doc.text(cx + 18.0, y + 10.0, &format!("{bmax}"), &ts);
    }
    doc.finish()
}

/// Located H1 bars drawn over a network figure (vertex ids = node indices).
pub struct H1Overlay<'a> {
    /// The bars to draw.
    pub bars: &'a [&'a LocatedBar],
    /// Which bars these are, in words (the caption).
    pub rule: &'a str,
}

/// The colour of a located bar's cycle (the figure's and the viewer's).
pub const H1_CYCLE: Color = Color(0x1f, 0x9e, 0xd8);
/// The colour of a located bar's birth edge.
pub const H1_BIRTH_EDGE: Color = Color(0xe0, 0x1b, 0x84);
/// The colour of a located bar's death triangle.
pub const H1_DEATH_TRIANGLE: Color = Color(0xf5, 0x8b, 0x27);

/// The network over the region's particles: grey discs, links as lines with
/// width ∝ force, the region's frame in red, and the located H1 bars of
/// `h1`: each bar's cycle (blue), birth edge (magenta) and death triangle
/// (orange).
pub fn network_svg(
    net: &Network,
    particles: &[([f64; 2], f64)],
    region: &Region,
    label: &str,
    h1: &H1Overlay<'_>,
) -> String {
    let (x0, x1, y0, y1) = network_bounds(net, particles, region);
    let w = 820.0;
    let pw = w - 40.0;
    let ph = pw * (y1 - y0) / (x1 - x0);
    let ph = ph.clamp(100.0, 1400.0);
    let mut doc = Document::new(w, ph + 76.0);
    title(&mut doc, w / 2.0, label);
    let ax = Axes::new(
        Rect {
            x: 20.0,
            y: 34.0,
            w: pw,
            h: ph,
        },
        (x0, x1),
        (y0, y1),
    );
    let scale = pw / (x1 - x0);
    for (p, r) in particles {
        let st = Style {
            opacity: 0.6,
            ..Style::fill(Color(210, 210, 210))
        };
        doc.circle(ax.px(p[0]), ax.py(p[1]), (r * scale).max(0.5), &st);
    }
    let fmax = net.edges.iter().map(|e| e.2).fold(0.0, f64::max);
    let dpx = net.mean_diameter() * scale;
    for &(u, v, f) in &net.edges {
        let (a, b) = (net.pos[u as usize], net.pos[v as usize]);
        let width = if fmax > 0.0 {
            (f / fmax) * 0.8 * dpx.max(2.0)
        } else {
            1.0
        };
        doc.line(
            ax.px(a[0]),
            ax.py(a[1]),
            ax.px(b[0]),
            ax.py(b[1]),
            &Style::stroke(Color::BLACK, width.max(0.3)),
        );
    }
    let at = |k: u32| {
        let p = net.pos[k as usize];
        (ax.px(p[0]), ax.py(p[1]))
    };
    draw_h1(&mut doc, h1, at, dpx.clamp(1.0, 6.0));
    if region.x_min.is_finite() {
        let (rx0, rx1, ry0, ry1) = (
            ax.px(region.x_min),
            ax.px(region.x_max),
            ax.py(region.y_max),
            ax.py(region.y_min),
        );
        doc.rect(
            rx0,
            ry0,
            rx1 - rx0,
            ry1 - ry0,
            &Style::stroke(Color::RED, 1.5),
        );
    }
    let ts = TextStyle {
        size: 11.0,
        ..Default::default()
    };
    doc.text(
        24.0,
        ph + 52.0,
        &format!(
            "{} nodes, {} links; line width ∝ normal force (max {:.3} N); red: region {}",
            net.len(),
            net.edges.len(),
            fmax,
            region.name
        ),
        &ts,
    );
    doc.text(
        24.0,
        ph + 68.0,
        &format!(
            "{} {}: cycle (blue), birth edge (magenta), death triangle (orange)",
            h1.bars.len(),
            h1.rule
        ),
        &ts,
    );
    doc.finish()
}

/// The network figure's drawn box, m: the particles' and nodes' extent,
/// within 1 cm of the region, padded by 3 %.
fn network_bounds(
    net: &Network,
    particles: &[([f64; 2], f64)],
    region: &Region,
) -> (f64, f64, f64, f64) {
    let xs = particles
        .iter()
        .map(|p| p.0[0])
        .chain(net.pos.iter().map(|p| p[0]));
    let ys = particles
        .iter()
        .map(|p| p.0[1])
        .chain(net.pos.iter().map(|p| p[1]));
    let fin = |v: f64, d: f64| if v.is_finite() { v } else { d };
    let (mut x0, mut x1) = xs
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    let (mut y0, mut y1) = ys
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    x0 = fin(region.x_min, x0).max(x0 - 0.01).min(x0);
    x1 = fin(region.x_max, x1).min(x1 + 0.01).max(x1);
    y0 = fin(region.y_min, y0).max(y0 - 0.01).min(y0);
    y1 = fin(region.y_max, y1).min(y1 + 0.01).max(y1);
    if !(x1 > x0 && y1 > y0) {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    let pad = 0.03 * (x1 - x0).max(y1 - y0);
    (x0 - pad, x1 + pad, y0 - pad, y1 + pad)
}

/// The network figure's located bars: each one's death triangle, cycle and
/// birth edge (`at`: a node's pixel position; `lw`: the line width).
fn draw_h1(doc: &mut Document, h1: &H1Overlay<'_>, at: impl Fn(u32) -> (f64, f64), lw: f64) {
    for b in h1.bars {
        if let Some(t) = b.death_triangle {
            let pts: Vec<(f64, f64)> = [t[0], t[1], t[2], t[0]].into_iter().map(&at).collect();
            let st = Style {
                fill: Some(H1_DEATH_TRIANGLE),
                opacity: 0.55,
                ..Style::stroke(H1_DEATH_TRIANGLE, 0.5 * lw)
            };
            doc.polyline(&pts, &st);
        }
        let mut pts: Vec<(f64, f64)> = b.cycle.iter().map(|&k| at(k)).collect();
        pts.extend(pts.first().copied());
        doc.polyline(&pts, &Style::stroke(H1_CYCLE, 0.6 * lw));
        let (p, q) = (at(b.birth_edge[0]), at(b.birth_edge[1]));
        doc.line(p.0, p.1, q.0, q.1, &Style::stroke(H1_BIRTH_EDGE, 1.2 * lw));
    }
}

/// One time-series panel: its label and how to read the value off a frame.
pub type Panel<'a> = (&'a str, fn(&Indicators) -> Option<f64>);

/// Stacked time series of the chosen indicators with the trigger time marked.
pub fn timeseries_svg(series: &[Indicators], panels: &[Panel<'_>], trigger: Option<f64>) -> String {
    let (w, ph, gap, left) = (760.0, 110.0, 34.0, 80.0);
    let mut doc = Document::new(w, 40.0 + panels.len() as f64 * (ph + gap));
    title(&mut doc, w / 2.0, "Indicators over time");
    let t0 = series.first().map_or(0.0, |s| s.time);
    let t1 = series.last().map_or(1.0, |s| s.time);
    for (k, (name, get)) in panels.iter().enumerate() {
        let y = 34.0 + k as f64 * (ph + gap);
        let vals: Vec<(f64, f64)> = series
            .iter()
            .filter_map(|s| get(s).map(|v| (s.time, v)))
            .filter(|p| p.1.is_finite())
            .collect();
        let lo = vals.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = vals.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let m = 0.05 * (hi - lo).max(1e-12);
        let ax = Axes::new(
            Rect {
                x: left,
                y,
                w: w - left - 20.0,
                h: ph,
            },
            (t0, t1),
            (lo - m, hi + m),
        );
        if let Some(t) = trigger {
            let st = Style {
                dash: Some("4 3".into()),
                ..Style::stroke(Color::RED, 1.2)
            };
            doc.line(ax.px(t), y, ax.px(t), y + ph, &st);
        }
        let pts: Vec<(f64, f64)> = vals.iter().map(|&(t, v)| (ax.px(t), ax.py(v))).collect();
        doc.polyline(&pts, &Style::stroke(Color::BLUE, 1.3));
        ax.frame(&mut doc);
        ax.x_axis(
            &mut doc,
            if k + 1 == panels.len() {
                "time (s)"
            } else {
                ""
            },
        );
        ax.y_axis(&mut doc, "");
        let ts = TextStyle {
            size: 11.0,
            ..Default::default()
        };
        doc.text(left + 6.0, y + 13.0, name, &ts);
    }
    doc.finish()
}

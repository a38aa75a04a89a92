//! The SVG figures of `slope-topo kinematics`: the paper's Fig. 2 (velocity
//! vectors), Fig. 3 (speed maps), Fig. 4 (E's y-velocity), the plate's force
//! against displacement, broken bonds over time and a map of where they broke
//! with the fitted slip line.

use super::bonds::{cumulative, BrokenBond, Mode};
use super::mechanism::{ExitKind, Mechanism, MechanismClass};
use super::plate::PlateSample;
use super::reference::Reference;
use super::slip::{Slip, SlipSurface};
use super::velocity::{Field, MonitorSample, Peaks};
use crate::plot::charts::{arrow, clip_segment, colorbar, line_plot, Mark, Series};
use crate::plot::{viridis, Axes, Color, Document, Rect, Style, TextAnchor, TextStyle};
use crate::record::pb;

/// The data extent of the slope figures, m: `(x_min, x_max, y_min, y_max)`.
pub type Extent = (f64, f64, f64, f64);

/// The extent of the particles in `positions` with a margin, including the
/// plate's top. Give the first frame: particles ejected later are clipped
/// rather than shrinking the slope to a corner of the figure.
pub fn extent(positions: &[&[[f64; 2]]], scene: &pb::Scene) -> Extent {
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for p in positions.iter().flat_map(|v| v.iter()) {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    if let Some(pl) = &scene.plate {
        y1 = y1.max(pl.y_bottom0 + pl.height);
    }
    if !x0.is_finite() {
        return (0.0, 1.0, 0.0, 1.0);
    }
    let m = 0.01 * (x1 - x0).max(y1 - y0) + scene.radius.iter().copied().fold(0.0, f64::max);
    (x0 - m, x1 + m, (y0 - m).min(0.0), y1 + m)
}

/// The colour-scale top: the 99th percentile of the speeds of the particles
/// in view (a few ejected grains would otherwise turn the slope dark).
fn speed_scale(f: &Field, e: Extent) -> f64 {
    let mut v: Vec<f64> = (0..f.len())
        .filter(|&k| inside(f, k, e))
        .map(|k| f.speed(k))
        .collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * 0.99).round() as usize]
}

fn inside(f: &Field, k: usize, e: Extent) -> bool {
    f.x[k] >= e.0 && f.x[k] <= e.1 && f.y[k] >= e.2 && f.y[k] <= e.3
}

const LEFT: f64 = 60.0;
const TOP: f64 = 34.0;
const BAR: f64 = 100.0;

/// A canvas with equal-aspect axes on `e`, `width` pixels for the data.
fn canvas(e: Extent, width: f64, title: &str) -> (Document, Axes) {
    let h = width * (e.3 - e.2) / (e.1 - e.0).max(1e-12);
    let mut doc = Document::new(LEFT + width + BAR, TOP + h + 64.0);
    let a = Axes::new(
        Rect {
            x: LEFT,
            y: TOP,
            w: width,
            h,
        },
        (e.0 * 1e3, e.1 * 1e3),
        (e.2 * 1e3, e.3 * 1e3),
    );
    let ts = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    doc.text(LEFT + width / 2.0, 20.0, title, &ts);
    (doc, a)
}

fn finish(mut doc: Document, a: &Axes) -> String {
    a.frame(&mut doc);
    a.x_axis(&mut doc, "x (mm)");
    a.y_axis(&mut doc, "y (mm)");
    doc.finish()
}

/// Draws the walls (clipped to the axes) and the plate at `plate` (or its initial place).
fn walls_and_plate(doc: &mut Document, a: &Axes, scene: &pb::Scene, plate: Option<&PlateSample>) {
    let st = Style::stroke(Color(60, 60, 60), 2.5);
    for w in &scene.walls {
        let c = clip_segment(
            (w.x0 * 1e3, w.y0 * 1e3),
            (w.x1 * 1e3, w.y1 * 1e3),
            a.xlim,
            a.ylim,
        );
        if let Some((p, q)) = c {
            doc.line(a.px(p.0), a.py(p.1), a.px(q.0), a.py(q.1), &st);
        }
    }
    if let Some(pl) = &scene.plate {
        let (xc, yb) = plate
            .map(|p| (p.x_center, p.y_bottom))
            .unwrap_or((pl.x_center0, pl.y_bottom0));
        let (x, y) = (
            a.px((xc - pl.width / 2.0) * 1e3),
            a.py((yb + pl.height) * 1e3),
        );
        let (w, h) = (a.px((xc + pl.width / 2.0) * 1e3) - x, a.py(yb * 1e3) - y);
        doc.rect(
            x,
            y,
            w,
            h,
            &Style {
                fill: Some(Color(150, 150, 170)),
                ..Style::stroke(Color::BLACK, 1.0)
            },
        );
    }
}

fn bar_rect(a: &Axes) -> Rect {
    Rect {
        x: a.rect.x + a.rect.w + 14.0,
        y: a.rect.y,
        w: 14.0,
        h: a.rect.h.max(60.0),
    }
}

/// Fig. 2: one arrow per particle, length ∝ speed (the fastest is 4 mean
/// diameters long), coloured by speed; walls and plate drawn.
pub fn velocity_svg(
    f: &Field,
    scene: &pb::Scene,
    plate: Option<&PlateSample>,
    e: Extent,
) -> String {
    let vmax = speed_scale(f, e);
    let title = format!(
        "Velocity vectors, t = {:.3} s (colour scale to the 99th percentile, {:.3} m/s; max {:.3} m/s)",
        f.time,
        vmax,
        f.max_speed()
    );
    let (mut doc, a) = canvas(e, 1100.0, &title);
    walls_and_plate(&mut doc, &a, scene, plate);
    let d = 2e3 * f.r.iter().sum::<f64>() / f.r.len().max(1) as f64;
    let scale = if vmax > 0.0 { 3.0 * d / vmax } else { 0.0 };
    particles(&mut doc, &a, f, e, |_| {
        Style::stroke(Color(215, 215, 215), 0.5)
    });
    for k in (0..f.len()).filter(|&k| inside(f, k, e)) {
        let s = f.speed(k);
        if vmax <= 0.0 || s < 0.05 * vmax {
            continue; // nearly still: an arrow would be a dot
        }
        // arrows of the fastest grains are capped at the colour-scale length
        let c = (vmax / s).min(1.0) * scale;
        let (x, y) = (f.x[k] * 1e3, f.y[k] * 1e3);
        let (x2, y2) = (x + f.vx[k] * c, y + f.vy[k] * c);
        arrow(
            &mut doc,
            (a.px(x), a.py(y)),
            (a.px(x2), a.py(y2)),
            viridis(s / vmax),
            1.0,
        );
    }
    colorbar(&mut doc, bar_rect(&a), 0.0, vmax, "speed (m/s)");
    finish(doc, &a)
}

/// The particles inside `e`, each drawn with `style(k)`.
fn particles(doc: &mut Document, a: &Axes, f: &Field, e: Extent, style: impl Fn(usize) -> Style) {
    for k in (0..f.len()).filter(|&k| inside(f, k, e)) {
        let (x, y) = (f.x[k] * 1e3, f.y[k] * 1e3);
        doc.circle(
            a.px(x),
            a.py(y),
            (a.px(x + f.r[k] * 1e3) - a.px(x)).max(0.5),
            &style(k),
        );
    }
}

/// The particles inside `e`, filled by speed on viridis up to `vmax`.
fn speed_particles(doc: &mut Document, a: &Axes, f: &Field, e: Extent, vmax: f64) {
    particles(doc, a, f, e, |k| {
        Style::fill(viridis(if vmax > 0.0 { f.speed(k) / vmax } else { 0.0 }))
    });
}

/// Fig. 3: particles filled by speed, with a colour bar.
pub fn speed_svg(f: &Field, scene: &pb::Scene, plate: Option<&PlateSample>, e: Extent) -> String {
    let vmax = speed_scale(f, e);
    let title = format!(
        "Speed, t = {:.3} s (colour scale to the 99th percentile; max {:.3} m/s)",
        f.time,
        f.max_speed()
    );
    let (mut doc, a) = canvas(e, 1100.0, &title);
    walls_and_plate(&mut doc, &a, scene, plate);
    speed_particles(&mut doc, &a, f, e, vmax);
    colorbar(&mut doc, bar_rect(&a), 0.0, vmax, "speed (m/s)");
    finish(doc, &a)
}

/// Fig. 4: the monitor's mean y-velocity against time, with its peaks.
/// With `smoothed` (the moving average, its window in s), the raw series is
/// drawn light and the peaks are those of the smoothed one.
pub fn monitor_svg(
    name: &str,
    samples: &[MonitorSample],
    peaks: &Peaks,
    smoothed: Option<(&[(f64, f64)], f64)>,
) -> String {
    let pts = samples
        .iter()
        .map(|s| (s.time, s.vy.map_or(f64::NAN, |v| v * 1e3)))
        .collect();
    let mut series = vec![Series {
        label: format!("{name}, frames"),
        color: if smoothed.is_some() {
            Color(170, 200, 230)
        } else {
            Color::BLUE
        },
        points: pts,
        steps: false,
    }];
    if let Some((sm, w)) = smoothed {
        series.push(Series {
            label: format!("{:.0} ms average", w * 1e3),
            color: Color::BLUE,
            points: sm.iter().map(|&(t, v)| (t, v * 1e3)).collect(),
            steps: false,
        });
    }
    let mut marks = Vec::new();
    for (p, what) in [
        (peaks.upward, "upward peak"),
        (peaks.downward, "downward peak"),
    ] {
        if let Some(p) = p {
            marks.push(Mark {
                x: p.time_s,
                y: Some(p.value * 1e3),
                label: format!("{what} {:.2} mm/s at {:.3} s", p.value * 1e3, p.time_s),
            });
        }
    }
    line_plot(
        &format!("Mean y-velocity of monitoring point {name}"),
        "t (s)",
        "vy (mm/s)",
        &series,
        &marks,
    )
}

/// The plate's resisting force against its displacement.
pub fn plate_svg(samples: &[PlateSample]) -> String {
    let pts = samples
        .iter()
        .map(|s| (s.displacement * 1e3, s.force_y))
        .collect();
    let series = [Series {
        label: "force y".into(),
        color: Color::RED,
        points: pts,
        steps: false,
    }];
    line_plot(
        "Plate force against displacement",
        "plate displacement (mm)",
        "force of the soil on the plate, y (N)",
        &series,
        &[],
    )
}

/// Cumulative broken bonds over time, total and by mode.
pub fn bonds_time_svg(bonds: &[BrokenBond], t_range: (f64, f64), formed_at: Option<f64>) -> String {
    let c = cumulative(bonds);
    let mk = |f: &dyn Fn(&super::bonds::Counts) -> usize| {
        let mut v = vec![(t_range.0, 0.0)];
        v.extend(c.iter().map(|(t, k)| (*t, f(k) as f64)));
        v.push((t_range.1, c.last().map_or(0.0, |(_, k)| f(k) as f64)));
        v
    };
    let series = [
        Series {
            label: "total".into(),
            color: Color::BLACK,
            points: mk(&|k| k.total),
            steps: true,
        },
        Series {
            label: "tension".into(),
            color: Color::BLUE,
            points: mk(&|k| k.tension),
            steps: true,
        },
        Series {
            label: "shear".into(),
            color: Color::RED,
            points: mk(&|k| k.shear),
            steps: true,
        },
    ];
    let marks: Vec<Mark> = formed_at
        .map(|t| Mark {
            x: t,
            y: None,
            label: format!("slip surface formed {t:.3} s"),
        })
        .into_iter()
        .collect();
    line_plot(
        "Broken bonds (cumulative)",
        "t (s)",
        "bonds broken",
        &series,
        &marks,
    )
}

/// Where bonds broke (coloured by time; circle = tension, square = shear)
/// over the particles of `f` in grey, with the fitted slip line.
pub fn bond_map_svg(
    f: &Field,
    bonds: &[BrokenBond],
    slip: &Slip,
    onset: Option<&SlipSurface>,
    scene: &pb::Scene,
    t_range: (f64, f64),
    e: Extent,
) -> String {
    let title = match slip {
        Slip::Surface(s) => format!(
            "Broken bonds and slip surface: {:.1}° ± {:.1}°{} (particles at t = {:.3} s)",
            s.angle_deg,
            s.angle_uncertainty_deg,
            onset.map_or(String::new(), |o| format!(
                "; at onset {:.1}° ± {:.1}°",
                o.angle_deg, o.angle_uncertainty_deg
            )),
            f.time
        ),
        Slip::None { .. } => format!(
            "Broken bonds: no slip surface (particles at t = {:.3} s)",
            f.time
        ),
    };
    let (mut doc, a) = canvas(e, 1100.0, &title);
    walls_and_plate(&mut doc, &a, scene, None);
    particles(&mut doc, &a, f, e, |_| {
        Style::stroke(Color(200, 200, 200), 0.6)
    });
    let span = (t_range.1 - t_range.0).max(1e-12);
    for b in bonds
        .iter()
        .filter(|b| b.x >= e.0 && b.x <= e.1 && b.y >= e.2 && b.y <= e.3)
    {
        let c = viridis((b.time - t_range.0) / span);
        let (x, y) = (a.px(b.x * 1e3), a.py(b.y * 1e3));
        match b.mode {
            Mode::Shear => doc.rect(
                x - 3.0,
                y - 3.0,
                6.0,
                6.0,
                &Style {
                    fill: Some(c),
                    ..Style::stroke(Color::BLACK, 0.4)
                },
            ),
            _ => doc.circle(
                x,
                y,
                3.2,
                &Style {
                    fill: Some(c),
                    ..Style::stroke(Color::BLACK, 0.4)
                },
            ),
        }
    }
    // The surface at onset (blue) under the one at the last frame (red).
    let lines = [
        (onset, Color(31, 119, 180), "2 3"),
        (
            match slip {
                Slip::Surface(s) => Some(s),
                Slip::None { .. } => None,
            },
            Color::RED,
            "6 3",
        ),
    ];
    for (s, color, dash) in lines {
        let Some(s) = s else { continue };
        let [p, q] = s.ends;
        let st = Style {
            dash: Some(dash.into()),
            ..Style::stroke(color, 2.2)
        };
        doc.line(
            a.px(p[0] * 1e3),
            a.py(p[1] * 1e3),
            a.px(q[0] * 1e3),
            a.py(q[1] * 1e3),
            &st,
        );
    }
    colorbar(
        &mut doc,
        bar_rect(&a),
        t_range.0,
        t_range.1,
        "break time (s)",
    );
    bond_map_legend(&mut doc, &a);
    finish(doc, &a)
}

/// The bond map's key: tension and shear marks, the two surfaces' lines.
fn bond_map_legend(doc: &mut Document, a: &Axes) {
    let ts = TextStyle {
        size: 10.5,
        ..Default::default()
    };
    let y = a.rect.y + a.rect.h + 44.0;
    doc.circle(LEFT + 6.0, y - 4.0, 3.2, &Style::stroke(Color::BLACK, 0.6));
    doc.text(LEFT + 14.0, y, "tension", &ts);
    doc.rect(
        LEFT + 70.0,
        y - 7.0,
        6.0,
        6.0,
        &Style::stroke(Color::BLACK, 0.6),
    );
    doc.text(LEFT + 82.0, y, "shear", &ts);
    doc.line(
        LEFT + 130.0,
        y - 4.0,
        LEFT + 155.0,
        y - 4.0,
        &Style {
            dash: Some("6 3".into()),
            ..Style::stroke(Color::RED, 2.2)
        },
    );
    doc.text(LEFT + 160.0, y, "slip surface at the last frame", &ts);
    doc.line(
        LEFT + 330.0,
        y - 4.0,
        LEFT + 355.0,
        y - 4.0,
        &Style {
            dash: Some("2 3".into()),
            ..Style::stroke(Color(31, 119, 180), 2.2)
        },
    );
    doc.text(LEFT + 360.0, y, "at onset", &ts);
}

/// Draws the traced surface, the chord from the plate edge to the exit and
/// their end points (reference coordinates), with the reading's label.
fn draw_mechanism(doc: &mut Document, a: &Axes, m: &Mechanism) {
    let red = Color(220, 40, 40);
    if m.trace.len() >= 2 {
        let pts: Vec<(f64, f64)> = m
            .trace
            .iter()
            .map(|p| (a.px(p[0] * 1e3), a.py(p[1] * 1e3)))
            .collect();
        doc.polyline(&pts, &Style::stroke(red, 2.5));
    }
    if let Some(x) = m.exit {
        doc.line(
            a.px(m.edge[0] * 1e3),
            a.py(m.edge[1] * 1e3),
            a.px(x[0] * 1e3),
            a.py(x[1] * 1e3),
            &Style {
                dash: Some("6 4".into()),
                ..Style::stroke(Color::WHITE, 1.8)
            },
        );
        doc.circle(a.px(x[0] * 1e3), a.py(x[1] * 1e3), 5.0, &Style::fill(red));
    }
    doc.circle(
        a.px(m.edge[0] * 1e3),
        a.py(m.edge[1] * 1e3),
        5.0,
        &Style::fill(red),
    );
}

/// The label of a reading: class and angles.
pub fn mechanism_label(m: &Mechanism) -> String {
    let deg = |v: Option<f64>| v.map_or("–".to_string(), |a| format!("{a:.1}°"));
    match m.class {
        MechanismClass::FaceSlip => format!(
            "face slip {} (plate edge → exit at the {}, {} d below the crest); least squares {}; {} at 1 d, {} at 3 d",
            deg(m.angle_deg),
            m.exit_kind.map_or("–", ExitKind::as_str),
            m.exit_depth_d.map_or("–".to_string(), |v| format!("{v:.1}")),
            deg(m.fit_angle_deg),
            deg(m.angle_shallow_deg),
            deg(m.angle_deep_deg)
        ),
        c => c.as_str().to_string(),
    }
}

/// The grains' displacement since the first frame, against the plate's.
pub struct Displacement<'a> {
    /// The first frame's grains.
    pub reference: &'a Reference,
    /// The positions now, in the reference's order (m).
    pub current: &'a [[f64; 2]],
    /// The plate's displacement since the first frame (m).
    pub push_m: f64,
}

/// The mechanism reading on two panels: the speed contour at the read
/// frame (the paper's Fig. 3), and the displacement since the first frame
/// as a fraction of the plate's, at the first frame's positions, with the
/// block's grains outlined. Both carry the traced surface and the chord
/// from the plate's crest-side edge to the exit, drawn where they lay in the
/// first frame.
pub fn mechanism_svg(
    f: &Field,
    d: &Displacement,
    m: &Mechanism,
    scene: &pb::Scene,
    plate: Option<&PlateSample>,
    e: Extent,
) -> String {
    let (r, current, push_m) = (d.reference, d.current, d.push_m);
    let width = 1100.0;
    let h = width * (e.3 - e.2) / (e.1 - e.0).max(1e-12);
    let gap = 70.0;
    let mut doc = Document::new(LEFT + width + BAR, TOP + 2.0 * h + gap + 64.0);
    let ts = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    let panel = |y: f64| {
        Axes::new(
            Rect {
                x: LEFT,
                y,
                w: width,
                h,
            },
            (e.0 * 1e3, e.1 * 1e3),
            (e.2 * 1e3, e.3 * 1e3),
        )
    };
    // speed at the frame
    let a = panel(TOP);
    let vmax = speed_scale(f, e);
    doc.text(
        LEFT + width / 2.0,
        20.0,
        &format!(
            "t = {:.3} s: {} | speed (colour to the 99th percentile, {:.3} m/s)",
            f.time,
            mechanism_label(m),
            vmax
        ),
        &ts,
    );
    walls_and_plate(&mut doc, &a, scene, plate);
    speed_particles(&mut doc, &a, f, e, vmax);
    draw_mechanism(&mut doc, &a, m);
    colorbar(&mut doc, bar_rect(&a), 0.0, vmax, "speed (m/s)");
    a.frame(&mut doc);
    a.y_axis(&mut doc, "y (mm)");
    // displacement since the first frame, at the first frame's positions
    let b = panel(TOP + h + gap);
    doc.text(
        LEFT + width / 2.0,
        TOP + h + gap - 14.0,
        &format!(
            "displacement since the first frame / the plate's {:.2} mm (at the first frame's positions; block outlined, {} grains)",
            push_m * 1e3,
            m.block_grains
        ),
        &ts,
    );
    walls_and_plate(&mut doc, &b, scene, None);
    for (k, now) in current.iter().enumerate().take(r.len()) {
        let (x, y) = (r.pos[k][0] * 1e3, r.pos[k][1] * 1e3);
        let u = (now[0] - r.pos[k][0]).hypot(now[1] - r.pos[k][1]);
        let t = if push_m > 0.0 {
            (u / push_m).min(1.0)
        } else {
            0.0
        };
        let rr = (b.px(x + r.radius[k] * 1e3) - b.px(x)).max(0.5);
        doc.circle(b.px(x), b.py(y), rr, &Style::fill(viridis(t)));
        if m.block.get(k).copied().unwrap_or(false) {
            doc.circle(b.px(x), b.py(y), rr, &Style::stroke(Color::WHITE, 0.8));
        }
    }
    draw_mechanism(&mut doc, &b, m);
    colorbar(&mut doc, bar_rect(&b), 0.0, 1.0, "|u| / plate push");
    finish(doc, &b)
}

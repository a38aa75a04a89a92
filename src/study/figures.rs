//! The study's own figures: every packing's slip angle at each load
//! position against the paper's, with the mean and its 95 % interval, per
//! condition; and E's tagged y-velocity at every position of one packing on
//! one plot (the paper's Fig. 4). The per-run figures come from
//! [`crate::kinematics`] and [`crate::analysis`].

use super::row::{paper_angle, RunRow};
use super::summary::ConditionSummary;
use crate::plot::charts::{line_plot, title, Mark, Series};
use crate::plot::svg::{Color, Document, Style, TextAnchor, TextStyle};
use crate::plot::{Axes, Rect};

/// A colour per series, in order (matplotlib's first four).
pub const COLORS: [Color; 4] = [
    Color(31, 119, 180),
    Color(255, 127, 14),
    Color(44, 160, 44),
    Color(214, 39, 40),
];

const POSITIONS: [&str; 4] = ["A", "B", "C", "D"];

/// Every face-slip run's angle at formation, per position (x) and condition
/// (colour, side by side), with each condition's mean and bootstrap 95 %
/// interval, and the paper's angles (red bars; D: no slip surface).
pub fn angles_svg(summaries: &[ConditionSummary], rows: &[RunRow]) -> String {
    let (w, h, left, top) = (900.0, 480.0, 70.0, 50.0);
    let mut doc = Document::new(w + left + 220.0, h + top + 70.0);
    let a = Axes::new(
        Rect {
            x: left,
            y: top,
            w,
            h,
        },
        (-0.5, 3.5),
        (0.0, 90.0),
    );
    title(
        &mut doc,
        left + w / 2.0,
        25.0,
        "Slip angle at formation, every packing with a face slip, against the paper",
    );
    let n = summaries.len().max(1) as f64;
    let red = Color(220, 30, 30);
    for (k, p) in POSITIONS.iter().enumerate() {
        if let Some(pa) = paper_angle(p) {
            doc.line(
                a.px(k as f64 - 0.4),
                a.py(pa),
                a.px(k as f64 + 0.4),
                a.py(pa),
                &Style::stroke(red, 2.5),
            );
        }
    }
    for (ci, s) in summaries.iter().enumerate() {
        let color = COLORS[ci % COLORS.len()];
        let off = (ci as f64 - (n - 1.0) / 2.0) * 0.25;
        for (k, p) in POSITIONS.iter().enumerate() {
            let at: Vec<(u64, f64)> = rows
                .iter()
                .filter(|r| r.condition == s.condition && r.position == *p && r.face_slip())
                .filter_map(|r| Some((r.seed.unwrap_or(0), r.angle_deg?)))
                .collect();
            for (j, (seed, ang)) in at.iter().enumerate() {
                // a fixed spread by seed, so the same packing sits at the same place
                let jitter = ((seed.wrapping_mul(2654435761) % 1000) as f64 / 1000.0 - 0.5) * 0.16;
                let _ = j;
                doc.circle(
                    a.px(k as f64 + off + jitter),
                    a.py(*ang),
                    3.5,
                    &Style {
                        fill: Some(color),
                        opacity: 0.55,
                        ..Style::stroke(color, 0.5)
                    },
                );
            }
            if let Some(ps) = s.positions.iter().find(|x| x.position == *p) {
                if let (Some(m), Some((lo, hi))) = (ps.angle.mean, ps.angle.ci) {
                    let x = a.px(k as f64 + off + 0.1);
                    doc.line(x, a.py(lo), x, a.py(hi), &Style::stroke(Color::BLACK, 2.0));
                    doc.rect(
                        x - 5.0,
                        a.py(m) - 2.0,
                        10.0,
                        4.0,
                        &Style::fill(Color::BLACK),
                    );
                }
            }
        }
    }
    a.frame(&mut doc);
    a.y_axis(&mut doc, "angle to the horizontal (°)");
    let tick = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    for (k, p) in POSITIONS.iter().enumerate() {
        doc.text(
            a.px(k as f64),
            top + h + 22.0,
            &format!("{p} ({:.1} mm from the crest)", 2.5 + 10.0 * k as f64),
            &tick,
        );
    }
    let legend = TextStyle {
        size: 12.0,
        ..Default::default()
    };
    let lx = left + w + 20.0;
    for (ci, s) in summaries.iter().enumerate() {
        let y = top + 20.0 + 22.0 * ci as f64;
        doc.circle(lx, y - 4.0, 5.0, &Style::fill(COLORS[ci % COLORS.len()]));
        doc.text(
            lx + 12.0,
            y,
            &format!("{} ({} packings)", s.condition, s.packings),
            &legend,
        );
    }
    let y = top + 20.0 + 22.0 * summaries.len() as f64;
    doc.line(
        lx - 6.0,
        y - 4.0,
        lx + 6.0,
        y - 4.0,
        &Style::stroke(red, 2.5),
    );
    doc.text(lx + 12.0, y, "the paper (D: none)", &legend);
    doc.line(
        lx,
        y + 14.0,
        lx,
        y + 30.0,
        &Style::stroke(Color::BLACK, 2.0),
    );
    doc.text(lx + 12.0, y + 26.0, "mean, 95 % interval", &legend);
    doc.finish()
}

/// One position's curve of E's tagged mean y-velocity.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Letter, `A`–`D`.
    pub position: String,
    /// (time s, mean y-velocity m/s).
    pub points: Vec<(f64, f64)>,
    /// Upward peak (time s, m/s).
    pub up: Option<(f64, f64)>,
    /// Downward peak (time s, m/s).
    pub down: Option<(f64, f64)>,
}

/// Reads `monitor_<name>.csv` of the kinematics: the moving average of the
/// tagged mean where filled, else the tagged mean; frames without a value
/// become gaps.
pub fn read_monitor_csv(text: &str) -> Vec<(f64, f64)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(t), Some(raw)) = (col("time_s"), col("tagged_vy_m_s")) else {
        return vec![];
    };
    let smooth = col("tagged_vy_smoothed_m_s");
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let time = f.get(t)?.parse::<f64>().ok()?;
            let pick = |k: Option<usize>| k.and_then(|k| f.get(k)?.parse::<f64>().ok());
            Some((time, pick(smooth).or(pick(Some(raw))).unwrap_or(f64::NAN)))
        })
        .collect()
}

/// E's y-velocity (mm/s) against time, one line per position.
pub fn e_velocity_svg(monitor: &str, curves: &[Curve]) -> String {
    let mut series = Vec::new();
    let mut marks = Vec::new();
    for (k, c) in curves.iter().enumerate() {
        series.push(Series {
            label: c.position.clone(),
            color: COLORS[k % COLORS.len()],
            points: c.points.iter().map(|(t, v)| (*t, v * 1e3)).collect(),
            steps: false,
        });
        for (p, what) in [(c.up, "up"), (c.down, "down")] {
            if let Some((t, v)) = p {
                marks.push(Mark {
                    x: t,
                    y: Some(v * 1e3),
                    label: format!("{} {what}", c.position),
                });
            }
        }
    }
    line_plot(
        &format!("Mean y-velocity of the grains tagged at {monitor}, at each load position"),
        "t (s)",
        "vy (mm/s)",
        &series,
        &marks,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn monitor_csv_prefers_the_moving_average() {
        let csv =
            "time_s,tagged_vy_m_s,tagged_in_slope,tagged_left,tagged_vy_smoothed_m_s,disc_vy_m_s\n\
                   0,1e-3,9,0,,\n0.001,2e-3,9,0,1.5e-3,\n0.002,,0,9,,\n";
        let p = read_monitor_csv(csv);
        assert_eq!(p.len(), 3);
        assert_eq!(p[0], (0.0, 1e-3));
        assert_eq!(p[1], (0.001, 1.5e-3));
        assert!(p[2].1.is_nan());
    }

    #[test]
    fn one_line_per_position() {
        let c = |l: &str| Curve {
            position: l.into(),
            points: vec![(0.0, 0.0), (0.1, 0.01)],
            up: Some((0.1, 0.01)),
            down: None,
        };
        let svg = e_velocity_svg("E", &[c("B"), c("D")]);
        assert!(svg.starts_with("<svg"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("B up") && svg.contains("D up"));
    }
}

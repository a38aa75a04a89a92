//! The study's table (CSV, Markdown), Pareto figure and recommendation.

use super::variant::Variant;
use super::{AccuracyOptions, Row};
use crate::plot::axes::{Axes, Rect};
use crate::plot::svg::{Color, Document, Style, TextStyle};
use anyhow::Context;
use std::path::Path;

/// Acceptance of a setting: E's curve and the plate force within 5 % of the
/// finest run (the scatter of the paper's Fig. 4 curves between positions is
/// far larger), the bond-break count within 10 % (at least one break), and
/// a run that completed.
pub const MAX_CURVE_ERROR: f64 = 0.05;
/// See [`MAX_CURVE_ERROR`].
pub const MAX_BREAK_COUNT_ERROR: f64 = 0.10;

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}"))
        .unwrap_or_else(|| "–".into())
}

/// A relative error as a percentage; below 0.01 % in two significant digits
/// ("1.0e-3 %"), so that converging errors do not all read 0.00 %.
fn pct(v: Option<f64>) -> String {
    v.map(|x| {
        let p = x * 100.0;
        if p != 0.0 && p.abs() < 0.01 {
            format!("{p:.1e} %")
        } else {
            format!("{p:.2} %")
        }
    })
    .unwrap_or_else(|| "–".into())
}

fn acceptable(r: &Row, reference: &Row) -> bool {
    let n_ref = reference.m.breaks.len() as f64;
    let n = r.m.breaks.len() as f64;
    r.m.outcome == "complete"
        && r.err_monitor.is_some_and(|e| e <= MAX_CURVE_ERROR)
        && r.err_plate.is_some_and(|e| e <= MAX_CURVE_ERROR)
        && (n - n_ref).abs() <= (MAX_BREAK_COUNT_ERROR * n_ref).max(1.0)
}

/// The recommended default: the largest acceptable dt fraction and the
/// fastest acceptable skin (None when no run of that knob is acceptable).
pub fn recommend(rows: &[Row]) -> (Option<f64>, Option<f64>) {
    let Some(reference) = rows.first() else {
        return (None, None);
    };
    let dt = rows
        .iter()
        .filter(|r| acceptable(r, reference))
        .filter_map(|r| match r.variant {
            Variant::DtFraction(f) => Some(f),
            _ => None,
        })
        .fold(None, |a: Option<f64>, f| Some(a.map_or(f, |a| a.max(f))));
    // The skins, and the default run standing for the default skin.
    let d = super::variant::Defaults::default();
    let skin = rows
        .iter()
        .filter(|r| acceptable(r, reference))
        .filter_map(|r| match r.variant {
            Variant::Skin(s) => Some((s, r.m.wall_s)),
            Variant::DtFraction(f) if f == d.dt_fraction => Some((d.skin, r.m.wall_s)),
            _ => None,
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(s, _)| s);
    (dt, skin)
}

/// Write accuracy.csv, accuracy.md and pareto.svg into `out`.
pub fn write(out: &Path, a: &AccuracyOptions, rows: &[Row]) -> anyhow::Result<()> {
    let mut csv = String::from(
        "variant,knob,value,outcome,wall_s,steps,dt_s,monitor_vy_smoothed_rel_l2,monitor_vy_raw_rel_l2,plate_force_rel_l2,plate_force_pre_break_rel_l2,bond_breaks,break_time_shift_s,slip_deg,slip_error_deg,h1_bottleneck,last_frame_s,commit\n",
    );
    // Errors at full precision: a converging error reads as its digits, not 0.000000.
    let full = |v: Option<f64>| v.map_or_else(|| "–".into(), |x| format!("{x:e}"));
    for r in rows {
        csv += &format!(
            "{},{},{},{},{:.3},{},{:e},{},{},{},{},{},{},{},{},{},{:.6},{}\n",
            r.variant.name(),
            r.variant.knob(),
            r.variant.value(),
            r.m.outcome.replace(',', ";").lines().next().unwrap_or(""),
            r.m.wall_s,
            r.m.steps,
            r.m.dt_s,
            full(r.err_monitor),
            full(r.err_monitor_raw),
            full(r.err_plate),
            full(r.err_plate_pre_break),
            r.m.breaks.len(),
            full(r.break_shift_s),
            opt(r.m.slip_deg, 2),
            opt(r.err_slip_deg, 2),
            full(Some(r.h1_bottleneck).filter(|b| b.is_finite())),
            r.m.last_frame_s,
            crate::build_info::GIT_COMMIT
        );
    }
    std::fs::write(out.join("accuracy.csv"), csv).context("cannot write accuracy.csv")?;

    let (dt, skin) = recommend(rows);
    let mut md = format!(
        "Trajectory study: `slope-sim study trajectory --from {} --load-position {}mm --duration {} --finest {}`.\n\
         Reference: the first row (finest dt). Errors are against it (relative L2; E's y-velocity smoothed over {} and raw); the integrator is velocity Verlet (the only one).\n\n\
         | knob | value | wall (s) | E vy err (smoothed) | E vy err (raw) | plate F err | plate F err before 1st break | breaks | break shift (ms) | slip (°) | H1 bottleneck | outcome |\n\
         |---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
        a.from.display(),
        a.load_x_m * 1e3,
        a.duration,
        a.finest,
        a.smooth
    );
    for r in rows {
        md += &format!(
            "| {} | {} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.variant.knob(),
            r.variant.value(),
            r.m.wall_s,
            pct(r.err_monitor),
            pct(r.err_monitor_raw),
            pct(r.err_plate),
            pct(r.err_plate_pre_break),
            r.m.breaks.len(),
            opt(r.break_shift_s.map(|s| s * 1e3), 3),
            opt(r.m.slip_deg, 1),
            opt(Some(r.h1_bottleneck).filter(|b| b.is_finite()), 3),
            r.m.outcome.lines().next().unwrap_or("")
        );
    }
    md += &format!(
        "\nRecommended (errors ≤ {:.0} % on both curves, break count within {:.0} %, run complete): dt fraction {}, skin {}.\n",
        MAX_CURVE_ERROR * 100.0,
        MAX_BREAK_COUNT_ERROR * 100.0,
        opt(dt, 2),
        opt(skin, 2)
    );
    std::fs::write(out.join("accuracy.md"), &md).context("cannot write accuracy.md")?;
    std::fs::write(out.join("pareto.svg"), pareto_svg(rows)).context("cannot write pareto.svg")?;
    Ok(())
}

/// Error of E's curve (log10) against wall time, one labelled point a run.
pub fn pareto_svg(rows: &[Row]) -> String {
    let (w, h) = (760.0, 480.0);
    let mut doc = Document::new(w, h);
    let pts: Vec<(f64, f64, String)> = rows
        .iter()
        .skip(1)
        .filter_map(|r| {
            let e = r.err_monitor?;
            Some((r.m.wall_s, e.max(1e-12).log10(), r.variant.name()))
        })
        .collect();
    let (mut x1, mut y0, mut y1) = (1.0f64, -6.0f64, 0.0f64);
    for p in &pts {
        x1 = x1.max(p.0);
        y0 = y0.min(p.1.floor());
        y1 = y1.max(p.1.ceil());
    }
    let axes = Axes::new(
        Rect {
            x: 80.0,
            y: 40.0,
            w: w - 120.0,
            h: h - 100.0,
        },
        (0.0, x1 * 1.1),
        (y0, y1),
    );
    axes.frame(&mut doc);
    axes.x_axis(&mut doc, "wall time of the run (s)");
    axes.y_axis(
        &mut doc,
        "log10 relative L2 error of E's smoothed y-velocity",
    );
    crate::plot::charts::title(
        &mut doc,
        w / 2.0,
        24.0,
        "Speed against accuracy (reference: finest dt; errors at 1e-12 are exact)",
    );
    for (x, y, label) in &pts {
        let (px, py) = (axes.px(*x), axes.py(*y));
        doc.circle(px, py, 4.0, &Style::fill(Color(31, 119, 180)));
        doc.text(
            px + 6.0,
            py - 6.0,
            label,
            &TextStyle {
                size: 11.0,
                ..TextStyle::default()
            },
        );
    }
    doc.finish()
}

#[cfg(test)]
mod tests {
    use super::pct;

    #[test]
    fn small_errors_keep_their_digits() {
        assert_eq!(pct(Some(0.1772)), "17.72 %");
        assert_eq!(pct(Some(1e-5)), "1.0e-3 %");
        assert_eq!(pct(Some(0.0)), "0.00 %");
        assert_eq!(pct(None), "–");
    }
}

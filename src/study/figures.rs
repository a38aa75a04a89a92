//! The study's own figure: E's mean y-velocity at every load position on one
//! plot (the paper's Fig. 4 overlays A–D), with each position's upward and
//! downward peaks marked. The per-position figures come from
//! [`crate::kinematics`] and [`crate::analysis`].

use super::table::Peak;
use crate::plot::charts::{line_plot, Mark, Series};
use crate::plot::svg::Color;

/// One position's curve: letter, (t s, v_y m/s) points, and its peaks.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Letter, `A`–`D`.
    pub position: String,
    /// (time s, mean y-velocity m/s).
    pub points: Vec<(f64, f64)>,
    /// Upward peak.
    pub up: Option<Peak>,
    /// Downward peak.
    pub down: Option<Peak>,
}

/// A colour per position, in order (matplotlib's first four).
const COLORS: [Color; 4] = [
    Color(31, 119, 180),
    Color(255, 127, 14),
    Color(44, 160, 44),
    Color(214, 39, 40),
];

/// Reads `monitor_<name>.csv` of `slope-topo kinematics`: the smoothed
/// column when it is filled, else the raw mean; rows without particles at E
/// become gaps.
pub fn read_monitor_csv(text: &str) -> Vec<(f64, f64)> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let (Some(t), Some(raw)) = (col("time_s"), col("vy_mean_m_s")) else {
        return vec![];
    };
    let smooth = col("vy_smoothed_m_s");
    lines
        .filter_map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let time = f.get(t)?.parse::<f64>().ok()?;
            let pick = |k: Option<usize>| k.and_then(|k| f.get(k)?.parse::<f64>().ok());
            let v = pick(smooth).or(pick(Some(raw))).unwrap_or(f64::NAN);
            Some((time, v))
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
            if let Some(p) = p {
                marks.push(Mark {
                    x: p.time_s,
                    y: Some(p.vy_m_s * 1e3),
                    label: format!("{} {what}", c.position),
                });
            }
        }
    }
    line_plot(
        &format!("Mean y-velocity of monitoring point {monitor} at each load position"),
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
    fn monitor_csv_prefers_the_smoothed_column() {
        let csv = "time_s,vy_mean_m_s,count,vx_mean_m_s,stats_vy_m_s,vy_smoothed_m_s\n\
                   0,1e-3,3,0,,\n0.001,2e-3,3,0,,1.5e-3\n0.002,,0,,,\n";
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
            up: Some(Peak {
                time_s: 0.1,
                vy_m_s: 0.01,
            }),
            down: None,
        };
        let svg = e_velocity_svg("E", &[c("B"), c("D")]);
        assert!(svg.starts_with("<svg"));
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("B up") && svg.contains("D up"));
    }
}

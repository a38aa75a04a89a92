//! The study's table: one [`Row`] per load position, filled from what the
//! kinematics and the analysis of its log found, and written as CSV
//! (machine-readable, SI units) and Markdown (for humans; the same cells as
//! the HTML report).

use crate::analysis::warning::Warning;
use serde::Serialize;
use serde_json::Value;
use std::fmt::Write as _;

/// The paper's slip-surface angles (Zhang et al. §3.3, Fig. 3): 63° at A,
/// 40° at B, 31° at C, and no slip surface at D.
pub const PAPER_SLIP_ANGLE_DEG: [(&str, Option<f64>); 4] = [
    ("A", Some(63.0)),
    ("B", Some(40.0)),
    ("C", Some(31.0)),
    ("D", None),
];

/// The paper's angle at `letter`: `None` for D (no slip surface) and for an
/// unknown letter.
pub fn paper_angle(letter: &str) -> Option<f64> {
    PAPER_SLIP_ANGLE_DEG
        .iter()
        .find(|(l, _)| l.eq_ignore_ascii_case(letter))
        .and_then(|(_, a)| *a)
}

/// What the slip detection reported for a position.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SlipCell {
    /// A slip surface.
    Surface {
        /// Angle to the horizontal, degrees.
        angle_deg: f64,
        /// Bootstrap standard deviation, degrees.
        uncertainty_deg: f64,
        /// When it formed, s.
        formed_at_s: Option<f64>,
    },
    /// No slip surface, with the criterion that failed.
    None {
        /// Why.
        reason: String,
    },
    /// Not known: the kinematics did not run or its output lacks the result.
    Unknown,
}

impl SlipCell {
    /// The cell of a slip entry of `kinematics.json` (`slip` or `slip_onset`).
    fn of(sl: &Value) -> SlipCell {
        if sl["no_slip_surface"].as_bool() == Some(true) {
            return SlipCell::None {
                reason: sl["reason"].as_str().unwrap_or("").to_string(),
            };
        }
        match (
            sl["angle_deg"].as_f64(),
            sl["angle_uncertainty_deg"].as_f64(),
        ) {
            (Some(a), Some(u)) => SlipCell::Surface {
                angle_deg: a,
                uncertainty_deg: u,
                formed_at_s: sl["formed_at_s"].as_f64(),
            },
            _ => SlipCell::Unknown,
        }
    }

    /// Angle, uncertainty and time, when a surface.
    fn surface(&self) -> Option<(f64, f64, Option<f64>)> {
        match self {
            SlipCell::Surface {
                angle_deg,
                uncertainty_deg,
                formed_at_s,
            } => Some((*angle_deg, *uncertainty_deg, *formed_at_s)),
            _ => None,
        }
    }
}

/// A peak of E's mean y-velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Time, s.
    pub time_s: f64,
    /// Mean y-velocity, m/s.
    pub vy_m_s: f64,
}

/// The early warning of a position.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct WarningCell {
    /// Whether the analysis ran.
    pub evaluated: bool,
    /// Trigger time, s.
    pub trigger_s: Option<f64>,
    /// The indicators that fired first.
    pub indicators: Vec<String>,
    /// Why it was not evaluated.
    pub note: Option<String>,
}

/// One load position of the study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    /// Letter, `A`–`D`.
    pub position: String,
    /// Plate centre, m.
    pub x_m: f64,
    /// The paper's angle (`None`: the paper reports no slip surface).
    pub paper_angle_deg: Option<f64>,
    /// Slip surface at the last frame.
    pub slip: SlipCell,
    /// Slip surface at the onset of failure (the first frame with one).
    pub slip_onset: SlipCell,
    /// Early warning.
    pub warning: WarningCell,
    /// E's upward peak.
    pub e_up: Option<Peak>,
    /// E's downward peak.
    pub e_down: Option<Peak>,
    /// Bonds broken during the run.
    pub bonds_broken: Option<u64>,
    /// How the recording ended: `complete`, `interrupted`, or `failed: …`.
    pub run_status: String,
    /// Stages that failed, with their errors.
    pub problems: Vec<String>,
}

impl Row {
    /// An empty row for `letter` at `x_m`, before any stage ran.
    pub fn new(letter: &str, x_m: f64) -> Row {
        Row {
            position: letter.to_string(),
            x_m,
            paper_angle_deg: paper_angle(letter),
            slip: SlipCell::Unknown,
            slip_onset: SlipCell::Unknown,
            warning: WarningCell::default(),
            e_up: None,
            e_down: None,
            bonds_broken: None,
            run_status: "not run".into(),
            problems: vec![],
        }
    }

    /// Fills the slip, E and bond cells from `kinematics.json` (the value
    /// [`crate::kinematics::cli::run`] returns).
    pub fn fill_kinematics(&mut self, j: &Value) {
        self.slip = SlipCell::of(&j["slip"]);
        self.slip_onset = SlipCell::of(&j["slip_onset"]);
        let peak = |k: &str| {
            let p = &j["monitor"][k];
            Some(Peak {
                time_s: p["time_s"].as_f64()?,
                vy_m_s: p["vy_m_s"].as_f64()?,
            })
        };
        self.e_up = peak("upward_peak");
        self.e_down = peak("downward_peak");
        self.bonds_broken = j["bonds"]["broken"].as_u64();
    }

    /// Fills the early-warning cell from the analysis.
    pub fn fill_warning(&mut self, w: &Warning) {
        self.warning = WarningCell {
            evaluated: w.note.is_none(),
            trigger_s: w.trigger_time,
            indicators: w.fired.clone(),
            note: w.note.clone(),
        };
    }

    /// When the slip surface formed, s.
    pub fn slip_formed_s(&self) -> Option<f64> {
        match &self.slip {
            SlipCell::Surface { formed_at_s, .. } => *formed_at_s,
            _ => None,
        }
    }

    /// Lead of the early warning over the slip surface's formation, s
    /// (positive: the warning came first).
    pub fn lead_s(&self) -> Option<f64> {
        Some(self.slip_formed_s()? - self.warning.trigger_s?)
    }

    /// The cells of the human-readable table, in [`HEADERS`] order.
    pub fn cells(&self) -> [String; 9] {
        let slip = match &self.slip {
            SlipCell::Surface {
                angle_deg,
                uncertainty_deg,
                ..
            } => format!("{angle_deg:.1}° ± {uncertainty_deg:.1}°"),
            SlipCell::None { .. } => "none".into(),
            SlipCell::Unknown => "n/a".into(),
        };
        let onset = match &self.slip_onset {
            SlipCell::Surface {
                angle_deg,
                uncertainty_deg,
                formed_at_s,
            } => format!(
                "{angle_deg:.1}° ± {uncertainty_deg:.1}° at {}",
                formed_at_s.map_or("–".into(), secs)
            ),
            SlipCell::None { .. } => "none".into(),
            SlipCell::Unknown => "n/a".into(),
        };
        let warning = match (&self.warning.trigger_s, &self.warning.note) {
            (Some(t), _) => format!("{} ({})", secs(*t), self.warning.indicators.join(", ")),
            (None, Some(_)) => "not evaluated".into(),
            (None, None) if self.warning.evaluated => "no trigger".into(),
            (None, None) => "n/a".into(),
        };
        let peak = |p: Option<Peak>| {
            p.map_or("–".into(), |p| {
                format!("{}, {:+.2} mm/s", secs(p.time_s), p.vy_m_s * 1e3)
            })
        };
        [
            format!("{} ({:.1} mm)", self.position, self.x_m * 1e3),
            slip,
            onset,
            self.paper_angle_deg
                .map_or("none".into(), |a| format!("{a:.0}°")),
            self.slip_formed_s().map_or("–".into(), secs),
            warning,
            self.lead_s().map_or("–".into(), |l| format!("{:+.4} s", l)),
            peak(self.e_up),
            peak(self.e_down),
        ]
    }

    /// Notes for the row (no-slip reason, run status, stage failures), for
    /// the lines under the table.
    pub fn notes(&self) -> Vec<String> {
        let mut n = Vec::new();
        if self.run_status != "complete" {
            n.push(format!("recording {}", self.run_status));
        }
        if let SlipCell::None { reason } = &self.slip {
            n.push(format!("no slip surface: {reason}"));
        }
        if let Some(note) = &self.warning.note {
            n.push(format!("early warning not evaluated: {note}"));
        }
        n.extend(self.problems.iter().cloned());
        n
    }
}

/// Column headers of the human-readable table.
pub const HEADERS: [&str; 9] = [
    "position",
    "slip angle ± uncertainty",
    "at onset",
    "paper's angle",
    "slip surface forms",
    "early warning (indicator)",
    "lead over slip formation",
    "E upward peak (time, v_y)",
    "E downward peak (time, v_y)",
];

fn secs(t: f64) -> String {
    format!("{t:.4} s")
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn num(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x}"))
}

/// The CSV header of [`to_csv`].
pub const CSV_HEADER: &str = "position,x_m,slip_surface,slip_angle_deg,slip_angle_uncertainty_deg,paper_slip_surface,paper_angle_deg,slip_formed_s,warning_trigger_s,warning_indicators,warning_lead_s,e_up_peak_s,e_up_peak_vy_m_s,e_down_peak_s,e_down_peak_vy_m_s,bonds_broken,onset_angle_deg,onset_angle_uncertainty_deg,onset_s,run_status,notes";

/// The table as CSV: SI units, empty cells for "none" / not known.
pub fn to_csv(rows: &[Row]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        let (surface, angle, unc) = match &r.slip {
            SlipCell::Surface {
                angle_deg,
                uncertainty_deg,
                ..
            } => ("true", Some(*angle_deg), Some(*uncertainty_deg)),
            SlipCell::None { .. } => ("false", None, None),
            SlipCell::Unknown => ("", None, None),
        };
        let fields = [
            r.position.clone(),
            format!("{}", r.x_m),
            surface.into(),
            num(angle),
            num(unc),
            r.paper_angle_deg.is_some().to_string(),
            num(r.paper_angle_deg),
            num(r.slip_formed_s()),
            num(r.warning.trigger_s),
            r.warning.indicators.join(";"),
            num(r.lead_s()),
            num(r.e_up.map(|p| p.time_s)),
            num(r.e_up.map(|p| p.vy_m_s)),
            num(r.e_down.map(|p| p.time_s)),
            num(r.e_down.map(|p| p.vy_m_s)),
            r.bonds_broken.map_or(String::new(), |b| b.to_string()),
            num(r.slip_onset.surface().map(|s| s.0)),
            num(r.slip_onset.surface().map(|s| s.1)),
            num(r.slip_onset.surface().and_then(|s| s.2)),
            r.run_status.clone(),
            r.notes().join("; "),
        ];
        let line: Vec<String> = fields.iter().map(|f| csv_field(f)).collect();
        let _ = writeln!(s, "{}", line.join(","));
    }
    s
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The table as Markdown, with the rows' notes as a list under it.
pub fn to_markdown(rows: &[Row]) -> String {
    let mut s = format!("| {} |\n", HEADERS.join(" | "));
    let _ = writeln!(s, "|{}", " --- |".repeat(HEADERS.len()));
    for r in rows {
        let cells: Vec<String> = r.cells().iter().map(|c| md_cell(c)).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let notes: Vec<String> = rows
        .iter()
        .flat_map(|r| {
            r.notes()
                .into_iter()
                .map(move |n| format!("- {}: {}", r.position, md_cell(&n)))
        })
        .collect();
    if !notes.is_empty() {
        s.push('\n');
        for n in notes {
            let _ = writeln!(s, "{n}");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn paper_angles_by_letter() {
        assert_eq!(paper_angle("a"), Some(63.0));
        assert_eq!(paper_angle("B"), Some(40.0));
        assert_eq!(paper_angle("C"), Some(31.0));
        assert_eq!(paper_angle("D"), None);
    }

    #[test]
    fn row_from_kinematics_and_warning() {
        let mut r = Row::new("B", -0.0625);
        r.fill_kinematics(&json!({
            "slip": {"angle_deg": 41.25, "angle_uncertainty_deg": 1.5, "formed_at_s": 0.4},
            "slip_onset": {"angle_deg": 52.5, "angle_uncertainty_deg": 2.0, "formed_at_s": 0.3},
            "monitor": {"upward_peak": {"time_s": 0.1, "vy_m_s": 0.012},
                        "downward_peak": {"time_s": 0.6, "vy_m_s": -0.03}},
            "bonds": {"broken": 17}
        }));
        r.fill_warning(&Warning {
            rule: Default::default(),
            baseline_frames: 5,
            baseline_end: Some(0.2),
            trigger_time: Some(0.35),
            fired: vec!["h0_max_death".into()],
            watches: vec![],
            note: None,
        });
        r.run_status = "complete".into();
        assert!((r.lead_s().unwrap() - 0.05).abs() < 1e-12);
        let c = r.cells();
        assert_eq!(c[1], "41.2° ± 1.5°");
        assert_eq!(c[2], "52.5° ± 2.0° at 0.3000 s");
        assert_eq!(c[3], "40°");
        assert_eq!(c[5], "0.3500 s (h0_max_death)");
        assert_eq!(c[7], "0.1000 s, +12.00 mm/s");
        let csv = to_csv(&[r]);
        let line = csv.lines().nth(1).unwrap();
        assert!(
            line.starts_with("B,-0.0625,true,41.25,1.5,true,40,0.4,0.35,h0_max_death,"),
            "{line}"
        );
        assert!(line.ends_with(",17,52.5,2,0.3,complete,"), "{line}");
        assert_eq!(
            line.split(',').count(),
            CSV_HEADER.split(',').count(),
            "{line}"
        );
    }

    #[test]
    fn no_slip_row_has_empty_angle_and_a_note() {
        let mut r = Row::new("D", -0.0825);
        r.fill_kinematics(
            &json!({"slip": {"no_slip_surface": true, "reason": "too few, candidates"}}),
        );
        r.run_status = "complete".into();
        assert_eq!(r.cells()[1], "none");
        assert_eq!(r.cells()[2], "n/a");
        assert_eq!(r.cells()[3], "none");
        assert_eq!(r.lead_s(), None);
        let csv = to_csv(&[r.clone()]);
        let line = csv.lines().nth(1).unwrap();
        assert!(line.starts_with("D,-0.0825,false,,,false,,"), "{line}");
        assert!(
            line.ends_with("\"no slip surface: too few, candidates\""),
            "{line}"
        );
        assert!(to_markdown(&[r]).contains("- D: no slip surface: too few, candidates"));
    }
}

//! One run of a study, as a row: a packing loaded at one position in one
//! condition, and everything its readings found. Rows are written as
//! `row.json` next to each run's log, so a study is resumed and collected
//! from its rows, and as one CSV for the whole study.

use serde::{Deserialize, Serialize};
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

/// The paper's angle at `letter` (`None` for D and unknown letters).
pub fn paper_angle(letter: &str) -> Option<f64> {
    PAPER_SLIP_ANGLE_DEG
        .iter()
        .find(|(l, _)| l.eq_ignore_ascii_case(letter))
        .and_then(|(_, a)| *a)
}

/// One run's readings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
pub struct RunRow {
    /// `literal` or `soil`.
    pub condition: String,
    /// Rain seed of the packing (`None`: a packing given with `--from`).
    pub seed: Option<u64>,
    /// Load position, `A`–`D`.
    pub position: String,
    /// Plate centre, m.
    pub x_m: f64,
    /// How the recording ended: `complete`, `interrupted`, `failed: …`.
    pub run_status: String,
    /// Simulated loading time, s.
    pub duration_s: f64,
    /// Bonds broken during the run.
    pub bonds_broken: Option<u64>,
    /// The plate's peak resisting force, N.
    pub peak_plate_force_n: Option<f64>,

    /// The mechanism at the last frame: `face slip`, `plateau side`, `punching` or `none`.
    pub class: Option<String>,
    /// When the face slip formed (the first frame from which every later one reads one), s.
    pub formed_s: Option<f64>,
    /// The slip angle when it formed (plate edge to exit), degrees: the study's angle.
    pub angle_deg: Option<f64>,
    /// The angle of the line from the plate edge to where the surface crosses 1 d below the top, at formation, degrees.
    pub angle_1d_deg: Option<f64>,
    /// The same at 3 d, degrees.
    pub angle_3d_deg: Option<f64>,
    /// Where the walk left the slope at formation: `face` or `floor` (kept
    /// beside `exit_kind`, which refines it with the toe).
    pub exit_on: Option<String>,
    /// The slip angle at the last frame, degrees.
    pub final_angle_deg: Option<f64>,
    /// The exit point at formation, x, mm.
    pub exit_x_mm: Option<f64>,
    /// The exit point at formation, y, mm.
    pub exit_y_mm: Option<f64>,
    /// The exit's kind at formation: `face`, `toe` (within 2 d of the toe
    /// point) or `floor`.
    pub exit_kind: Option<String>,
    /// The exit's depth below the crest at formation, in the reading's grain
    /// diameters d (both at the grains' centres).
    pub exit_depth_d: Option<f64>,
    /// The plate's crest-side edge, where the chord starts, x, mm.
    pub plate_edge_x_mm: Option<f64>,
    /// The same, y (on the line through the top layer's centres), mm.
    pub plate_edge_y_mm: Option<f64>,
    /// The face's top, the crest corner, in the first frame, x, mm.
    #[serde(default)]
    pub crest_x_mm: Option<f64>,
    /// The same, y, mm.
    #[serde(default)]
    pub crest_y_mm: Option<f64>,
    /// The face's toe point in the first frame, x, mm.
    #[serde(default)]
    pub toe_x_mm: Option<f64>,
    /// The same, y, mm.
    #[serde(default)]
    pub toe_y_mm: Option<f64>,
    /// The least-squares line through the traced surface at formation, to the
    /// horizontal, degrees.
    pub fit_angle_deg: Option<f64>,
    /// The developed instant: the first frame at which the plate has pushed
    /// 10 mm, or the last frame when the run ends before, s.
    pub developed_s: Option<f64>,
    /// The plate's push at the developed instant, mm.
    pub developed_push_mm: Option<f64>,
    /// Whether the plate had pushed 10 mm by the developed instant (false: it
    /// is the run's last frame).
    pub developed_reached: Option<bool>,
    /// The mechanism at the developed instant.
    pub developed_class: Option<String>,
    /// The chord angle at the developed instant, degrees.
    pub developed_angle_deg: Option<f64>,
    /// The least-squares angle at the developed instant, degrees.
    pub developed_fit_angle_deg: Option<f64>,
    /// The exit's kind at the developed instant.
    pub developed_exit_kind: Option<String>,
    /// The exit's depth below the crest at the developed instant, d.
    pub developed_exit_depth_d: Option<f64>,

    /// The broken-bond line at the last frame (the second reading), degrees.
    pub bond_line_deg: Option<f64>,
    /// The first broken-bond line, degrees.
    pub bond_line_onset_deg: Option<f64>,

    /// Grains tagged for E in the first frame.
    pub e_grains: Option<usize>,
    /// Tagged grains that had left the slope by the end.
    pub e_left_at_end: Option<u32>,
    /// Frames in which no tagged grain was in the slope.
    pub e_frames_without_grains: Option<usize>,
    /// E's upward peak (tagged mean, moving average), s.
    pub e_up_s: Option<f64>,
    /// Its value, m/s.
    pub e_up_m_s: Option<f64>,
    /// E's downward peak, s.
    pub e_down_s: Option<f64>,
    /// Its value, m/s.
    pub e_down_m_s: Option<f64>,
    /// The moving average of E's peaks, s.
    pub e_smoothing_s: Option<f64>,
    /// Frames in which E's fixed disc held no grain (the old reading).
    pub e_disc_empty_frames: Option<usize>,

    /// H0 levels at 0.2 s, nodes `all` (docs/paper-study.md, Readings).
    pub h0_levels_all: Option<usize>,
    /// H0 levels at 0.2 s, nodes `loaded`.
    pub h0_levels_loaded: Option<usize>,
    /// H1 bars dying beyond ε = 1.5 at the first (pre-load) frame.
    pub h1_beyond_preload: Option<usize>,
    /// The same at the frame nearest the slip's formation.
    pub h1_beyond_at_formation: Option<usize>,
    /// H1 bars dying beyond ε = 1.5 at the analysed frame nearest the
    /// slip's formation (v2 rule 7b).
    #[serde(default)]
    pub h1_place_n: Option<usize>,
    /// Their birth edges' mean distance to the traced boundary, d.
    #[serde(default)]
    pub h1_place_mean_d: Option<f64>,
    /// The mean distance of as many random edges of the same network, d.
    #[serde(default)]
    pub h1_place_random_mean_d: Option<f64>,
    /// H1 bars dying beyond ε = 1.5 every 5 ms from the first frame (the
    /// frame nearest each grid time), for the v2 table's control at a
    /// matched time.
    #[serde(default)]
    pub h1_beyond_5ms: Vec<usize>,
    /// When the slope starts to fail (end of the warning's baseline), s.
    pub failure_onset_s: Option<f64>,
    /// Baseline frames of the early warning.
    pub baseline_frames: Option<usize>,
    /// The early warning's trigger, s.
    pub warning_s: Option<f64>,
    /// The indicators that fired first.
    pub warning_indicators: Vec<String>,
    /// Why the warning was not evaluated (e.g. "no baseline: …").
    pub warning_note: Option<String>,
    /// The warning's lead over the slip's formation, s (> 0: it came first).
    pub lead_s: Option<f64>,

    /// Stages that failed, with their errors.
    pub problems: Vec<String>,

    /// The commit the run was made with (`slope-sim --version`).
    #[serde(default)]
    pub commit: String,
    /// The time step taken, s.
    pub dt_s: Option<f64>,
    /// dt as a fraction of the critical step.
    pub dt_fraction: Option<f64>,
    /// The critical step: the smaller of the Rayleigh and bond limits, times local damping's factor, s.
    pub dt_critical_s: Option<f64>,
    /// The Rayleigh step of the run's scene, s.
    pub dt_rayleigh_s: Option<f64>,
    /// The bond graph's limit of the run's scene and restored bonds, s (`None` without bonds).
    pub dt_bond_s: Option<f64>,
}

impl RunRow {
    /// A complete soil run for tests: a face slip at `angle_deg`, else a punching.
    #[cfg(test)]
    pub(crate) fn test_run(
        seed: u64,
        position: &str,
        duration_s: f64,
        angle_deg: Option<f64>,
    ) -> RunRow {
        let mut r = RunRow::new("soil", Some(seed), position, 0.0, duration_s);
        r.run_status = "complete".into();
        let class = if angle_deg.is_some() {
            "face slip"
        } else {
            "punching"
        };
        r.class = Some(class.into());
        r.angle_deg = angle_deg;
        r
    }

    /// An empty row before any stage ran.
    pub fn new(
        condition: &str,
        seed: Option<u64>,
        position: &str,
        x_m: f64,
        duration_s: f64,
    ) -> RunRow {
        RunRow {
            condition: condition.into(),
            seed,
            position: position.into(),
            x_m,
            duration_s,
            run_status: "not run".into(),
            ..Default::default()
        }
    }

    /// The paper's angle at this position.
    pub fn paper_angle_deg(&self) -> Option<f64> {
        paper_angle(&self.position)
    }

    /// Whether the run recorded to its end and every stage ran.
    pub fn ok(&self) -> bool {
        self.run_status == "complete" && self.problems.is_empty()
    }

    /// Whether the last frame reads a face slip.
    pub fn face_slip(&self) -> bool {
        self.class.as_deref() == Some("face slip")
    }

    /// Fills the mechanism, bond-line, E and plate cells from `kinematics.json`.
    pub fn fill_kinematics(&mut self, j: &Value) {
        let m = &j["mechanism"];
        self.class = m["final"]["class"].as_str().map(String::from);
        self.final_angle_deg = m["final"]["angle_deg"].as_f64();
        self.formed_s = m["formed_at_s"].as_f64();
        let f = &m["at_formation"];
        self.angle_deg = f["angle_deg"].as_f64();
        self.angle_1d_deg = f["angle_shallow_deg"].as_f64();
        self.angle_3d_deg = f["angle_deep_deg"].as_f64();
        self.exit_on = f["exit_on"].as_str().map(String::from);
        self.exit_x_mm = f["exit"][0].as_f64().map(|x| x * 1e3);
        self.exit_y_mm = f["exit"][1].as_f64().map(|y| y * 1e3);
        self.exit_kind = f["exit_kind"].as_str().map(String::from);
        self.exit_depth_d = f["exit_depth_d"].as_f64();
        self.fit_angle_deg = f["fit_angle_deg"].as_f64();
        let face = &m["face"];
        let mm = |v: &Value| v.as_f64().map(|x| x * 1e3);
        (self.crest_x_mm, self.crest_y_mm) = (mm(&face["crest"][0]), mm(&face["crest"][1]));
        (self.toe_x_mm, self.toe_y_mm) = (mm(&face["toe"][0]), mm(&face["toe"][1]));
        // the edge is the same at every frame
        let edge = &m["final"]["edge"];
        self.plate_edge_x_mm = edge[0].as_f64().map(|x| x * 1e3);
        self.plate_edge_y_mm = edge[1].as_f64().map(|y| y * 1e3);
        let dv = &m["developed"];
        let dm = &dv["mechanism"];
        self.developed_s = dv["time_s"].as_f64();
        self.developed_push_mm = dv["push_m"].as_f64().map(|p| p * 1e3);
        self.developed_reached = dv["reached"].as_bool();
        self.developed_class = dm["class"].as_str().map(String::from);
        self.developed_angle_deg = dm["angle_deg"].as_f64();
        self.developed_fit_angle_deg = dm["fit_angle_deg"].as_f64();
        self.developed_exit_kind = dm["exit_kind"].as_str().map(String::from);
        self.developed_exit_depth_d = dm["exit_depth_d"].as_f64();
        let bl = &j["bond_line"];
        self.bond_line_deg = bl["final"]["angle_deg"].as_f64();
        self.bond_line_onset_deg = bl["onset"]["angle_deg"].as_f64();
        let e = &j["monitor"];
        let t = &e["tagged"];
        self.e_grains = t["grains"].as_u64().map(|v| v as usize);
        self.e_left_at_end = t["left_at_end"].as_u64().map(|v| v as u32);
        self.e_frames_without_grains = t["frames_without_grains"].as_u64().map(|v| v as usize);
        self.e_up_s = t["peaks"]["upward_peak"]["time_s"].as_f64();
        self.e_up_m_s = t["peaks"]["upward_peak"]["vy_m_s"].as_f64();
        self.e_down_s = t["peaks"]["downward_peak"]["time_s"].as_f64();
        self.e_down_m_s = t["peaks"]["downward_peak"]["vy_m_s"].as_f64();
        self.e_smoothing_s = e["smoothing_window_s"].as_f64();
        self.e_disc_empty_frames = e["disc"]["frames_without_particles"]
            .as_u64()
            .map(|v| v as usize);
        self.bonds_broken = j["bonds"]["broken"].as_u64();
        self.peak_plate_force_n = j["plate"]["peak_force_y_n"].as_f64();
    }

    /// The time-step limits the run took.
    pub fn fill_limits(&mut self, l: &crate::sim::timestep::TimeStepLimits) {
        self.dt_s = Some(l.dt);
        self.dt_fraction = Some(l.fraction());
        self.dt_critical_s = Some(l.critical);
        self.dt_rayleigh_s = Some(l.rayleigh);
        self.dt_bond_s = l.bond.is_finite().then_some(l.bond);
    }

    /// The lead of the warning over the slip's formation.
    pub fn update_lead(&mut self) {
        self.lead_s = match (self.formed_s, self.warning_s) {
            (Some(f), Some(w)) => Some(f - w),
            _ => None,
        };
    }
}

/// Every CSV column: its name and its cell (SI units, empty for "none"
/// or not known), in order.
type Column = (&'static str, fn(&RunRow) -> String);

fn field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt<T: std::fmt::Display>(v: &Option<T>) -> String {
    v.as_ref().map_or(String::new(), |x| x.to_string())
}

const COLUMNS: &[Column] = &[
    ("condition", |r| r.condition.clone()),
    ("seed", |r| opt(&r.seed)),
    ("position", |r| r.position.clone()),
    ("x_m", |r| r.x_m.to_string()),
    ("run_status", |r| r.run_status.clone()),
    ("duration_s", |r| r.duration_s.to_string()),
    ("bonds_broken", |r| opt(&r.bonds_broken)),
    ("peak_plate_force_n", |r| opt(&r.peak_plate_force_n)),
    ("class", |r| opt(&r.class)),
    ("formed_s", |r| opt(&r.formed_s)),
    ("angle_deg", |r| opt(&r.angle_deg)),
    ("angle_1d_deg", |r| opt(&r.angle_1d_deg)),
    ("angle_3d_deg", |r| opt(&r.angle_3d_deg)),
    ("exit_on", |r| opt(&r.exit_on)),
    ("final_angle_deg", |r| opt(&r.final_angle_deg)),
    ("exit_x_mm", |r| opt(&r.exit_x_mm)),
    ("exit_y_mm", |r| opt(&r.exit_y_mm)),
    ("exit_kind", |r| opt(&r.exit_kind)),
    ("exit_depth_d", |r| opt(&r.exit_depth_d)),
    ("plate_edge_x_mm", |r| opt(&r.plate_edge_x_mm)),
    ("plate_edge_y_mm", |r| opt(&r.plate_edge_y_mm)),
    ("crest_x_mm", |r| opt(&r.crest_x_mm)),
    ("crest_y_mm", |r| opt(&r.crest_y_mm)),
    ("toe_x_mm", |r| opt(&r.toe_x_mm)),
    ("toe_y_mm", |r| opt(&r.toe_y_mm)),
    ("fit_angle_deg", |r| opt(&r.fit_angle_deg)),
    ("developed_s", |r| opt(&r.developed_s)),
    ("developed_push_mm", |r| opt(&r.developed_push_mm)),
    ("developed_reached", |r| opt(&r.developed_reached)),
    ("developed_class", |r| opt(&r.developed_class)),
    ("developed_angle_deg", |r| opt(&r.developed_angle_deg)),
    ("developed_fit_angle_deg", |r| {
        opt(&r.developed_fit_angle_deg)
    }),
    ("developed_exit_kind", |r| opt(&r.developed_exit_kind)),
    ("developed_exit_depth_d", |r| opt(&r.developed_exit_depth_d)),
    ("paper_angle_deg", |r| opt(&r.paper_angle_deg())),
    ("bond_line_deg", |r| opt(&r.bond_line_deg)),
    ("bond_line_onset_deg", |r| opt(&r.bond_line_onset_deg)),
    ("e_grains", |r| opt(&r.e_grains)),
    ("e_left_at_end", |r| opt(&r.e_left_at_end)),
    ("e_frames_without_grains", |r| {
        opt(&r.e_frames_without_grains)
    }),
    ("e_up_s", |r| opt(&r.e_up_s)),
    ("e_up_m_s", |r| opt(&r.e_up_m_s)),
    ("e_down_s", |r| opt(&r.e_down_s)),
    ("e_down_m_s", |r| opt(&r.e_down_m_s)),
    ("e_smoothing_s", |r| opt(&r.e_smoothing_s)),
    ("e_disc_empty_frames", |r| opt(&r.e_disc_empty_frames)),
    ("h0_levels_all", |r| opt(&r.h0_levels_all)),
    ("h0_levels_loaded", |r| opt(&r.h0_levels_loaded)),
    ("h1_beyond_preload", |r| opt(&r.h1_beyond_preload)),
    ("h1_beyond_at_formation", |r| opt(&r.h1_beyond_at_formation)),
    ("h1_place_n", |r| opt(&r.h1_place_n)),
    ("h1_place_mean_d", |r| opt(&r.h1_place_mean_d)),
    ("h1_place_random_mean_d", |r| opt(&r.h1_place_random_mean_d)),
    ("failure_onset_s", |r| opt(&r.failure_onset_s)),
    ("baseline_frames", |r| opt(&r.baseline_frames)),
    ("warning_s", |r| opt(&r.warning_s)),
    ("warning_indicators", |r| r.warning_indicators.join(";")),
    ("warning_note", |r| opt(&r.warning_note)),
    ("lead_s", |r| opt(&r.lead_s)),
    ("problems", |r| r.problems.join("; ")),
    ("dt_s", |r| opt(&r.dt_s)),
    ("dt_fraction", |r| opt(&r.dt_fraction)),
    ("dt_critical_s", |r| opt(&r.dt_critical_s)),
    ("dt_rayleigh_s", |r| opt(&r.dt_rayleigh_s)),
    ("dt_bond_s", |r| opt(&r.dt_bond_s)),
    ("commit", |r| r.commit.clone()),
    ("h1_beyond_5ms", |r| {
        r.h1_beyond_5ms
            .iter()
            .map(|n| n.to_string())
            .collect::<Vec<_>>()
            .join(";")
    }),
];

/// The CSV header of [`to_csv`].
pub fn csv_header() -> String {
    COLUMNS
        .iter()
        .map(|(n, _)| *n)
        .collect::<Vec<_>>()
        .join(",")
}

/// The rows as CSV: SI units, empty cells for "none" or not known.
pub fn to_csv(rows: &[RunRow]) -> String {
    let mut s = csv_header();
    s.push('\n');
    for r in rows {
        let line: Vec<String> = COLUMNS.iter().map(|(_, cell)| field(&cell(r))).collect();
        let _ = writeln!(s, "{}", line.join(","));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn a_row_from_kinematics_and_its_csv() {
        let mut r = RunRow::new("soil", Some(3), "B", -0.0625, 0.3);
        r.fill_kinematics(&json!({
            "mechanism": {
                "face": {"crest": [-0.04, 0.0905], "toe": [0.02, 0.0], "d_m": 0.003},
                "final": {"class": "face slip", "angle_deg": 44.0, "edge": [-0.0575, 0.0905]},
                "formed_at_s": 0.12,
                "at_formation": {"angle_deg": 41.5, "angle_shallow_deg": 60.0, "angle_deep_deg": 50.0, "exit_on": "face",
                    "exit": [-0.026, 0.0625], "exit_kind": "face", "exit_depth_d": 9.25, "fit_angle_deg": 38.5},
                "developed": {"time_s": 0.2, "push_m": 0.01, "reached": true,
                    "mechanism": {"class": "face slip", "angle_deg": 43.0, "fit_angle_deg": 40.0, "exit_kind": "toe", "exit_depth_d": 29.5}}
            },
            "bond_line": {"final": {"angle_deg": 70.0}, "onset": {"no_slip_surface": true}},
            "monitor": {"smoothing_window_s": 0.005, "tagged": {"grains": 9, "left_at_end": 1, "frames_without_grains": 0,
                "peaks": {"upward_peak": {"time_s": 0.05, "vy_m_s": 0.01}, "downward_peak": {"time_s": 0.2, "vy_m_s": -0.03}}},
                "disc": {"frames_without_particles": 120}},
            "bonds": {"broken": 17},
            "plate": {"peak_force_y_n": 0.4}
        }));
        r.run_status = "complete".into();
        r.warning_s = Some(0.1);
        r.update_lead();
        assert!(r.face_slip() && r.ok());
        assert_eq!(
            (r.angle_deg, r.final_angle_deg, r.bond_line_onset_deg),
            (Some(41.5), Some(44.0), None)
        );
        assert!((r.lead_s.unwrap() - 0.02).abs() < 1e-12);
        assert_eq!(
            (r.exit_kind.as_deref(), r.exit_depth_d, r.fit_angle_deg),
            (Some("face"), Some(9.25), Some(38.5))
        );
        let mm = |v: Option<f64>| v.map(|x| (x * 1e6).round() / 1e6);
        assert_eq!(
            [
                r.exit_x_mm,
                r.exit_y_mm,
                r.plate_edge_x_mm,
                r.plate_edge_y_mm,
                r.crest_x_mm,
                r.crest_y_mm,
                r.toe_x_mm,
                r.toe_y_mm
            ]
            .map(mm),
            [
                Some(-26.0),
                Some(62.5),
                Some(-57.5),
                Some(90.5),
                Some(-40.0),
                Some(90.5),
                Some(20.0),
                Some(0.0)
            ]
        );
        assert_eq!(
            (
                r.developed_s,
                r.developed_reached,
                r.developed_class.as_deref(),
                r.developed_exit_kind.as_deref()
            ),
            (Some(0.2), Some(true), Some("face slip"), Some("toe"))
        );
        assert_eq!(
            (
                r.developed_angle_deg,
                r.developed_fit_angle_deg,
                r.developed_exit_depth_d
            ),
            (Some(43.0), Some(40.0), Some(29.5))
        );
        let csv = to_csv(&[r.clone()]);
        let line = csv.lines().nth(1).unwrap();
        assert_eq!(
            line.split(',').count(),
            csv_header().split(',').count(),
            "{line}"
        );
        assert!(line.starts_with("soil,3,B,-0.0625,complete,0.3,17,0.4,face slip,0.12,41.5,60,50,face,44,-26,62.5,face,9.25,-57.5,90.5,-40,90.5,20,0,38.5,0.2,10,true,face slip,43,40,toe,29.5,40,70,,9,1,0,"), "{line}");
        // a row survives row.json
        let back: RunRow = serde_json::from_str(&serde_json::to_string(&r).unwrap()).unwrap();
        assert_eq!(back, r);
    }
}

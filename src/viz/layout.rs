//! The viewer layout of a log (Foxglove / Lichtblick layout JSON): a
//! top-down orthographic 3D panel on the viewer topics with its camera fitted
//! to the log's own scene, and Plot panels of `/dem/stats`.
//!
//! The camera holds the [`SceneExtent`] of the log: every wall from its
//! leftmost to its rightmost point and from its lowest point up to the top
//! of what is in the box (the particles of the first frame and the plate over
//! its whole path). Walls rising above the contents are cut there: the paper's
//! side walls are 400 mm tall around a 92 mm slope. The view is centred on
//! the extent and adds [`MARGIN`] of it on each side along the axis that
//! fills the panel.
//!
//! An orthographic Foxglove camera shows `distance` m vertically and
//! `distance` × the panel's width / height horizontally, centred on
//! `targetOffset`. The fit assumes a panel [`PANEL_ASPECT`] wide per unit of
//! height; a wider panel shows more on the sides, a narrower one cuts them.
//! `tools/viewer-contract/contract.mjs` checks a layout against a log.

use crate::record::pb;
use serde_json::{json, Value};
use std::path::Path;

/// Width / height of the 3D panel the camera is fitted for. The layout gives
/// the panel 62 % of the window's width and its full height: 1.0 at about
/// 1600 × 1000 px of panels, and wider in a wider window.
pub const PANEL_ASPECT: f64 = 1.0;

/// Margin around the extent along the axis that fills the panel, as a
/// fraction of the extent's size on that axis, each side.
pub const MARGIN: f64 = 0.05;

/// The camera's numbers are rounded to 0.1 mm, i.e. to whole 1/10000 m
/// (readable layouts; the distance is rounded up, so the view still holds
/// the extent).
const STEPS_PER_M: f64 = 1e4;

/// Share of the 3D panel in the window's width, percent.
const PANEL_SPLIT_PERCENT: u32 = 62;

/// An axis-aligned box in the plane of the simulation, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneExtent {
    /// Left edge.
    pub x_min: f64,
    /// Right edge.
    pub x_max: f64,
    /// Bottom edge.
    pub y_min: f64,
    /// Top edge.
    pub y_max: f64,
}

/// A box that grows by points, ignoring non-finite ones.
#[derive(Debug, Clone, Copy)]
struct Bounds(Option<SceneExtent>);

impl Bounds {
    fn add(&mut self, x: f64, y: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        self.0 = Some(match self.0 {
            None => SceneExtent {
                x_min: x,
                x_max: x,
                y_min: y,
                y_max: y,
            },
            Some(e) => SceneExtent {
                x_min: e.x_min.min(x),
                x_max: e.x_max.max(x),
                y_min: e.y_min.min(y),
                y_max: e.y_max.max(y),
            },
        });
    }

    fn add_box(&mut self, x0: f64, x1: f64, y0: f64, y1: f64) {
        self.add(x0, y0);
        self.add(x1, y1);
    }
}

/// The plate's bottom-centre at time `t`: it moves at the scene's velocity
/// on [t_start, t_stop) and holds outside, from `at` (x, y) at time `t_at`.
fn plate_at(plate: &pb::Plate, at: (f64, f64), t_at: f64, t: f64) -> (f64, f64) {
    // max/min rather than clamp, which panics on a NaN bound.
    let moving = |t: f64| t.max(plate.t_start).min(plate.t_stop);
    let dt = moving(t) - moving(t_at);
    (at.0 + plate.velocity_x * dt, at.1 + plate.velocity_y * dt)
}

impl SceneExtent {
    /// The extent of a log from its scene and its first frame (`particles`,
    /// and `plate` for where the plate is then; without it, the scene's
    /// initial plate position at its start time).
    pub fn of(
        scene: &pb::Scene,
        particles: &pb::ParticleFrame,
        plate: Option<&pb::PlateFrame>,
    ) -> SceneExtent {
        let mut contents = Bounds(None);
        for (k, (&x, &y)) in particles.x.iter().zip(&particles.y).enumerate() {
            let r = scene.radius.get(k).copied().unwrap_or(0.0);
            let (x, y) = (x as f64, y as f64);
            contents.add_box(x - r, x + r, y - r, y + r);
        }
        if let Some(g) = &scene.plate {
            let (at, t_at) = match plate {
                Some(f) => ((f.x_center, f.y_bottom), f.time),
                None => ((g.x_center0, g.y_bottom0), scene.start_time),
            };
            // A straight path: its two ends bound every position between.
            for t in [t_at, scene.duration.max(t_at)] {
                let (x, y) = plate_at(g, at, t_at, t);
                contents.add_box(x - 0.5 * g.width, x + 0.5 * g.width, y, y + g.height);
            }
        }
        let mut all = contents;
        let top = contents.0.map(|c| c.y_max);
        for w in &scene.walls {
            for (x, y) in [(w.x0, w.y0), (w.x1, w.y1)] {
                all.add(x, top.map_or(y, |t| y.min(t)));
            }
        }
        all.0.unwrap_or(SceneExtent {
            x_min: -0.05,
            x_max: 0.05,
            y_min: -0.05,
            y_max: 0.05,
        })
    }
}

/// A top-down orthographic camera: the centre of the view and its height, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Centre of the view, x.
    pub x: f64,
    /// Centre of the view, y.
    pub y: f64,
    /// Height of the view (Foxglove's `distance` in orthographic mode).
    pub distance: f64,
}

fn round(v: f64) -> f64 {
    (v * STEPS_PER_M).round() / STEPS_PER_M + 0.0 // + 0.0: no "-0.0" in the layout
}

fn round_up(v: f64) -> f64 {
    // The small allowance keeps a value already on the grid there.
    (v * STEPS_PER_M - 1e-6).ceil() / STEPS_PER_M
}

impl Camera {
    /// The camera that holds `e` with [`MARGIN`] in a panel of [`PANEL_ASPECT`].
    pub fn fit(e: &SceneExtent) -> Camera {
        let (w, h) = (e.x_max - e.x_min, e.y_max - e.y_min);
        let size = w.max(h).max(1e-3);
        let pad = |s: f64| MARGIN * if s > 0.0 { s } else { size };
        let (x_lo, x_hi) = (e.x_min - pad(w), e.x_max + pad(w));
        let (y_lo, y_hi) = (e.y_min - pad(h), e.y_max + pad(h));
        let (x, y) = (round(0.5 * (x_lo + x_hi)), round(0.5 * (y_lo + y_hi)));
        // The rounded centre may sit off the middle by 0.05 mm: hold the far side.
        let wide = 2.0 * (x - x_lo).max(x_hi - x) / PANEL_ASPECT;
        let tall = 2.0 * (y - y_lo).max(y_hi - y);
        Camera {
            x,
            y,
            distance: round_up(wide.max(tall)),
        }
    }
}

/// A Plot panel of `/dem/stats` paths: (field path, label).
fn plot(title: &str, paths: &[(String, String)], show_line: bool) -> Value {
    let paths: Vec<Value> = paths
        .iter()
        .map(|(path, label)| {
            json!({
                "value": format!("/dem/stats.{path}"),
                "enabled": true,
                "timestampMethod": "receiveTime",
                "label": label,
                "showLine": show_line,
            })
        })
        .collect();
    json!({
        "title": title,
        "paths": paths,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": true,
        "isSynced": true,
        "xAxisVal": "timestamp",
    })
}

/// Panels stacked top to bottom in equal heights (Foxglove's binary split tree).
fn column(ids: &[&str]) -> Value {
    match ids {
        [] => Value::Null,
        [one] => json!(one),
        [first, rest @ ..] => json!({
            "first": first,
            "second": column(rest),
            "direction": "column",
            "splitPercentage": (100.0 / ids.len() as f64 * 10.0).round() / 10.0,
        }),
    }
}

/// The layout of a log of `scene` whose first frame is `particles` (and
/// `plate`): the 3D panel fitted to its [`SceneExtent`], and Plots of the
/// kinetic energy, the intact bonds and each monitor's mean y-velocity
/// (points, so that a frame with an empty disc is a gap) and count.
pub fn layout(
    scene: &pb::Scene,
    particles: &pb::ParticleFrame,
    plate: Option<&pb::PlateFrame>,
) -> Value {
    let cam = Camera::fit(&SceneExtent::of(scene, particles, plate));
    let mut topics = serde_json::Map::new();
    for t in ["/viz/particles", "/viz/force_chains", "/viz/broken_bonds"] {
        topics.insert(t.into(), json!({ "visible": true }));
    }
    if scene.plate.is_some() {
        topics.insert("/viz/plate".into(), json!({ "visible": true }));
    }
    let mut panels = serde_json::Map::new();
    panels.insert(
        "3D!slope".into(),
        json!({
            "cameraState": {
                "distance": cam.distance,
                "perspective": false,
                "phi": 0,
                "thetaOffset": 0,
                "target": [0, 0, 0],
                "targetOffset": [cam.x, cam.y, 0],
                "targetOrientation": [0, 0, 0, 1],
                "fovy": 45,
                "near": 0.001,
                "far": 100,
            },
            "followTf": super::FRAME_ID,
            "followMode": "follow-pose",
            "scene": {
                "backgroundColor": "#202020",
                "transforms": { "showLabel": false, "axisScale": 0.3 },
            },
            "topics": topics,
            "layers": {},
        }),
    );
    let one = |path: &str, label: &str| [(path.to_string(), label.to_string())];
    panels.insert(
        "Plot!energy".into(),
        plot(
            "Kinetic energy (J)",
            &one("kinetic_energy", "kinetic energy (J)"),
            true,
        ),
    );
    let mut plots = vec!["Plot!energy"];
    if scene.bonds.is_some() {
        panels.insert(
            "Plot!bonds".into(),
            plot("Intact bonds", &one("n_bonds_intact", "intact bonds"), true),
        );
        plots.push("Plot!bonds");
    }
    if !scene.monitors.is_empty() {
        let names: Vec<&str> = scene.monitors.iter().map(|m| m.name.as_str()).collect();
        // Logs of schema v1-v2 hold the monitors in parallel arrays, 0 for an empty disc.
        let legacy = (1..=2).contains(&scene.schema_version);
        let each = |field: &str, unit: &str| -> Vec<(String, String)> {
            names
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    let path = if legacy {
                        format!("monitor_{field}[{k}]")
                    } else {
                        format!("monitors[{k}].{field}")
                    };
                    (path, format!("{n} {field}{unit}"))
                })
                .collect()
        };
        let empty = if legacy {
            "0 where the disc is empty (older log)"
        } else {
            "a gap where the disc is empty"
        };
        panels.insert(
            "Plot!monitor".into(),
            plot(
                &format!(
                    "Monitoring point {}: mean y-velocity (m/s), {empty}",
                    names.join(", ")
                ),
                &each("vy", " (m/s)"),
                false,
            ),
        );
        panels.insert(
            "Plot!monitor_count".into(),
            plot(
                &format!("Monitoring point {}: grains in the disc", names.join(", ")),
                &each("count", ""),
                true,
            ),
        );
        plots.extend(["Plot!monitor", "Plot!monitor_count"]);
    }
    json!({
        "configById": panels,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 0.1 },
        "layout": {
            "first": "3D!slope",
            "second": column(&plots),
            "direction": "row",
            "splitPercentage": PANEL_SPLIT_PERCENT,
        },
    })
}

/// The layout as written to a file: pretty JSON and a final newline.
pub fn layout_text(
    scene: &pb::Scene,
    particles: &pb::ParticleFrame,
    plate: Option<&pb::PlateFrame>,
) -> String {
    let mut s = serde_json::to_string_pretty(&layout(scene, particles, plate))
        .unwrap_or_else(|_| String::from("{}"));
    s.push('\n');
    s
}

/// Checks, before a run or an export, that `path` can be written: its
/// directory exists and it is not a directory. The error names the path.
pub fn check_path(path: &Path) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if path.is_dir() {
        return Err(format!(
            "--layout-out {}: is a directory; give a file name, e.g. {}/slope-layout.json",
            path.display(),
            path.display()
        ));
    }
    if !dir.is_dir() {
        return Err(format!(
            "--layout-out {}: the directory {} does not exist; create it or write the layout elsewhere",
            path.display(),
            dir.display()
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROUND_M: f64 = 1.0 / STEPS_PER_M;

    fn wall(x0: f64, y0: f64, x1: f64, y1: f64) -> pb::Wall {
        pb::Wall {
            x0,
            y0,
            x1,
            y1,
            ..Default::default()
        }
    }

    /// A box 0.3 m wide with 0.4 m walls, two grains above the floor and a
    /// plate above them (binary fractions, so the f32 positions are exact).
    fn scene() -> (pb::Scene, pb::ParticleFrame) {
        let scene = pb::Scene {
            radius: vec![0.015625; 2],
            walls: vec![
                wall(-0.1, 0.0, 0.2, 0.0),
                wall(-0.1, 0.0, -0.1, 0.4),
                wall(0.2, 0.0, 0.2, 0.4),
            ],
            plate: Some(pb::Plate {
                width: 0.02,
                height: 0.01,
                x_center0: 0.0,
                y_bottom0: 0.05,
                velocity_y: -0.1,
                t_start: 0.0,
                t_stop: 0.2,
                ..Default::default()
            }),
            duration: 1.0,
            ..Default::default()
        };
        let p = pb::ParticleFrame {
            x: vec![0.0, 0.125],
            y: vec![0.03125, 0.03125],
            ..Default::default()
        };
        (scene, p)
    }

    #[test]
    fn the_extent_is_the_walls_cut_at_the_top_of_the_contents() {
        let (s, p) = scene();
        let e = SceneExtent::of(&s, &p, None);
        // The plate starts with its top at 0.06 and moves 0.02 down until t_stop.
        assert_eq!((e.x_min, e.x_max, e.y_min), (-0.1, 0.2, 0.0));
        assert!((e.y_max - 0.06).abs() < 1e-15, "{e:?}");
        // Where the first plate frame says the plate is wins over the scene's start.
        let f = pb::PlateFrame {
            y_bottom: 0.1,
            time: 0.5,
            ..Default::default()
        };
        let e = SceneExtent::of(&s, &p, Some(&f));
        assert!((e.y_max - 0.11).abs() < 1e-15, "held since t_stop: {e:?}");
        // A plate moving up: its path's end counts.
        let mut up = s.clone();
        up.plate.as_mut().unwrap().velocity_y = 0.5;
        let e = SceneExtent::of(&up, &p, None);
        assert!((e.y_max - 0.16).abs() < 1e-12, "{e:?}");
    }

    #[test]
    fn the_camera_holds_the_extent_with_the_margin_on_the_filling_axis() {
        let (s, p) = scene();
        let e = SceneExtent::of(&s, &p, None);
        let c = Camera::fit(&e);
        let half_w = 0.5 * c.distance * PANEL_ASPECT;
        let (left, right) = (e.x_min - (c.x - half_w), c.x + half_w - e.x_max);
        let (bottom, top) = (
            e.y_min - (c.y - 0.5 * c.distance),
            c.y + 0.5 * c.distance - e.y_max,
        );
        let w = e.x_max - e.x_min;
        for m in [left, right] {
            assert!(m >= 0.0 && m <= (MARGIN * w) + 2.0 * ROUND_M, "{c:?}: {m}");
        }
        assert!(
            (bottom - top).abs() < 2.0 * ROUND_M && bottom > 0.0,
            "centred: {c:?}"
        );
        // Tall scenes fill the height instead.
        let tall = SceneExtent {
            x_min: 0.0,
            x_max: 0.01,
            y_min: 0.0,
            y_max: 1.0,
        };
        let c = Camera::fit(&tall);
        assert!(
            (c.distance - 1.1).abs() < 2.0 * ROUND_M && (c.y - 0.5).abs() < ROUND_M,
            "{c:?}"
        );
        // The numbers are on the 0.1 mm grid.
        for v in [c.x, c.y, c.distance] {
            assert!(((v / ROUND_M).round() * ROUND_M - v).abs() < 1e-12, "{v}");
        }
    }

    #[test]
    fn panels_follow_the_scene() {
        let (mut s, p) = scene();
        let l = layout(&s, &p, None);
        assert!(l["configById"]["3D!slope"]["topics"]["/viz/plate"].is_object());
        assert!(
            l["configById"].get("Plot!monitor").is_none(),
            "no monitor, no plot"
        );
        assert_eq!(l["layout"]["second"], "Plot!energy");
        s.monitors = vec![pb::MonitorPoint {
            name: "E".into(),
            ..Default::default()
        }];
        s.plate = None;
        let l = layout(&s, &p, None);
        let m = &l["configById"]["Plot!monitor"]["paths"][0];
        assert_eq!(m["value"], "/dem/stats.monitors[0].vy");
        assert_eq!(m["showLine"], false, "points: an empty disc is a gap");
        assert!(l["configById"]["3D!slope"]["topics"]
            .get("/viz/plate")
            .is_none());
        s.schema_version = 2;
        let l = layout(&s, &p, None);
        let m = &l["configById"]["Plot!monitor_count"]["paths"][0];
        assert_eq!(
            m["value"], "/dem/stats.monitor_count[0]",
            "older logs: their arrays"
        );
        assert_eq!(l["layout"]["second"]["second"]["first"], "Plot!monitor");
        assert_eq!(
            l["layout"]["second"]["second"]["second"],
            "Plot!monitor_count"
        );
    }
}

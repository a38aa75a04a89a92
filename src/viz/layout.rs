//! The viewer layout of a log (Foxglove / Lichtblick layout JSON): a
//! top-down orthographic 3D panel on the viewer topics with its camera fitted
//! to the material, its frame axes hidden, and Plot panels of `/dem/stats`
//! and the tagged monitor, their legends above the plots.
//!
//! The camera holds the [`SceneExtent`] of the material: every particle (its
//! disc) and the plate, over the frames the view shows. `export-viz` knows
//! them: the frames of its window. A recording writes its layout at its first
//! frame, when only that frame is known: its particles, and the plate over
//! its whole planned path. The walls are left out: the paper's box runs
//! 370 mm along a 205 mm slope and its floor run-out held most of the view.
//! The view is centred on the extent and adds [`MARGIN`] of it on each side
//! along the axis that fills the panel.
//!
//! An orthographic Foxglove camera shows `distance` m vertically and
//! `distance` × the panel's width / height horizontally, centred on
//! `targetOffset`. The fit assumes a panel [`PANEL_ASPECT`] wide per unit of
//! height; a wider panel shows more on the sides, a narrower one cuts them.
//! `tools/viewer-contract/contract.mjs` checks a layout against a log.

use super::topic::VizTopic;
use crate::kinematics::pipeline::default_monitor;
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

/// The box of the material seen so far: particles and plate, grown frame by
/// frame, ignoring non-finite numbers.
#[derive(Debug, Clone, Copy, Default)]
pub struct Material(Option<SceneExtent>);

impl Material {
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

    /// Adds every particle of `p` as its disc (radii from the scene).
    pub fn add_particles(&mut self, p: &pb::ParticleFrame, radius: &[f64]) {
        for (k, (&x, &y)) in p.x.iter().zip(&p.y).enumerate() {
            let r = radius.get(k).copied().unwrap_or(0.0);
            let (x, y) = (x as f64, y as f64);
            self.add_box(x - r, x + r, y - r, y + r);
        }
    }

    /// Adds the plate `g` with its bottom face centred at `(x, y)`.
    pub fn add_plate(&mut self, g: &pb::Plate, x: f64, y: f64) {
        self.add_box(x - 0.5 * g.width, x + 0.5 * g.width, y, y + g.height);
    }

    /// The box, or a 0.1 m square at the origin when nothing was added.
    pub fn extent(&self) -> SceneExtent {
        self.0.unwrap_or(SceneExtent {
            x_min: -0.05,
            x_max: 0.05,
            y_min: -0.05,
            y_max: 0.05,
        })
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
    /// What a recording knows at its first frame: the particles of that
    /// frame, and the plate from where `plate` (the first frame's plate;
    /// without it, the scene's initial position at its start time) puts it
    /// over its path to the run's end.
    pub fn at_start(
        scene: &pb::Scene,
        particles: &pb::ParticleFrame,
        plate: Option<&pb::PlateFrame>,
    ) -> SceneExtent {
        let mut m = Material::default();
        m.add_particles(particles, &scene.radius);
        if let Some(g) = &scene.plate {
            let (at, t_at) = match plate {
                Some(f) => ((f.x_center, f.y_bottom), f.time),
                None => ((g.x_center0, g.y_bottom0), scene.start_time),
            };
            // A straight path: its two ends bound every position between.
            for t in [t_at, scene.duration.max(t_at)] {
                let (x, y) = plate_at(g, at, t_at, t);
                m.add_plate(g, x, y);
            }
        }
        m.extent()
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

/// A Plot panel of message paths (`/topic.field`, label), its legend above
/// the plot (a floating legend covers the curves).
fn plot(title: &str, paths: &[(String, String)], show_line: bool) -> Value {
    let paths: Vec<Value> = paths
        .iter()
        .map(|(path, label)| {
            json!({
                "value": path,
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
        "legendDisplay": "top",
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

/// The 3D panel's topics for a log of `scene`: the drawing, the monitor and
/// the slip reading where the scene has a monitor and a plate, and the H1
/// bars when `h1` (an export with an analysis).
pub fn scene_topics(scene: &pb::Scene, h1: bool) -> Vec<&'static str> {
    let mut t = vec!["/viz/particles", "/viz/force_chains", "/viz/broken_bonds"];
    if !scene.monitors.is_empty() {
        t.push("/viz/monitor");
    }
    if scene.plate.is_some() {
        t.push("/viz/slip");
    }
    if h1 {
        t.push("/viz/h1");
    }
    if scene.plate.is_some() {
        t.push("/viz/plate");
    }
    t
}

/// The layout of a log of `scene`: the 3D panel fitted to `extent` (the
/// material, [`SceneExtent`]) with its frame axes hidden and `/viz/h1` when
/// `h1`, and Plots of the kinetic energy, the intact bonds, and the
/// monitor: the tagged grains' mean y-velocity beside the fixed disc's
/// (points, so that an empty disc is a gap), and how many grains each holds.
pub fn layout(scene: &pb::Scene, extent: &SceneExtent, h1: bool) -> Value {
    let cam = Camera::fit(extent);
    let mut topics = serde_json::Map::new();
    for t in scene_topics(scene, h1) {
        topics.insert(t.into(), json!({ "visible": true }));
    }
    let hidden = json!({ "visible": false });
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
                "transforms": { "showLabel": false },
            },
            // no frame axes: at the world origin they covered the toe
            "transforms": {
                format!("frame:{}", super::FRAME_ID): hidden,
                format!("frame:{}", super::topic::CHILD_FRAME_ID): hidden,
            },
            "topics": topics,
            "layers": {},
        }),
    );
    let stats = |path: &str| format!("/dem/stats.{path}");
    let one = |path: &str, label: &str| [(stats(path), label.to_string())];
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
    if let Some(m) = default_monitor(&scene.monitors) {
        let k = scene
            .monitors
            .iter()
            .position(|x| x.name == m.name)
            .unwrap_or(0);
        // Logs of schema v1-v2 hold the monitors in parallel arrays, 0 for an empty disc.
        let legacy = (1..=2).contains(&scene.schema_version);
        let disc = |field: &str| {
            stats(&if legacy {
                format!("monitor_{field}[{k}]")
            } else {
                format!("monitors[{k}].{field}")
            })
        };
        let empty = if legacy {
            "0 where it is empty (older log)"
        } else {
            "a gap where it is empty"
        };
        let tagged = |field: &str| format!("{}.{field}", VizTopic::MonitorTagged.name());
        let n = &m.name;
        panels.insert(
            "Plot!monitor".into(),
            plot(
                &format!("{n}: mean y-velocity (m/s) of the tagged grains and of the fixed disc ({empty})"),
                &[
                    (tagged("vy_m_s"), format!("{n} tagged grains vy (m/s)")),
                    (disc("vy"), format!("{n} fixed disc vy (m/s)")),
                ],
                false,
            ),
        );
        panels.insert(
            "Plot!monitor_count".into(),
            plot(
                &format!("{n}: grains of the tagged set in the slope, and in the fixed disc"),
                &[
                    (
                        tagged("in_slope"),
                        format!("{n} tagged grains in the slope"),
                    ),
                    (disc("count"), format!("{n} fixed disc grains")),
                ],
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
pub fn layout_text(scene: &pb::Scene, extent: &SceneExtent, h1: bool) -> String {
    let mut s = serde_json::to_string_pretty(&layout(scene, extent, h1))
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
    fn the_extent_is_the_material_not_the_walls() {
        let (s, p) = scene();
        let e = SceneExtent::at_start(&s, &p, None);
        // The grains' discs; the plate starts with its top at 0.06 and moves
        // 0.02 down until t_stop; the 0.4 m walls are left out.
        assert_eq!((e.x_min, e.x_max, e.y_min), (-0.015625, 0.140625, 0.015625));
        assert!((e.y_max - 0.06).abs() < 1e-15, "{e:?}");
        // Where the first plate frame says the plate is wins over the scene's start.
        let f = pb::PlateFrame {
            y_bottom: 0.1,
            time: 0.5,
            ..Default::default()
        };
        let e = SceneExtent::at_start(&s, &p, Some(&f));
        assert!((e.y_max - 0.11).abs() < 1e-15, "held since t_stop: {e:?}");
        // A plate moving up: its path's end counts.
        let mut up = s.clone();
        up.plate.as_mut().unwrap().velocity_y = 0.5;
        let e = SceneExtent::at_start(&up, &p, None);
        assert!((e.y_max - 0.16).abs() < 1e-12, "{e:?}");
        // Over frames: every frame's grains count.
        let mut m = Material::default();
        m.add_particles(&p, &s.radius);
        let moved = pb::ParticleFrame {
            x: vec![0.25, 0.125],
            ..p.clone()
        };
        m.add_particles(&moved, &s.radius);
        assert_eq!(m.extent().x_max, 0.265625);
    }

    #[test]
    fn the_camera_holds_the_extent_with_the_margin_on_the_filling_axis() {
        let (s, p) = scene();
        let e = SceneExtent::at_start(&s, &p, None);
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
        let e = SceneExtent::at_start(&s, &p, None);
        let l = layout(&s, &e, false);
        let d3 = &l["configById"]["3D!slope"];
        assert!(d3["topics"]["/viz/plate"].is_object() && d3["topics"]["/viz/slip"].is_object());
        assert!(
            d3["topics"].get("/viz/h1").is_none()
                && layout(&s, &e, true)["configById"]["3D!slope"]["topics"]["/viz/h1"].is_object()
        );
        assert_eq!(d3["transforms"]["frame:world"]["visible"], false, "no axes");
        assert!(
            l["configById"].get("Plot!monitor").is_none(),
            "no monitor, no plot"
        );
        assert_eq!(l["configById"]["Plot!energy"]["legendDisplay"], "top");
        assert_eq!(l["layout"]["second"], "Plot!energy");
        s.monitors = vec![pb::MonitorPoint {
            name: "E".into(),
            ..Default::default()
        }];
        s.plate = None;
        let l = layout(&s, &e, false);
        let m = &l["configById"]["Plot!monitor"]["paths"];
        assert_eq!(m[0]["value"], "/viz/monitor_tagged.vy_m_s");
        assert_eq!(m[0]["label"], "E tagged grains vy (m/s)");
        assert_eq!(m[1]["value"], "/dem/stats.monitors[0].vy");
        assert_eq!(m[1]["showLine"], false, "points: an empty disc is a gap");
        let topics = &l["configById"]["3D!slope"]["topics"];
        assert!(topics.get("/viz/plate").is_none() && topics["/viz/monitor"].is_object());
        s.schema_version = 2;
        let l = layout(&s, &e, false);
        let m = &l["configById"]["Plot!monitor_count"]["paths"];
        assert_eq!(m[0]["value"], "/viz/monitor_tagged.in_slope");
        assert_eq!(
            m[1]["value"], "/dem/stats.monitor_count[0]",
            "older logs: their arrays"
        );
        assert_eq!(l["layout"]["second"]["second"]["first"], "Plot!monitor");
        assert_eq!(
            l["layout"]["second"]["second"]["second"],
            "Plot!monitor_count"
        );
    }
}

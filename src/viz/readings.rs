//! The study's readings as viewer entities: the slip surface the kinematics
//! reads (`/viz/slip`), the monitoring point's tagged grains (`/viz/monitor`,
//! and their mean on the plotted `/viz/monitor_tagged`), and the located H1
//! bars of an analysis (`/viz/h1`). Pure functions of their inputs, drawn at
//! the heights of [`Heights`].

use super::primitives::{entity, point, pose_at, rgb, Heights};
use super::topic::VizTopic;
use crate::analysis::figures::{H1_BIRTH_EDGE, H1_CYCLE, H1_DEATH_TRIANGLE};
use crate::analysis::places::PlacedBar;
use crate::kinematics::mechanism::{ExitOn, Mechanism, MechanismClass};
use crate::kinematics::tagged::{Tag, TaggedSample};
use crate::plot::Color as Rgb;
use crate::record::pb;
use foxglove::messages::line_primitive::Type as LineType;
use foxglove::messages::{
    Color, LinePrimitive, Point3, SceneEntity, SpherePrimitive, TextPrimitive, Timestamp, Vector3,
};

/// The slip surface's colour (the trace, its chord and the exit marker).
const SLIP: Rgb = Rgb(0xff, 0xff, 0xff);
/// The tagged grains' rings (white: the speed map has no white) and the
/// monitor's fixed disc.
const TAGGED: Rgb = Rgb(0xff, 0xff, 0xff);
const DISC: Rgb = Rgb(0xff, 0x6b, 0x00);

/// Segments of a drawn circle.
const CIRCLE_SEGMENTS: usize = 24;

fn line(kind: LineType, points: Vec<Point3>, thickness: f64, c: Rgb) -> LinePrimitive {
    LinePrimitive {
        r#type: kind as i32,
        pose: Some(pose_at(0.0, 0.0, 0.0)),
        thickness,
        scale_invariant: false,
        points,
        color: Some(rgb(c)),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

fn label(x: f64, y: f64, z: f64, text: String) -> TextPrimitive {
    TextPrimitive {
        pose: Some(pose_at(x, y, z)),
        billboard: true,
        font_size: 14.0,
        scale_invariant: true,
        color: Some(Color {
            r: 1.0,
            g: 1.0,
            b: 1.0,
            a: 1.0,
        }),
        text,
    }
}

/// The circle of radius `r` around `(x, y)` as LINE_LIST segments.
fn circle(x: f64, y: f64, r: f64, z: f64, out: &mut Vec<Point3>) {
    let at = |k: usize| {
        let a = std::f64::consts::TAU * k as f64 / CIRCLE_SEGMENTS as f64;
        point(x + r * a.cos(), y + r * a.sin(), z)
    };
    for k in 0..CIRCLE_SEGMENTS {
        out.push(at(k));
        out.push(at(k + 1));
    }
}

/// What the slip label says: the class, and for a face slip its angle and exit.
pub fn slip_text(m: &Mechanism) -> String {
    match (m.class, m.angle_deg) {
        (MechanismClass::FaceSlip, Some(a)) => {
            let exit = match m.exit_on {
                Some(ExitOn::Face) => ", exit on the face",
                Some(ExitOn::Floor) => ", exit on the floor",
                None => "",
            };
            format!("face slip {a:.1}°{exit}")
        }
        (c, _) => c.as_str().to_string(),
    }
}

/// `/viz/slip`: the traced surface (`lines[0]`, a LINE_STRIP of the
/// reading's trace, when it has one), the chord from the plate edge to the
/// exit (`lines[1]`), a marker at the exit, and the class and angle as a label.
pub fn slip(m: &Mechanism, d: f64, h: &Heights, ts: Timestamp) -> SceneEntity {
    let mut e = entity(VizTopic::Slip, ts);
    let z = h.slip();
    if m.trace.len() >= 2 {
        let pts = m.trace.iter().map(|p| point(p[0], p[1], z)).collect();
        e.lines.push(line(LineType::LineStrip, pts, 0.35 * d, SLIP));
    }
    if let Some(x) = m.exit {
        let chord = vec![point(m.edge[0], m.edge[1], z), point(x[0], x[1], z)];
        e.lines
            .push(line(LineType::LineStrip, chord, 0.12 * d, SLIP));
        e.spheres.push(SpherePrimitive {
            pose: Some(pose_at(x[0], x[1], z)),
            size: Some(Vector3 {
                x: 1.2 * d,
                y: 1.2 * d,
                z: 0.2 * d,
            }),
            color: Some(rgb(Rgb(0xff, 0x3b, 0x30))),
        });
    }
    // beside the exit, off the slope (the face falls away from the plate);
    // a billboard label is centred on its point
    let at = m.exit.unwrap_or(m.edge);
    let side = if at[0] >= m.edge[0] { 1.0 } else { -1.0 };
    e.texts.push(label(
        at[0] + side * 10.0 * d,
        at[1] - 2.0 * d,
        h.labels(),
        slip_text(m),
    ));
    e
}

/// `/viz/slip` without a reading (the first frame had no slope to read): a
/// label at `at` saying so.
pub fn no_slip(at: [f64; 2], h: &Heights, ts: Timestamp) -> SceneEntity {
    let mut e = entity(VizTopic::Slip, ts);
    e.texts.push(label(
        at[0],
        at[1],
        h.labels(),
        "no slip reading: the first frame holds no slope".into(),
    ));
    e
}

/// `/viz/monitor`: a ring around each tagged grain, the monitor's disc, and
/// the tagged mean as a label beside the disc.
pub fn monitor(
    tag: &Tag,
    s: &TaggedSample,
    p: &pb::ParticleFrame,
    radius: &[f64],
    h: &Heights,
    ts: Timestamp,
) -> SceneEntity {
    let mut e = entity(VizTopic::Monitor, ts);
    let z = h.monitor();
    let mut rings = Vec::new();
    let mut r_max: f64 = 0.0;
    for &id in &tag.ids {
        let k = id as usize;
        if let (Some(&x), Some(&y), Some(&r)) = (p.x.get(k), p.y.get(k), radius.get(k)) {
            circle(x as f64, y as f64, 1.1 * r, z, &mut rings);
            r_max = r_max.max(r);
        }
    }
    let [cx, cy, cr] = tag.disc;
    if !rings.is_empty() {
        e.lines
            .push(line(LineType::LineList, rings, 0.45 * r_max, TAGGED));
    }
    let mut disc = Vec::new();
    circle(cx, cy, cr, z, &mut disc);
    e.lines
        .push(line(LineType::LineList, disc, 0.3 * r_max.max(1e-4), DISC));
    let vy = s.vy.map_or("no tagged grain in the slope".into(), |v| {
        format!("vy {:.1} mm/s", v * 1e3)
    });
    // above and beside the disc, clear of the grains it rings
    e.texts.push(label(
        cx + cr + 24.0 * r_max,
        cy + cr + 6.0 * r_max,
        h.labels(),
        format!(
            "{} tagged: {vy}, {}/{} in the slope",
            tag.name,
            s.in_slope,
            tag.ids.len()
        ),
    ));
    e
}

/// `/viz/monitor_tagged`: the tagged mean as JSON (`vy_m_s` absent when no
/// tagged grain is in the slope, a gap in a plot, never a zero).
pub fn tagged_json(tag: &Tag, s: &TaggedSample) -> Vec<u8> {
    let mut j = serde_json::json!({
        "monitor": tag.name,
        "in_slope": s.in_slope,
        "left": s.left,
        "grains": tag.ids.len(),
    });
    if let Some(v) = s.vy.filter(|v| v.is_finite()) {
        j["vy_m_s"] = v.into();
    }
    j.to_string().into_bytes()
}

/// `/viz/h1`: for each bar, in order, three lines: its cycle (a LINE_LOOP
/// through the particles' centres), its birth edge (a LINE_STRIP) and its
/// death triangle (a LINE_LOOP, empty for a bar that never dies), at the
/// positions of frame `p`. Bars with a particle id outside the frame are
/// left out (the caller checks the analysis belongs to the log).
pub fn h1(
    bars: &[&PlacedBar],
    p: &pb::ParticleFrame,
    d: f64,
    h: &Heights,
    ts: Timestamp,
) -> SceneEntity {
    let mut e = entity(VizTopic::H1, ts);
    let z = h.h1();
    let at = |k: u32| -> Option<Point3> {
        let k = k as usize;
        Some(point(*p.x.get(k)? as f64, *p.y.get(k)? as f64, z))
    };
    let all = |ids: &[u32]| -> Option<Vec<Point3>> { ids.iter().map(|&k| at(k)).collect() };
    for b in bars {
        let b = &b.bar;
        let (Some(cycle), Some(birth)) = (all(&b.cycle), all(&b.birth_edge)) else {
            continue;
        };
        let triangle = match &b.death_triangle {
            Some(t) => match all(t) {
                Some(pts) => pts,
                None => continue,
            },
            None => Vec::new(),
        };
        e.lines
            .push(line(LineType::LineLoop, cycle, 0.15 * d, H1_CYCLE));
        e.lines
            .push(line(LineType::LineStrip, birth, 0.35 * d, H1_BIRTH_EDGE));
        e.lines.push(line(
            LineType::LineLoop,
            triangle,
            0.12 * d,
            H1_DEATH_TRIANGLE,
        ));
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topo::LocatedBar;
    use crate::viz::primitives::timestamp;

    /// A face slip and a field at rest, read as `kinematics` reads them
    /// (the synthetic slope of `kinematics::formation`'s test).
    fn readings() -> (Mechanism, Mechanism) {
        use crate::kinematics::mechanism::{detect, MechanismOptions};
        use crate::kinematics::synthetic_field::{
            field, small_slope, small_slope_plate, FieldKind,
        };
        let reference = small_slope();
        let plate = small_slope_plate();
        let kind = FieldKind::Block { angle_deg: 45.0 };
        let slide = field(&reference, kind, plate, 0.0, 1).current;
        let o = MechanismOptions::default();
        (
            detect(&reference, &slide, plate.window(&reference), &o),
            detect(&reference, &reference.pos, plate.window(&reference), &o),
        )
    }

    #[test]
    fn the_slip_entity_holds_the_trace_first_and_says_the_reading() {
        let (m, rest) = readings();
        assert_eq!(m.class, MechanismClass::FaceSlip);
        assert!(m.trace.len() >= 2);
        let h = Heights::new(0.0015);
        let e = slip(&m, 0.003, &h, timestamp(1).unwrap());
        let xy: Vec<[f64; 2]> = e.lines[0].points.iter().map(|p| [p.x, p.y]).collect();
        assert_eq!(xy, m.trace);
        assert_eq!(e.lines[0].r#type, LineType::LineStrip as i32);
        assert!(
            e.texts[0].text.starts_with("face slip "),
            "{}",
            e.texts[0].text
        );
        assert!(e.texts[0]
            .text
            .contains(&format!("{:.1}°", m.angle_deg.unwrap())));
        assert!(e
            .lines
            .iter()
            .all(|l| l.points.iter().all(|p| p.z < h.plate_bottom())));
        assert_eq!(rest.class, MechanismClass::None);
        let e = slip(&rest, 0.003, &h, timestamp(1).unwrap());
        assert!(e.lines.is_empty() && e.texts[0].text == "none");
    }

    #[test]
    fn h1_lines_come_three_per_bar_at_the_particles() {
        let p = pb::ParticleFrame {
            x: vec![0.0, 0.003, 0.003, 0.0],
            y: vec![0.0, 0.0, 0.003, 0.003],
            ..Default::default()
        };
        let bar = |death: Option<f64>, cycle: Vec<u32>| PlacedBar {
            bar: LocatedBar {
                birth: 1.0,
                death,
                birth_edge: [0, 3],
                death_triangle: death.map(|_| [0, 1, 3]),
                death_edge: death.map(|_| [1, 3]),
                cycle,
            },
            birth_midpoint_mm: [0.0, 1.5],
        };
        let (a, b, far) = (
            bar(Some(1.4), vec![0, 1, 2, 3]),
            bar(None, vec![0, 1, 2, 3]),
            bar(None, vec![0, 9, 3]),
        );
        let e = h1(
            &[&a, &b, &far],
            &p,
            0.003,
            &Heights::new(0.0015),
            timestamp(1).unwrap(),
        );
        assert_eq!(
            e.lines.len(),
            6,
            "the bar reaching past the frame is left out"
        );
        assert_eq!(e.lines[0].r#type, LineType::LineLoop as i32);
        assert_eq!(e.lines[0].points.len(), 4);
        assert_eq!(e.lines[1].points[1].y, 0.003f32 as f64);
        assert_eq!(e.lines[2].points.len(), 3);
        assert!(e.lines[5].points.is_empty(), "no death triangle");
    }

    #[test]
    fn the_tagged_mean_is_absent_not_zero_without_grains() {
        let tag = Tag {
            name: "E".into(),
            ids: vec![1, 2],
            disc: [0.0, 0.0, 0.005],
        };
        let s = TaggedSample {
            time: 0.0,
            vy: None,
            in_slope: 0,
            left: 2,
        };
        let j: serde_json::Value = serde_json::from_slice(&tagged_json(&tag, &s)).unwrap();
        assert!(j.get("vy_m_s").is_none() && j["left"] == 2);
        let s = TaggedSample {
            vy: Some(-0.0125),
            in_slope: 2,
            left: 0,
            ..s
        };
        let j: serde_json::Value = serde_json::from_slice(&tagged_json(&tag, &s)).unwrap();
        assert_eq!(j["vy_m_s"], -0.0125);
    }
}

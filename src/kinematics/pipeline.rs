//! The kinematics of one log, written to a directory: figures, CSVs and
//! `kinematics.json` (see the module doc of [`super`]). Library callers (the
//! study, the accuracy study) and `slope-topo kinematics` both come here with
//! a [`KinematicsOptions`].

use super::figures;
use super::formation::{read_series, MechanismSeries, DEVELOPED_PUSH_M};
use super::mechanism::{MechanismOptions, PlateWindow};
use super::plate::{peak_force, PlateSample};
use super::reference::Reference;
use super::series::{collect, Series};
use super::slip::{detect, formation_time, onset, Slip, SlipInput, SlipOptions, SlipSurface};
use super::tagged::MIN_TAGGED;
use super::velocity::{peaks, smooth, Peaks};
use super::KinematicsError;
use crate::files::OutFile;
use crate::record::{pb, Topic};
use crate::replay::{Log, Window};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What the kinematics of a log computes and where it writes.
#[derive(Debug, Clone)]
pub struct KinematicsOptions {
    /// The log (.mcap).
    pub log: PathBuf,
    /// Times of the velocity and speed figures, s (nearest frame; empty: 4
    /// evenly spaced over the log).
    pub times: Vec<f64>,
    /// Output directory (created).
    pub out: PathBuf,
    /// Monitoring point of the scene (`None`: E, else the first one).
    pub monitor: Option<String>,
    /// Moving-average window of the monitor's y-velocity and its peaks, s
    /// (`None`: the raw frames).
    pub smooth: Option<f64>,
    /// The mechanism reading's thresholds.
    pub mechanism: MechanismOptions,
    /// Progress bar on stderr.
    pub progress: bool,
}

impl KinematicsOptions {
    /// The defaults for `log` into `out`.
    pub fn new(log: impl Into<PathBuf>, out: impl Into<PathBuf>) -> Self {
        KinematicsOptions {
            log: log.into(),
            times: vec![],
            out: out.into(),
            monitor: None,
            smooth: None,
            mechanism: MechanismOptions::default(),
            progress: false,
        }
    }
}

/// What [`run`] wrote and found, for callers and tests.
#[derive(Debug, Clone)]
pub struct Report {
    /// The content of `kinematics.json`.
    pub json: Value,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
}

/// The monitoring point read when none is named: `E`, else the first.
pub fn default_monitor(monitors: &[pb::MonitorPoint]) -> Option<&pb::MonitorPoint> {
    monitors.iter().find(|m| m.name == "E").or(monitors.first())
}

/// Picks the monitoring point: `name` if given, else `E`, else the first.
pub fn find_monitor<'a>(
    log: &'a Log,
    name: Option<&str>,
) -> Result<Option<&'a pb::MonitorPoint>, KinematicsError> {
    let ms = &log.scene().monitors;
    match name {
        Some(n) => ms.iter().find(|m| m.name == n).map(Some).ok_or_else(|| {
            KinematicsError::UnknownMonitor {
                path: log.path().display().to_string(),
                name: n.to_string(),
                available: if ms.is_empty() {
                    "none".into()
                } else {
                    ms.iter()
                        .map(|m| m.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                },
            }
        }),
        None => Ok(default_monitor(ms)),
    }
}

/// A requested figure time resolved to a frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chosen {
    /// The requested time, s.
    pub requested: f64,
    /// Index of the nearest particle frame.
    pub frame: usize,
    /// Its time, s.
    pub time: f64,
}

/// Resolves `times` (default: 4 evenly spaced after the first frame) to the
/// nearest frames; times more than half a frame interval outside the
/// frames' range are returned as skipped.
pub fn choose_times(frame_times: &[f64], times: &[f64]) -> (Vec<Chosen>, Vec<f64>) {
    let (Some(&t0), Some(&t1)) = (frame_times.first(), frame_times.last()) else {
        return (vec![], times.to_vec());
    };
    let wanted: Vec<f64> = if times.is_empty() {
        (1..=4).map(|k| t0 + (t1 - t0) * k as f64 / 4.0).collect()
    } else {
        times.to_vec()
    };
    let half = if frame_times.len() > 1 {
        0.5 * (t1 - t0) / (frame_times.len() - 1) as f64
    } else {
        1e-9
    };
    let (mut chosen, mut skipped) = (Vec::new(), Vec::new());
    for t in wanted {
        if t < t0 - half || t > t1 + half {
            skipped.push(t);
            continue;
        }
        let i = frame_times.partition_point(|&x| x < t);
        let frame = match (i.checked_sub(1), frame_times.get(i)) {
            (Some(a), Some(&b)) if t - frame_times[a] <= b - t => a,
            (Some(a), None) => a,
            _ => i,
        };
        chosen.push(Chosen {
            requested: t,
            frame,
            time: frame_times[frame],
        });
    }
    (chosen, skipped)
}

/// The output directory and the files written to it, in order.
struct OutDir<'a> {
    dir: &'a Path,
    files: Vec<String>,
}

impl OutDir<'_> {
    /// Writes `text` to `name` in the directory.
    fn write(&mut self, name: &str, text: &str) -> Result<(), KinematicsError> {
        let mut f = OutFile::create(self.dir.join(name))?;
        f.put(text.as_bytes())?;
        f.finish()?;
        self.files.push(name.to_string());
        Ok(())
    }
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:e}"))
}

fn tag(t: f64) -> String {
    format!("{t:.3}s")
}

fn peak_json(p: Option<super::velocity::Peak>) -> Value {
    p.map_or(
        Value::Null,
        |p| json!({"time_s": p.time_s, "vy_m_s": p.value}),
    )
}

fn peaks_json(pk: &Peaks) -> Value {
    json!({"upward_peak": peak_json(pk.upward), "downward_peak": peak_json(pk.downward)})
}

/// The plate over the window from the first frame to `t`: its footprint at
/// the start and how far it has moved down since (`plate`: its samples, the
/// first frame's first; the one nearest `t` is read).
pub fn plate_window(scene: &pb::Scene, plate: &[PlateSample], t: f64) -> Option<PlateWindow> {
    let pl = scene.plate.as_ref()?;
    let at = |t: f64| plate_near(plate, t).map(|p| p.displacement);
    let first = plate.first().map(|p| p.time).unwrap_or(0.0);
    let push = match (at(first), at(t)) {
        (Some(a), Some(b)) => (b - a).max(0.0),
        _ => 0.0,
    };
    let x0 = plate.first().map_or(pl.x_center0, |p| p.x_center);
    Some(PlateWindow {
        x_min: x0 - pl.width / 2.0,
        x_max: x0 + pl.width / 2.0,
        displacement: push,
    })
}

/// The field of the particle frame at `time` (s), read again from the log.
fn field_at(log: &Log, time: f64) -> Option<super::velocity::Field> {
    let ns = crate::record::time_to_ns(time)?;
    let f = log
        .frames(Window {
            start_ns: ns,
            end_ns: ns + 1,
        })
        .ok()?
        .next()?
        .ok()?;
    Some(super::velocity::Field::from_frame(
        &f.particles,
        &log.scene().radius,
    ))
}

/// The mechanism at every frame, its formation, and its figures.
fn mechanism(
    log: &Log,
    s: &Series,
    scene: &pb::Scene,
    o: &MechanismOptions,
    extent: figures::Extent,
    out: &mut OutDir,
) -> Result<Value, KinematicsError> {
    let Some(reference) = s
        .positions
        .first()
        .and_then(|first| Reference::new(first, &scene.radius))
    else {
        return Ok(json!({"reason": "the log has no particle frames"}));
    };
    let Some(window0) = plate_window(scene, &s.plate, 0.0) else {
        return Ok(
            json!({"reason": "the scene has no plate: the mechanism is read relative to the plate's push"}),
        );
    };
    let frames = frame_list(s);
    let plate_at = |t: f64| plate_window(scene, &s.plate, t).unwrap_or(window0);
    let ms: MechanismSeries = read_series(&reference, &frames, &plate_at, o);
    let mut figure =
        |name: &str, k: usize, m: &super::mechanism::Mechanism, field: &super::velocity::Field| {
            let t = s.times[k];
            let svg = figures::mechanism_svg(
                field,
                &figures::Displacement {
                    reference: &reference,
                    current: &s.positions[k],
                    push_m: plate_at(t).displacement,
                },
                m,
                scene,
                plate_near(&s.plate, t).as_ref(),
                extent,
            );
            out.write(name, &svg)
        };
    if let (Some(m), Some(field)) = (&ms.last, &s.last) {
        figure("mechanism_final.svg", s.times.len() - 1, m, field)?;
    }
    if let Some(f) = &ms.formed {
        if let Some(field) = field_at(log, f.time_s) {
            figure("mechanism_formation.svg", f.frame, &f.mechanism, &field)?;
        }
    }
    if let Some(dv) = &ms.developed {
        if let Some(field) = field_at(log, dv.time_s) {
            figure("mechanism_developed.svg", dv.frame, &dv.mechanism, &field)?;
        }
    }
    let counts: serde_json::Map<String, Value> = super::mechanism::MechanismClass::ALL
        .iter()
        .map(|c| {
            (
                c.as_str().to_string(),
                json!(ms.classes.iter().filter(|x| *x == c).count()),
            )
        })
        .collect();
    Ok(json!({
        "final": ms.last,
        "formed_at_s": ms.formed.as_ref().map(|f| f.time_s),
        "at_formation": ms.formed.as_ref().map(|f| &f.mechanism),
        "developed": ms.developed,
        "developed_push_m": DEVELOPED_PUSH_M,
        // The face the exits are read against, first frame (m).
        "face": {"crest": reference.profile.crest, "toe": reference.profile.toe, "d_m": reference.profile.d},
        "frames_by_class": counts,
        "rule": "src/kinematics/mechanism.rs (docs/paper-study.md, Readings)",
    }))
}

/// Runs the kinematics of `o.log` into `o.out`: the frames, the mechanism
/// (the primary reading), the bond line (the second), the figures at the
/// chosen times, the monitor, the plate and the broken bonds, then
/// `kinematics.json`.
pub fn run(o: &KinematicsOptions) -> Result<Report, KinematicsError> {
    let log = Log::open(&o.log)?;
    // fails early, naming the recorded topics, when there are no particle frames
    drop(log.frames(Window::ALL)?);
    let monitor = find_monitor(&log, o.monitor.as_deref())?;
    let times = FigureTimes::of(&log, &o.times)?;
    std::fs::create_dir_all(&o.out).map_err(|e| crate::files::FileError::new(&o.out, e))?;
    let s = read(&log, monitor, &times, o.progress)?;
    let scene = log.scene();
    let mut out = OutDir {
        dir: o.out.as_path(),
        files: Vec::new(),
    };
    let e = {
        let first: Vec<&[[f64; 2]]> = s.positions.first().map(Vec::as_slice).into_iter().collect();
        figures::extent(&first, scene)
    };
    let mechanism_json = mechanism(&log, &s, scene, &o.mechanism, e, &mut out)?;
    let line = bond_line(&s, scene);
    let used = snapshots(&times.chosen, &s, scene, e, &mut out)?;
    let monitor_json = match monitor {
        Some(m) => monitor_reading(m, &s, o.smooth, &mut out)?,
        None => Value::Null,
    };
    let plate_json = plate(&s, &mut out)?;
    let bonds_json = bonds(&s, scene, &line, times.range, e, &mut out)?;
    let (t0, t1) = times.range;
    let json = json!({
        "log": o.log.display().to_string(),
        "frames": s.times.len(),
        "time_range_s": [t0, t1],
        "times": {"used": used, "skipped_s": times.skipped},
        "mechanism": mechanism_json,
        "monitor": monitor_json,
        "plate": plate_json,
        "bonds": bonds_json,
        "bond_line": line.json(t1),
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
    out.write("kinematics.json", &text)?;
    Ok(Report {
        json,
        files: out.files,
    })
}

/// The log's frame times and the frames the velocity figures show.
struct FigureTimes {
    /// Particle frame times, s.
    frames: Vec<f64>,
    /// The requested times resolved to frames.
    chosen: Vec<Chosen>,
    /// Requested times outside the frames, s.
    skipped: Vec<f64>,
    /// First and last frame times, s.
    range: (f64, f64),
}

impl FigureTimes {
    /// The frames nearest `requested` (a warning for each one outside the log).
    fn of(log: &Log, requested: &[f64]) -> Result<FigureTimes, KinematicsError> {
        let frames: Vec<f64> = log
            .frame_times(Topic::Particles)?
            .into_iter()
            .map(crate::record::ns_to_time)
            .collect();
        let (chosen, skipped) = choose_times(&frames, requested);
        let range = (
            frames.first().copied().unwrap_or(0.0),
            frames.last().copied().unwrap_or(0.0),
        );
        for t in &skipped {
            eprintln!(
                "warning: t = {t} s is outside the log's frames [{} s, {} s]; skipped",
                range.0, range.1
            );
        }
        Ok(FigureTimes {
            frames,
            chosen,
            skipped,
            range,
        })
    }
}

/// Every frame of the log read once into a [`Series`], with a progress bar.
fn read(
    log: &Log,
    monitor: Option<&pb::MonitorPoint>,
    times: &FigureTimes,
    progress: bool,
) -> Result<Series, KinematicsError> {
    let bar = progress.then(|| {
        crate::progress::bar(
            true,
            times.frames.len() as u64,
            "reading frames {bar:30} {pos}/{len} ETA {eta}",
        )
    });
    let frames: Vec<usize> = times.chosen.iter().map(|c| c.frame).collect();
    let s = collect(log, monitor, &frames, |k, _| {
        if let Some(b) = &bar {
            if k % 10 == 0 {
                b.set_position(k);
            }
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(s)
}

/// The particle frames as `(time, centres)`.
fn frame_list(s: &Series) -> Vec<(f64, &[[f64; 2]])> {
    s.times
        .iter()
        .zip(&s.positions)
        .map(|(t, p)| (*t, p.as_slice()))
        .collect()
}

/// The plate sample nearest `t`.
fn plate_near(plate: &[PlateSample], t: f64) -> Option<PlateSample> {
    plate
        .iter()
        .min_by(|x, y| (x.time - t).abs().total_cmp(&(y.time - t).abs()))
        .copied()
}

/// The second reading: the broken-bond line at the last frame and when it
/// formed, and the first frame that reads a line.
struct BondLine {
    last: Slip,
    onset: Option<SlipSurface>,
}

impl BondLine {
    /// Its part of `kinematics.json` (`t1`: the last frame's time, s).
    fn json(&self, t1: f64) -> Value {
        let last = match &self.last {
            Slip::Surface(sf) => serde_json::to_value(sf).unwrap_or(Value::Null),
            Slip::None { reason } => json!({"no_slip_surface": true, "reason": reason}),
        };
        json!({
            "final": last,
            "evaluated_at_s": t1,
            "onset": self.onset.as_ref().map_or_else(
                || json!({"no_slip_surface": true, "reason": "no frame of the log has a bond line"}),
                |sf| serde_json::to_value(sf).unwrap_or(Value::Null),
            ),
            "rule": "src/kinematics/slip.rs: a line through broken bonds and separated pairs (a second reading)",
        })
    }
}

fn bond_line(s: &Series, scene: &pb::Scene) -> BondLine {
    let opts = SlipOptions::default();
    let footprint = scene
        .plate
        .as_ref()
        .map(|p| (p.x_center0 - p.width / 2.0, p.x_center0 + p.width / 2.0));
    let fr = frame_list(s);
    let last = match (s.positions.first(), s.positions.last()) {
        (Some(first), Some(last)) => {
            let inp = SlipInput {
                reference: first,
                current: last,
                radius: &scene.radius,
                bonds: &s.bonds,
                footprint,
            };
            let mut slip = detect(&inp, &opts);
            if let Slip::Surface(sf) = &mut slip {
                sf.formed_at_s = formation_time(sf, &inp, &fr, &opts);
            }
            slip
        }
        _ => Slip::None {
            reason: "the log has no particle frames".into(),
        },
    };
    let onset = s.positions.first().and_then(|first| {
        let mut bonds = s.bonds.clone();
        bonds.sort_by(|x, y| x.time.total_cmp(&y.time));
        let inp = SlipInput {
            reference: first,
            current: first,
            radius: &scene.radius,
            bonds: &bonds,
            footprint,
        };
        onset(&inp, &fr, fr.len().div_ceil(100), &opts)
    });
    BondLine { last, onset }
}

/// The velocity and speed figures at the chosen frames; their entries of
/// `times.used`.
fn snapshots(
    chosen: &[Chosen],
    s: &Series,
    scene: &pb::Scene,
    e: figures::Extent,
    out: &mut OutDir,
) -> Result<Vec<Value>, KinematicsError> {
    let mut used = Vec::new();
    for (c, f) in chosen.iter().zip(&s.snapshots) {
        let pl = plate_near(&s.plate, f.time);
        let (v, sp) = (
            format!("velocity_{}.svg", tag(f.time)),
            format!("speed_{}.svg", tag(f.time)),
        );
        out.write(&v, &figures::velocity_svg(f, scene, pl.as_ref(), e))?;
        out.write(&sp, &figures::speed_svg(f, scene, pl.as_ref(), e))?;
        used.push(json!({"requested_s": c.requested, "frame_s": c.time, "max_speed_m_s": f.max_speed(), "figures": [v, sp]}));
    }
    Ok(used)
}

/// The monitor: the tagged grains (the reading), and the fixed disc beside
/// it; `monitor_<name>.csv` and `.svg`.
fn monitor_reading(
    m: &pb::MonitorPoint,
    s: &Series,
    smooth_s: Option<f64>,
    out: &mut OutDir,
) -> Result<Value, KinematicsError> {
    let tagged: Vec<(f64, f64)> = s
        .tagged
        .iter()
        .map(|x| (x.time, x.vy.unwrap_or(f64::NAN)))
        .collect();
    let disc: Vec<(f64, f64)> = s
        .monitor
        .iter()
        .map(|x| (x.time, x.vy.unwrap_or(f64::NAN)))
        .collect();
    let window = smooth_s.filter(|w| *w > 0.0);
    let sm = window.map(|w| (smooth(&tagged, w), w));
    let pk = sm.as_ref().map_or_else(
        || peaks(tagged.iter().copied()),
        |(v, _)| peaks(v.iter().copied()),
    );
    let pk_disc = match window {
        Some(w) => peaks(smooth(&disc, w)),
        None => peaks(disc.iter().copied()),
    };
    let mut csv = String::from(
        "time_s,tagged_vy_m_s,tagged_in_slope,tagged_left,tagged_vy_smoothed_m_s,disc_vy_m_s,disc_count,disc_vx_m_s,stats_vy_m_s\n",
    );
    for (k, (t, x)) in s.tagged.iter().zip(&s.monitor).enumerate() {
        let smv = sm
            .as_ref()
            .and_then(|(v, _)| v.get(k))
            .map(|p| p.1)
            .filter(|v| v.is_finite());
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{}",
            t.time,
            opt(t.vy),
            t.in_slope,
            t.left,
            opt(smv),
            opt(x.vy),
            x.count,
            opt(x.vx),
            opt(x.stats_vy)
        );
    }
    out.write(&format!("monitor_{}.csv", m.name), &csv)?;
    let tagged_samples: Vec<super::velocity::MonitorSample> = s
        .tagged
        .iter()
        .map(|t| super::velocity::MonitorSample {
            time: t.time,
            vx: None,
            vy: t.vy,
            count: t.in_slope,
            stats_vy: None,
        })
        .collect();
    out.write(
        &format!("monitor_{}.svg", m.name),
        &figures::monitor_svg(
            &format!("{} (tagged grains)", m.name),
            &tagged_samples,
            &pk,
            sm.as_ref().map(|(v, w)| (v.as_slice(), *w)),
        ),
    )?;
    let grains = s.tag.as_ref().map_or(0, |t| t.ids.len());
    Ok(json!({
        "name": m.name, "x_m": m.x, "y_m": m.y, "radius_m": m.radius,
        "smoothing_window_s": window,
        "tagged": {
            "grains": grains,
            "ids": s.tag.as_ref().map(|t| &t.ids),
            "enough": grains >= MIN_TAGGED,
            "frames_without_grains": s.tagged.iter().filter(|x| x.in_slope == 0).count(),
            "most_left": s.tagged.iter().map(|x| x.left).max().unwrap_or(0),
            "left_at_end": s.tagged.last().map(|x| x.left),
            "peaks": peaks_json(&pk),
        },
        "disc": {
            "frames_without_particles": s.monitor.iter().filter(|x| x.count == 0).count(),
            "mean_count": s.monitor.iter().map(|x| x.count as f64).sum::<f64>() / s.monitor.len().max(1) as f64,
            "peaks": peaks_json(&pk_disc),
        },
    }))
}

/// The plate: `plate.csv`, `plate_force.svg` and its peak force.
fn plate(s: &Series, out: &mut OutDir) -> Result<Value, KinematicsError> {
    if s.plate.is_empty() {
        return Ok(Value::Null);
    }
    let mut csv = String::from("time_s,displacement_m,x_center_m,y_bottom_m,force_x_n,force_y_n\n");
    for p in &s.plate {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{}",
            p.time, p.displacement, p.x_center, p.y_bottom, p.force_x, p.force_y
        );
    }
    out.write("plate.csv", &csv)?;
    out.write("plate_force.svg", &figures::plate_svg(&s.plate))?;
    let pk = peak_force(&s.plate);
    Ok(json!({
        "final_displacement_m": s.plate.last().map(|p| p.displacement),
        "peak_force_y_n": pk.map(|p| p.force_y), "peak_at_displacement_m": pk.map(|p| p.displacement), "peak_at_s": pk.map(|p| p.time),
    }))
}

/// The broken bonds: `bonds_broken.csv` (which lie on the bond line), their
/// time and map figures, and their counts.
fn bonds(
    s: &Series,
    scene: &pb::Scene,
    line: &BondLine,
    range: (f64, f64),
    e: figures::Extent,
    out: &mut OutDir,
) -> Result<Value, KinematicsError> {
    let (inl_b, formed) = match &line.last {
        Slip::Surface(sf) => (
            sf.bond_inliers
                .iter()
                .copied()
                .collect::<std::collections::HashSet<_>>(),
            sf.formed_at_s,
        ),
        Slip::None { .. } => (Default::default(), None),
    };
    let mut csv = String::from(
        "time_s,step,i,j,x_m,y_m,mode,tensile_stress_pa,shear_stress_pa,on_bond_line\n",
    );
    for (k, b) in s.bonds.iter().enumerate() {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            b.time,
            b.step,
            b.i,
            b.j,
            b.x,
            b.y,
            b.mode.as_str(),
            b.tensile_stress,
            b.shear_stress,
            inl_b.contains(&k) as u8
        );
    }
    out.write("bonds_broken.csv", &csv)?;
    out.write(
        "bonds_broken_time.svg",
        &figures::bonds_time_svg(&s.bonds, range, formed),
    )?;
    if let Some(last) = &s.last {
        out.write(
            "bonds_broken_map.svg",
            &figures::bond_map_svg(
                last,
                &s.bonds,
                &line.last,
                line.onset.as_ref(),
                scene,
                range,
                e,
            ),
        )?;
    }
    let count = |m: super::bonds::Mode| s.bonds.iter().filter(|b| b.mode == m).count();
    Ok(json!({
        "broken": s.bonds.len(), "tension": count(super::bonds::Mode::Tension), "shear": count(super::bonds::Mode::Shear),
        "first_s": s.bonds.first().map(|b| b.time), "last_s": s.bonds.last().map(|b| b.time),
        "bonded_scene": scene.bonds.is_some(),
    }))
}

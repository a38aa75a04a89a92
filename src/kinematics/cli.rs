//! `slope-topo kinematics LOG --times … --out DIR`: figures, CSVs and
//! `kinematics.json` (see the module doc of [`super`]).

use super::figures;
use super::plate::{peak_force, PlateSample};
use super::series::{collect, Series};
use super::slip::{detect, formation_time, onset, Slip, SlipInput, SlipOptions};
use super::velocity::{peaks, smooth};
use super::KinematicsError;
use crate::record::{pb, Topic};
use crate::replay::{Log, Window};
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Arguments of `slope-topo kinematics`.
#[derive(Debug, Clone, clap::Args)]
pub struct KinematicsArgs {
    /// The log (.mcap).
    pub log: PathBuf,
    /// Times of the velocity and speed figures, e.g. 0.2s,0.6s,0.8s,1s (nearest frame; default: 4 evenly spaced over the log).
    #[arg(long, value_delimiter = ',', value_parser = crate::units::parse_time)]
    pub times: Vec<f64>,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Monitoring point of the scene (default: E, else the first one).
    #[arg(long)]
    pub monitor: Option<String>,
    /// Moving-average window for the monitor's y-velocity and its peaks, e.g. 10ms (default: the raw frames).
    #[arg(long, value_parser = crate::units::parse_time)]
    pub smooth: Option<f64>,
    /// No progress bar and no summary on standard output.
    #[arg(long, short)]
    pub quiet: bool,
}

/// What `run` wrote and found, for callers and tests.
#[derive(Debug, Clone)]
pub struct Report {
    /// The content of `kinematics.json`.
    pub json: Value,
    /// Files written, relative to the output directory.
    pub files: Vec<String>,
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
        None => Ok(ms.iter().find(|m| m.name == "E").or(ms.first())),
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

fn write(
    dir: &Path,
    name: &str,
    text: &str,
    files: &mut Vec<String>,
) -> Result<(), KinematicsError> {
    let path = dir.join(name);
    std::fs::write(&path, text).map_err(|source| KinematicsError::Write {
        path: path.display().to_string(),
        source,
    })?;
    files.push(name.to_string());
    Ok(())
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| format!("{x:e}"))
}

fn tag(t: f64) -> String {
    format!("{t:.3}s")
}

/// Runs the subcommand.
pub fn run(a: &KinematicsArgs) -> Result<Report, KinematicsError> {
    let log = Log::open(&a.log)?;
    // fails early, naming the recorded topics, when there are no particle frames
    drop(log.frames(Window::ALL)?);
    let monitor = find_monitor(&log, a.monitor.as_deref())?;
    let frame_times: Vec<f64> = log
        .frame_times(Topic::Particles)?
        .into_iter()
        .map(crate::record::ns_to_time)
        .collect();
    let (chosen, skipped) = choose_times(&frame_times, &a.times);
    let (t0, t1) = (
        frame_times.first().copied().unwrap_or(0.0),
        frame_times.last().copied().unwrap_or(0.0),
    );
    for t in &skipped {
        eprintln!("warning: t = {t} s is outside the log's frames [{t0} s, {t1} s]; skipped");
    }
    std::fs::create_dir_all(&a.out).map_err(|source| KinematicsError::Write {
        path: a.out.display().to_string(),
        source,
    })?;

    let bar = (!a.quiet).then(|| {
        let b = indicatif::ProgressBar::new(frame_times.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "reading frames {bar:30} {pos}/{len} ETA {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let frames: Vec<usize> = chosen.iter().map(|c| c.frame).collect();
    let s = collect(&log, monitor, &frames, |k, _| {
        if let Some(b) = &bar {
            if k % 10 == 0 {
                b.set_position(k);
            }
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let scene = log.scene();
    let mut files = Vec::new();
    let dir = a.out.as_path();

    // Slip surface at the last frame, then when it formed.
    let opts = SlipOptions::default();
    let footprint = scene
        .plate
        .as_ref()
        .map(|p| (p.x_center0 - p.width / 2.0, p.x_center0 + p.width / 2.0));
    let fr: Vec<(f64, &[[f64; 2]])> = s
        .times
        .iter()
        .zip(&s.positions)
        .map(|(t, p)| (*t, p.as_slice()))
        .collect();
    let slip = match (s.positions.first(), s.positions.last()) {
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
    // The surface at the onset of failure: the first frame with one (about 100
    // frames scanned, then frame by frame).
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

    let e = {
        let first: Vec<&[[f64; 2]]> = s.positions.first().map(Vec::as_slice).into_iter().collect();
        figures::extent(&first, scene)
    };
    let plate_at = |t: f64| -> Option<PlateSample> {
        s.plate
            .iter()
            .min_by(|x, y| (x.time - t).abs().total_cmp(&(y.time - t).abs()))
            .copied()
    };
    let mut used = Vec::new();
    for (c, f) in chosen.iter().zip(&s.snapshots) {
        let pl = plate_at(f.time);
        let (v, sp) = (
            format!("velocity_{}.svg", tag(f.time)),
            format!("speed_{}.svg", tag(f.time)),
        );
        write(
            dir,
            &v,
            &figures::velocity_svg(f, scene, pl.as_ref(), e),
            &mut files,
        )?;
        write(
            dir,
            &sp,
            &figures::speed_svg(f, scene, pl.as_ref(), e),
            &mut files,
        )?;
        used.push(json!({"requested_s": c.requested, "frame_s": c.time, "max_speed_m_s": f.max_speed(), "figures": [v, sp]}));
    }

    // Monitor
    let mut monitor_json = Value::Null;
    if let Some(m) = monitor {
        let raw: Vec<(f64, f64)> = s
            .monitor
            .iter()
            .map(|x| (x.time, x.vy.unwrap_or(f64::NAN)))
            .collect();
        let sm = a.smooth.filter(|w| *w > 0.0).map(|w| (smooth(&raw, w), w));
        let pk_raw = peaks(raw.iter().copied());
        let pk = sm
            .as_ref()
            .map_or(pk_raw, |(v, _)| peaks(v.iter().copied()));
        let mut csv =
            String::from("time_s,vy_mean_m_s,count,vx_mean_m_s,stats_vy_m_s,vy_smoothed_m_s\n");
        for (k, x) in s.monitor.iter().enumerate() {
            let smv = sm
                .as_ref()
                .and_then(|(v, _)| v.get(k))
                .map(|p| p.1)
                .filter(|v| v.is_finite());
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{}",
                x.time,
                opt(x.vy),
                x.count,
                opt(x.vx),
                opt(x.stats_vy),
                opt(smv)
            );
        }
        write(dir, &format!("monitor_{}.csv", m.name), &csv, &mut files)?;
        write(
            dir,
            &format!("monitor_{}.svg", m.name),
            &figures::monitor_svg(
                &m.name,
                &s.monitor,
                &pk,
                sm.as_ref().map(|(v, w)| (v.as_slice(), *w)),
            ),
            &mut files,
        )?;
        let peak = |p: Option<super::velocity::Peak>| {
            p.map_or(
                Value::Null,
                |p| json!({"time_s": p.time_s, "vy_m_s": p.value}),
            )
        };
        monitor_json = json!({
            "name": m.name, "x_m": m.x, "y_m": m.y, "radius_m": m.radius,
            "frames_without_particles": s.monitor.iter().filter(|x| x.count == 0).count(),
            "mean_count": s.monitor.iter().map(|x| x.count as f64).sum::<f64>() / s.monitor.len().max(1) as f64,
            "smoothing_window_s": sm.as_ref().map(|(_, w)| *w),
            "upward_peak": peak(pk.upward), "downward_peak": peak(pk.downward),
            "raw_upward_peak": peak(pk_raw.upward), "raw_downward_peak": peak(pk_raw.downward),
        });
    }

    // Plate
    let mut plate_json = Value::Null;
    if !s.plate.is_empty() {
        let mut csv =
            String::from("time_s,displacement_m,x_center_m,y_bottom_m,force_x_n,force_y_n\n");
        for p in &s.plate {
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{}",
                p.time, p.displacement, p.x_center, p.y_bottom, p.force_x, p.force_y
            );
        }
        write(dir, "plate.csv", &csv, &mut files)?;
        write(
            dir,
            "plate_force.svg",
            &figures::plate_svg(&s.plate),
            &mut files,
        )?;
        let pk = peak_force(&s.plate);
        plate_json = json!({
            "final_displacement_m": s.plate.last().map(|p| p.displacement),
            "peak_force_y_n": pk.map(|p| p.force_y), "peak_at_displacement_m": pk.map(|p| p.displacement), "peak_at_s": pk.map(|p| p.time),
        });
    }

    // Bonds
    let (inl_b, formed) = match &slip {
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
        "time_s,step,i,j,x_m,y_m,mode,tensile_stress_pa,shear_stress_pa,on_slip_surface\n",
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
    write(dir, "bonds_broken.csv", &csv, &mut files)?;
    write(
        dir,
        "bonds_broken_time.svg",
        &figures::bonds_time_svg(&s.bonds, (t0, t1), formed),
        &mut files,
    )?;
    if let Some(last) = &s.last {
        write(
            dir,
            "bonds_broken_map.svg",
            &figures::bond_map_svg(last, &s.bonds, &slip, onset.as_ref(), scene, (t0, t1), e),
            &mut files,
        )?;
    }
    let count = |m: super::bonds::Mode| s.bonds.iter().filter(|b| b.mode == m).count();
    let bonds_json = json!({
        "broken": s.bonds.len(), "tension": count(super::bonds::Mode::Tension), "shear": count(super::bonds::Mode::Shear),
        "first_s": s.bonds.first().map(|b| b.time), "last_s": s.bonds.last().map(|b| b.time),
        "bonded_scene": scene.bonds.is_some(),
    });
    let slip_json = match &slip {
        Slip::Surface(sf) => serde_json::to_value(sf).unwrap_or(Value::Null),
        Slip::None { reason } => json!({"no_slip_surface": true, "reason": reason}),
    };
    let json = json!({
        "log": a.log.display().to_string(),
        "frames": s.times.len(),
        "time_range_s": [t0, t1],
        "times": {"used": used, "skipped_s": skipped},
        "monitor": monitor_json,
        "plate": plate_json,
        "bonds": bonds_json,
        "slip": slip_json,
        "slip_evaluated_at_s": t1,
        "slip_onset": onset.as_ref().map_or_else(
            || json!({"no_slip_surface": true, "reason": "no frame of the log has a slip surface"}),
            |sf| serde_json::to_value(sf).unwrap_or(Value::Null),
        ),
    });
    let text = serde_json::to_string_pretty(&json).unwrap_or_default() + "\n";
    write(dir, "kinematics.json", &text, &mut files)?;
    if !a.quiet {
        print_summary(&json, &s, dir);
    }
    Ok(Report { json, files })
}

fn print_summary(j: &Value, s: &Series, dir: &Path) {
    println!(
        "{} frames, t = {} .. {} s",
        s.times.len(),
        j["time_range_s"][0],
        j["time_range_s"][1]
    );
    if let Some(name) = j["monitor"]["name"].as_str() {
        for k in ["upward_peak", "downward_peak"] {
            let p = &j["monitor"][k];
            if let (Some(t), Some(v)) = (p["time_s"].as_f64(), p["vy_m_s"].as_f64()) {
                println!(
                    "monitor {name}: {} {:.3} mm/s at {t:.3} s",
                    k.replace('_', " "),
                    v * 1e3
                );
            }
        }
    }
    let b = &j["bonds"];
    println!(
        "broken bonds: {} (tension {}, shear {})",
        b["broken"], b["tension"], b["shear"]
    );
    // "41.2° ± 1.5° to the horizontal" and "at 0.123 s" of a slip entry.
    let angle = |sl: &Value| {
        format!(
            "{:.1}° ± {:.1}° to the horizontal",
            sl["angle_deg"].as_f64().unwrap_or(f64::NAN),
            sl["angle_uncertainty_deg"].as_f64().unwrap_or(f64::NAN)
        )
    };
    let when = |sl: &Value| {
        sl["formed_at_s"]
            .as_f64()
            .map_or("an unknown time".to_string(), |t| format!("{t:.3} s"))
    };
    let on = &j["slip_onset"];
    if on["no_slip_surface"].as_bool() != Some(true) {
        println!("slip surface at onset: {} at {}", angle(on), when(on));
    }
    let sl = &j["slip"];
    if sl["no_slip_surface"].as_bool() == Some(true) {
        println!("no slip surface: {}", sl["reason"].as_str().unwrap_or(""));
    } else {
        println!(
            "slip surface at the last frame: {}, formed at {}, {} broken bonds + {} pairs",
            angle(sl),
            when(sl),
            sl["n_broken_bonds_used"],
            sl["n_pairs_used"]
        );
    }
    println!("wrote {}", dir.display());
}

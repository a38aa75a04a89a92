//! `slope-topo kinematics LOG --times … --out DIR`: the arguments, and the
//! summary on standard output; the work is [`crate::kinematics::pipeline`].

use crate::kinematics::pipeline::{self, KinematicsOptions, Report};
use crate::kinematics::KinematicsError;
use serde_json::Value;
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

impl KinematicsArgs {
    /// The options these arguments ask for.
    pub fn options(&self) -> KinematicsOptions {
        KinematicsOptions {
            times: self.times.clone(),
            monitor: self.monitor.clone(),
            smooth: self.smooth,
            progress: !self.quiet,
            ..KinematicsOptions::new(&self.log, &self.out)
        }
    }
}

/// Runs the subcommand.
pub fn run(a: &KinematicsArgs) -> Result<Report, KinematicsError> {
    let rep = pipeline::run(&a.options())?;
    if !a.quiet {
        print_summary(&rep.json, &a.out);
    }
    Ok(rep)
}

fn print_summary(j: &Value, dir: &Path) {
    println!(
        "{} frames, t = {} .. {} s",
        j["frames"], j["time_range_s"][0], j["time_range_s"][1]
    );
    let m = &j["mechanism"];
    let reading = |r: &Value| {
        let class = r["class"].as_str().unwrap_or("n/a");
        match (r["angle_deg"].as_f64(), r["exit_depth_d"].as_f64()) {
            (Some(a), Some(depth)) => format!(
                "{class} at {a:.1}° (plate edge to exit; least squares {:.1}°), exit at the {} {depth:.1} d below the crest",
                r["fit_angle_deg"].as_f64().unwrap_or(f64::NAN),
                r["exit_kind"].as_str().unwrap_or("n/a"),
            ),
            _ => class.to_string(),
        }
    };
    if !m["final"].is_null() {
        println!("mechanism at the last frame: {}", reading(&m["final"]));
    } else if let Some(r) = m["reason"].as_str() {
        println!("mechanism not read: {r}");
    }
    match m["formed_at_s"].as_f64() {
        Some(t) => println!(
            "face slip formed at {t:.4} s: {}",
            reading(&m["at_formation"])
        ),
        None => println!("no face slip forms (the last frame does not read one)"),
    }
    let dv = &m["developed"];
    if let (Some(t), Some(push)) = (dv["time_s"].as_f64(), dv["push_m"].as_f64()) {
        let full = m["developed_push_m"].as_f64().unwrap_or(f64::NAN) * 1e3;
        let when = if dv["reached"].as_bool() == Some(true) {
            format!("developed (the plate pushed {full:.0} mm at {t:.4} s)")
        } else {
            format!(
                "not developed: the run ends with the plate pushed {:.1} of {full:.0} mm; at its last frame ({t:.4} s)",
                push * 1e3
            )
        };
        println!("{when}: {}", reading(&dv["mechanism"]));
    }
    let e = &j["monitor"];
    if let Some(name) = e["name"].as_str() {
        let t = &e["tagged"];
        println!(
            "monitor {name}: {} tagged grains, {} left the slope by the end",
            t["grains"], t["left_at_end"]
        );
        for k in ["upward_peak", "downward_peak"] {
            let p = &t["peaks"][k];
            if let (Some(tt), Some(v)) = (p["time_s"].as_f64(), p["vy_m_s"].as_f64()) {
                println!("  {} {:.3} mm/s at {tt:.3} s", k.replace('_', " "), v * 1e3);
            }
        }
    }
    let b = &j["bonds"];
    println!(
        "broken bonds: {} (tension {}, shear {})",
        b["broken"], b["tension"], b["shear"]
    );
    let bl = &j["bond_line"]["final"];
    if bl["no_slip_surface"].as_bool() != Some(true) {
        println!(
            "bond line (second reading): {:.1}° ± {:.1}°",
            bl["angle_deg"].as_f64().unwrap_or(f64::NAN),
            bl["angle_uncertainty_deg"].as_f64().unwrap_or(f64::NAN)
        );
    }
    println!("wrote {}", dir.display());
}

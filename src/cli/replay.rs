//! The `slope-topo` subcommands on logs: `info`, `verify`, `recover`.
//! Each returns the process exit code; errors go to `main`, which prints them.

use crate::record::Topic;
use crate::replay::{self, Log};
use anyhow::Context as _;
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;

/// `slope-topo info LOG [--json]`
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// The log (.mcap).
    pub log: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `slope-topo verify LOG`
#[derive(Debug, clap::Args)]
pub struct VerifyArgs {
    /// The log (.mcap).
    pub log: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `slope-topo recover IN OUT`
#[derive(Debug, clap::Args)]
pub struct RecoverArgs {
    /// The truncated, unfinished or damaged log.
    pub input: PathBuf,
    /// Where to write the rebuilt log.
    pub output: PathBuf,
}

/// The summary of a log as JSON (what `info --json` prints).
pub fn info_json(log: &Log) -> serde_json::Value {
    let s = log.scene();
    let (t0, t1) = log.time_range();
    let frames = log
        .message_count(Topic::Particles)
        .max(log.message_count(Topic::Stats));
    let topics: Vec<_> = log
        .topics()
        .iter()
        .map(|t| json!({"topic": t.name, "schema": t.schema_name, "messages": t.message_count}))
        .collect();
    json!({
        "path": log.path().display().to_string(),
        "file_size": log.file_size(),
        "bytes_per_frame": (frames > 0).then(|| log.file_size() / frames),
        "frames": frames,
        "time_range_ns": [t0, t1],
        "time_range_s": [t0 as f64 * 1e-9, t1 as f64 * 1e-9],
        "topics": topics,
        "scene": {
            "name": s.name,
            "schema_version": s.schema_version,
            "code_version": s.code_version,
            "seed": s.seed,
            "particles": s.radius.len(),
            "walls": s.walls.iter().map(|w| w.name.clone()).collect::<Vec<_>>(),
            "plate": s.plate.is_some(),
            "bonds": s.bonds.is_some(),
            "regions": s.regions.iter().map(|r| r.name.clone()).collect::<Vec<_>>(),
            "monitors": s.monitors.iter().map(|m| m.name.clone()).collect::<Vec<_>>(),
            "dt": s.dt,
            "dt_rayleigh": s.dt_rayleigh,
            "dt_bond": s.dt_bond,
            "dt_critical": s.dt_critical,
            "dt_fraction": if s.dt_critical > 0.0 { Some(s.dt / s.dt_critical) } else { None },
            "duration": s.duration,
            "frame_interval": s.frame_interval,
            "start_step": s.start_step,
        },
        "run": log.run_status(),
    })
}

/// Prints the topics, time range, scene summary and run status of a log.
pub fn info(args: &InfoArgs) -> anyhow::Result<ExitCode> {
    let log = Log::open(&args.log)?;
    let j = info_json(&log);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&j)?);
        return Ok(ExitCode::SUCCESS);
    }
    let s = log.scene();
    let (a, b) = log.time_range_s();
    println!("{}", log.path().display());
    let frames = log
        .message_count(Topic::Particles)
        .max(log.message_count(Topic::Stats));
    let per_frame = if frames > 0 {
        format!(
            ", {:.1} kB/frame",
            log.file_size() as f64 / frames as f64 / 1e3
        )
    } else {
        String::new()
    };
    println!(
        "  file      {:.2} MB{per_frame}",
        log.file_size() as f64 / 1e6
    );
    println!("  time      {a:.6} s .. {b:.6} s, {frames} frames");
    match log.run_status() {
        Some(m) => {
            let get = |k: &str| m.get(k).map(String::as_str).unwrap_or("?");
            let err = m
                .get("error")
                .filter(|e| !e.is_empty())
                .map(|e| format!(": {e}"))
                .unwrap_or_default();
            println!(
                "  run       {}{err} ({} steps, {} s wall, slope {}, commit {}, schema v{})",
                get("status"),
                get("steps"),
                get("wall_time_s"),
                get("code_version"),
                get("commit"),
                get("schema_version")
            );
        }
        None => println!("  run       no slope.run metadata"),
    }
    println!(
        "  scene     `{}`: {} particles, {} walls, plate: {}, bonds: {}, seed {}, slope {}",
        s.name,
        s.radius.len(),
        s.walls.len(),
        if s.plate.is_some() { "yes" } else { "no" },
        if s.bonds.is_some() { "yes" } else { "no" },
        s.seed,
        s.code_version
    );
    let names = |v: Vec<&str>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.join(", ")
        }
    };
    println!(
        "  regions   {}",
        names(s.regions.iter().map(|r| r.name.as_str()).collect())
    );
    println!(
        "  monitors  {}",
        names(s.monitors.iter().map(|m| m.name.as_str()).collect())
    );
    let frac = if s.dt_critical > 0.0 {
        format!(" = {:.3} x critical", s.dt / s.dt_critical)
    } else {
        String::new()
    };
    println!(
        "  dt        {:.3e} s{frac} (Rayleigh {:.3e} s, bond {:.3e} s, critical {:.3e} s)",
        s.dt, s.dt_rayleigh, s.dt_bond, s.dt_critical
    );
    println!("  topics");
    for t in log.topics() {
        println!(
            "    {:<18} {:>8}  {}",
            t.name, t.message_count, t.schema_name
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Verifies a log; exit code 1 when problems were found.
pub fn verify(args: &VerifyArgs) -> anyhow::Result<ExitCode> {
    let report = replay::verify(&args.log)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{report}");
    }
    Ok(if report.ok() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

/// Recovers a log and reports what was saved.
pub fn recover(args: &RecoverArgs) -> anyhow::Result<ExitCode> {
    let report = crate::runs::recover(&args.input, &args.output).with_context(|| {
        format!(
            "recovering {} into {}",
            args.input.display(),
            args.output.display()
        )
    })?;
    println!("{report}");
    println!("wrote {}", args.output.display());
    Ok(ExitCode::SUCCESS)
}

//! The analysis of a window: frames are read in order, analysed in parallel
//! batches (rayon), and streamed to `barcodes.json` and `indicators.csv`, so
//! memory is bounded by a few batches, not by the window length. Figures and
//! `summary.json` are written at the end from the small per-frame indicators.

use super::baseline;
use super::filtration::{self, FiltrationOptions};
use super::indicators::{self, Grid, Indicators};
use super::network::{self, ForceThreshold, Links, Network, NetworkOptions, NodeRule, RegionFrame};
use super::places::{self, H1Filter};
use super::region::Region;
use super::warning::{self, Warning, WarningRule};
use super::{figures, AnalysisError};
use crate::plot::barcode::{barcode_svg, BarcodePlot};
use crate::record::{time_to_ns, Topic};
use crate::replay::{Frame, Log, Window};
use crate::topo::{Barcode, LocatedBar};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::HashSet;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub use crate::replay::window::WindowSpec;

/// Everything `analyze` needs besides the log.
#[derive(Debug, Clone)]
pub struct AnalyzeOptions {
    /// The frames.
    pub window: WindowSpec,
    /// Analyse every Nth frame of the window (1 = all).
    pub every: usize,
    /// The filtration.
    pub filtration: FiltrationOptions,
    /// `--region` text; `None`: `slope-top` if the scene has it, else everything.
    pub region: Option<String>,
    /// Which links.
    pub links: Links,
    /// The force cut.
    pub force_threshold: ForceThreshold,
    /// Output directory.
    pub out: PathBuf,
    /// Frames that get barcode and network figures; `None`: first, middle, last.
    pub plot_times: Option<Vec<f64>>,
    /// The early-warning rule.
    pub warning: WarningRule,
    /// Frames per parallel batch.
    pub batch: usize,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Compute the bottleneck and W1 distances to the previous frame (exact;
    /// the W1 Hungarian step dominates the run time on large dense diagrams).
    pub distances: bool,
    /// Which region particles are nodes.
    pub nodes: NodeRule,
    /// Whether the region follows its particles.
    pub region_frame: RegionFrame,
    /// Which located H1 bars the network figures draw.
    pub h1_drawn: H1Filter,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        AnalyzeOptions {
            window: WindowSpec::Range(0.0, f64::MAX),
            every: 1,
            filtration: FiltrationOptions::default(),
            region: None,
            links: Links::Contacts,
            force_threshold: ForceThreshold::None,
            out: PathBuf::from("analysis"),
            plot_times: None,
            warning: WarningRule::default(),
            batch: 32,
            progress: false,
            distances: true,
            nodes: NodeRule::Loaded,
            region_frame: RegionFrame::Material,
            h1_drawn: H1Filter {
                beyond: Some(indicators::H1_CUT),
                min_persistence: 0.0,
            },
        }
    }
}

/// The outcome of [`analyze`].
#[derive(Debug, Clone)]
pub struct Report {
    /// Per-frame indicators, in time order.
    pub series: Vec<Indicators>,
    /// The early-warning result.
    pub warning: Warning,
    /// The region used.
    pub region: Region,
    /// Times of the frames that got figures.
    pub plotted: Vec<f64>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Wall time, s.
    pub seconds: f64,
}

fn missing(log: &Log, topic: Topic) -> AnalysisError {
    crate::replay::window::missing_topic(log, topic).into()
}

/// The Betti grid: ε in [0, threshold] for Rips, −f/⟨f⟩ in [−4, 0] for force.
pub fn grid_for(o: &FiltrationOptions) -> Grid {
    match o.kind {
        filtration::Filtration::Rips => Grid::linspace(0.0, o.threshold, 61),
        filtration::Filtration::Force => Grid::linspace(-4.0, 0.0, 41),
    }
}

struct Done {
    time: f64,
    step: u64,
    /// The frame's entry of `barcodes.json`.
    json: String,
    net: Network,
    barcode: Barcode,
    /// The located H1 bars (node indices), for the network figure.
    h1: Vec<LocatedBar>,
    plot: bool,
    particles: Vec<([f64; 2], f64)>,
}

struct Out {
    path: PathBuf,
    w: BufWriter<File>,
}

impl Out {
    fn create(path: PathBuf) -> Result<Out, AnalysisError> {
        let f = File::create(&path).map_err(|source| AnalysisError::Write {
            path: path.display().to_string(),
            source,
        })?;
        Ok(Out {
            path,
            w: BufWriter::new(f),
        })
    }
    fn put(&mut self, s: &str) -> Result<(), AnalysisError> {
        self.w
            .write_all(s.as_bytes())
            .map_err(|source| AnalysisError::Write {
                path: self.path.display().to_string(),
                source,
            })
    }
    fn finish(mut self) -> Result<PathBuf, AnalysisError> {
        self.w.flush().map_err(|source| AnalysisError::Write {
            path: self.path.display().to_string(),
            source,
        })?;
        Ok(self.path)
    }
}

fn write_file(path: PathBuf, text: &str) -> Result<PathBuf, AnalysisError> {
    let mut o = Out::create(path)?;
    o.put(text)?;
    o.finish()
}

fn region_json(r: &Region) -> Value {
    let f = |v: f64| {
        if v.is_finite() {
            json!(v * 1e3)
        } else {
            Value::Null
        }
    };
    json!({"name": r.name, "x_mm": [f(r.x_min), f(r.x_max)], "y_mm": [f(r.y_min), f(r.y_max)]})
}

/// What a reader of the results must know about the log: a run that did
/// not complete, or a log with parts lost to damage.
fn status_note(log: &Log) -> Option<String> {
    let path = log.path().display();
    let mut notes = Vec::new();
    let status = log.run_status().and_then(|m| m.get("status").cloned());
    match status.as_deref() {
        Some("failed") => notes.push(format!(
            "{path} is the log of a run that failed ({}); the results cover the frames before the failure",
            log.run_status()
                .and_then(|m| m.get("error"))
                .map(String::as_str)
                .unwrap_or("no error recorded")
        )),
        Some("interrupted") => notes.push(format!(
            "{path} is the log of an interrupted run (it ends at {:.6} s of a planned {:.6} s); the results cover the frames recorded",
            log.time_range_s().1,
            log.scene().duration
        )),
        Some("recovered") => notes.push(format!(
            "{path} was rebuilt by `slope-topo recover` (original status `{}`)",
            log.run_status()
                .and_then(|m| m.get("original_status"))
                .map(String::as_str)
                .unwrap_or("unknown")
        )),
        _ => {}
    }
    if let Some(d) = log.metadata().get(crate::replay::recover::DAMAGE_METADATA) {
        notes.push(format!(
            "it lacks data lost to damage: {}",
            d.get("lost").map(String::as_str).unwrap_or("?")
        ));
    }
    for part in log.damage() {
        notes.push(format!("damaged and skipped (--allow-damaged): {part}"));
    }
    (!notes.is_empty()).then(|| notes.join("; "))
}

/// Whether `name` is a file that `analyze` writes.
fn is_analyze_output(name: &str) -> bool {
    let frame_figure = |prefix: &str| {
        name.strip_prefix(prefix)
            .and_then(|r| r.strip_suffix("ms.svg"))
            .is_some_and(|ms| !ms.is_empty() && ms.bytes().all(|b| b.is_ascii_digit()))
    };
    matches!(
        name,
        "barcodes.json" | "indicators.csv" | "betti.svg" | "indicators.svg" | "summary.json"
    ) || frame_figure("barcode_")
        || frame_figure("network_")
}

/// Removes the outputs of an earlier `analyze` from `out`, so that no figure
/// of another window survives next to the new results; refuses a directory
/// that holds anything else.
fn clear_stale_outputs(out: &Path) -> Result<(), AnalysisError> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(()); // a new directory
    };
    let write_err = |source| AnalysisError::Write {
        path: out.display().to_string(),
        source,
    };
    let mut ours = Vec::new();
    let mut foreign = Vec::new();
    for e in entries {
        let e = e.map_err(write_err)?;
        let name = e.file_name().to_string_lossy().into_owned();
        let is_file = e.file_type().map_err(write_err)?.is_file();
        if is_file && is_analyze_output(&name) {
            ours.push(e.path());
        } else {
            foreign.push(name);
        }
    }
    if !foreign.is_empty() {
        foreign.sort();
        return Err(AnalysisError::BadOption {
            option: "--out",
            text: out.display().to_string(),
            reason: format!(
                "the directory holds files analyze did not write ({}); give a new or empty directory, or one with only an earlier analysis's outputs (they are replaced)",
                foreign.join(", ")
            ),
        });
    }
    if !ours.is_empty() {
        for p in &ours {
            std::fs::remove_file(p).map_err(write_err)?;
        }
        eprintln!(
            "note: removed {} outputs of an earlier analysis from {}",
            ours.len(),
            out.display()
        );
    }
    Ok(())
}

/// Analyses `log_path` into `opts.out` (see the module docs).
pub fn analyze(log_path: &Path, opts: &AnalyzeOptions) -> Result<Report, AnalysisError> {
    let started = std::time::Instant::now();
    let log = Log::open(log_path)?;
    let log_status = status_note(&log);
    if let Some(note) = &log_status {
        eprintln!("note: {note}");
    }
    let scene = log.scene();
    let region = match &opts.region {
        Some(t) => Region::resolve(t, scene)?,
        None if scene.regions.iter().any(|r| r.name == "slope-top") => {
            Region::resolve("slope-top", scene)?
        }
        None => Region::everything(),
    };
    if opts.links != Links::Bonds && log.message_count(Topic::Contacts) == 0 {
        return Err(missing(&log, Topic::Contacts));
    }
    if opts.links == Links::Bonds && log.message_count(Topic::Bonds) == 0 {
        return Err(missing(&log, Topic::Bonds));
    }
    let every = opts.every.max(1);
    let selected = crate::replay::window::select_frames(&log, opts.window, every)?;
    let wanted: HashSet<u64> = selected.iter().copied().collect();
    let plot_ns: HashSet<u64> = match &opts.plot_times {
        Some(ts) => ts
            .iter()
            .map(|&t| {
                let tn = time_to_ns(t.max(0.0)).unwrap_or(0);
                *selected
                    .iter()
                    .min_by_key(|&&x| x.abs_diff(tn))
                    .unwrap_or(&selected[0])
            })
            .collect(),
        None => [
            selected[0],
            selected[selected.len() / 2],
            selected[selected.len() - 1],
        ]
        .into(),
    };
    clear_stale_outputs(&opts.out)?;
    std::fs::create_dir_all(&opts.out).map_err(|source| AnalysisError::Write {
        path: opts.out.display().to_string(),
        source,
    })?;
    // A material region: the particles in it at the log's first frame.
    let members = match opts.region_frame {
        RegionFrame::Space => None,
        RegionFrame::Material => log
            .frames(Window::ALL)?
            .next()
            .transpose()?
            .map(|f| network::members_of(&f.particles, &region)),
    };
    let net_opts = NetworkOptions {
        region: region.clone(),
        links: opts.links,
        threshold: opts.force_threshold,
        nodes: opts.nodes,
        members,
    };
    let grid = grid_for(&opts.filtration);
    let fo = opts.filtration;
    let radius = &scene.radius;

    let mut bj = Out::create(opts.out.join("barcodes.json"))?;
    bj.put(&format!(
        "{{\"log\": {}, \"filtration\": \"{}\", \"max_dim\": {}, \"threshold\": {}, \"region\": {}, \"links\": \"{:?}\", \"frames\": [\n",
        json!(log_path.display().to_string()),
        fo.kind.name(),
        fo.max_dim,
        fo.threshold,
        region_json(&region),
        opts.links
    ))?;
    let mut csv = Out::create(opts.out.join("indicators.csv"))?;
    csv.put(&indicators::csv_header(fo.max_dim, &grid))?;
    csv.put("\n")?;

    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(selected.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} analyze [{bar:30}] {pos}/{len} frames {per_sec} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };

    let window = Window {
        start_ns: selected[0],
        end_ns: selected[selected.len() - 1] + 1,
    };
    let frames = log.frames(window)?;
    let mut series: Vec<Indicators> = Vec::with_capacity(selected.len());
    let mut plots: Vec<Done> = Vec::new();
    let mut prev: Option<Barcode> = None;
    let mut first_frame = true;
    let batch = opts.batch.max(1);
    // A reader thread decodes the next batch while this one is analysed
    // (one batch ahead), so the log's serial decoding overlaps the parallel work.
    std::thread::scope(|scope| -> Result<(), AnalysisError> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Result<Vec<Frame>, AnalysisError>>(1);
        let wanted = &wanted;
        scope.spawn(move || {
            let mut frames = frames;
            loop {
                let mut chunk: Vec<Frame> = Vec::with_capacity(batch);
                for f in frames.by_ref() {
                    match f {
                        Ok(f) => {
                            if wanted.contains(&time_to_ns(f.time).unwrap_or(u64::MAX)) {
                                chunk.push(f);
                                if chunk.len() == batch {
                                    break;
                                }
                            }
                        }
                        Err(e) => {
                            let _ = tx.send(Err(e.into()));
                            return;
                        }
                    }
                }
                // an empty chunk ends the stream; a closed channel means the
                // consumer stopped early (an error downstream)
                let last = chunk.is_empty();
                if tx.send(Ok(chunk)).is_err() || last {
                    return;
                }
            }
        });
        for chunk in rx {
            let chunk = chunk?;
            if chunk.is_empty() {
                break;
            }
            let done: Vec<Result<Done, AnalysisError>> = chunk
                .par_iter()
                .map(|f| {
                    let net = network::build(f, radius, &net_opts);
                    let located = filtration::located(&net, &fo).map_err(|source| {
                        AnalysisError::Topo {
                            time: f.time,
                            source,
                        }
                    })?;
                    let plot = plot_ns.contains(&time_to_ns(f.time).unwrap_or(0));
                    let particles = if plot {
                        let p = &f.particles;
                        let inside = |i: usize| match &net_opts.members {
                            Some(m) => m.get(i).copied().unwrap_or(false),
                            None => region.contains(p.x[i] as f64, p.y[i] as f64),
                        };
                        (0..p.x.len().min(p.y.len()))
                            .filter(|&i| inside(i))
                            .map(|i| {
                                (
                                    [p.x[i] as f64, p.y[i] as f64],
                                    radius.get(i).copied().unwrap_or(0.0),
                                )
                            })
                            .collect()
                    } else {
                        vec![]
                    };
                    // the frame's barcodes.json entry, built here in parallel
                    let mut obj = json!({"time": f.time, "step": f.step, "nodes": net.len(), "region_particles": net.region_particles, "edges": net.edges.len(),
                        "mean_diameter_mm": net.mean_diameter() * 1e3});
                    if let (Value::Object(m), Value::Object(b)) =
                        (&mut obj, located.barcode.to_json())
                    {
                        m.extend(b);
                    }
                    // the located bars written straight to text (through a
                    // `Value` they cost more than the barcode itself)
                    let mut json = obj.to_string();
                    json.pop();
                    json.push_str(",\"h1_bars\":");
                    json.push_str(
                        &serde_json::to_string(&places::placed(&located.h1, &net))
                            .unwrap_or_else(|_| "[]".into()),
                    );
                    json.push('}');
                    Ok(Done {
                        time: f.time,
                        step: f.step,
                        json,
                        net,
                        barcode: located.barcode,
                        h1: if plot { located.h1 } else { Vec::new() },
                        plot,
                        particles,
                    })
                })
                .collect();
            drop(chunk);
            let done: Vec<Done> = done.into_iter().collect::<Result<_, _>>()?;
            let inds: Vec<(Indicators, String)> = (0..done.len())
                .into_par_iter()
                .map(|i| {
                    let d = &done[i];
                    let p = if !opts.distances {
                        None
                    } else if i == 0 {
                        prev.as_ref()
                    } else {
                        Some(&done[i - 1].barcode)
                    };
                    let ind = indicators::compute(
                        d.time,
                        d.step,
                        d.net.len(),
                        d.net.edges.len(),
                        d.net.mean_force(),
                        &d.barcode,
                        p,
                        &grid,
                    );
                    let row = indicators::csv_row(&ind);
                    (ind, row)
                })
                .collect();
            for (d, (_, row)) in done.iter().zip(&inds) {
                bj.put(if first_frame { "  " } else { ",\n  " })?;
                first_frame = false;
                bj.put(&d.json)?;
                csv.put(row)?;
                csv.put("\n")?;
            }
            bar.inc(done.len() as u64);
            series.extend(inds.into_iter().map(|(ind, _)| ind));
            let mut done = done;
            prev = done.last().map(|d| d.barcode.clone());
            plots.extend(done.drain(..).filter(|d| d.plot));
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    bj.put("\n]}\n")?;
    let mut files = vec![bj.finish()?, csv.finish()?];

    let onset = baseline::onset_of(&log, &opts.warning.baseline)?;
    let warn = warning::evaluate(&series, &opts.warning, &onset);
    let eps_label = match fo.kind {
        filtration::Filtration::Rips => "ε (diameters)",
        filtration::Filtration::Force => "−f/⟨f⟩",
    };
    for d in &plots {
        let ms = (d.time * 1e3).round() as i64;
        let tag = format!("{:.4}s", d.time);
        let title = format!(
            "Barcode at {tag} ({} filtration, region {}, {} nodes)",
            fo.kind.name(),
            region.name,
            d.net.len()
        );
        let svg = barcode_svg(
            &d.barcode,
            &BarcodePlot {
                title: Some(title),
                x_max: (fo.kind == filtration::Filtration::Rips).then_some(fo.threshold),
                x_label: eps_label.into(),
                ..Default::default()
            },
        );
        files.push(write_file(
            opts.out.join(format!("barcode_{ms:05}ms.svg")),
            &svg,
        )?);
        let drawn: Vec<&LocatedBar> = d.h1.iter().filter(|b| opts.h1_drawn.keeps(b)).collect();
        let svg = figures::network_svg(
            &d.net,
            &d.particles,
            &region,
            &format!("Force-chain network at {tag}"),
            &figures::H1Overlay {
                bars: &drawn,
                rule: &opts.h1_drawn.describe(),
            },
        );
        files.push(write_file(
            opts.out.join(format!("network_{ms:05}ms.svg")),
            &svg,
        )?);
    }
    files.push(write_file(
        opts.out.join("betti.svg"),
        &figures::betti_heatmap(&series, &grid, eps_label),
    )?);
    let panels: Vec<figures::Panel> = vec![
        ("nodes", |i| Some(i.nodes as f64)),
        ("H0 largest death", |i| i.dims.first().map(|d| d.max_death)),
        ("H0 sd of deaths", |i| i.dims.first().map(|d| d.sd_death)),
        ("H0 mean death", |i| i.dims.first().map(|d| d.mean_death)),
        ("H1 bars with death > 1.5", |i| {
            i.dims.get(1).map(|d| d.death_gt_cut as f64)
        }),
        ("H1 bars with length > 1.5", |i| {
            i.dims.get(1).map(|d| d.length_gt_cut as f64)
        }),
        ("H1 longest bar", |i| i.dims.get(1).map(|d| d.max_length)),
        ("H1 bottleneck to previous", |i| {
            i.change.get(1).copied().flatten().map(|c| c.bottleneck)
        }),
        ("H1 W1 to previous", |i| {
            i.change.get(1).copied().flatten().map(|c| c.w1)
        }),
    ];
    files.push(write_file(
        opts.out.join("indicators.svg"),
        &figures::timeseries_svg(&series, &panels, warn.trigger_time),
    )?);
    let seconds = started.elapsed().as_secs_f64();
    let plotted: Vec<f64> = plots.iter().map(|d| d.time).collect();
    let summary = json!({
        "log": log_path.display().to_string(),
        "window": opts.window.to_string(),
        "every": every,
        "frames_analysed": series.len(),
        "first_time": series.first().map(|s| s.time),
        "last_time": series.last().map(|s| s.time),
        "filtration": fo.kind.name(),
        "max_dim": fo.max_dim,
        "threshold": fo.threshold,
        "region": region_json(&region),
        "region_frame": format!("{:?}", opts.region_frame).to_lowercase(),
        "nodes": format!("{:?}", opts.nodes).to_lowercase(),
        "links": format!("{:?}", opts.links).to_lowercase(),
        "force_threshold": match opts.force_threshold {
            ForceThreshold::None => json!("none"),
            ForceThreshold::Mean => json!("mean"),
            ForceThreshold::Value(v) => json!(v),
        },
        "early_warning": {
            "trigger_time": warn.trigger_time,
            "result": warn.trigger_time.map_or("no trigger".to_string(), |t| format!("trigger at {t} s")),
            "fired": warn.fired,
            "detail": warn,
            "rule": "baseline: the frames before the slope starts to fail (the first bond break more than `away_d` diameters from the plate, or the plate force at `force_fraction` of its peak, whichever first; fewer than 5 frames: no baseline); the warning: the first frame after the baseline from which an indicator stays above its baseline median + k*s for `persist` frames, s = 1.4826*MAD of the baseline's frame-to-frame changes / sqrt(2), floored at 1 bar or 0.01 diameters; watched: h0_mean_death, h0_sd_death, h1_death_gt_1.5, h1_len_gt_1.5 (src/analysis/warning.rs, src/analysis/baseline.rs)",
        },
        "distances": opts.distances,
        "h1_bars": "each frame of barcodes.json lists its H1 bars located (h1_bars: birth, death, birth_edge and death_triangle and death_edge as particle ids, cycle, birth_midpoint_mm; src/topo/located.rs, src/analysis/places.rs)",
        "network_figures_draw": opts.h1_drawn.describe(),
        "log_status": log.run_status().and_then(|m| m.get("status")),
        "log_note": log_status,
        "plotted_times": plotted,
        "seconds": seconds,
    });
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    files.push(write_file(opts.out.join("summary.json"), &text)?);
    Ok(Report {
        series,
        warning: warn,
        region,
        plotted,
        files,
        seconds,
    })
}

//! The analysis of a window: frames are read in order, analysed in parallel
//! batches (rayon), and streamed to `barcodes.json` and `indicators.csv`, so
//! memory is bounded by a few batches, not by the window length. Figures and
//! `summary.json` are written at the end from the small per-frame indicators.
//!
//! [`analyze`] reads as its phases: open the log and select the frames,
//! fix the region's members, stream the batches, draw the figures, write
//! the summary.

use super::baseline;
use super::filtration::{self, FiltrationOptions};
use super::indicators::{self, Grid, Indicators};
use super::network::{self, ForceThreshold, Links, Network, NetworkOptions, RegionFrame};
use super::places;
use super::region::Region;
use super::warning::{self, Warning};
use super::{figures, AnalysisError};
use crate::files::{FileError, OutFile};
use crate::plot::barcode::{barcode_svg, BarcodePlot};
use crate::record::{time_to_ns, Topic};
use crate::replay::{Frame, Log, Window};
use crate::topo::{Barcode, LocatedBar};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::mpsc::SyncSender;

pub use super::options::AnalyzeOptions;
pub use crate::replay::window::WindowSpec;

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

/// Analyses `log_path` into `opts.out` (see the module docs).
pub fn analyze(log_path: &Path, opts: &AnalyzeOptions) -> Result<Report, AnalysisError> {
    opts.validate()?;
    let started = std::time::Instant::now();
    let sel = open_and_select(log_path, opts)?;
    prepare_out(&opts.out)?;
    let net_opts = members(&sel, opts)?;
    let mut streamed = batches(log_path, &sel, &net_opts, opts)?;
    let onset = baseline::onset_of(&sel.log, &opts.warning.baseline)?;
    let warn = warning::evaluate(&streamed.series, &opts.warning, &onset);
    let drawn = figures(&sel.region, &streamed, &warn, opts)?;
    streamed.files.extend(drawn);
    let seconds = started.elapsed().as_secs_f64();
    let plotted: Vec<f64> = streamed.plots.iter().map(|d| d.time).collect();
    let written = summary(
        log_path,
        &sel,
        &streamed.series,
        &warn,
        &plotted,
        opts,
        seconds,
    )?;
    streamed.files.push(written);
    Ok(Report {
        series: streamed.series,
        warning: warn,
        region: sel.region,
        plotted,
        files: streamed.files,
        seconds,
    })
}

/// The Betti grid: ε in [0, threshold] for Rips, −f/⟨f⟩ in [−4, 0] for force.
pub fn grid_for(o: &FiltrationOptions) -> Grid {
    match o.kind {
        filtration::Filtration::Rips => Grid::linspace(0.0, o.threshold, 61),
        filtration::Filtration::Force => Grid::linspace(-4.0, 0.0, 41),
    }
}

// ---- open and select -------------------------------------------------------

/// The log, its region and the frames to analyse.
struct Selection {
    log: Log,
    /// What a reader of the results must know about the log.
    status: Option<String>,
    region: Region,
    /// The analysed frames' times, ns, in order (never empty).
    selected: Vec<u64>,
    /// The frames that get figures, ns.
    plot_ns: HashSet<u64>,
}

fn open_and_select(log_path: &Path, opts: &AnalyzeOptions) -> Result<Selection, AnalysisError> {
    let log = Log::open(log_path)?;
    let status = status_note(&log);
    if let Some(note) = &status {
        eprintln!("note: {note}");
    }
    let region = default_region(&log, opts.region.as_deref())?;
    let needed = if opts.links == Links::Bonds {
        Topic::Bonds
    } else {
        Topic::Contacts
    };
    if log.message_count(needed) == 0 {
        return Err(crate::replay::window::missing_topic(&log, needed).into());
    }
    let selected = crate::replay::window::select_frames(&log, opts.window, opts.every.max(1))?;
    let plot_ns = plot_frames(&selected, opts.plot_times.as_deref());
    Ok(Selection {
        log,
        status,
        region,
        selected,
        plot_ns,
    })
}

/// `--region`, or `slope-top` if the scene has it, else everything.
fn default_region(log: &Log, text: Option<&str>) -> Result<Region, AnalysisError> {
    let scene = log.scene();
    match text {
        Some(t) => Region::resolve(t, scene),
        None if scene.regions.iter().any(|r| r.name == "slope-top") => {
            Region::resolve("slope-top", scene)
        }
        None => Ok(Region::everything()),
    }
}

/// The selected frames nearest `times`, or the first, middle and last.
fn plot_frames(selected: &[u64], times: Option<&[f64]>) -> HashSet<u64> {
    match times {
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
    }
}

// ---- members ---------------------------------------------------------------

/// The network options; a material region's members are the particles in it
/// at the log's first frame.
fn members(sel: &Selection, opts: &AnalyzeOptions) -> Result<NetworkOptions, AnalysisError> {
    let members = match opts.region_frame {
        RegionFrame::Space => None,
        RegionFrame::Material => sel
            .log
            .frames(Window::ALL)?
            .next()
            .transpose()?
            .map(|f| network::members_of(&f.particles, &sel.region)),
    };
    Ok(NetworkOptions {
        region: sel.region.clone(),
        links: opts.links,
        threshold: opts.force_threshold,
        nodes: opts.nodes,
        members,
    })
}

// ---- batches ---------------------------------------------------------------

/// One analysed frame.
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

/// What the batches leave for the figures and the summary.
struct Streamed {
    /// Per-frame indicators, in time order.
    series: Vec<Indicators>,
    /// The frames that get figures.
    plots: Vec<Done>,
    /// `barcodes.json` and `indicators.csv`.
    files: Vec<PathBuf>,
}

/// A batch of frames read from the log, or the error that ended the reading.
type Batch = Result<Vec<Frame>, AnalysisError>;

/// Analyses the selected frames batch by batch, streaming `barcodes.json`
/// and `indicators.csv`.
fn batches(
    log_path: &Path,
    sel: &Selection,
    net_opts: &NetworkOptions,
    opts: &AnalyzeOptions,
) -> Result<Streamed, AnalysisError> {
    let grid = grid_for(&opts.filtration);
    let mut streams = Streams::create(log_path, &sel.region, &grid, opts)?;
    let bar = crate::progress::frames_bar("analyze", sel.selected.len(), opts.progress);
    let window = Window {
        start_ns: sel.selected[0],
        end_ns: sel.selected[sel.selected.len() - 1] + 1,
    };
    let frames = sel.log.frames(window)?;
    let wanted: HashSet<u64> = sel.selected.iter().copied().collect();
    let mut series: Vec<Indicators> = Vec::with_capacity(sel.selected.len());
    let mut plots: Vec<Done> = Vec::new();
    let mut prev: Option<Barcode> = None;
    let batch = opts.batch.max(1);
    // A reader thread decodes the next batch while this one is analysed
    // (one batch ahead), so the log's serial decoding overlaps the parallel work.
    std::thread::scope(|scope| -> Result<(), AnalysisError> {
        let (tx, rx) = std::sync::mpsc::sync_channel::<Batch>(1);
        let wanted = &wanted;
        scope.spawn(move || read_ahead(frames, wanted, batch, tx));
        for chunk in rx {
            let chunk = chunk?;
            if chunk.is_empty() {
                break;
            }
            let done: Vec<Result<Done, AnalysisError>> = chunk
                .par_iter()
                .map(|f| analyse_frame(f, sel, net_opts, opts))
                .collect();
            drop(chunk);
            let done: Vec<Done> = done.into_iter().collect::<Result<_, _>>()?;
            let inds = indicators_of(&done, prev.as_ref(), opts.distances, &grid);
            streams.append(&done, &inds)?;
            bar.inc(done.len() as u64);
            series.extend(inds.into_iter().map(|(ind, _)| ind));
            prev = done.last().map(|d| d.barcode.clone());
            plots.extend(done.into_iter().filter(|d| d.plot));
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    Ok(Streamed {
        series,
        plots,
        files: streams.finish()?,
    })
}

/// Sends the `wanted` frames in batches of `batch`; an empty batch ends the
/// stream. A closed channel means the consumer stopped early (an error
/// downstream).
fn read_ahead(
    mut frames: impl Iterator<Item = Result<Frame, crate::replay::ReplayError>>,
    wanted: &HashSet<u64>,
    batch: usize,
    tx: SyncSender<Batch>,
) {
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
        let last = chunk.is_empty();
        if tx.send(Ok(chunk)).is_err() || last {
            return;
        }
    }
}

/// A frame's network, located barcode and `barcodes.json` entry (run in
/// parallel over a batch).
fn analyse_frame(
    f: &Frame,
    sel: &Selection,
    net_opts: &NetworkOptions,
    opts: &AnalyzeOptions,
) -> Result<Done, AnalysisError> {
    let radius = &sel.log.scene().radius;
    let net = network::build(f, radius, net_opts);
    let located =
        filtration::located(&net, &opts.filtration).map_err(|source| AnalysisError::Topo {
            time: f.time,
            source,
        })?;
    let plot = sel.plot_ns.contains(&time_to_ns(f.time).unwrap_or(0));
    let particles = if plot {
        region_particles(f, net_opts, radius)
    } else {
        vec![]
    };
    let json = frame_json(f, &net, &located);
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
}

/// The region's particles of a figure frame: centre and radius.
fn region_particles(f: &Frame, net_opts: &NetworkOptions, radius: &[f64]) -> Vec<([f64; 2], f64)> {
    let p = &f.particles;
    let inside = |i: usize| match &net_opts.members {
        Some(m) => m.get(i).copied().unwrap_or(false),
        None => net_opts.region.contains(p.x[i] as f64, p.y[i] as f64),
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
}

/// The frame's entry of `barcodes.json`.
fn frame_json(f: &Frame, net: &Network, located: &crate::topo::Located) -> String {
    let mut obj = json!({"time": f.time, "step": f.step, "nodes": net.len(), "region_particles": net.region_particles, "edges": net.edges.len(),
        "mean_diameter_mm": net.mean_diameter() * 1e3});
    if let (Value::Object(m), Value::Object(b)) = (&mut obj, located.barcode.to_json()) {
        m.extend(b);
    }
    // the located bars written straight to text (through a `Value` they
    // cost more than the barcode itself)
    let mut json = obj.to_string();
    json.pop();
    json.push_str(",\"h1_bars\":");
    json.push_str(
        &serde_json::to_string(&places::placed(&located.h1, net)).unwrap_or_else(|_| "[]".into()),
    );
    json.push('}');
    json
}

/// The batch's indicators and their CSV rows; the first frame's distances
/// are to `prev`, the last frame of the batch before.
fn indicators_of(
    done: &[Done],
    prev: Option<&Barcode>,
    distances: bool,
    grid: &Grid,
) -> Vec<(Indicators, String)> {
    (0..done.len())
        .into_par_iter()
        .map(|i| {
            let d = &done[i];
            let p = if !distances {
                None
            } else if i == 0 {
                prev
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
                grid,
            );
            let row = indicators::csv_row(&ind);
            (ind, row)
        })
        .collect()
}

/// `barcodes.json` and `indicators.csv`, written as the batches finish.
struct Streams {
    barcodes: OutFile,
    csv: OutFile,
    first_frame: bool,
}

impl Streams {
    /// Both files, with their headers.
    fn create(
        log_path: &Path,
        region: &Region,
        grid: &Grid,
        opts: &AnalyzeOptions,
    ) -> Result<Streams, AnalysisError> {
        let fo = opts.filtration;
        let mut barcodes = OutFile::create(opts.out.join("barcodes.json"))?;
        barcodes.put(format!(
            "{{\"log\": {}, \"filtration\": \"{}\", \"max_dim\": {}, \"threshold\": {}, \"region\": {}, \"links\": \"{:?}\", \"frames\": [\n",
            json!(log_path.display().to_string()),
            fo.kind.name(),
            fo.max_dim,
            fo.threshold,
            region_json(region),
            opts.links
        ).as_bytes())?;
        let mut csv = OutFile::create(opts.out.join("indicators.csv"))?;
        csv.put(indicators::csv_header(fo.max_dim, grid).as_bytes())?;
        csv.put(b"\n")?;
        Ok(Streams {
            barcodes,
            csv,
            first_frame: true,
        })
    }

    /// A batch's entries and rows.
    fn append(&mut self, done: &[Done], inds: &[(Indicators, String)]) -> Result<(), FileError> {
        for (d, (_, row)) in done.iter().zip(inds) {
            self.barcodes
                .put(if self.first_frame { b"  " } else { b",\n  " })?;
            self.first_frame = false;
            self.barcodes.put(d.json.as_bytes())?;
            self.csv.put(row.as_bytes())?;
            self.csv.put(b"\n")?;
        }
        Ok(())
    }

    /// Closes the frame list; both paths.
    fn finish(mut self) -> Result<Vec<PathBuf>, FileError> {
        self.barcodes.put(b"\n]}\n")?;
        Ok(vec![self.barcodes.finish()?, self.csv.finish()?])
    }
}

// ---- figures ---------------------------------------------------------------

fn eps_label(o: &FiltrationOptions) -> &'static str {
    match o.kind {
        filtration::Filtration::Rips => "ε (diameters)",
        filtration::Filtration::Force => "−f/⟨f⟩",
    }
}

/// The barcode and network figure of each plotted frame, then the Betti
/// heat map and the indicator time series.
fn figures(
    region: &Region,
    s: &Streamed,
    warn: &Warning,
    opts: &AnalyzeOptions,
) -> Result<Vec<PathBuf>, AnalysisError> {
    let mut files = Vec::new();
    for d in &s.plots {
        files.extend(frame_figures(d, region, opts)?);
    }
    let label = eps_label(&opts.filtration);
    let grid = grid_for(&opts.filtration);
    files.push(write_file(
        opts.out.join("betti.svg"),
        &figures::betti_heatmap(&s.series, &grid, label),
    )?);
    files.push(write_file(
        opts.out.join("indicators.svg"),
        &figures::timeseries_svg(&s.series, &indicator_panels(), warn.trigger_time),
    )?);
    Ok(files)
}

/// `barcode_<ms>ms.svg` and `network_<ms>ms.svg` of one frame.
fn frame_figures(
    d: &Done,
    region: &Region,
    opts: &AnalyzeOptions,
) -> Result<[PathBuf; 2], AnalysisError> {
    let fo = opts.filtration;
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
            x_label: eps_label(&fo).into(),
            ..Default::default()
        },
    );
    let barcode = write_file(opts.out.join(format!("barcode_{ms:05}ms.svg")), &svg)?;
    let drawn: Vec<&LocatedBar> = d.h1.iter().filter(|b| opts.h1_drawn.keeps(b)).collect();
    let svg = figures::network_svg(
        &d.net,
        &d.particles,
        region,
        &format!("Force-chain network at {tag}"),
        &figures::H1Overlay {
            bars: &drawn,
            rule: &opts.h1_drawn.describe(),
        },
    );
    let network = write_file(opts.out.join(format!("network_{ms:05}ms.svg")), &svg)?;
    Ok([barcode, network])
}

/// The panels of `indicators.svg`, top to bottom.
fn indicator_panels() -> Vec<figures::Panel<'static>> {
    vec![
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
    ]
}

// ---- summary ---------------------------------------------------------------

/// `summary.json`: the request, the window analysed and the warning.
fn summary(
    log_path: &Path,
    sel: &Selection,
    series: &[Indicators],
    warn: &Warning,
    plotted: &[f64],
    opts: &AnalyzeOptions,
    seconds: f64,
) -> Result<PathBuf, AnalysisError> {
    let fo = opts.filtration;
    let summary = json!({
        "log": log_path.display().to_string(),
        "window": opts.window.to_string(),
        "every": opts.every.max(1),
        "frames_analysed": series.len(),
        "first_time": series.first().map(|s| s.time),
        "last_time": series.last().map(|s| s.time),
        "filtration": fo.kind.name(),
        "max_dim": fo.max_dim,
        "threshold": fo.threshold,
        "region": region_json(&sel.region),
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
        "log_status": sel.log.run_status().and_then(|m| m.get("status")),
        "log_note": sel.status,
        "plotted_times": plotted,
        "seconds": seconds,
    });
    let text = serde_json::to_string_pretty(&summary).unwrap_or_default();
    write_file(opts.out.join("summary.json"), &text)
}

// ---- the output directory --------------------------------------------------

fn write_file(path: PathBuf, text: &str) -> Result<PathBuf, AnalysisError> {
    let mut o = OutFile::create(path)?;
    o.put(text.as_bytes())?;
    Ok(o.finish()?)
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

/// `out`, cleared of an earlier analysis's outputs, and created.
fn prepare_out(out: &Path) -> Result<(), AnalysisError> {
    clear_stale_outputs(out)?;
    std::fs::create_dir_all(out).map_err(|e| FileError::new(out, e))?;
    Ok(())
}

/// Removes the outputs of an earlier `analyze` from `out`, so that no figure
/// of another window survives next to the new results; refuses a directory
/// that holds anything else.
fn clear_stale_outputs(out: &Path) -> Result<(), AnalysisError> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(()); // a new directory
    };
    let write_err = |source| FileError::new(out, source);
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

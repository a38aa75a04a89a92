//! `slope-topo export-viz`: a copy of a log with the viewer topics added.

use crate::analysis::network::ForceThreshold;
use crate::analysis::places::H1Filter;
use crate::analysis::run::WindowSpec;
use crate::record::McapSink;
use crate::viz::builder::VizOptions;
use crate::viz::export::{export_viz, ExportOptions, H1Source};
use crate::viz::{self, LiveView, VizError, VizSink, DEFAULT_EVERY};
use std::path::PathBuf;

/// Arguments of `slope-topo export-viz`.
#[derive(Debug, clap::Args)]
pub struct ExportVizArgs {
    /// The log to read (`slope-sim record` output).
    pub input: PathBuf,
    /// The copy to write, with `/viz/*` and `/tf` added.
    pub output: PathBuf,
    /// Draw every Nth recorded frame of the window.
    #[arg(long, default_value_t = DEFAULT_EVERY)]
    pub every: u64,
    /// Frames to draw: one time (`0.6s`, the nearest frame) or a range (`0.2s..1s`, inclusive).
    #[arg(long, default_value = "0s..1e9s")]
    pub window: WindowSpec,
    /// Force chains drawn: contacts with force ≥ the frame's mean (`mean`, the strong network), ≥ VALUE N, or all (`none`).
    #[arg(long, default_value = "mean")]
    pub force_threshold: ForceThreshold,
    /// Speed at the top of the colour map, m/s (default: the plate's speed).
    #[arg(long)]
    pub speed_max: Option<f64>,
    /// Also write a viewer layout whose camera is fitted to the material over the window (docs/viewer.md).
    #[arg(long, value_name = "FILE")]
    pub layout_out: Option<PathBuf>,
    /// Draw the located H1 bars of this `slope-topo analyze` output (its directory or barcodes.json) on /viz/h1, at the frames it read.
    #[arg(long, value_name = "DIR")]
    pub analysis: Option<PathBuf>,
    /// With --analysis: draw the bars at least this long (death − birth, the filtration's units: mean diameters for `rips`).
    #[arg(long, default_value_t = 0.5, requires = "analysis")]
    pub h1_min_persistence: f64,
    /// With --analysis: draw only the finite bars dying beyond this value (the study's ε = 1.5 for `rips`).
    #[arg(long, allow_negative_numbers = true, requires = "analysis")]
    pub h1_beyond: Option<f64>,
}

/// Runs `export-viz` (which checks the options) and prints what it wrote.
pub fn run(a: &ExportVizArgs) -> Result<(), VizError> {
    let h1 = a.analysis.as_ref().map(|dir| H1Source {
        analysis: dir.clone(),
        filter: H1Filter {
            beyond: a.h1_beyond,
            min_persistence: a.h1_min_persistence,
        },
    });
    let opts = ExportOptions {
        every: a.every,
        window: a.window,
        viz: VizOptions {
            threshold: a.force_threshold,
            speed_max: a.speed_max,
        },
        layout_out: a.layout_out.clone(),
        h1,
    };
    let r = export_viz(&a.input, &a.output, &opts)?;
    let added = r.output_bytes as f64 / r.input_bytes.max(1) as f64 - 1.0;
    println!(
        "{} frames drawn ({} viewer messages), {} messages copied{}{} → {} ({:.2} MB, {:+.1} % against {:.2} MB)",
        r.frames,
        r.viz_messages,
        r.copied,
        if r.outside_window > 0 {
            format!(", {} outside the window left out", r.outside_window)
        } else {
            String::new()
        },
        if r.replaced > 0 {
            format!(", {} earlier viewer messages replaced", r.replaced)
        } else {
            String::new()
        },
        a.output.display(),
        r.output_bytes as f64 / 1e6,
        100.0 * added,
        r.input_bytes as f64 / 1e6
    );
    if let Some(p) = &a.layout_out {
        println!(
            "layout fitted to the material over the window → {}",
            p.display()
        );
    }
    Ok(())
}

/// The viewer flags of `slope-sim record`.
#[derive(Debug, Clone, clap::Args)]
pub struct RecordVizArgs {
    /// Also write the viewer topics (/viz/*, /tf) every N recorded frames (docs/viewer.md).
    #[arg(long)]
    pub viz_every: Option<u64>,
    /// Stream the viewer topics and /dem/stats on HOST:PORT, e.g. 127.0.0.1:8765 (cargo feature `live`).
    #[arg(long)]
    pub live: Option<String>,
    /// With --viz-every or --live: write a viewer layout whose camera is fitted to this run's scene.
    #[arg(long, value_name = "FILE")]
    pub layout_out: Option<PathBuf>,
}

impl RecordVizArgs {
    /// Checks the flags before a run starts (and before the log is created).
    pub fn check(&self) -> anyhow::Result<()> {
        if self.viz_every == Some(0) {
            anyhow::bail!(
                "--viz-every 0: must be at least 1 (leave it out for no viewer topics in the log)"
            );
        }
        if let Some(path) = &self.layout_out {
            if self.viz_every.is_none() && self.live.is_none() {
                anyhow::bail!(
                    "--layout-out {}: the layout shows the viewer topics; add --viz-every N or --live HOST:PORT, or write it later with `slope-topo export-viz LOG COPY --layout-out FILE`",
                    path.display()
                );
            }
            viz::layout::check_path(path).map_err(anyhow::Error::msg)?;
        }
        if let Some(address) = &self.live {
            viz::live::parse_address(address).map_err(anyhow::Error::msg)?;
            if !cfg!(feature = "live") {
                anyhow::bail!("--live needs the WebSocket server, which this build does not have: build with `cargo build --release --features live`");
            }
        }
        Ok(())
    }

    /// The sink of the run: viewer topics every N frames into `log` (none
    /// without `--viz-every`), every frame to a live viewer (announced on
    /// stderr) while one is subscribed, and the layout with `--layout-out`.
    pub fn sink<'a>(&self, log: &'a mut McapSink) -> anyhow::Result<VizSink<&'a mut McapSink>> {
        self.check()?;
        let view = match &self.live {
            Some(address) => {
                let view = LiveView::start(address).map_err(anyhow::Error::msg)?;
                let (host, _) = viz::live::parse_address(address).map_err(anyhow::Error::msg)?;
                eprintln!(
                    "live view on ws://{host}:{} (in Foxglove: Open connection, Foxglove WebSocket)",
                    view.port()
                );
                Some(view)
            }
            None => None,
        };
        let sink = VizSink::new(
            log,
            self.viz_every.unwrap_or(0),
            view,
            VizOptions::default(),
        );
        Ok(match &self.layout_out {
            Some(path) => sink.with_layout(path.clone()),
            None => sink,
        })
    }
}

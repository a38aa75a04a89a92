//! `slope-topo analyze`: force-chain topology of a recorded window; the
//! arguments, turned into [`AnalyzeOptions`], and a short report.

use crate::analysis::baseline::BaselineRule;
use crate::analysis::filtration::{Filtration, FiltrationOptions};
use crate::analysis::indicators::H1_CUT;
use crate::analysis::network::{ForceThreshold, Links, NodeRule, RegionFrame};
use crate::analysis::places::H1Filter;
use crate::analysis::run::{analyze, AnalyzeOptions, WindowSpec};
use crate::analysis::warning::WarningRule;
use crate::analysis::AnalysisError;
use std::path::PathBuf;

super::value_enum!(Filtration {
    Rips => "rips", "Vietoris–Rips on node centres, ε in mean diameters";
    Force => "force", "Flag complex of the network by decreasing normal force (−f/⟨f⟩)";
});

super::value_enum!(Links {
    Contacts => "contacts", "Particle–particle contacts in compression (default)";
    Bonds => "bonds", "Intact bonds";
    Both => "both", "Both; one link per pair";
});

super::value_enum!(NodeRule {
    Loaded => "loaded", "Particles that carry at least one kept link";
    All => "all", "Every particle of the region";
});

super::value_enum!(RegionFrame {
    Material => "material", "The particles in the region at the log's first frame, followed";
    Space => "space", "The particles in the region's box at each frame";
});

/// Arguments of `slope-topo analyze`.
#[derive(Debug, clap::Args)]
pub struct AnalyzeArgs {
    /// The log (`slope-sim record` output).
    pub log: PathBuf,
    /// One time (`0.6s`: the recorded frame nearest it) or a range (`0.2s..1.0s`, inclusive).
    #[arg(long, default_value = "0s..1e9s")]
    pub window: WindowSpec,
    /// Analyse every Nth frame of the range.
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// `rips`: node centres, ε in mean diameters; `force`: flag complex by decreasing normal force.
    #[arg(long, value_enum, default_value_t = Filtration::Rips)]
    pub filtration: Filtration,
    /// Highest homology dimension (0–2).
    #[arg(long, default_value_t = 1)]
    pub max_dim: usize,
    /// Rips threshold in mean particle diameters.
    #[arg(long, default_value_t = 3.0)]
    pub threshold: f64,
    /// A scene region name (e.g. `slope-top`) or a box `x0:x1,y0:y1` in mm; default `slope-top` if the scene has it, else everything.
    /// A box may start with a minus sign (`--region -80:-40,0:50`).
    #[arg(long, allow_hyphen_values = true)]
    pub region: Option<String>,
    /// Which links make the network.
    #[arg(long, value_enum, default_value_t = Links::Contacts)]
    pub links: Links,
    /// Keep links with force ≥ VALUE (N), or ≥ the frame's mean (`mean`: the strong network).
    #[arg(long, default_value = "none")]
    pub force_threshold: ForceThreshold,
    /// Output directory.
    #[arg(long, default_value = "analysis")]
    pub out: PathBuf,
    /// Frames that get barcode/network figures, e.g. `0.2s,0.6s,1s` (default: first, middle, last).
    #[arg(long, value_delimiter = ',', value_parser = crate::units::parse_time)]
    pub plot_times: Option<Vec<f64>>,
    /// Early warning: multiples of the baseline's frame-to-frame noise (robust sd) above its median.
    #[arg(long, default_value_t = 3.0)]
    pub warn_k: f64,
    /// Early warning: consecutive frames above the level.
    #[arg(long, default_value_t = 3)]
    pub warn_persist: usize,
    /// Early warning: the baseline ends at the first bond break farther than this from the plate, in mean diameters.
    #[arg(long, default_value_t = 2.0)]
    pub warn_break_away: f64,
    /// Early warning: the baseline ends when the plate force first reaches this fraction of its peak.
    #[arg(long, default_value_t = 0.5)]
    pub warn_force_fraction: f64,
    /// Which region particles are nodes: `loaded` (they carry a kept link) or `all`.
    #[arg(long, value_enum, default_value_t = NodeRule::Loaded)]
    pub nodes: NodeRule,
    /// `material`: the particles in the region at the log's first frame, followed; `space`: those in the box at each frame.
    #[arg(long, value_enum, default_value_t = RegionFrame::Material)]
    pub region_frame: RegionFrame,
    /// Frames per parallel batch (memory is a few batches).
    #[arg(long, default_value_t = 32)]
    pub batch: usize,
    /// Skip the bottleneck/W1 distances to the previous frame (their columns stay empty).
    #[arg(long)]
    pub no_distances: bool,
    /// The network figures draw the located H1 bars dying beyond this value (default: 1.5, the study's ε, with `rips`; no cut with `force`).
    #[arg(long, allow_negative_numbers = true)]
    pub h1_beyond: Option<f64>,
    /// The network figures draw the located H1 bars at least this long (death − birth).
    #[arg(long, default_value_t = 0.0)]
    pub h1_min_persistence: f64,
    /// No progress bar.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `analyze` (which checks the options) and prints a short report on stdout.
pub fn run(a: &AnalyzeArgs) -> Result<(), AnalysisError> {
    // the figures' default cut is the study's ε, which only `rips` measures
    let default_beyond = (a.filtration == Filtration::Rips).then_some(H1_CUT);
    let opts = AnalyzeOptions {
        window: a.window,
        every: a.every,
        filtration: FiltrationOptions {
            kind: a.filtration,
            max_dim: a.max_dim,
            threshold: a.threshold,
        },
        region: a.region.clone(),
        links: a.links,
        force_threshold: a.force_threshold,
        out: a.out.clone(),
        plot_times: a.plot_times.clone(),
        warning: WarningRule {
            k: a.warn_k,
            persist: a.warn_persist,
            baseline: BaselineRule {
                away_d: a.warn_break_away,
                force_fraction: a.warn_force_fraction,
            },
        },
        nodes: a.nodes,
        region_frame: a.region_frame,
        batch: a.batch,
        progress: !a.quiet,
        distances: !a.no_distances,
        h1_drawn: H1Filter {
            beyond: a.h1_beyond.or(default_beyond),
            min_persistence: a.h1_min_persistence,
        },
    };
    let r = analyze(&a.log, &opts)?;
    let sparse = r.series.iter().filter(|s| s.nodes < 2).count();
    if sparse > 0 {
        eprintln!(
            "note: {sparse} of {} frames have fewer than 2 nodes in region {} (their barcodes are empty or a single H0 bar); widen --region or lower --force-threshold",
            r.series.len(),
            r.region.name
        );
    }
    let (t0, t1) = (
        r.series.first().map_or(0.0, |s| s.time),
        r.series.last().map_or(0.0, |s| s.time),
    );
    println!(
        "analysed {} frames [{t0:.4} s, {t1:.4} s] of {} in {:.2} s; region {}; {} filtration",
        r.series.len(),
        a.log.display(),
        r.seconds,
        r.region.name,
        a.filtration.name()
    );
    println!("{}", r.warning.line());
    println!("wrote {} files to {}", r.files.len(), a.out.display());
    Ok(())
}

//! What `analyze` is asked to do ([`AnalyzeOptions`]), and the check that
//! the request makes sense before a frame is read.

use super::filtration::FiltrationOptions;
use super::indicators;
use super::network::{ForceThreshold, Links, NodeRule, RegionFrame};
use super::places::H1Filter;
use super::warning::WarningRule;
use super::AnalysisError;
use crate::replay::window::WindowSpec;
use std::path::PathBuf;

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

impl AnalyzeOptions {
    /// The filtration, the warning's baseline and the drawn bars, checked;
    /// the error names the option and how to write it.
    pub fn validate(&self) -> Result<(), AnalysisError> {
        self.filtration.validate()?;
        self.warning.baseline.validate()?;
        self.h1_drawn.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_pass_and_each_bad_value_is_named() {
        assert!(AnalyzeOptions::default().validate().is_ok());
        let named = |o: AnalyzeOptions| match o.validate() {
            Err(AnalysisError::BadOption { option, .. }) => option,
            other => panic!("expected a bad option, got {other:?}"),
        };
        let d = AnalyzeOptions::default;
        let mut o = d();
        o.filtration.threshold = 0.0;
        assert_eq!(named(o), "--threshold");
        let mut o = d();
        o.filtration.max_dim = 3;
        assert_eq!(named(o), "--max-dim");
        let mut o = d();
        o.warning.baseline.away_d = f64::NAN;
        assert_eq!(named(o), "--warn-break-away");
        let mut o = d();
        o.warning.baseline.force_fraction = 0.0;
        assert_eq!(named(o), "--warn-force-fraction");
        let mut o = d();
        o.h1_drawn.beyond = Some(f64::INFINITY);
        assert_eq!(named(o), "--h1-beyond");
        let mut o = d();
        o.h1_drawn.min_persistence = -1.0;
        assert_eq!(named(o), "--h1-min-persistence");
    }
}

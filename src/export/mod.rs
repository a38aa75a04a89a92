//! `slope-topo export`: a log's frames for tools outside slope (docs/export.md).
//!
//! - [`vtk`]: VTK XML PolyData, one `.vtp` per frame plus a `.pvd` time
//!   series (ParaView opens the `.pvd` as one animation).
//! - [`csv`]: long-format tables, one row per particle or link per frame
//!   (`pandas.read_csv` with no options).
//! - [`links`]: the links of a frame (contacts and intact bonds) and where a
//!   wall or plate contact touches its partner.
//!
//! The subcommand's arguments are in `crate::cli::export`.
//!
//! Frames are chosen as by `slope-topo analyze` ([`crate::replay::window`])
//! and streamed: memory holds one frame and the log's broken bonds.

pub mod csv;
mod error;
pub mod links;
pub mod vtk;

pub use error::ExportError;

use crate::kinematics::bonds::BrokenBond;
use crate::record::{time_to_ns, Record, Topic};
use crate::replay::window::{select_frames, WindowSpec};
use crate::replay::{Frame, Log, Window};
use links::Link;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// What `export` writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportFormat {
    /// VTK XML PolyData: `frame_NNNNNN.vtp` per frame and `frames.pvd` (ParaView).
    Vtk,
    /// `particles.csv`, `links.csv` and `broken_bonds.csv` in long format (pandas).
    Csv,
}

/// Everything `export` needs besides the log.
#[derive(Debug, Clone)]
pub struct ExportOptions {
    /// The output format.
    pub format: ExportFormat,
    /// The frames, as `analyze --window`.
    pub window: WindowSpec,
    /// Every Nth frame of the window, as `analyze --every` (0 counts as 1).
    pub every: usize,
    /// Output directory (created if missing).
    pub out: PathBuf,
    /// Show a progress bar on stderr.
    pub progress: bool,
}

/// What [`export`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportReport {
    /// Frames exported.
    pub frames: usize,
    /// Times of the first and the last exported frame, s.
    pub time_range: (f64, f64),
    /// Bonds broken up to the last exported frame.
    pub broken_bonds: usize,
    /// Files written.
    pub files: Vec<PathBuf>,
}

/// One exported frame with what the writers need besides it.
pub struct FrameView<'a> {
    /// The frame, as the replay joins it.
    pub frame: &'a Frame,
    /// Its contacts, then its intact bonds, checked against the scene.
    pub links: &'a [Link],
    /// The bonds broken at or before the frame's time, in time order.
    pub broken: &'a [BrokenBond],
}

/// A writer of one output format, fed frame by frame.
trait FrameWriter {
    fn frame(&mut self, view: &FrameView) -> Result<(), ExportError>;
    /// Ends the output; returns the files written.
    fn finish(self: Box<Self>, all_broken: &[BrokenBond]) -> Result<Vec<PathBuf>, ExportError>;
}

/// Every `BOND_BROKEN` event of the log with log time up to `end_ns`, in time order.
fn broken_bonds(log: &Log, end_ns: u64) -> Result<Vec<BrokenBond>, ExportError> {
    if log.message_count(Topic::Events) == 0 {
        return Ok(Vec::new());
    }
    let window = Window {
        start_ns: 0,
        end_ns: end_ns.saturating_add(1),
    };
    let mut out = Vec::new();
    for r in log.messages(window, &[Topic::Events])? {
        if let Record::Event(e) = r? {
            out.extend(BrokenBond::from_event(&e));
        }
    }
    out.sort_by(|a, b| a.time.total_cmp(&b.time));
    Ok(out)
}

/// Exports the frames of `log_path` that `opts` selects into `opts.out`.
pub fn export(log_path: &Path, opts: &ExportOptions) -> Result<ExportReport, ExportError> {
    let log = Log::open(log_path)?;
    let selected = select_frames(&log, opts.window, opts.every)?;
    let wanted: HashSet<u64> = selected.iter().copied().collect();
    let (first_ns, last_ns) = (selected[0], selected[selected.len() - 1]);
    let broken = broken_bonds(&log, last_ns)?;
    std::fs::create_dir_all(&opts.out).map_err(|e| crate::files::FileError::new(&opts.out, e))?;
    let mut writer: Box<dyn FrameWriter> = match opts.format {
        ExportFormat::Vtk => Box::new(vtk::VtkSeries::create(&opts.out, log.scene())?),
        ExportFormat::Csv => Box::new(csv::Tables::create(&opts.out)?),
    };
    let bar = crate::progress::frames_bar("export", selected.len(), opts.progress);
    let mut frames = 0usize;
    let mut time_range = (f64::NAN, f64::NAN);
    let window = Window {
        start_ns: first_ns,
        end_ns: last_ns + 1,
    };
    for f in log.frames(window)? {
        let f = f?;
        let ns = time_to_ns(f.time).unwrap_or(u64::MAX);
        if !wanted.contains(&ns) {
            continue;
        }
        // Bonds broken at the frame's own step are already missing from its bond frame.
        let upto = broken.partition_point(|b| time_to_ns(b.time).is_some_and(|t| t <= ns));
        let links = links::links(log.scene(), &f).map_err(|what| ExportError::Inconsistent {
            path: log_path.display().to_string(),
            time: f.time,
            what,
        })?;
        writer.frame(&FrameView {
            frame: &f,
            links: &links,
            broken: &broken[..upto],
        })?;
        if frames == 0 {
            time_range.0 = f.time;
        }
        time_range.1 = f.time;
        frames += 1;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let files = writer.finish(&broken)?;
    Ok(ExportReport {
        frames,
        time_range,
        broken_bonds: broken.len(),
        files,
    })
}

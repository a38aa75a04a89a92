//! Viewer topics: the log drawn for Foxglove-style viewers (Foxglove,
//! Lichtblick) with Foxglove's own schemas from the `foxglove` crate.
//!
//! | topic | schema | content |
//! | --- | --- | --- |
//! | `/viz/particles` | `foxglove.SceneUpdate` | a sphere per particle (diameter 2r), coloured by speed |
//! | `/viz/force_chains` | `foxglove.SceneUpdate` | LINE_LISTs above the spheres, one per force class (width and colour) |
//! | `/viz/broken_bonds` | `foxglove.SceneUpdate` | a marker at every bond broken so far (magenta tension, cyan shear) |
//! | `/viz/monitor` | `foxglove.SceneUpdate` | the monitoring point's tagged grains (rings) and its disc, with their mean |
//! | `/viz/monitor_tagged` | JSON `slope.TaggedMonitor` | the tagged grains' mean y-velocity, for the plots |
//! | `/viz/slip` | `foxglove.SceneUpdate` | the slip surface `kinematics` traces, its chord, exit and class |
//! | `/viz/h1` | `foxglove.SceneUpdate` | the located H1 bars of an analysis (`export-viz --analysis`) |
//! | `/viz/plate` | `foxglove.SceneUpdate` | the plate as a box, above everything else |
//! | `/tf` | `foxglove.FrameTransforms` | `world` → `slope`, identity |
//!
//! Everything is in frame `world`, in meters, with stable entity ids and
//! entity timestamps equal to the log time, stacked in z so that the plate
//! lies above every marker (`primitives::Heights`). The messages are drawn
//! from the recorded `/dem/*` frames only (the readings from the log's first
//! frame on, as `slope-topo kinematics` reads them), so recording them
//! (`slope-sim record --viz-every N`) and exporting them later (`slope-topo
//! export-viz`) give the same bytes; `/viz/h1` needs an analysis and is
//! exported only.
//!
//! One concept per module:
//! - [`topic`]: the topics, their schemas, the frame id.
//! - `primitives`: poses, colours, timestamps, the entity every topic publishes.
//! - `entities`: the entities of one frame.
//! - `readings`: the study's readings as entities (slip, monitor, H1 bars).
//! - `finite`: the output guard (no NaN reaches a viewer topic).
//! - [`builder`]: [`VizBuilder`], the encoded messages of a frame.
//! - [`sink`]: [`VizSink`], viewer topics while recording.
//! - [`live`]: [`LiveView`], the WebSocket server (feature `live`).
//! - [`export`]: [`export_viz`], viewer topics added to a copy of a log.
//! - [`layout`]: the viewer layout of a log, its camera fitted to the scene.
//!
//! The `export-viz` subcommand and the viewer flags of `record` are in `crate::cli::viz`.

pub mod builder;
mod entities;
mod error;
pub mod export;
mod finite;
pub mod layout;
pub mod live;
mod primitives;
mod readings;
pub mod sink;
pub mod topic;

pub use builder::{VizBuilder, VizMessage, VizOptions};
pub use error::VizError;
pub use export::{export_viz, ExportOptions, ExportReport};
pub use live::LiveView;
pub use sink::{VizOut, VizSink};
pub use topic::{VizTopic, FRAME_ID};

/// Default decimation of `export-viz`: every N-th recorded frame. Every frame
/// added 18.7 % to `recordings/paper-b-short` and every 2nd 10.8 %
/// (docs/viewer.md); 2 keeps a margin under the
/// 25 % budget for frames with more motion than that early-loading log.
pub const DEFAULT_EVERY: u64 = 2;

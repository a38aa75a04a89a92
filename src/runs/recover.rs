//! `slope-topo recover` with the engine: [`crate::replay::recover()`] copies
//! what a damaged log still holds, and a log whose `/dem/scene` was lost gets
//! it back from its last intact checkpoint, restored into a world here.

use crate::record::pb;
use crate::replay::{RecoverReport, ReplayError};
use crate::sim::scene_message::scene_message;
use crate::sim::{World, WorldOptions};
use std::path::Path;

/// Rebuilds a cut or damaged log into a valid, finished one
/// ([`crate::replay::recover()`]), its scene rebuilt by
/// [`scene_from_checkpoint`] when it was lost.
pub fn recover(
    input: impl AsRef<Path>,
    output: impl AsRef<Path>,
) -> Result<RecoverReport, ReplayError> {
    crate::replay::recover(input, output, &scene_from_checkpoint)
}

/// The `/dem/scene` message of the run that saved `ck`, for a run that
/// started at `start_time_s`: the scene of the world the checkpoint restores,
/// with the start step counted back from the checkpoint's.
pub fn scene_from_checkpoint(ck: &pb::Checkpoint, start_time_s: f64) -> Result<pb::Scene, String> {
    let scene = crate::config::parse_toml(&ck.scene_toml, "the checkpoint's scene")
        .and_then(crate::config::Scene::resolve)
        .map_err(|e| format!("the checkpoint's scene does not resolve: {e}"))?;
    let (duration, frame_interval) = (scene.run.duration, scene.run.frame_interval);
    let w = World::restore(scene, ck, WorldOptions::default())
        .map_err(|e| format!("the checkpoint does not restore: {e}"))?;
    let mut msg = scene_message(&w, start_time_s + duration, frame_interval);
    msg.start_time = start_time_s;
    msg.start_step = ck
        .step
        .saturating_sub(((ck.time - start_time_s) / w.dt()).round().max(0.0) as u64);
    Ok(msg)
}

//! The paper's slope as a packed log, the file every load position starts
//! from: prepared ([`super::prepare`]), then recorded as its scene, one frame
//! and the checkpoint ([`super::recording`]).

use super::prepare::{prepare_paper, PackingGeometry, PrepareOptions};
use super::recording::{record_run, Hooks, RecordingOptions, Start};
use super::start::read_checkpoint;
use std::path::Path;

/// What [`write_packed`] wrote.
#[derive(Debug, Clone)]
pub struct Packed {
    /// Particles.
    pub particles: usize,
    /// Bonds formed.
    pub bonds: usize,
    /// Crest height, m.
    pub crest_height: f64,
    /// Kinetic energy at bonding, J.
    pub kinetic_energy: f64,
    /// Steps of all phases.
    pub steps: u64,
    /// Bytes of the log.
    pub bytes: u64,
}

/// Prepares the paper's slope and writes it to `out` as a packed log: the
/// scene, one frame and the checkpoint every load position starts from.
pub fn write_packed(opts: &PrepareOptions, out: &Path) -> anyhow::Result<Packed> {
    let prep = prepare_paper(opts)?;
    let recorded = record_run(
        RecordingOptions {
            // The scene, one frame and the checkpoint.
            start: Start::World {
                world: Box::new(prep.world),
                duration_s: 0.0,
                frame_interval_s: 0.0,
            },
            world: crate::sim::WorldOptions::default(), // the world is built
            until: None,
            dense_start: None,
            checkpoint_every: None,
            out: out.to_path_buf(),
            log: crate::record::McapOptions::default(),
            progress: false,
            phase_timing: false,
        },
        Hooks::default(),
        &std::sync::atomic::AtomicBool::new(false),
    )?;
    let (w, r) = recorded.into_result(|| format!("cannot write {}", out.display()))?;
    Ok(Packed {
        particles: w.p.len(),
        bonds: w.bonds.as_ref().map(|b| b.len()).unwrap_or(0),
        crest_height: prep.crest_height,
        kinetic_energy: prep.kinetic_energy,
        steps: prep.steps,
        bytes: r.bytes,
    })
}

/// Prepares the packing of `seed` and `geometry` into `path` (one thread),
/// unless a readable packing is already there.
pub fn ensure(path: &Path, seed: u64, geometry: PackingGeometry) -> anyhow::Result<()> {
    if path.exists() && read_checkpoint(path, None).is_ok() {
        return Ok(());
    }
    if let Some(dir) = path.parent() {
        crate::files::create_dir(dir)?;
    }
    write_packed(
        &PrepareOptions {
            threads: 1,
            seed,
            geometry,
            ..PrepareOptions::default()
        },
        path,
    )?;
    Ok(())
}

//! The engine fingerprint: a digest of what the engine computes on one short
//! canonical run, so that a study's records made by one engine are told
//! apart from another's. The canonical run is the committed packing
//! (`recordings/paper-packed/packed.mcap`, built into the binary) loaded at
//! B in the `soil` condition for [`CANONICAL_DURATION_S`], through the same
//! job as every study run ([`run_job`]); the digest covers every decoded
//! message of its log (scene, particles, contacts, plate, stats, events)
//! with the wall-clock fields blanked: the scene's `code_version` and the
//! stats' `steps_per_second` (the run metadata, which holds `wall_time_s`,
//! is not a message and is left out). Two binaries whose engines give the
//! same bits on that run share a fingerprint; a change of the physics, the
//! time step or the loading changes it.
//!
//! The digest is FNV-1a of 128 bits: it tells accidental changes apart, it
//! does not resist forgery.

use super::job::{run_job, RunJob};
use super::StudyError;
use crate::record::{Record, Topic};
use crate::replay::{Log, Window};
use anyhow::Context;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// The packing of the canonical run (the committed paper packing).
const CANONICAL_PACKING: &[u8] = include_bytes!("../../recordings/paper-packed/packed.mcap");

/// Simulated loading time of the canonical run, s: the plate reaches the
/// slope and the first bonds break.
pub const CANONICAL_DURATION_S: f64 = 5e-3;

/// FNV-1a, 128 bits.
#[derive(Debug, Clone)]
pub struct Digest(u128);

impl Default for Digest {
    fn default() -> Self {
        Digest(0x6c62_272e_07bb_0142_62b8_2175_6295_c58d)
    }
}

impl Digest {
    /// Feeds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
        for &b in bytes {
            self.0 ^= u128::from(b);
            self.0 = self.0.wrapping_mul(PRIME);
        }
    }

    /// Feeds one length-prefixed item (so that item boundaries count).
    pub fn item(&mut self, bytes: &[u8]) {
        self.update(&(bytes.len() as u64).to_le_bytes());
        self.update(bytes);
    }

    /// 32 hex digits.
    pub fn hex(&self) -> String {
        format!("{:032x}", self.0)
    }
}

/// The digest of a log's decoded messages, wall-clock fields blanked.
pub fn digest_log(log: &Log) -> anyhow::Result<String> {
    let mut d = Digest::default();
    let mut buf = Vec::new();
    for rec in log.messages(Window::ALL, &Topic::ALL)? {
        let mut rec = rec?;
        match &mut rec {
            Record::Scene(s) => s.code_version.clear(),
            Record::Stats(s) => s.steps_per_second = 0.0,
            _ => {}
        }
        buf.clear();
        rec.encode(&mut buf);
        d.item(rec.topic().name().as_bytes());
        d.item(&buf);
    }
    Ok(d.hex())
}

/// Runs the canonical run in `scratch` (created, and removed afterwards)
/// and returns its digest: the engine fingerprint. About a second of work.
pub fn engine_fingerprint(scratch: &Path) -> anyhow::Result<String> {
    std::fs::create_dir_all(scratch)
        .with_context(|| format!("cannot create {}", scratch.display()))?;
    let packing = scratch.join("packed.mcap");
    std::fs::write(&packing, CANONICAL_PACKING)
        .with_context(|| format!("cannot write {}", packing.display()))?;
    let job = RunJob {
        condition: "soil".into(),
        seed: None,
        position: "B".into(),
        packing,
        duration_s: CANONICAL_DURATION_S,
        frame_interval_s: 0.5e-3,
        smooth_s: 1e-3,
        dir: scratch.join("run"),
        variant: Default::default(),
        geometry: Default::default(),
        record: None,
        e_curve: false,
    };
    let row = run_job(&job, &AtomicBool::new(false))?;
    if row.run_status != "complete" {
        anyhow::bail!(
            "the canonical run of the engine fingerprint did not complete ({}): the engine cannot run the committed packing",
            row.run_status
        );
    }
    let digest = digest_log(&Log::open(job.log())?)?;
    let _ = std::fs::remove_dir_all(scratch);
    Ok(digest)
}

/// The engine fingerprint of this binary, computed in `out/fingerprint`.
pub fn fingerprint_in(out: &Path, progress: bool) -> Result<String, StudyError> {
    let t = Instant::now();
    let engine = engine_fingerprint(&out.join("fingerprint"))
        .map_err(|e| StudyError::Fingerprint { source: e.into() })?;
    if progress {
        eprintln!(
            "engine fingerprint {engine} ({:.1} s)",
            t.elapsed().as_secs_f64()
        );
    }
    Ok(engine)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_128_of_known_inputs() {
        // Reference values of FNV-1a 128 (the draft-eastlake-fnv test vectors).
        let hex = |s: &str| {
            let mut d = Digest::default();
            d.update(s.as_bytes());
            d.hex()
        };
        assert_eq!(hex(""), "6c62272e07bb014262b821756295c58d");
        assert_eq!(hex("a"), "d228cb696f1a8caf78912b704e4a8964");
        assert_eq!(hex("foobar"), "343e1662793c64bf6f0d3597ba446f18");
    }
}

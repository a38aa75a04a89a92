//! Sensitivity experiment, not a default: the paper slope loaded at one
//! position with the bond strengths (sigma_c, tau_c) scaled by a factor.
//! Usage: cargo run --release --example bond_strength_scale -- POS SCALE DURATION_S OUT [PACKED_LOG]
//! (PACKED_LOG: a `slope-sim prepare` output, default the committed packing).
//! One thread, the topics of `tools/slip_ensemble.sh`, so that two runs share
//! the two cores and `slope-topo kinematics` reads the log as the ensemble's.
use slope::cli_sim::{start_world_edited, SourceArgs};
use slope::record::{McapOptions, McapSink};
use slope::run::{record, RecordPlan};
use slope::sim::WorldOptions;
use std::sync::atomic::AtomicBool;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let (pos, scale, dur, out, packed) = match a.as_slice() {
        [pos, scale, dur, out] => (pos, scale, dur, out, "recordings/paper-packed/packed.mcap"),
        [pos, scale, dur, out, packed] => (pos, scale, dur, out, packed.as_str()),
        _ => anyhow::bail!(
            "usage: bond_strength_scale POS SCALE DURATION_S OUT [PACKED_LOG] (e.g. B 0.01 0.2 /tmp/b.mcap)"
        ),
    };
    let (pos, out) = (pos.clone(), out.clone());
    let scale: f64 = scale.parse()?;
    let dur: f64 = dur.parse()?;
    let src = SourceArgs {
        scene: None,
        preset: None,
        from: Some(packed.into()),
        at: None,
    };
    let edit = move |raw: &mut slope::config::raw::RawScene| {
        if let Some(b) = raw.bonds.as_mut() {
            b.normal_strength *= scale;
            b.shear_strength *= scale;
        }
    };
    let mut w = start_world_edited(
        &src,
        Some(&pos),
        Some(dur),
        WorldOptions {
            threads: 1,
            ..WorldOptions::default()
        },
        false,
        &edit,
    )?;
    let options = McapOptions {
        topics: "particles,bonds,plate,stats,events".parse()?,
        ..McapOptions::default()
    };
    let mut sink = McapSink::create(std::path::Path::new(&out), options)?;
    let plan = RecordPlan {
        end_time: dur,
        frame_interval: 1e-3,
        checkpoint_every: None,
        progress: false,
    };
    let r = record(&mut w, &mut sink, &plan, &AtomicBool::new(false));
    println!(
        "{pos} x{scale}: {:?}",
        r.map(|r| (r.steps, r.bonds_broken, r.outcome))
    );
    Ok(())
}

//! Sensitivity experiment, not a default: the paper slope loaded at one
//! position with the bond strengths (sigma_c, tau_c) scaled by a factor.
//! Usage: cargo run --release --example bond_strength_scale -- POS SCALE DURATION_S OUT
use slope::cli_sim::{start_world_edited, SourceArgs};
use slope::record::{McapOptions, McapSink};
use slope::run::{record, RecordPlan};
use slope::sim::WorldOptions;
use std::sync::atomic::AtomicBool;

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    let [pos, scale, dur, out] = a.as_slice() else {
        anyhow::bail!(
            "usage: bond_strength_scale POS SCALE DURATION_S OUT (e.g. B 0.01 0.2 /tmp/b.mcap)"
        );
    };
    let (pos, out) = (pos.clone(), out.clone());
    let scale: f64 = scale.parse()?;
    let dur: f64 = dur.parse()?;
    let src = SourceArgs {
        scene: None,
        preset: None,
        from: Some("recordings/paper-packed/packed.mcap".into()),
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
        WorldOptions::default(),
        false,
        &edit,
    )?;
    let mut sink = McapSink::create(std::path::Path::new(&out), McapOptions::default())?;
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

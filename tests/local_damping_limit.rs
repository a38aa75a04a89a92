//! Cundall local damping lowers the stability limit by sqrt(1 + alpha)
//! (timestep::local_damping_factor): on the loaded paper slope with
//! alpha = 0.7 a dt just under the lowered limit runs, and a dt that the
//! undamped bond limit would accept (0.96 of it) blows up.

mod common;

use slope::sim::{SimError, World, WorldOptions};

/// The loaded slope with local damping 0.7 and dt at `fraction` of its limit.
fn loaded_slope(fraction: f64, force_dt: bool) -> Result<World, SimError> {
    common::packed_slope_under_plate_with(
        0.05,
        WorldOptions {
            force_dt,
            ..WorldOptions::default()
        },
        |raw| {
            raw.run.local_damping = 0.7;
            raw.run.dt_fraction = Some(fraction);
        },
    )
}

#[test]
fn the_limit_includes_local_damping_and_holds_on_both_sides() {
    // Just under the lowered limit: stable.
    let mut w = loaded_slope(0.95, false).unwrap();
    let l = w.limits;
    assert!((l.damping - 1.0 / 1.7f64.sqrt()).abs() < 1e-15);
    assert!((l.critical - l.bond.min(l.rayleigh) * l.damping).abs() < 1e-20);
    assert!((l.fraction() - 0.95).abs() < 1e-12);
    w.run_steps(1500).expect("0.95 of the damped limit runs");
    assert!(w.last.kinetic_energy < 1e-4, "KE {}", w.last.kinetic_energy);
    // 1.25 x the lowered limit = 0.96 x the undamped one: refused ...
    let e = loaded_slope(1.25, false).err().expect("refused");
    assert!(e.to_string().contains("for local damping"), "{e}");
    // ... and, forced, it is indeed unstable: the watchdog stops it.
    let mut w = loaded_slope(1.25, true).unwrap();
    match w.run_steps(1500) {
        Err(SimError::EnergyRunaway { .. }) | Err(SimError::Overlap { .. }) => {}
        other => panic!("expected a blow-up, got {other:?}"),
    }
}

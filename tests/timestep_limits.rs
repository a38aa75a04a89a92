//! The step a run declares is the step it takes: a world restored from a
//! packing computes its limits from the scene that runs (its condition,
//! bonds and damping), not from the packing's logged ones, and every
//! override reaches the resolved scene and the limits.

use slope::presets::paper::{self, Condition};
use slope::runs::start::{start_world, RunSetup, Source};
use slope::sim::timestep::rayleigh_step;
use slope::sim::{World, WorldOptions};

fn packing() -> Source {
    Source {
        from: Some(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("recordings/paper-packed/packed.mcap"),
        ),
        ..Source::default()
    }
}

fn loaded_at_a<'a>(condition: Condition, edit: impl FnOnce(&mut RunSetup<'a>)) -> World {
    let mut setup = RunSetup {
        load_x_m: paper::load_position("A"),
        condition,
        duration_s: Some(1e-3),
        ..RunSetup::default()
    };
    edit(&mut setup);
    start_world(&packing(), &setup, WorldOptions::default(), false).unwrap()
}

/// The Rayleigh step of a 1.5 mm grain of Tab. 1's soil:
/// pi R sqrt(rho / G) / (0.1631 nu + 0.8766), computed here by hand.
fn paper_rayleigh_s() -> f64 {
    let (r, rho, g, nu): (f64, f64, f64, f64) = (1.5e-3, 2000.0, 469e6, 0.35);
    std::f64::consts::PI * r * (rho / g).sqrt() / (0.1631 * nu + 0.8766)
}

#[test]
fn soil_takes_the_rayleigh_step_of_its_softened_bonds() {
    let w = loaded_at_a(Condition::Soil, |_| {});
    let l = w.limits;
    // Every bond spring x 3e-4: the stiffness matrix scales, so 2/omega_max
    // grows by exactly 1/sqrt(3e-4) = 57.7 over Tab. 2's bonds, to 9.4 x Rayleigh.
    let printed = loaded_at_a(Condition::Literal, |_| {}).limits.bond;
    let scale = paper::SOIL_BOND_SCALE;
    assert!(
        (l.bond * scale.sqrt() / printed - 1.0).abs() < 1e-9,
        "{l:?}, printed {printed}"
    );
    assert!(l.bond > 9.0 * l.rayleigh, "{l:?}");
    assert_eq!(l.damping, 1.0, "soil has no local damping");
    assert_eq!(l.critical, l.rayleigh);
    assert!(
        (l.rayleigh / paper_rayleigh_s() - 1.0).abs() < 1e-12,
        "{l:?}"
    );
    assert!((l.rayleigh - 1.042e-5).abs() < 5e-9, "{l:?}");
    assert_eq!(l.dt, 0.7 * l.rayleigh);
    // What the run metadata and the scene message log.
    assert_eq!(w.scene.run.local_damping, 0.0);
    assert_eq!(w.scene.raw.run.dt_fraction, Some(0.7));
}

#[test]
fn literal_keeps_the_bond_limit_with_local_damping_s_factor() {
    let w = loaded_at_a(Condition::Literal, |_| {});
    let l = w.limits;
    let factor = 1.0 / 1.7f64.sqrt();
    assert!((l.damping - factor).abs() < 1e-15);
    assert!(l.bond < l.rayleigh, "{l:?}");
    assert_eq!(l.critical, l.bond * l.damping);
    // The packing's bond graph (Tab. 2's stiffnesses): 1.695e-6 s undamped.
    assert!((l.critical - 1.2983e-6).abs() < 5e-11, "{l:?}");
    assert_eq!(l.dt, 0.7 * l.critical);
}

#[test]
fn the_packing_restored_as_it_is_goes_on_with_its_logged_step() {
    // No load position: the checkpoint's own scene, unchanged.
    let w = start_world(
        &packing(),
        &RunSetup::default(),
        WorldOptions::default(),
        false,
    )
    .unwrap();
    let log = slope::replay::Log::open(packing().from.unwrap()).unwrap();
    let s = log.scene();
    assert_eq!(w.limits.dt, s.dt);
    assert_eq!(w.limits.critical, s.dt_critical);
    assert_eq!(w.limits.bond, s.dt_bond);
    assert_eq!(w.limits.rayleigh, s.dt_rayleigh);
    // Its own figures, recomputed from the restored state, are the logged
    // ones up to the settling since the bonds formed.
    assert!(
        (w.bond_limit() / s.dt_bond - 1.0).abs() < 1e-3,
        "{} vs {}",
        w.bond_limit(),
        s.dt_bond
    );
    assert_eq!(rayleigh_step(&w.scene), s.dt_rayleigh);
}

#[test]
fn every_override_reaches_the_scene_and_the_limits() {
    let base = loaded_at_a(Condition::Soil, |_| {});
    let w = loaded_at_a(Condition::Soil, |s| {
        s.dt_fraction = Some(0.35);
        s.local_damping = Some(0.1);
        s.bond_damping = Some(0.05);
        s.duration_s = Some(2e-3);
        s.frame_interval_s = Some(0.5e-3);
        s.plate = paper::PlateShape {
            width_m: 0.02,
            speed_m_s: 0.01,
        };
    });
    let l = w.limits;
    assert_eq!(w.scene.run.local_damping, 0.1);
    assert!((l.damping - 1.0 / 1.1f64.sqrt()).abs() < 1e-15);
    assert!((l.fraction() - 0.35).abs() < 1e-12);
    assert_eq!(w.scene.bonds.unwrap().damping_ratio, 0.05);
    // A bond dashpot lowers the bond limit; the softened bonds stay far above Rayleigh.
    assert!(l.bond < base.limits.bond && l.bond > l.rayleigh);
    assert_eq!(w.scene.run.duration, 2e-3);
    assert_eq!(w.scene.run.frame_interval, 0.5e-3);
    let plate = w.scene.plate.as_ref().unwrap();
    assert_eq!(plate.width, 0.02);
    assert_eq!(plate.velocity, [0.0, -0.01]);
    // The same travel at any speed: 25 mm.
    assert!((plate.t_stop * 0.01 - 0.025).abs() < 1e-12);
    // The log records what ran.
    assert_eq!(w.scene.raw.run.dt_fraction, Some(0.35));
    assert_eq!(w.scene.raw.run.local_damping, 0.1);
}

#[test]
fn a_model_edit_reaches_the_limits() {
    // Stiffer bonds (x 100 on the soil condition's) bring the bond limit below Rayleigh.
    let edit = |raw: &mut slope::config::RawScene| {
        let b = raw.bonds.as_mut().unwrap();
        b.normal_stiffness *= 100.0;
        b.shear_stiffness *= 100.0;
    };
    let soft = loaded_at_a(Condition::Soil, |_| {});
    let stiff = loaded_at_a(Condition::Soil, |s| s.model_edit = Some(&edit));
    // 2/omega scales as 1/sqrt(k).
    assert!((stiff.limits.bond / soft.limits.bond - 0.1).abs() < 1e-3);
    assert_eq!(
        stiff.limits.critical,
        stiff.limits.rayleigh.min(stiff.limits.bond)
    );
}

#[test]
fn bad_overrides_are_refused_with_the_flag_named() {
    for (edit, flag) in [
        (
            RunSetup {
                dt_fraction: Some(-1.0),
                ..RunSetup::default()
            },
            "--dt-fraction",
        ),
        (
            RunSetup {
                local_damping: Some(1.5),
                ..RunSetup::default()
            },
            "--local-damping",
        ),
        (
            RunSetup {
                bond_damping: Some(f64::NAN),
                ..RunSetup::default()
            },
            "--bond-damping",
        ),
        (
            RunSetup {
                duration_s: Some(0.0),
                ..RunSetup::default()
            },
            "--duration",
        ),
    ] {
        let e = start_world(&packing(), &edit, WorldOptions::default(), false)
            .err()
            .expect("refused")
            .to_string();
        assert!(e.contains(flag), "{flag}: {e}");
    }
    // Above the limit without --force: the message names the limits.
    let above = RunSetup {
        load_x_m: paper::load_position("A"),
        condition: Condition::Soil,
        dt_fraction: Some(1.2),
        ..RunSetup::default()
    };
    let e = start_world(&packing(), &above, WorldOptions::default(), false)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        e.contains("stability limit") && e.contains("Rayleigh"),
        "{e}"
    );
}

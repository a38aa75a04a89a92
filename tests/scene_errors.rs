//! Bad scenes and unstable runs get clear errors that name the problem.
use slope::config::raw::RawBonds;
use slope::config::{parse_toml, Scene};
use slope::presets;
use slope::sim::{SimError, World, WorldOptions};

const GOOD: &str = r#"
name = "box"
[run]
duration = 0.01
dt_fraction = 0.2
[[material]]
name = "soil"
density = 2000.0
shear_modulus = 469e6
poisson_ratio = 0.35
[[material]]
name = "steel"
density = 7850.0
youngs_modulus = 2e11
poisson_ratio = 0.3
[[particles]]
kind = "hex_lattice"
material = "soil"
radius = 1.5e-3
spacing = 3.03e-3
origin = [0.002, 0.002]
columns = 10
rows = 5
[[walls]]
from = [0.0, 0.0]
to = [0.05, 0.0]
material = "steel"
"#;

fn resolve(text: &str) -> Result<Scene, String> {
    parse_toml(text, "test.toml")
        .and_then(Scene::resolve)
        .map_err(|e| e.to_string())
}

#[test]
fn good_scene_resolves_and_runs() {
    let scene = resolve(GOOD).unwrap();
    assert_eq!(scene.particles.len(), 50);
    let mut w = World::new(scene, WorldOptions::default()).unwrap();
    w.run_steps(100).unwrap();
}

#[test]
fn malformed_toml_names_the_line() {
    let e = resolve("[run\nduration = 1").unwrap_err();
    assert!(e.contains("test.toml") && e.contains("line 1"), "{e}");
}

#[test]
fn unknown_key_is_named() {
    let e = resolve(&GOOD.replace("dt_fraction = 0.2", "dt_fraction = 0.2\ndt_fractoin = 0.1"))
        .unwrap_err();
    assert!(e.contains("dt_fractoin"), "{e}");
}

#[test]
fn negative_radius_and_density_are_refused() {
    let e = resolve(&GOOD.replace("radius = 1.5e-3", "radius = -1.5e-3")).unwrap_err();
    assert!(
        e.contains("particles[0].radius") && e.contains("-0.0015") && e.contains("> 0"),
        "{e}"
    );
    let e = resolve(&GOOD.replace("density = 2000.0", "density = -2000.0")).unwrap_err();
    assert!(
        e.contains("material[0].density") && e.contains("-2000"),
        "{e}"
    );
}

#[test]
fn overlapping_particles_are_refused() {
    let e = resolve(&GOOD.replace("spacing = 3.03e-3", "spacing = 2.5e-3")).unwrap_err();
    assert!(
        e.contains("particles 0 and 1") && e.contains("overlap"),
        "{e}"
    );
}

#[test]
fn dt_above_the_limit_is_refused_with_the_limit() {
    let scene = resolve(&GOOD.replace("dt_fraction = 0.2", "dt_fraction = 1.5")).unwrap();
    let err = World::new(scene.clone(), WorldOptions::default())
        .err()
        .expect("refused");
    let msg = err.to_string();
    assert!(matches!(err, SimError::TimeStep(_)), "{msg}");
    assert!(
        msg.contains("stability limit") && msg.contains("--force"),
        "{msg}"
    );
    // --force accepts it.
    assert!(World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        }
    )
    .is_ok());
}

#[test]
fn a_run_that_blows_up_stops_with_a_clear_error() {
    // 20x the critical step under gravity: the pile explodes.
    let scene = resolve(&GOOD.replace("dt_fraction = 0.2", "dt_fraction = 20.0")).unwrap();
    let mut w = World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .unwrap();
    let err = w.run_steps(100_000).expect_err("must stop");
    let msg = err.to_string();
    assert!(
        matches!(
            err,
            SimError::Overlap { .. } | SimError::NonFinite { .. } | SimError::EnergyRunaway { .. }
        ),
        "{msg}"
    );
    assert!(msg.contains("step") && msg.contains("dt"), "{msg}");
    // Nothing non-finite is left behind in the state at the stop.
    assert!(
        w.p.pos.iter().all(|p| p.x.is_finite() && p.y.is_finite())
            || matches!(err, SimError::NonFinite { .. })
    );
}

#[test]
fn damping_out_of_range_is_named_with_its_range() {
    let e = resolve(&GOOD.replace(
        "dt_fraction = 0.2",
        "dt_fraction = 0.2\nlocal_damping = 1.5",
    ))
    .unwrap_err();
    assert!(
        e.contains("run.local_damping") && e.contains("[0, 1)"),
        "{e}"
    );
    let bonds = RawBonds {
        damping_ratio: -0.1,
        ..presets::paper_bonds()
    };
    let bonded = format!("{GOOD}\n[bonds]\n{}", toml::to_string(&bonds).unwrap());
    let e = resolve(&bonded).unwrap_err();
    assert!(
        e.contains("bonds.damping_ratio") && e.contains("[0, 1)"),
        "{e}"
    );
}

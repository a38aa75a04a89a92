//! Scene parser: arbitrary bytes as a scene file → parse → resolve (all
//! validation, particle generation, the initial-overlap check) → the TOML the
//! log records, parsed again; small scenes are also built into a world and
//! stepped once (time-step limits, neighbour grid, forces, bonds at t = 0).
//! Any input must give a scene or a `ConfigError` / `SimError`, never a
//! panic, a hang or an unbounded allocation.
#![no_main]

use libfuzzer_sys::fuzz_target;
use slope::config::{parse_toml, Scene};
use slope::sim::{World, WorldOptions};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(raw) = parse_toml(text, "<fuzz>") else {
        return;
    };
    let Ok(scene) = Scene::resolve(raw) else {
        return;
    };
    // What a log records must parse back to a scene with the same particles.
    let again = parse_toml(&scene.to_toml(), "<fuzz, recorded>")
        .expect("the recorded scene TOML must parse");
    let again = Scene::resolve(again).expect("the recorded scene must resolve");
    assert_eq!(again.particles, scene.particles);
    if scene.particles.len() <= 200 {
        if let Ok(mut w) = World::new(scene, WorldOptions::default()) {
            let _ = w.step();
        }
    }
});

//! An unbonded slope sheds grains from its face; the same slope bonded holds
//! (issue 4). A small hexagonal slope with a 45° face (the LIGGGHTS peer's
//! geometry, scaled down), under gravity, paper materials.
use slope::config::raw::*;
use slope::config::Scene;
use slope::presets;
use slope::sim::{World, WorldOptions};

fn slope(bonded: bool) -> World {
    let mut raw = presets::paper_base();
    let a = 3.03e-3;
    let mut positions = Vec::new();
    for row in 0..12 {
        let y = 1.6e-3 + row as f64 * a * 0.866;
        let x0 = -0.06 + 1.6e-3 + if row % 2 == 1 { 0.5 * a } else { 0.0 };
        for col in 0..40 {
            let x = x0 + col as f64 * a;
            // crest height 0.033 m; 45° face from x = 0
            if x <= 0.0 || y <= 0.033 - x {
                positions.push([x, y]);
            }
        }
    }
    raw.particles = vec![RawParticles::List {
        material: "soil".into(),
        radius: Some(1.5e-3),
        radii: None,
        positions,
        velocities: None,
        omegas: None,
    }];
    raw.walls[0].from = [-0.06, 0.0];
    raw.walls[1] = RawWall {
        name: "left".into(),
        from: [-0.06, 0.0],
        to: [-0.06, 0.2],
        material: "steel".into(),
    };
    if !bonded {
        raw.bonds = None;
        raw.run.dt_fraction = Some(0.3);
    }
    let mut w = World::new(
        Scene::resolve(raw).unwrap(),
        WorldOptions {
            threads: 2,
            ..WorldOptions::default()
        },
    )
    .unwrap();
    let steps = (0.12 / w.dt()) as u64;
    w.run_steps(steps).unwrap();
    w
}

fn moved(w: &World, start: &[[f64; 2]], by: f64) -> usize {
    (0..w.p.len())
        .filter(|&k| {
            ((w.p.pos[k].x - start[k][0]).powi(2) + (w.p.pos[k].y - start[k][1]).powi(2)).sqrt()
                > by
        })
        .count()
}

#[test]
fn unbonded_face_sheds_bonded_face_holds() {
    let loose = slope(false);
    let start = loose.scene.particles.position.clone();
    let shed = moved(&loose, &start, 3e-3);
    let bonded = slope(true);
    let held = moved(&bonded, &start, 0.3e-3);
    assert!(
        bonded.bonds.as_ref().map(|b| b.len()).unwrap_or(0) > 2 * bonded.p.len(),
        "the lattice should be bonded"
    );
    assert!(
        shed >= 5,
        "unbonded: only {shed} grains moved more than one diameter"
    );
    assert_eq!(held, 0, "bonded: {held} grains moved more than 0.1 d");
    assert_eq!(bonded.bonds.as_ref().unwrap().broken, 0);
}

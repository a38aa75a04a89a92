//! What every verification case is built from: the benchmark's materials,
//! small scenes without gravity, a world that keeps its given step, and the
//! Hertz closed forms the impacts are checked against.

use crate::config::raw::*;
use crate::config::Scene;
use crate::presets::paper;
use crate::sim::{World, WorldOptions};
use std::f64::consts::PI;

/// A material of the benchmark.
#[derive(Clone, Copy)]
pub(super) struct Mat {
    pub(super) name: &'static str,
    pub(super) e: f64,
    pub(super) nu: f64,
    pub(super) rho: f64,
}

pub(super) const GLASS: Mat = Mat {
    name: "glass",
    e: 48e9,
    nu: 0.20,
    rho: 2800.0,
};
pub(super) const LIMESTONE: Mat = Mat {
    name: "limestone",
    e: 20e9,
    nu: 0.25,
    rho: 2500.0,
};
pub(super) const AL_ALLOY_030: Mat = Mat {
    name: "al-alloy",
    e: 70e9,
    nu: 0.30,
    rho: 2699.0,
};
pub(super) const AL_ALLOY: Mat = Mat {
    name: "al-alloy",
    e: 70e9,
    nu: 0.33,
    rho: 2700.0,
};
pub(super) const MG_ALLOY: Mat = Mat {
    name: "mg-alloy",
    e: 40e9,
    nu: 0.35,
    rho: 1800.0,
};
pub(super) const AL_OXIDE: Mat = Mat {
    name: "al-oxide",
    e: 380e9,
    nu: 0.23,
    rho: 4000.0,
};
pub(super) const CAST_IRON: Mat = Mat {
    name: "cast-iron",
    e: 100e9,
    nu: 0.25,
    rho: 7000.0,
};
pub(super) const STEEL: Mat = Mat {
    name: "steel",
    e: 208e9,
    nu: 0.30,
    rho: 7850.0,
};
pub(super) const POLYETHYLENE: Mat = Mat {
    name: "polyethylene",
    e: 1e9,
    nu: 0.40,
    rho: 1400.0,
};
pub(super) const NYLON: Mat = Mat {
    name: "nylon",
    e: 2.5e9,
    nu: 0.40,
    rho: 1000.0,
};
pub(super) const COPPER: Mat = Mat {
    name: "copper",
    e: 120e9,
    nu: 0.35,
    rho: 8900.0,
};
/// The paper's soil (Tab. 1), with E = 2 G (1 + nu).
pub(super) const SOIL: Mat = Mat {
    name: "soil",
    e: 2.0 * paper::SOIL_SHEAR_MODULUS * (1.0 + paper::SOIL_POISSON_RATIO),
    nu: paper::SOIL_POISSON_RATIO,
    rho: paper::SOIL_DENSITY,
};

pub(super) fn raw_material(m: Mat, name: &str) -> RawMaterial {
    RawMaterial {
        name: name.into(),
        density: m.rho,
        youngs_modulus: Some(m.e),
        shear_modulus: None,
        poisson_ratio: m.nu,
    }
}

pub(super) fn rigid_material(nu: f64) -> RawMaterial {
    RawMaterial {
        name: "rigid".into(),
        density: 1000.0,
        youngs_modulus: Some(f64::INFINITY),
        shear_modulus: None,
        poisson_ratio: nu,
    }
}

/// A scene with no gravity and the given contact slots.
pub(super) fn base_scene(
    materials: Vec<RawMaterial>,
    restitution: f64,
    friction: f64,
    dt: f64,
) -> RawScene {
    RawScene {
        name: "verify".into(),
        gravity: [0.0, 0.0],
        run: RawRun {
            dt: Some(dt),
            duration: 1.0,
            initial_overlap_limit: 1e-6,
            overlap_limit: 0.5,
            ..RawRun::default()
        },
        materials,
        contact: RawContact {
            normal: RawNormal::Hertz,
            damping: if restitution < 1.0 {
                RawDamping::Tsuji { restitution }
            } else {
                RawDamping::None
            },
            tangential: if friction > 0.0 {
                RawTangential::Mindlin {
                    friction,
                    coulomb: CoulombBasis::Elastic,
                }
            } else {
                RawTangential::None
            },
            rolling: RawRolling::None,
        },
        interactions: vec![],
        particles: vec![],
        walls: vec![],
        plate: None,
        bonds: None,
        regions: vec![],
        monitors: vec![],
    }
}

pub(super) fn particle(
    material: &str,
    radius: f64,
    pos: [f64; 2],
    vel: [f64; 2],
    omega: f64,
) -> RawParticles {
    RawParticles::List {
        material: material.into(),
        radius: Some(radius),
        radii: None,
        positions: vec![pos],
        velocities: Some(vec![vel]),
        omegas: Some(vec![omega]),
    }
}

/// Grains of `soil` of radius `r` at rest at `positions`.
pub(super) fn soil_at_rest(r: f64, positions: Vec<[f64; 2]>) -> RawParticles {
    RawParticles::List {
        material: "soil".into(),
        radius: Some(r),
        radii: None,
        positions,
        velocities: None,
        omegas: None,
    }
}

pub(super) fn world(raw: RawScene) -> World {
    let scene = Scene::resolve(raw).expect("verification scene is valid");
    World::new(
        scene,
        WorldOptions {
            force_dt: true,
            ..WorldOptions::default()
        },
    )
    .expect("verification world builds")
}

pub(super) fn touching(w: &World) -> bool {
    w.pairs
        .out
        .iter()
        .chain(w.wall_pairs.out.iter())
        .any(|o| o.overlap > 0.0)
}

/// Peak values over one impact: (max overlap, max normal force, contact
/// duration = steps with overlap × dt, good to ±1 step).
pub(super) fn run_impact(w: &mut World, max_steps: u64) -> (f64, f64, f64) {
    let (mut dmax, mut fmax) = (0.0f64, 0.0f64);
    let mut touching_steps = 0u64;
    for _ in 0..max_steps {
        w.step().expect("verification step");
        let o = w
            .pairs
            .out
            .iter()
            .chain(w.wall_pairs.out.iter())
            .fold((0.0f64, 0.0f64), |a, o| {
                (a.0.max(o.overlap), a.1.max(o.force_n))
            });
        if o.0 > 0.0 {
            touching_steps += 1;
            dmax = dmax.max(o.0);
            fmax = fmax.max(o.1);
        } else if touching_steps > 0 {
            break;
        }
    }
    (dmax, fmax, touching_steps as f64 * w.dt())
}

pub(super) fn run_until_separated(w: &mut World, max_steps: u64) {
    let mut started = false;
    for _ in 0..max_steps {
        w.step().expect("verification step");
        let t = touching(w);
        if t {
            started = true;
        } else if started {
            return;
        }
    }
}

pub(super) fn hertz_peak(m_eff: f64, r_eff: f64, e_star: f64, v: f64) -> (f64, f64, f64) {
    let dmax = (15.0 * m_eff * v * v / (16.0 * e_star * r_eff.sqrt())).powf(0.4);
    let fmax = 4.0 / 3.0 * e_star * r_eff.sqrt() * dmax.powf(1.5);
    // t_c = 2 (dmax / v) * integral_0^1 (1 - x^2.5)^-1/2 dx, the integral = 0.4 B(0.4, 0.5) = 1.471640.
    let tc = 2.0 * 1.471_640 * dmax / v;
    (dmax, fmax, tc)
}

/// E* of `a` against `b` (`None`: a rigid wall), written from the textbook
/// (Johnson, Contact Mechanics, ch. 4) rather than taken from `Material::e_star_with`:
/// the checks use it as an oracle against the engine's pair table, so it
/// must not share the engine's code.
pub(super) fn e_star_pair(a: Mat, b: Option<Mat>) -> f64 {
    let ca = (1.0 - a.nu * a.nu) / a.e;
    let cb = b.map(|b| (1.0 - b.nu * b.nu) / b.e).unwrap_or(0.0);
    1.0 / (ca + cb)
}

pub(super) fn mass(m: Mat, r: f64) -> f64 {
    m.rho * 4.0 / 3.0 * PI * r.powi(3)
}

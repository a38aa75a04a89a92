//! Built-in scenes. `liggghts-slope` is the peer benchmark scene of
//! `shared/peers/liggghts/gen_slope.py` + `in.slope_hm.liggghts`, mapped to our
//! plane (LIGGGHTS z → our y): 1637 spheres, d = 3 mm, on a hexagonal lattice
//! (a = 3.03 mm), crest 87.5 mm high to x = 0.108 m, then a 45° face.

use crate::config::raw::*;

/// Particle material of the slope (paper Tab. 1): G = 469 MPa, nu = 0.35, rho = 2000.
pub fn soil() -> RawMaterial {
    RawMaterial {
        name: "soil".into(),
        density: 2000.0,
        youngs_modulus: None,
        shear_modulus: Some(469e6),
        poisson_ratio: 0.35,
    }
}

/// Steel for walls and the plate (E = 200 GPa, nu = 0.3; LIGGGHTS peer input).
pub fn steel() -> RawMaterial {
    RawMaterial {
        name: "steel".into(),
        density: 7850.0,
        youngs_modulus: Some(2.0e11),
        shear_modulus: None,
        poisson_ratio: 0.30,
    }
}

/// Lattice sites of `gen_slope.py`, in the same order (rows bottom-up, then x).
pub fn liggghts_slope_sites(n_target: usize) -> Vec<[f64; 2]> {
    let (d, a) = (3.0e-3, 3.03e-3);
    let r = d / 2.0;
    let (w, hc, xc) = (0.240, 0.0875, 0.108);
    let theta = 45f64.to_radians();
    let dz = a * 3f64.sqrt() / 2.0;
    let mut pts = Vec::new();
    let mut k = 0usize;
    loop {
        let z = r + 0.1e-3 + k as f64 * dz;
        if z > hc {
            break;
        }
        let x0 = r + 0.1e-3 + if k % 2 == 1 { 0.5 * a } else { 0.0 };
        let xlim = (w - r - 0.1e-3).min(xc + (hc - z) / theta.tan());
        let mut i = 0usize;
        while x0 + i as f64 * a <= xlim {
            pts.push([x0 + i as f64 * a, z]);
            i += 1;
        }
        k += 1;
    }
    // Sort by (height, x) and keep the lowest n_target, as gen_slope.py does.
    pts.sort_by(|p, q| {
        (p[1], p[0])
            .partial_cmp(&(q[1], q[0]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    pts.truncate(n_target);
    pts
}

/// The unbonded LIGGGHTS peer scene: Hertz-Mindlin + CDT rolling, e = 0.5,
/// mu = 0.5, mu_r = 0.001, dt = 2.0844e-6 s (0.2 T_R), skin 0.3 mm. The plate
/// (40 mm, steel) waits above the box; the benchmark moves it into place.
pub fn liggghts_slope() -> RawScene {
    let positions = liggghts_slope_sites(1637);
    RawScene {
        name: "liggghts-slope".into(),
        gravity: [0.0, -9.81],
        run: RawRun {
            duration: 1.0,
            dt: Some(2.0844e-6),
            skin_fraction: 0.1,
            ..RawRun::default()
        },
        materials: vec![soil(), steel()],
        contact: RawContact {
            normal: RawNormal::Hertz,
            damping: RawDamping::Tsuji { restitution: 0.5 },
            tangential: RawTangential::Mindlin {
                friction: 0.5,
                coulomb: CoulombBasis::Elastic,
            },
            rolling: RawRolling::Cdt { friction: 0.001 },
        },
        interactions: vec![],
        particles: vec![RawParticles::List {
            material: "soil".into(),
            radius: Some(1.5e-3),
            radii: None,
            positions,
            velocities: None,
            omegas: None,
        }],
        walls: vec![
            RawWall {
                name: "floor".into(),
                from: [0.0, 0.0],
                to: [0.24, 0.0],
                material: "steel".into(),
            },
            RawWall {
                name: "left".into(),
                from: [0.0, 0.0],
                to: [0.0, 0.3],
                material: "steel".into(),
            },
            RawWall {
                name: "right".into(),
                from: [0.24, 0.0],
                to: [0.24, 0.3],
                material: "steel".into(),
            },
        ],
        plate: Some(RawPlate {
            material: "steel".into(),
            width: 0.04,
            height: 0.005,
            bottom_center: [0.035, 0.25],
            velocity: [0.0, -0.02],
            t_start: 1e9,
            t_stop: 1e9,
        }),
        bonds: None,
        regions: vec![],
        monitors: vec![],
    }
}

/// A dense pile of `n` spheres (3 mm, soil) on a hexagonal lattice resting on a floor,
/// four times wider than high: the scaling benchmark.
pub fn lattice_pile(n: usize) -> RawScene {
    let mut s = liggghts_slope();
    let cols = ((4.0 * n as f64 / 0.866).sqrt().ceil() as usize).max(1);
    let rows = n.div_ceil(cols);
    let a = 3.03e-3;
    let width = (cols as f64 + 1.0) * a;
    s.name = format!("lattice-pile-{n}");
    s.particles = vec![RawParticles::HexLattice {
        material: "soil".into(),
        radius: 1.5e-3,
        spacing: a,
        origin: [1.6e-3, 1.6e-3],
        columns: cols,
        rows,
    }];
    s.walls = vec![
        RawWall {
            name: "floor".into(),
            from: [0.0, 0.0],
            to: [width + a, 0.0],
            material: "steel".into(),
        },
        RawWall {
            name: "left".into(),
            from: [0.0, 0.0],
            to: [0.0, 10.0],
            material: "steel".into(),
        },
        RawWall {
            name: "right".into(),
            from: [width + a, 0.0],
            to: [width + a, 10.0],
            material: "steel".into(),
        },
    ];
    s.plate = None;
    s
}

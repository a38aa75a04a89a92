//! Built-in scenes. `liggghts-slope` is the peer benchmark scene of
//! `shared/peers/liggghts/gen_slope.py` + `in.slope_hm.liggghts`, mapped to our
//! plane (LIGGGHTS z → our y): 1637 spheres, d = 3 mm, on a hexagonal lattice
//! (a = 3.03 mm), crest 87.5 mm high to x = 0.108 m, then a 45° face.

use crate::config::raw::*;

/// Particle material of the slope (paper Tab. 1): G = 469 MPa, nu = 0.35, rho = 2000.
pub fn soil() -> RawMaterial {
    RawMaterial {
        name: "soil".into(),
        density: paper::SOIL_DENSITY,
        youngs_modulus: None,
        shear_modulus: Some(paper::SOIL_SHEAR_MODULUS),
        poisson_ratio: paper::SOIL_POISSON_RATIO,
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

/// The contact slots of the paper and of the LIGGGHTS peer: Hertz-Mindlin, e = 0.5
/// (not in the paper; the peer's assumption for soil), mu = 0.5 and mu_r = 0.001
/// (Tab. 1), rolling type A (EDEM's default and the peer's `cdt`).
pub fn soil_contact() -> RawContact {
    RawContact {
        normal: RawNormal::Hertz,
        damping: RawDamping::Tsuji {
            restitution: paper::RESTITUTION,
        },
        tangential: RawTangential::Mindlin {
            friction: paper::FRICTION,
            coulomb: CoulombBasis::Elastic,
        },
        rolling: RawRolling::Cdt {
            friction: paper::ROLLING_FRICTION,
        },
    }
}

/// The paper's parallel bonds (Tab. 2), formed at t = 0 within
/// [`BOND_CONTACT_RADIUS_RATIO`](paper::BOND_CONTACT_RADIUS_RATIO) (r_i + r_j),
/// without bond damping (as in EDEM).
pub fn paper_bonds() -> RawBonds {
    RawBonds {
        normal_stiffness: paper::BOND_NORMAL_STIFFNESS,
        shear_stiffness: paper::BOND_SHEAR_STIFFNESS,
        normal_strength: paper::BOND_NORMAL_STRENGTH,
        shear_strength: paper::BOND_SHEAR_STRENGTH,
        bond_radius: paper::BOND_RADIUS,
        contact_radius_ratio: paper::BOND_CONTACT_RADIUS_RATIO,
        t_bond: 0.0,
        damping_ratio: 0.0,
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
        contact: soil_contact(),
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
/// four times wider than high: the scaling benchmark. Neighbours start exactly
/// touching and the bottom row on the floor, so every grain is in contact
/// (about 3 contacts per grain) from the first step, with no stored energy.
pub fn lattice_pile(n: usize) -> RawScene {
    let mut s = liggghts_slope();
    let cols = ((4.0 * n as f64 / 0.866).sqrt().ceil() as usize).max(1);
    let rows = n.div_ceil(cols);
    let a = 3.0e-3;
    let width = (cols as f64 + 1.0) * a;
    s.name = format!("lattice-pile-{n}");
    s.particles = vec![RawParticles::HexLattice {
        material: "soil".into(),
        radius: 1.5e-3,
        spacing: a,
        origin: [1.6e-3, 1.5e-3],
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

/// The paper's material table (Zhang et al., Tab. 1 and Tab. 2) and the
/// geometry of its slope (Fig. 1), in the paper's coordinates: the load
/// positions A-D at negative x, the plateau to the left of the crest edge at
/// [`CREST_X`](paper::CREST_X), y = 0 on the floor.
pub mod paper {
    // The paper's material table (Tab. 1: the soil and its contacts; Tab. 2:
    // the parallel bonds) as printed, plus the two values it leaves out. Each
    // is written here once: the presets, the verification suite and the tests
    // read them from here.

    /// Soil particle density rho, kg/m^3 (Tab. 1).
    pub const SOIL_DENSITY: f64 = 2000.0;
    /// Soil shear modulus G, Pa (Tab. 1).
    pub const SOIL_SHEAR_MODULUS: f64 = 469e6;
    /// Soil Poisson ratio nu (Tab. 1).
    pub const SOIL_POISSON_RATIO: f64 = 0.35;
    /// Sliding friction mu (Tab. 1).
    pub const FRICTION: f64 = 0.5;
    /// Rolling friction mu_r (Tab. 1).
    pub const ROLLING_FRICTION: f64 = 0.001;
    /// Coefficient of restitution. Not in the paper: the LIGGGHTS peer's
    /// assumption for soil.
    pub const RESTITUTION: f64 = 0.5;
    /// Bond normal stiffness per area Sn, N/m^3 (Tab. 2).
    pub const BOND_NORMAL_STIFFNESS: f64 = 1670e9;
    /// Bond shear stiffness per area St, N/m^3 (Tab. 2).
    pub const BOND_SHEAR_STIFFNESS: f64 = 667e9;
    /// Bond normal (tensile) strength sigma_c, Pa (Tab. 2).
    pub const BOND_NORMAL_STRENGTH: f64 = 36e6;
    /// Bond shear strength tau_c, Pa (Tab. 2).
    pub const BOND_SHEAR_STRENGTH: f64 = 24e6;
    /// Bond radius R_B, m (Tab. 2).
    pub const BOND_RADIUS: f64 = 0.8e-3;
    /// Bonding distance as a multiple of r_i + r_j. Not in the paper: pairs
    /// within 5 % of d of touching count as "in contact" at t_BOND (EDEM
    /// requires a contact radius above the physical one).
    pub const BOND_CONTACT_RADIUS_RATIO: f64 = 1.05;

    /// Crest edge, m. The paper gives A-D's x but not its origin. Its text
    /// places them by the free face: at B "the soil on the right side moves
    /// downward and to the right ... due to its proximity to the free end",
    /// and A's surface (63°) is "slightly larger than the angle of the slope",
    /// i.e. runs along the face, which only a plate at the crest edge makes.
    /// So A's right edge is 2.5 mm (under a grain) from the crest edge. This
    /// reads A's reported angle, so A's agreement is not an independent check;
    /// one placement was tried, not fitted (docs/design.md, The paper scene).
    pub const CREST_X: f64 = -0.045;
    /// Left wall, m: a 120 mm plateau, so a 10 mm plate at D = -82.5 mm sits
    /// well inside it.
    pub const X_LEFT: f64 = CREST_X - 0.120;
    /// Right wall, m (room for debris to run out).
    pub const X_RIGHT: f64 = CREST_X + 0.250;
    /// Face angle from the horizontal: the paper's A case (63°) is "slightly larger than
    /// the angle of the slope", and 55° leaves that ordering.
    pub const FACE_ANGLE_DEG: f64 = 55.0;
    /// Particles, all d = 3 mm (paper §3.1).
    pub const COUNT: usize = 1637;
    /// Particle radius, m.
    pub const RADIUS: f64 = 1.5e-3;
    /// Load positions (paper §3.1), m.
    pub const LOAD_POSITIONS: [(&str, f64); 4] = [
        ("A", -0.0525),
        ("B", -0.0625),
        ("C", -0.0725),
        ("D", -0.0825),
    ];
    /// Plate width, m: 10 mm keeps the four positions (10 mm apart) distinct.
    pub const PLATE_WIDTH: f64 = 0.010;
    /// Plate height, m (only its bottom face touches the soil).
    pub const PLATE_HEIGHT: f64 = 0.005;
    /// Plate speed, m/s (down). The paper gives none; 0.05 m/s indents 25 mm (8 d) by t_stop.
    pub const PLATE_SPEED: f64 = 0.05;
    /// Plate stops at, s; the paper's figures run to 1 s with the plate stopped before.
    pub const PLATE_STOP: f64 = 0.5;

    /// The plate's width and speed (the sensitivity study varies them).
    #[derive(Debug, Clone, Copy, PartialEq)]
    pub struct PlateShape {
        /// Width, m.
        pub width_m: f64,
        /// Speed down, m/s.
        pub speed_m_s: f64,
    }

    impl PlateShape {
        /// [`PLATE_WIDTH`] at [`PLATE_SPEED`].
        pub const PAPER: PlateShape = PlateShape {
            width_m: PLATE_WIDTH,
            speed_m_s: PLATE_SPEED,
        };
    }

    /// Cundall local damping of the loading phase (a documented deviation from
    /// EDEM, which has none). Potyondy & Cundall (2004) run their bonded-particle
    /// model at 0.7 for quasi-static loading. Undamped, the Tab. 2 bonds (72 N
    /// in tension, 2.5e5 x a grain's weight, each storing 7.8e-4 J at failure)
    /// make the slope fail explosively under the plate (docs/design.md, Damping;
    /// docs/paper-study.md, Conditions).
    /// `--local-damping 0` gives the EDEM-literal run.
    pub const LOCAL_DAMPING: f64 = 0.7;

    /// Time step of the loading phase as a fraction of its stability limit,
    /// which local damping lowers to 0.767 of the bond-graph limit (0.7 here
    /// is 0.537 of the bond limit, 0.905 us). In the accuracy study the plate
    /// force before the first bond break is within 1e-5 of the dt = 0.05
    /// reference; after it the failure sequence branches with the last bits
    /// at any dt (docs/accuracy.md).
    pub const LOADING_DT_FRACTION: f64 = 0.7;

    /// The `soil` condition's factor on both bond strengths and both bond
    /// stiffnesses: the smallest grid value at or above 3 s*, where s* is the
    /// weakest factor at which five unloaded calibration packings stand
    /// (docs/paper-study.md, Conditions; `recordings/soil-rule/`).
    pub const SOIL_BOND_SCALE: f64 = 3e-4;

    /// The two conditions of the paper scene (docs/paper-study.md, Conditions).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
    pub enum Condition {
        /// Tab. 1 and Tab. 2 as printed, with Cundall local damping.
        Literal,
        /// Bonds (strengths and stiffnesses) × [`SOIL_BOND_SCALE`], no local damping.
        Soil,
    }

    impl Condition {
        /// Both, in the order of the tables.
        pub const ALL: [Condition; 2] = [Condition::Literal, Condition::Soil];

        /// The name used on the command line and in files.
        pub fn name(self) -> &'static str {
            match self {
                Condition::Literal => "literal",
                Condition::Soil => "soil",
            }
        }

        /// Parses [`name`](Self::name).
        pub fn parse(text: &str) -> Result<Condition, String> {
            Self::ALL
                .into_iter()
                .find(|c| c.name().eq_ignore_ascii_case(text.trim()))
                .ok_or_else(|| {
                    format!("`{text}` is not a condition; use literal (Tab. 2 as printed) or soil")
                })
        }

        /// Factor on both bond strengths (σc, τc).
        pub fn strength_scale(self) -> f64 {
            match self {
                Condition::Literal => 1.0,
                Condition::Soil => SOIL_BOND_SCALE,
            }
        }

        /// Factor on both bond stiffnesses (Sn, St).
        pub fn stiffness_scale(self) -> f64 {
            self.strength_scale()
        }

        /// Cundall local damping of the loading phase.
        pub fn local_damping(self) -> f64 {
            match self {
                Condition::Literal => LOCAL_DAMPING,
                Condition::Soil => 0.0,
            }
        }

        /// Time step of the loading phase as a fraction of the condition's own limit.
        pub fn dt_fraction(self) -> f64 {
            LOADING_DT_FRACTION
        }

        /// Applies the condition to a paper scene: bonds, damping and the
        /// loading step (a fraction of the limits that the resolved scene
        /// then gives).
        pub fn apply(self, raw: &mut crate::config::raw::RawScene) {
            if let Some(b) = raw.bonds.as_mut() {
                b.normal_strength *= self.strength_scale();
                b.shear_strength *= self.strength_scale();
                b.normal_stiffness *= self.stiffness_scale();
                b.shear_stiffness *= self.stiffness_scale();
            }
            raw.run.local_damping = self.local_damping();
            raw.run.dt = None;
            raw.run.dt_fraction = Some(self.dt_fraction());
        }
    }

    /// Load position by name.
    pub fn load_position(name: &str) -> Option<f64> {
        LOAD_POSITIONS
            .iter()
            .find(|(n, _)| n.eq_ignore_ascii_case(name))
            .map(|(_, x)| *x)
    }
}

/// Material, contact and bond settings of the paper (Tab. 1, Tab. 2) with the
/// values the paper leaves out, each with its reason.
pub fn paper_base() -> RawScene {
    RawScene {
        name: "paper".into(),
        gravity: [0.0, -9.81],
        run: RawRun {
            duration: 1.0,
            // 0.4 of the critical step, which is computed from the bond graph once bonded
            // (2/omega_max, 1.70 us for the prepared slope). Under the plate the particle-plate
            // Hertz stiffness reaches ~3.5e7 N/m (10x a bond) and lowers the real limit to
            // ~1.5 us: at 0.8 a B-loading run stopped at t = 0.035 s (overlap watchdog), at 0.4
            // it runs.
            dt_fraction: Some(0.4),
            frame_interval: 1e-3,
            skin_fraction: 0.1,
            // Tab. 2 bonds hold 72 N in tension, 2.5e5 x a particle's weight: under the
            // indenting plate a particle is pressed ~20 % of a radius into the next before
            // the bonds around it shear (seen at B, t = 0.035 s, plate force 250 N). The
            // watchdog is for numerical blow-ups, which overshoot far beyond 50 %.
            overlap_limit: 0.5,
            ..RawRun::default()
        },
        materials: vec![soil(), steel()],
        contact: soil_contact(),
        interactions: vec![],
        particles: vec![],
        walls: vec![
            RawWall {
                name: "floor".into(),
                from: [paper::X_LEFT, 0.0],
                to: [paper::X_RIGHT, 0.0],
                material: "steel".into(),
            },
            RawWall {
                name: "left".into(),
                from: [paper::X_LEFT, 0.0],
                to: [paper::X_LEFT, 0.4],
                material: "steel".into(),
            },
            RawWall {
                name: "right".into(),
                from: [paper::X_RIGHT, 0.0],
                to: [paper::X_RIGHT, 0.4],
                material: "steel".into(),
            },
        ],
        plate: None,
        bonds: Some(paper_bonds()),
        regions: vec![],
        monitors: vec![],
    }
}

//! "Natural accumulation" of the paper's slope (docs/design.md, Preparation): rain the
//! particles into the box, let them settle, carve the slope profile, settle
//! again, bond. Every load position then starts from the same packing.

use crate::config::raw::*;
use crate::config::Scene;
use crate::presets::{self, paper};
use crate::sim::{World, WorldOptions};
use nalgebra::Vector2;

/// Settings of the accumulation.
#[derive(Debug, Clone)]
pub struct PrepareOptions {
    /// Particles rained in (more than kept: the carve removes the rest).
    pub rain_count: usize,
    /// Simulated time of the rain + settle phase, s.
    pub rain_time: f64,
    /// Simulated time between carving and bonding, s. 0 (the default) bonds
    /// the carved slope at once, while every grain is still at rest from the
    /// rain: bonds form between grains at rest and start with no force. Any
    /// wait lets the grains the carve freed fall (at g, 2 cm/s after 2 ms),
    /// and bonds formed between moving grains take stress from their first
    /// step: a bond 1000 times weaker than Tab. 2's breaks at once.
    pub settle_time: f64,
    /// Threads.
    pub threads: usize,
    /// Seed of the rain.
    pub seed: u64,
    /// Crest edge, m (the whole box moves with it; default
    /// [`paper::CREST_X`]).
    pub crest_x: f64,
    /// The packing's geometry and grain sizes.
    pub geometry: PackingGeometry,
    /// Progress bars.
    pub progress: bool,
}

impl Default for PrepareOptions {
    fn default() -> Self {
        PrepareOptions {
            rain_count: 2400,
            rain_time: 0.5,
            settle_time: 0.0,
            threads: 2,
            seed: 1,
            crest_x: paper::CREST_X,
            geometry: PackingGeometry::default(),
            progress: false,
        }
    }
}

/// What the paper leaves out of the slope's shape and grains, each with the
/// paper scene's value as its default (the sensitivity study varies them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackingGeometry {
    /// Face angle from the horizontal, degrees.
    pub face_angle_deg: f64,
    /// Radii uniform in R (1 ± spread); 0: every grain R = 1.5 mm (the paper's).
    pub radius_spread: f64,
    /// Left wall, m, in the paper's x (with the crest at [`paper::CREST_X`];
    /// it moves with `crest_x` like the rest of the box).
    pub left_wall_x: f64,
}

impl Default for PackingGeometry {
    fn default() -> Self {
        PackingGeometry {
            face_angle_deg: paper::FACE_ANGLE_DEG,
            radius_spread: 0.0,
            left_wall_x: paper::X_LEFT,
        }
    }
}

impl PackingGeometry {
    /// Checks the values before a rain is spent on them.
    pub fn check(&self) -> anyhow::Result<()> {
        if !(self.face_angle_deg.is_finite() && (20.0..=85.0).contains(&self.face_angle_deg)) {
            anyhow::bail!(
                "face angle {}° is outside 20°..85°; the paper's slope is 55° (a steeper face does not stand, a flatter one leaves no face for A)",
                self.face_angle_deg
            );
        }
        if !(self.radius_spread.is_finite() && (0.0..0.5).contains(&self.radius_spread)) {
            anyhow::bail!(
                "radius spread {} must be in [0, 0.5): radii are uniform in R (1 ± spread), e.g. 0.1 for ±10 %",
                self.radius_spread
            );
        }
        let plateau = paper::CREST_X - self.left_wall_x;
        let d_left = paper::LOAD_POSITIONS[3].1 - 0.5 * paper::PLATE_WIDTH - self.left_wall_x;
        if !(self.left_wall_x.is_finite() && d_left > 2.0 * paper::RADIUS && plateau <= 0.3) {
            anyhow::bail!(
                "left wall at x = {:.1} mm: it must leave room for a plate at D (its left edge at {:.1} mm) and a plateau of at most 300 mm; the paper scene's is {:.1} mm",
                self.left_wall_x * 1e3,
                (paper::LOAD_POSITIONS[3].1 - 0.5 * paper::PLATE_WIDTH) * 1e3,
                paper::X_LEFT * 1e3
            );
        }
        Ok(())
    }

    fn tan_face(&self) -> f64 {
        self.face_angle_deg.to_radians().tan()
    }
}

/// What the preparation produced.
pub struct Prepared {
    /// The scene of the loading runs (particles as carved, bonds formed).
    pub scene: Scene,
    /// The bonded, settled world at t = 0 of the loading clock.
    pub world: World,
    /// Crest height, m.
    pub crest_height: f64,
    /// Kinetic energy at the end, J.
    pub kinetic_energy: f64,
    /// Steps of all phases.
    pub steps: u64,
}

/// Face profile: is the centre (x, y) inside the slope of crest height h
/// with its crest edge at `crest_x` and a face of slope `tan`?
fn inside(x: f64, y: f64, h: f64, crest_x: f64, tan: f64) -> bool {
    let x = x - crest_x;
    y <= h && (x <= 0.0 || y <= h - x * tan)
}

/// The paper base's left wall (and the floor's left end) at `x`.
fn set_left_wall(s: &mut RawScene, x: f64) {
    for w in &mut s.walls {
        if w.name == "left" {
            w.from[0] = x;
            w.to[0] = x;
        }
        if w.name == "floor" {
            w.from[0] = x;
        }
    }
}

/// Move every wall by `dx` (the box follows the crest).
fn shift_walls(s: &mut RawScene, dx: f64) {
    for w in &mut s.walls {
        w.from[0] += dx;
        w.to[0] += dx;
    }
}

fn run_phase(w: &mut World, until: f64, label: &str, progress: bool) -> anyhow::Result<()> {
    let steps = ((until - w.time) / w.dt()).max(0.0) as u64;
    let bar = progress.then(|| {
        let b = crate::progress::bar(
            true,
            steps,
            "{msg:>22} {bar:30} {pos}/{len} steps ETA {eta}",
        );
        b.set_message(label.to_string());
        b
    });
    // Only the last step's contact outputs are read (the frame that closes
    // the prepared log): the others would write every contact's for nothing.
    w.set_contact_outputs_every_step(false);
    for k in 0..steps {
        if k + 1 == steps {
            w.request_contact_outputs();
        }
        w.step()?;
        if k % 2000 == 0 {
            if let Some(b) = &bar {
                b.set_position(k);
            }
        }
    }
    if let Some(b) = bar {
        b.finish();
    }
    Ok(())
}

/// The paper's slope with its named region and monitor for crest height h,
/// the box shifted so that the crest edge is at `crest_x`.
pub fn paper_scene(
    positions: Vec<[f64; 2]>,
    radii: Option<Vec<f64>>,
    crest_height: f64,
    crest_x: f64,
    geometry: &PackingGeometry,
) -> RawScene {
    let mut s = presets::paper_base();
    set_left_wall(&mut s, geometry.left_wall_x);
    shift_walls(&mut s, crest_x - paper::CREST_X);
    s.particles = vec![RawParticles::List {
        material: "soil".into(),
        radius: radii.is_none().then_some(paper::RADIUS),
        radii,
        positions,
        velocities: None,
        omegas: None,
    }];
    // Fig. 5 frame: the crest and the upper face, around the load positions.
    s.regions = vec![RawRegion {
        name: "slope-top".into(),
        x: [-0.095, crest_x + 0.030],
        y: [crest_height - 0.045, crest_height + 0.010],
    }];
    // Monitoring point E at the slope top (paper §3.3): the crest corner, just
    // inside the face, beside the plate and outside every load position's
    // footprint (A's right edge is 2.5 mm from the crest edge); particles
    // within 5 mm.
    s.monitors = vec![RawMonitor {
        name: "E".into(),
        position: [crest_x + 0.003, crest_height - 0.006],
        radius: 0.005,
    }];
    s.run.initial_overlap_limit = 0.05;
    s
}

/// Run the accumulation: rain, carve, settle and bond.
pub fn prepare_paper(opts: &PrepareOptions) -> anyhow::Result<Prepared> {
    let g = opts.geometry;
    g.check()?;
    let world_options = WorldOptions {
        threads: opts.threads,
        ..WorldOptions::default()
    };
    let mut w = World::new(Scene::resolve(rain_scene(opts))?, world_options)?;
    run_phase(&mut w, opts.rain_time, "rain and settle", opts.progress)?;
    let mut steps = w.step;
    let ke_rain = w.last.kinetic_energy;

    let carved = carve(&w.p.pos, &w.p.radius, opts)?;
    let crest = carved.crest;
    let mut raw = paper_scene(carved.positions, carved.radii, crest, opts.crest_x, &g);
    let mut w = settle_and_bond(&mut raw, opts, world_options)?;
    steps += w.step;

    // Loading clock starts at the bonded state: t = 0, bonds already formed.
    if let Some(b) = raw.bonds.as_mut() {
        b.t_bond = 0.0;
    }
    w.scene = Scene::resolve(raw)?;
    w.time = 0.0;
    w.step = 0;
    let ke = w.last.kinetic_energy;
    if opts.progress {
        eprintln!("kinetic energy: {ke_rain:.2e} J after the rain, {ke:.2e} J at bonding");
    }
    Ok(Prepared {
        scene: w.scene.clone(),
        world: w,
        crest_height: crest,
        kinetic_energy: ke,
        steps,
    })
}

/// Phase 1's scene: rain into the box, the right wall at the future toe.
fn rain_scene(opts: &PrepareOptions) -> RawScene {
    let g = opts.geometry;
    let shift = opts.crest_x - paper::CREST_X;
    let toe = opts.crest_x + 0.080;
    let mut rain = presets::paper_base();
    set_left_wall(&mut rain, g.left_wall_x);
    shift_walls(&mut rain, shift);
    rain.name = "paper-rain".into();
    rain.bonds = None;
    rain.run.dt_fraction = Some(0.3); // impacts at ~2 m/s: 10 steps per collision
    rain.run.seed = opts.seed;
    rain.walls[0].to = [toe, 0.0];
    rain.walls[2] = RawWall {
        name: "right".into(),
        from: [toe, 0.0],
        to: [toe, 0.6],
        material: "steel".into(),
    };
    rain.particles = vec![RawParticles::RandomFill {
        material: "soil".into(),
        radius: paper::RADIUS * (1.0 - g.radius_spread),
        radius_max: (g.radius_spread > 0.0).then_some(paper::RADIUS * (1.0 + g.radius_spread)),
        region: [g.left_wall_x + shift, 0.0, toe, 0.30],
        count: opts.rain_count,
    }];
    rain
}

/// The slope carved out of the rained packing.
struct Carved {
    /// Centres, sorted by height then x.
    positions: Vec<[f64; 2]>,
    /// Radii in the same order; `None` for the paper's single radius.
    radii: Option<Vec<f64>>,
    /// Top of the highest grain, m.
    crest: f64,
}

/// Phase 2: carve. The smallest crest height that keeps at least COUNT centres,
/// then drop the extra particles nearest the cut surface.
fn carve(
    pos: &[Vector2<f64>],
    rain_radius: &[f64],
    opts: &PrepareOptions,
) -> anyhow::Result<Carved> {
    let g = opts.geometry;
    let tan = g.tan_face();
    let count = |h: f64| {
        pos.iter()
            .filter(|p| inside(p.x, p.y, h, opts.crest_x, tan))
            .count()
    };
    let (mut lo, mut hi) = (0.0, 0.4);
    if count(hi) < paper::COUNT {
        anyhow::bail!(
            "the rain left only {} particles in the slope profile; raise the rain count",
            count(hi)
        );
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if count(mid) >= paper::COUNT {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let h = hi;
    let mut kept: Vec<(f64, [f64; 2], f64)> = pos
        .iter()
        .zip(rain_radius)
        .filter(|(p, _)| inside(p.x, p.y, h, opts.crest_x, tan))
        .map(|(p, r)| {
            let x = p.x - opts.crest_x;
            let surface = if x <= 0.0 { h } else { h - x * tan };
            (surface - p.y, [p.x, p.y], *r)
        })
        .collect();
    kept.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal));
    kept.truncate(paper::COUNT);
    kept.sort_by(|a, b| {
        (a.1[1], a.1[0])
            .partial_cmp(&(b.1[1], b.1[0]))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let crest = kept.iter().map(|k| k.1[1] + k.2).fold(f64::MIN, f64::max);
    let radii = (g.radius_spread > 0.0).then(|| kept.iter().map(|k| k.2).collect());
    let positions: Vec<[f64; 2]> = kept.into_iter().map(|k| k.1).collect();
    Ok(Carved {
        positions,
        radii,
        crest,
    })
}

/// Phase 3: settle the carved slope (unbonded), then step until the bonds
/// form at t_BOND = the settle time.
fn settle_and_bond(
    raw: &mut RawScene,
    opts: &PrepareOptions,
    world_options: WorldOptions,
) -> anyhow::Result<World> {
    if let Some(b) = raw.bonds.as_mut() {
        b.t_bond = opts.settle_time;
    }
    let scene = Scene::resolve(raw.clone())?;
    let mut w = World::new(scene, world_options)?;
    run_phase(
        &mut w,
        opts.settle_time,
        "settle carved slope",
        opts.progress,
    )?;
    while w.bonds.is_none() {
        w.request_contact_outputs();
        w.step()?;
    }
    Ok(w)
}

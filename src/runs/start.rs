//! Where a run starts: a scene file, a built-in preset (`paper` prepared in
//! memory, `liggghts-slope`) or the checkpoint of a log, with the paper
//! slope's plate placed at a load position (docs/design.md, The paper scene).

use crate::config::{
    self,
    raw::{RawParticles, RawPlate},
    RawScene, Scene,
};
use crate::presets::{self, paper, paper::Condition};
use crate::record::{pb, Topic};
use crate::replay::{Log, Window};
use crate::runs::prepare::{self, PrepareOptions};
use crate::sim::{World, WorldOptions};
use crate::units::parse_time;
use anyhow::{bail, Context};
use std::path::PathBuf;

/// Where the initial state comes from (at most one of `scene`, `preset`,
/// `from`; none: the `paper` preset).
#[derive(Debug, Clone, Default)]
pub struct Source {
    /// Scene file (TOML).
    pub scene: Option<PathBuf>,
    /// Built-in scene: `paper` or `liggghts-slope`.
    pub preset: Option<String>,
    /// A log whose checkpoint the run resumes from.
    pub from: Option<PathBuf>,
    /// With `from`: the checkpoint nearest this time, as written (`--at`;
    /// default: the last one).
    pub at: Option<String>,
}

/// Read the checkpoint of a log (the last, or the one nearest `at`).
pub fn read_checkpoint(path: &std::path::Path, at: Option<f64>) -> anyhow::Result<pb::Checkpoint> {
    let log = Log::open(path).with_context(|| format!("cannot resume from {}", path.display()))?;
    if log.message_count(Topic::Checkpoint) == 0 {
        bail!("{} holds no checkpoint (topic /dem/checkpoint); record it with the checkpoint topic, or pick a log from `slope-sim prepare`", path.display());
    }
    let mut best: Option<pb::Checkpoint> = None;
    let mut msgs = log.messages(Window::ALL, &[Topic::Checkpoint])?;
    while let Some(m) = msgs.next_stamped() {
        let (_, rec) = m?;
        if let crate::record::Record::Checkpoint(c) = rec {
            let better = match (&best, at) {
                (None, _) => true,
                (Some(_), None) => true,
                (Some(b), Some(t)) => (c.time - t).abs() < (b.time - t).abs(),
            };
            if better {
                best = Some(c);
            }
        }
    }
    best.context("no checkpoint decoded")
}

fn plate_for(
    positions: &[(f64, f64, f64)],
    x: f64,
    shape: paper::PlateShape,
) -> anyhow::Result<RawPlate> {
    // Bottom 0.1 mm above the highest particle under the plate's footprint.
    let half = 0.5 * shape.width_m;
    let under: Vec<_> = positions
        .iter()
        .filter(|(px, _, r)| (px - x).abs() < half + r)
        .collect();
    if under.is_empty() {
        let lo = positions
            .iter()
            .map(|p| p.0 - p.2)
            .fold(f64::INFINITY, f64::min);
        let hi = positions
            .iter()
            .map(|p| p.0 + p.2)
            .fold(f64::NEG_INFINITY, f64::max);
        bail!(
            "--load-position: x = {:.1} mm puts the plate over no particle (the slope spans x = {:.1} .. {:.1} mm); give A, B, C, D or an x inside the slope",
            x * 1e3,
            lo * 1e3,
            hi * 1e3
        );
    }
    let top = under.iter().map(|(_, py, r)| py + r).fold(0.0, f64::max);
    Ok(RawPlate {
        material: "steel".into(),
        width: shape.width_m,
        height: paper::PLATE_HEIGHT,
        bottom_center: [x, top + 1e-4],
        velocity: [0.0, -shape.speed_m_s],
        t_start: 0.0,
        // The same travel at any speed (25 mm at the paper scene's).
        t_stop: paper::PLATE_STOP * paper::PLATE_SPEED / shape.speed_m_s,
    })
}

/// The radii of a scene given as one particle list (a prepared packing),
/// empty otherwise.
pub fn list_radii(raw: &RawScene, n: usize) -> Vec<f64> {
    match raw.particles.as_slice() {
        [RawParticles::List { radii: Some(r), .. }] if r.len() == n => r.clone(),
        [RawParticles::List {
            radius: Some(r), ..
        }] => vec![*r; n],
        _ => Vec::new(),
    }
}

/// What a run changes in the scene it starts from. Each field is applied
/// once, to the raw scene, before it is resolved ([`RunSetup::apply`]), so
/// the resolved scene, the limits computed from it and the log all say the
/// same; nothing is patched afterwards.
#[derive(Clone, Copy)]
pub struct RunSetup<'a> {
    /// Where the plate loads the paper slope: its centre x, m (`None`: the
    /// scene's own plate; the `paper` preset then loads at B).
    pub load_x_m: Option<f64>,
    /// The plate's width and speed, with a load position.
    pub plate: paper::PlateShape,
    /// The condition of a loaded paper slope (with a load position, or the
    /// `paper` preset): its bonds, local damping and time step.
    pub condition: Condition,
    /// dt as a fraction of the run's own stability limit (`None`: the
    /// condition's with a load position, else the scene's).
    pub dt_fraction: Option<f64>,
    /// Cundall local damping alpha (`None`: the condition's or the scene's).
    pub local_damping: Option<f64>,
    /// Bond dashpot ratio (`None`: the scene's).
    pub bond_damping: Option<f64>,
    /// Simulated time to run, s (`None`: the scene's).
    pub duration_s: Option<f64>,
    /// Simulated time between frames, s, 0 = every step (`None`: the scene's).
    pub frame_interval_s: Option<f64>,
    /// A study's changes to the model (a sweep level, a trajectory knob),
    /// applied after the condition and before the overrides above.
    pub model_edit: Option<&'a dyn Fn(&mut RawScene)>,
}

impl Default for RunSetup<'_> {
    fn default() -> Self {
        RunSetup {
            load_x_m: None,
            plate: paper::PlateShape::PAPER,
            condition: Condition::Literal,
            dt_fraction: None,
            local_damping: None,
            bond_damping: None,
            duration_s: None,
            frame_interval_s: None,
            model_edit: None,
        }
    }
}

impl std::fmt::Debug for RunSetup<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunSetup")
            .field("load_x_m", &self.load_x_m)
            .field("plate", &self.plate)
            .field("condition", &self.condition)
            .field("dt_fraction", &self.dt_fraction)
            .field("local_damping", &self.local_damping)
            .field("bond_damping", &self.bond_damping)
            .field("duration_s", &self.duration_s)
            .field("frame_interval_s", &self.frame_interval_s)
            .field("model_edit", &self.model_edit.is_some())
            .finish()
    }
}

impl RunSetup<'_> {
    /// Checks the overrides; the message names the flag and its range.
    pub fn check(&self) -> anyhow::Result<()> {
        if let Some(f) = self.dt_fraction {
            if !(f.is_finite() && f > 0.0) {
                bail!("--dt-fraction {f} must be a number > 0 (0.7 is the loading default; above 1 needs --force)");
            }
        }
        if let Some(a) = self.local_damping {
            if !(a.is_finite() && (0.0..1.0).contains(&a)) {
                bail!("--local-damping {a} must be in [0, 1) (Cundall's alpha; PFC uses 0.7)");
            }
        }
        if let Some(z) = self.bond_damping {
            if !(z.is_finite() && (0.0..1.0).contains(&z)) {
                bail!("--bond-damping {z} must be in [0, 1) (fraction of critical damping)");
            }
        }
        if let Some(t) = self.duration_s {
            if !(t.is_finite() && t > 0.0) {
                bail!("--duration {t} s must be a finite time > 0");
            }
        }
        if let Some(t) = self.frame_interval_s {
            if !(t.is_finite() && t >= 0.0) {
                bail!("--frame-interval {t} s must be a finite time >= 0 (0: a frame every step)");
            }
        }
        Ok(())
    }

    /// Applies the setup to `raw`, whose particles are at `positions`
    /// ((x, y, r), m): the plate and the condition (with a load position,
    /// or `loaded`), the model edit, then each override.
    pub fn apply(
        &self,
        raw: &mut RawScene,
        positions: &[(f64, f64, f64)],
        loaded: bool,
    ) -> anyhow::Result<()> {
        if let Some(x) = self.load_x_m {
            raw.plate = Some(plate_for(positions, x, self.plate)?);
        }
        if self.load_x_m.is_some() || loaded {
            self.condition.apply(raw);
        }
        if let Some(edit) = self.model_edit {
            edit(raw);
        }
        if let Some(f) = self.dt_fraction {
            raw.run.dt = None;
            raw.run.dt_fraction = Some(f);
        }
        if let Some(a) = self.local_damping {
            raw.run.local_damping = a;
        }
        if let Some(z) = self.bond_damping {
            let b = raw
                .bonds
                .as_mut()
                .context("--bond-damping needs a bonded scene (this one has no [bonds])")?;
            b.damping_ratio = z;
        }
        if let Some(d) = self.duration_s {
            raw.run.duration = d;
        }
        if let Some(i) = self.frame_interval_s {
            raw.run.frame_interval = i;
        }
        Ok(())
    }
}

/// The particles of a checkpoint as (x, y, r), m.
fn checkpoint_positions(raw: &RawScene, ck: &pb::Checkpoint) -> Vec<(f64, f64, f64)> {
    let radii = list_radii(raw, ck.x.len());
    (0..ck.x.len())
        .map(|k| {
            (
                ck.x[k],
                ck.y[k],
                radii.get(k).copied().unwrap_or(paper::RADIUS),
            )
        })
        .collect()
}

/// Build the world a run starts from: `src` with `setup` applied to its raw
/// scene, resolved, and restored or built. A restored world's time-step
/// limits are its own scene's (`World::restore`).
pub fn start_world(
    src: &Source,
    setup: &RunSetup,
    opts: WorldOptions,
    progress: bool,
) -> anyhow::Result<World> {
    setup.check()?;
    if src.at.is_some() && src.from.is_none() {
        bail!("--at picks a checkpoint of the --from log; give --from LOG, or drop --at");
    }
    if let Some(path) = &src.from {
        let at = src
            .at
            .as_deref()
            .map(parse_time)
            .transpose()
            .map_err(|e| anyhow::anyhow!("--at: {e}"))?;
        let ck = read_checkpoint(path, at)?;
        let mut raw: RawScene = config::parse_toml(
            &ck.scene_toml,
            &format!("{} (checkpoint scene)", path.display()),
        )?;
        let positions = checkpoint_positions(&raw, &ck);
        setup.apply(&mut raw, &positions, false)?;
        return Ok(World::restore(Scene::resolve(raw)?, &ck, opts)?);
    }
    if let Some(path) = &src.scene {
        if setup.load_x_m.is_some() {
            bail!("--load-position applies to the paper slope (--preset paper or --from a prepared log); put a [plate] in the scene file instead");
        }
        let mut raw = config::load(path)?.raw;
        if raw.particles.is_empty() {
            bail!("scene file {} defines no particles: add a [[particles]] group (recordings/scenes/plate-on-pile.toml is an example)", path.display());
        }
        setup.apply(&mut raw, &[], false)?;
        return Ok(World::new(Scene::resolve(raw)?, opts)?);
    }
    match src.preset.as_deref().unwrap_or("paper") {
        "paper" => {
            let prep = prepare::prepare_paper(&PrepareOptions {
                threads: opts.threads,
                progress,
                ..PrepareOptions::default()
            })?;
            let w = prep.world;
            let ck = w.checkpoint();
            let mut raw = w.scene.raw.clone();
            let positions: Vec<(f64, f64, f64)> = (0..w.p.len())
                .map(|k| (w.p.pos[k].x, w.p.pos[k].y, w.p.radius[k]))
                .collect();
            // Without a position the preset loads at B, the paper's Fig. 2 case.
            let setup = RunSetup {
                load_x_m: Some(setup.load_x_m.unwrap_or(paper::LOAD_POSITIONS[1].1)),
                ..*setup
            };
            setup.apply(&mut raw, &positions, true)?;
            Ok(World::restore(Scene::resolve(raw)?, &ck, opts)?)
        }
        "liggghts-slope" => {
            if setup.load_x_m.is_some() {
                bail!("--load-position applies to the paper slope (--preset paper or --from a prepared log); liggghts-slope has its own loading");
            }
            let mut raw = presets::liggghts_slope();
            setup.apply(&mut raw, &[], false)?;
            Ok(World::new(Scene::resolve(raw)?, opts)?)
        }
        other => bail!("unknown preset `{other}`; known: paper, liggghts-slope"),
    }
}

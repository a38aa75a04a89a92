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
use crate::units::{parse_length, parse_time};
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

pub(crate) fn load_x(text: &str) -> anyhow::Result<f64> {
    if let Some(x) = paper::load_position(text) {
        return Ok(x);
    }
    parse_length(text).map_err(|e| anyhow::anyhow!("--load-position: {e}; or one of A, B, C, D"))
}

/// Build the world the command starts from.
pub fn start_world(
    src: &Source,
    load: Option<&str>,
    duration: Option<f64>,
    opts: WorldOptions,
    progress: bool,
) -> anyhow::Result<World> {
    start_world_edited(
        src,
        LoadCase {
            position: load,
            plate: paper::PlateShape::PAPER,
            condition: Condition::Literal,
        },
        duration,
        opts,
        progress,
        &|_| {},
    )
}

/// What loads the paper scene: the plate's position (`None`: the scene's
/// own plate), its shape, and the condition.
#[derive(Debug, Clone, Copy)]
pub struct LoadCase<'a> {
    /// `--load-position`: A-D or an x.
    pub position: Option<&'a str>,
    /// The plate's width and speed.
    pub plate: paper::PlateShape,
    /// The condition applied with a position.
    pub condition: Condition,
}

/// [`start_world`] with a last edit of the scene (from any source) before it
/// is resolved (the accuracy study varies the skin and the normal law this way).
pub fn start_world_edited(
    src: &Source,
    case: LoadCase,
    duration: Option<f64>,
    opts: WorldOptions,
    progress: bool,
    edit: &dyn Fn(&mut RawScene),
) -> anyhow::Result<World> {
    let LoadCase {
        position: load,
        plate,
        condition,
    } = case;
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
        if let Some(l) = load {
            let x = load_x(l)?;
            let radii = list_radii(&raw, ck.x.len());
            let pos: Vec<(f64, f64, f64)> = (0..ck.x.len())
                .map(|k| {
                    (
                        ck.x[k],
                        ck.y[k],
                        radii.get(k).copied().unwrap_or(paper::RADIUS),
                    )
                })
                .collect();
            raw.plate = Some(plate_for(&pos, x, plate)?);
            condition.apply(&mut raw);
        }
        if let Some(d) = duration {
            raw.run.duration = d;
        }
        edit(&mut raw);
        let scene = Scene::resolve(raw)?;
        let mut w = World::restore(scene, &ck, opts)?;
        if load.is_some() {
            w.set_dt_fraction(condition.dt_fraction(), opts.force_dt)?;
        }
        return Ok(w);
    }
    if let Some(path) = &src.scene {
        let mut raw = config::load(path)?.raw;
        if raw.particles.is_empty() {
            bail!("scene file {} defines no particles: add a [[particles]] group (recordings/scenes/plate-on-pile.toml is an example)", path.display());
        }
        if let Some(d) = duration {
            raw.run.duration = d;
        }
        edit(&mut raw);
        let scene = Scene::resolve(raw)?;
        if load.is_some() {
            bail!("--load-position applies to the paper slope (--preset paper or --from a prepared log); put a [plate] in the scene file instead");
        }
        return Ok(World::new(scene, opts)?);
    }
    match src.preset.as_deref().unwrap_or("paper") {
        "paper" => {
            let prep = prepare::prepare_paper(&PrepareOptions {
                threads: opts.threads,
                progress,
                ..PrepareOptions::default()
            })?;
            let mut w = prep.world;
            let ck = w.checkpoint();
            let mut raw = w.scene.raw.clone();
            let pos: Vec<(f64, f64, f64)> = (0..w.p.len())
                .map(|k| (w.p.pos[k].x, w.p.pos[k].y, w.p.radius[k]))
                .collect();
            raw.plate = Some(plate_for(&pos, load_x(load.unwrap_or("B"))?, plate)?);
            condition.apply(&mut raw);
            if let Some(d) = duration {
                raw.run.duration = d;
            }
            edit(&mut raw);
            w = World::restore(Scene::resolve(raw)?, &ck, opts)?;
            w.set_dt_fraction(condition.dt_fraction(), opts.force_dt)?;
            Ok(w)
        }
        "liggghts-slope" => {
            let mut raw = presets::liggghts_slope();
            if let Some(d) = duration {
                raw.run.duration = d;
            }
            edit(&mut raw);
            Ok(World::new(Scene::resolve(raw)?, opts)?)
        }
        other => bail!("unknown preset `{other}`; known: paper, liggghts-slope"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn load_position_is_a_letter_or_a_length() {
        assert!((load_x("-62.5mm").unwrap() + 0.0625).abs() < 1e-15);
        assert_eq!(load_x("b").unwrap(), -0.0625);
        let err = load_x("E").unwrap_err().to_string();
        assert!(
            err.contains("--load-position") && err.contains("A, B, C, D"),
            "{err}"
        );
    }
}

//! The checks of a scene: one value against its range (`check_pos`, ...),
//! and the whole placed scene (every particle caught by a wall, no initial
//! overlap beyond the limit). Each error names the key and what is allowed.

use super::model::{ParticleSpec, Scene, Wall};
use super::ConfigError;

/// Whether a wall lies ahead of a disc of radius `r` at `p` moving along the
/// unit direction `d`: some part of the wall within `r` of the line through
/// `p` along `d`, not behind the disc.
fn wall_ahead(p: [f64; 2], r: f64, d: [f64; 2], w: &Wall) -> bool {
    let n = [-d[1], d[0]];
    let rel = |q: [f64; 2]| [q[0] - p[0], q[1] - p[1]];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let (a, b) = (rel(w.from), rel(w.to));
    let (ua, ub) = (dot(a, n), dot(b, n));
    let (sa, sb) = (dot(a, d), dot(b, d));
    // The part of the segment (t in [0, 1]) with |u| <= r.
    let du = ub - ua;
    let (lo, hi) = if du.abs() < 1e-300 {
        if ua.abs() > r {
            return false;
        }
        (0.0, 1.0)
    } else {
        let (t1, t2) = ((-r - ua) / du, (r - ua) / du);
        (t1.min(t2).max(0.0), t1.max(t2).min(1.0))
    };
    lo <= hi && (sa + lo * (sb - sa)).max(sa + hi * (sb - sa)) >= -r
}

/// With gravity and walls, every particle must have a wall ahead of it
/// along gravity: one that has none falls past every wall for ever.
pub(super) fn check_particles_caught(
    particles: &ParticleSpec,
    walls: &[Wall],
    gravity: [f64; 2],
) -> Result<(), ConfigError> {
    let g = gravity[0].hypot(gravity[1]);
    if walls.is_empty() || g == 0.0 {
        return Ok(());
    }
    let d = [gravity[0] / g, gravity[1] / g];
    let lost: Vec<usize> = (0..particles.position.len())
        .filter(|&k| {
            let (p, r) = (particles.position[k], particles.radius[k]);
            !walls.iter().any(|w| wall_ahead(p, r, d, w))
        })
        .collect();
    let Some(&first) = lost.first() else {
        return Ok(());
    };
    let p = particles.position[first];
    Err(ConfigError::invalid(
        "particles",
        format!("{} of {} particles", lost.len(), particles.position.len()),
        format!(
            "no wall lies below them along gravity, so they would fall past every wall (the first at x = {:.2} mm, y = {:.2} mm); move them inside the walls or extend a wall under them",
            p[0] * 1e3,
            p[1] * 1e3
        ),
    ))
}

pub(super) fn check_pos(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            v,
            format!("must be a finite number > 0 ({unit})"),
        ))
    }
}

pub(super) fn check_nonneg(key: &str, v: f64, unit: &str) -> Result<(), ConfigError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            v,
            format!("must be a finite number ≥ 0 ({unit})"),
        ))
    }
}

pub(super) fn check_finite2(key: &str, v: [f64; 2]) -> Result<(), ConfigError> {
    if v[0].is_finite() && v[1].is_finite() {
        Ok(())
    } else {
        Err(ConfigError::invalid(
            key,
            format!("[{}, {}]", v[0], v[1]),
            "both components must be finite",
        ))
    }
}

pub(super) fn check_unit(key: &str, v: f64) -> Result<(), ConfigError> {
    if (0.0..=1.0).contains(&v) {
        Ok(())
    } else {
        Err(ConfigError::invalid(key, v, "must lie in [0, 1]"))
    }
}

/// Refuse particles placed overlapping each other or a wall by more than the allowed fraction.
pub(super) fn check_initial_overlaps(scene: &Scene) -> Result<(), ConfigError> {
    let p = &scene.particles;
    let limit = scene.raw.run.initial_overlap_limit;
    if p.is_empty() {
        return Ok(());
    }
    let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
    let pos: Vec<nalgebra::Vector2<f64>> = p
        .position
        .iter()
        .map(|q| nalgebra::Vector2::new(q[0], q[1]))
        .collect();
    let pairs = crate::geom::grid::all_pairs_within(&pos, &p.radius, 0.0, rmax);
    for (i, j) in pairs {
        let (a, b) = (p.position[i as usize], p.position[j as usize]);
        let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
        let (ri, rj) = (p.radius[i as usize], p.radius[j as usize]);
        let overlap = ri + rj - d;
        if overlap > limit * ri.min(rj) {
            return Err(ConfigError::invalid(
                format!("particles {i} and {j}"),
                format!("overlap {:.3e} m ({:.1} % of the smaller radius) at [{:.6}, {:.6}] and [{:.6}, {:.6}]", overlap, 100.0 * overlap / ri.min(rj), a[0], a[1], b[0], b[1]),
                format!("particles may start overlapping by at most {:.1} % of the smaller radius (run.initial_overlap_limit); move them apart", 100.0 * limit),
            ));
        }
    }
    for (w, wall) in scene.walls.iter().enumerate() {
        for k in 0..p.len() {
            let (d, _) = crate::geom::segment::segment_distance(p.position[k], wall.from, wall.to);
            let overlap = p.radius[k] - d;
            if overlap > limit * p.radius[k] {
                return Err(ConfigError::invalid(
                    format!("particle {k} and wall {w} ({})", wall.name),
                    format!("overlap {:.3e} m at [{:.6}, {:.6}]", overlap, p.position[k][0], p.position[k][1]),
                    format!("particles may start overlapping a wall by at most {:.1} % of the radius; move the particle or the wall", 100.0 * limit),
                ));
            }
        }
    }
    Ok(())
}

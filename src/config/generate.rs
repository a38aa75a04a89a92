//! Particle generation: a scene's particle groups (explicit lists, hex
//! lattices, random fills) become the particles of a [`ParticleSpec`].

use super::check::{check_finite2, check_pos};
use super::model::ParticleSpec;
use super::raw::RawParticles;
use super::ConfigError;
use crate::geom::rng::Rng;

/// Most particles a scene may hold: 100 times the largest benchmark scene
/// (100 000). A larger count in a scene file is a typo, and generating it
/// would exhaust memory before any error could be shown.
pub const MAX_PARTICLES: usize = 10_000_000;

fn check_count(
    key: String,
    value: String,
    n: Option<usize>,
    before: usize,
) -> Result<(), ConfigError> {
    match n.and_then(|n| n.checked_add(before)) {
        Some(total) if total <= MAX_PARTICLES => Ok(()),
        _ => Err(ConfigError::invalid(
            key,
            value,
            format!("a scene holds at most {MAX_PARTICLES} particles ({before} in the groups before this one)"),
        )),
    }
}

/// Appends particle group `g` to `out`, after checking it.
pub(super) fn add_group(
    out: &mut ParticleSpec,
    group: &RawParticles,
    g: usize,
    mat_id: &dyn Fn(&str, &str) -> Result<u16, ConfigError>,
    rng: &mut Rng,
) -> Result<(), ConfigError> {
    let key = format!("particles[{g}]");
    let (RawParticles::List { material, .. }
    | RawParticles::HexLattice { material, .. }
    | RawParticles::RandomFill { material, .. }) = group;
    let m = mat_id(&format!("{key}.material"), material)?;
    match group {
        RawParticles::List {
            radius,
            radii,
            positions,
            velocities,
            omegas,
            ..
        } => {
            let n = positions.len();
            let rs = list_radii(&key, *radius, radii.as_ref(), n)?;
            for (k, p) in positions.iter().enumerate() {
                check_finite2(&format!("{key}.positions[{k}]"), *p)?;
            }
            let vs = one_per_position(&format!("{key}.velocities"), velocities, n, [0.0; 2])?;
            for (k, v) in vs.iter().enumerate() {
                check_finite2(&format!("{key}.velocities[{k}]"), *v)?;
            }
            let ws = one_per_position(&format!("{key}.omegas"), omegas, n, 0.0)?;
            if let Some((k, w)) = ws.iter().enumerate().find(|(_, w)| !w.is_finite()) {
                return Err(ConfigError::invalid(
                    format!("{key}.omegas[{k}]"),
                    w,
                    "must be finite (rad/s)",
                ));
            }
            for k in 0..n {
                out.position.push(positions[k]);
                out.velocity.push(vs[k]);
                out.omega.push(ws[k]);
                out.radius.push(rs[k]);
                out.material.push(m);
            }
        }
        RawParticles::HexLattice {
            radius,
            spacing,
            origin,
            columns,
            rows,
            ..
        } => {
            check_count(
                format!("{key}.columns x rows"),
                format!("{columns} x {rows}"),
                columns.checked_mul(*rows),
                out.len(),
            )?;
            check_pos(&format!("{key}.radius"), *radius, "m")?;
            check_pos(&format!("{key}.spacing"), *spacing, "m")?;
            check_finite2(&format!("{key}.origin"), *origin)?;
            hex_lattice(out, m, *radius, *spacing, *origin, (*columns, *rows));
        }
        RawParticles::RandomFill {
            radius,
            radius_max,
            region,
            count,
            ..
        } => {
            check_count(
                format!("{key}.count"),
                count.to_string(),
                Some(*count),
                out.len(),
            )?;
            let rmax = fill_radius_max(&key, *radius, *radius_max, region)?;
            random_fill(out, m, *radius, rmax, *region, *count, rng)
                .map_err(|placed| ConfigError::invalid(format!("{key}.count"), count, format!("only {placed} particles fit in the region by random placement; enlarge `region` or lower `count`")))?;
        }
    }
    Ok(())
}

/// A list's radii: `radius` for every position, or `radii`, one per position.
fn list_radii(
    key: &str,
    radius: Option<f64>,
    radii: Option<&Vec<f64>>,
    n: usize,
) -> Result<Vec<f64>, ConfigError> {
    let rs: Vec<f64> = match (radius, radii) {
        (Some(r), None) => vec![r; n],
        (None, Some(rs)) if rs.len() == n => rs.clone(),
        (None, Some(rs)) => {
            return Err(ConfigError::invalid(
                format!("{key}.radii"),
                format!("{} values", rs.len()),
                format!("needs one radius per position ({n})"),
            ))
        }
        _ => {
            return Err(ConfigError::invalid(
                key.to_string(),
                "radius",
                "give exactly one of `radius` or `radii` (m)",
            ))
        }
    };
    for (k, r) in rs.iter().enumerate() {
        check_pos(&format!("{key}.radius[{k}]"), *r, "m")?;
    }
    Ok(rs)
}

/// An optional per-particle list of a list group (`field` names it):
/// `default` for every position when absent, else one value per position.
fn one_per_position<T: Clone>(
    field: &str,
    given: &Option<Vec<T>>,
    n: usize,
    default: T,
) -> Result<Vec<T>, ConfigError> {
    match given {
        None => Ok(vec![default; n]),
        Some(v) if v.len() == n => Ok(v.clone()),
        Some(v) => Err(ConfigError::invalid(
            field.to_string(),
            format!("{} values", v.len()),
            format!("needs one per position ({n})"),
        )),
    }
}

/// A hexagonal lattice of `columns × rows` at rest, odd rows shifted by half
/// a spacing.
fn hex_lattice(
    out: &mut ParticleSpec,
    m: u16,
    radius: f64,
    spacing: f64,
    origin: [f64; 2],
    (columns, rows): (usize, usize),
) {
    let dy = spacing * 3f64.sqrt() / 2.0;
    for row in 0..rows {
        let x0 = origin[0] + if row % 2 == 1 { 0.5 * spacing } else { 0.0 };
        for col in 0..columns {
            out.position
                .push([x0 + col as f64 * spacing, origin[1] + row as f64 * dy]);
            out.velocity.push([0.0; 2]);
            out.omega.push(0.0);
            out.radius.push(radius);
            out.material.push(m);
        }
    }
}

/// Checks a random fill's radii and region; its largest radius.
fn fill_radius_max(
    key: &str,
    radius: f64,
    radius_max: Option<f64>,
    region: &[f64; 4],
) -> Result<f64, ConfigError> {
    check_pos(&format!("{key}.radius"), radius, "m")?;
    let rmax = radius_max.unwrap_or(radius);
    if !(rmax.is_finite() && rmax >= radius) {
        return Err(ConfigError::invalid(
            format!("{key}.radius_max"),
            rmax,
            "must be ≥ radius (m)",
        ));
    }
    let [x0, y0, x1, y1] = *region;
    if !(region.iter().all(|v| v.is_finite()) && x1 - x0 > 2.0 * rmax && y1 - y0 > 2.0 * rmax) {
        return Err(ConfigError::invalid(
            format!("{key}.region"),
            format!("{region:?}"),
            "needs [x_min, y_min, x_max, y_max] larger than one particle",
        ));
    }
    Ok(rmax)
}

/// Random sequential addition on a grid; `Err(placed)` when it cannot fit all.
fn random_fill(
    out: &mut ParticleSpec,
    m: u16,
    rmin: f64,
    rmax: f64,
    region: [f64; 4],
    count: usize,
    rng: &mut Rng,
) -> Result<(), usize> {
    let [x0, y0, x1, y1] = region;
    // Cells of at least one diameter (the 3 x 3 scan needs that), and no more
    // cells than ~4 per particle: a huge region would not fit in memory.
    let mut cell = 2.0 * rmax;
    let max_cells = (4 * count).max(16) as f64;
    while ((x1 - x0) / cell).ceil() * ((y1 - y0) / cell).ceil() > max_cells {
        cell *= 2.0;
    }
    let nx = ((x1 - x0) / cell).ceil().max(1.0) as usize;
    let ny = ((y1 - y0) / cell).ceil().max(1.0) as usize;
    // A grid that grows as grains are placed (geom::grid::Bins is built once
    // from a finished set of points).
    let mut grid: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
    let mut placed = 0;
    let max_tries = 1000 * count.max(1);
    let mut tries = 0;
    while placed < count {
        tries += 1;
        if tries > max_tries {
            return Err(placed);
        }
        let r = if rmax > rmin {
            rmin + (rmax - rmin) * rng.uniform()
        } else {
            rmin
        };
        let x = x0 + r + (x1 - x0 - 2.0 * r) * rng.uniform();
        let y = y0 + r + (y1 - y0 - 2.0 * r) * rng.uniform();
        let cx = (((x - x0) / cell) as usize).min(nx - 1);
        let cy = (((y - y0) / cell) as usize).min(ny - 1);
        let mut ok = true;
        'scan: for gy in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
            for gx in cx.saturating_sub(1)..=(cx + 1).min(nx - 1) {
                for &k in &grid[gy * nx + gx] {
                    let p = out.position[k];
                    let d2 = (p[0] - x).powi(2) + (p[1] - y).powi(2);
                    if d2 < (r + out.radius[k]).powi(2) {
                        ok = false;
                        break 'scan;
                    }
                }
            }
        }
        if ok {
            grid[cy * nx + cx].push(out.len());
            out.position.push([x, y]);
            out.velocity.push([0.0; 2]);
            out.omega.push(0.0);
            out.radius.push(r);
            out.material.push(m);
            placed += 1;
        }
    }
    Ok(())
}

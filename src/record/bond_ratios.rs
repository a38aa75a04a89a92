//! The bond stress ratios of a [`pb::BondFrame`], derived from its forces
//! and the scene's [`pb::BondModel`] (docs/design.md, Bonds). The log omits them by
//! default (they are a quarter of a frame and incompressible) and the replay
//! derives them again with this same function, so both sides agree bit for bit.

use super::pb;

/// Fills `tensile_ratio` = (−Fn/A + 2|M| R_B/J)/σc and `shear_ratio` =
/// (|Ft|/A)/τc for every bond of `f`, with A = π R_B², J = π R_B⁴/2.
/// Does nothing when the model has no strength or radius.
pub fn fill_bond_ratios(model: &pb::BondModel, f: &mut pb::BondFrame) {
    let r = model.bond_radius;
    if r <= 0.0 || model.normal_strength <= 0.0 || model.shear_strength <= 0.0 {
        return;
    }
    let area = std::f64::consts::PI * r * r;
    let j = std::f64::consts::PI * r.powi(4) / 2.0;
    let n = f.force_n.len().min(f.force_t.len()).min(f.moment.len());
    f.tensile_ratio.clear();
    f.shear_ratio.clear();
    f.tensile_ratio.extend((0..n).map(|k| {
        let sigma = -(f.force_n[k] as f64) / area + 2.0 * (f.moment[k] as f64).abs() * r / j;
        (sigma / model.normal_strength) as f32
    }));
    f.shear_ratio
        .extend((0..n).map(|k| ((f.force_t[k] as f64).abs() / area / model.shear_strength) as f32));
}

/// Whether the ratios of `f` are absent (omitted by the writer) while it has bonds.
pub fn ratios_omitted(f: &pb::BondFrame) -> bool {
    !f.force_n.is_empty() && f.tensile_ratio.is_empty() && f.shear_ratio.is_empty()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pure_tension_and_pure_shear() {
        let m = pb::BondModel {
            bond_radius: 1e-3,
            normal_strength: 1e6,
            shear_strength: 2e6,
            ..Default::default()
        };
        let area = std::f64::consts::PI * 1e-6;
        let mut f = pb::BondFrame {
            force_n: vec![-(area * 1e6) as f32, 0.0],
            force_t: vec![0.0, -(area * 2e6) as f32],
            moment: vec![0.0, 0.0],
            ..Default::default()
        };
        assert!(ratios_omitted(&f));
        fill_bond_ratios(&m, &mut f);
        assert!((f.tensile_ratio[0] - 1.0).abs() < 1e-6 && f.shear_ratio[0] == 0.0);
        assert!((f.shear_ratio[1] - 1.0).abs() < 1e-6 && f.tensile_ratio[1] == 0.0);
        assert!(!ratios_omitted(&f));
    }
}

//! What a sweep changes around a condition: the run's model and loading
//! ([`Variant`]) and the packing's geometry ([`PackingSpec`]). Both default
//! to "as the condition has it", serialize only what they change, and say in
//! words which model parts a run ran.

use crate::config::raw::{RawNormal, RawRolling, RawScene};
use crate::presets::paper::{self, Condition, PlateShape};
use crate::runs::prepare::PackingGeometry;
use crate::runs::start::RunSetup;
use serde::{Deserialize, Serialize};

/// The contact force at which the Hooke level's stiffness matches Hertz's
/// secant stiffness, N: a grain under the plate at the `soil` condition's
/// peak plate force (0.3–0.5 N over three to four grains under a 10 mm plate).
pub const HOOKE_MATCH_FORCE_N: f64 = 0.1;

/// Normal law of a level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalLaw {
    /// Hertz (the paper's).
    Hertz,
    /// Linear, stiffness = Hertz's secant at [`HOOKE_MATCH_FORCE_N`].
    Hooke,
}

/// Rolling resistance of a level.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RollingLaw {
    /// None.
    None,
    /// EDEM type A, constant directional torque (the paper scene's).
    A,
    /// Type C, elastic-plastic spring-dashpot (Ai et al. 2011), damping 0.3.
    C,
}

/// Changes to a run's model and loading; `None`: as the condition has it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Variant {
    /// Plate width, m (it keeps its centre at the load position).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_width_m: Option<f64>,
    /// Plate speed, m/s.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plate_speed_m_s: Option<f64>,
    /// Cundall local damping.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local_damping: Option<f64>,
    /// Factor on both bond strengths, on top of the condition's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bond_strength_factor: Option<f64>,
    /// Time step as a fraction of the run's own stability limit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_fraction: Option<f64>,
    /// Normal law.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub normal: Option<NormalLaw>,
    /// Rolling resistance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingLaw>,
}

impl Variant {
    /// True when it changes nothing.
    pub fn is_default(&self) -> bool {
        *self == Variant::default()
    }

    /// Checks the values; the message names the key and its range.
    pub fn check(&self) -> Result<(), String> {
        let pos = |key: &str, v: Option<f64>, hint: &str| match v {
            Some(x) if !(x.is_finite() && x > 0.0) => Err(format!(
                "variant `{key}` = {x} must be a number > 0 ({hint})"
            )),
            _ => Ok(()),
        };
        pos("plate_width_m", self.plate_width_m, "e.g. 0.02 for 20 mm")?;
        pos("plate_speed_m_s", self.plate_speed_m_s, "e.g. 0.01")?;
        pos("bond_strength_factor", self.bond_strength_factor, "e.g. 3")?;
        pos("dt_fraction", self.dt_fraction, "at most 1, e.g. 0.1")?;
        if let Some(f) = self.dt_fraction {
            if f > 1.0 {
                return Err(format!(
                    "variant `dt_fraction` = {f} is above the stability limit (1)"
                ));
            }
        }
        if let Some(a) = self.local_damping {
            if !(a.is_finite() && (0.0..1.0).contains(&a)) {
                return Err(format!(
                    "variant `local_damping` = {a} must be in [0, 1) (Cundall's alpha)"
                ));
            }
        }
        Ok(())
    }

    /// The plate this run loads with.
    pub fn plate(&self) -> PlateShape {
        PlateShape {
            width_m: self.plate_width_m.unwrap_or(paper::PLATE_WIDTH),
            speed_m_s: self.plate_speed_m_s.unwrap_or(paper::PLATE_SPEED),
        }
    }

    /// Time step fraction of this run under `c`.
    pub fn dt_fraction_under(&self, c: Condition) -> f64 {
        self.dt_fraction.unwrap_or(c.dt_fraction())
    }

    /// The run's setup at the plate centre `x_m` (m) under `c`: this
    /// variant's plate, step and damping, with `edit` (the caller's closure
    /// over [`Variant::edit_model`]) as its model edit.
    pub fn setup<'a>(
        &self,
        c: Condition,
        x_m: f64,
        edit: &'a dyn Fn(&mut RawScene),
    ) -> RunSetup<'a> {
        RunSetup {
            load_x_m: Some(x_m),
            plate: self.plate(),
            condition: c,
            dt_fraction: self.dt_fraction,
            local_damping: self.local_damping,
            model_edit: Some(edit),
            ..RunSetup::default()
        }
    }

    /// Applies the model changes (bond strengths, normal law, rolling) to a
    /// scene the condition was applied to; the plate, step and damping go
    /// through [`Variant::setup`].
    pub fn edit_model(&self, raw: &mut RawScene) {
        if let (Some(f), Some(b)) = (self.bond_strength_factor, raw.bonds.as_mut()) {
            b.normal_strength *= f;
            b.shear_strength *= f;
        }
        match self.normal {
            Some(NormalLaw::Hooke) => {
                if let Some(e_star) = soil_e_star(raw) {
                    raw.contact.normal = RawNormal::Hooke {
                        stiffness: crate::sim::contact::kernels::hertz_secant_stiffness(
                            e_star,
                            0.5 * paper::RADIUS,
                            HOOKE_MATCH_FORCE_N,
                        ),
                    };
                }
            }
            Some(NormalLaw::Hertz) => raw.contact.normal = RawNormal::Hertz,
            None => {}
        }
        let mu_r = rolling_friction(&raw.contact.rolling);
        match self.rolling {
            Some(RollingLaw::None) => raw.contact.rolling = RawRolling::None,
            Some(RollingLaw::A) => raw.contact.rolling = RawRolling::Cdt { friction: mu_r },
            Some(RollingLaw::C) => {
                raw.contact.rolling = RawRolling::Epsd {
                    friction: mu_r,
                    damping: 0.3,
                }
            }
            None => {}
        }
    }

    /// The model parts a run with this variant ran under `c`, in words.
    pub fn model_parts(&self, c: Condition) -> String {
        let mut raw = crate::presets::paper_base();
        c.apply(&mut raw);
        self.edit_model(&mut raw);
        if let Some(a) = self.local_damping {
            raw.run.local_damping = a;
        }
        let normal = match raw.contact.normal {
            RawNormal::Hertz => "Hertz".to_string(),
            RawNormal::Hooke { stiffness } => format!("Hooke {stiffness:.3e} N/m"),
        };
        let rolling = match raw.contact.rolling {
            RawRolling::None => "no rolling".to_string(),
            RawRolling::Cdt { friction } => format!("rolling A mu_r {friction}"),
            RawRolling::Epsd { friction, .. } => format!("rolling C mu_r {friction}"),
        };
        let damping = if raw.run.local_damping > 0.0 {
            format!("local damping {}", raw.run.local_damping)
        } else {
            "no local damping".into()
        };
        let p = self.plate();
        format!(
            "{normal}, Mindlin, {rolling}, bonds x {:.3e} strength, {damping}, dt {} of limit, plate {} mm at {} m/s",
            c.strength_scale() * self.bond_strength_factor.unwrap_or(1.0),
            self.dt_fraction_under(c),
            p.width_m * 1e3,
            p.speed_m_s
        )
    }
}

fn rolling_friction(r: &RawRolling) -> f64 {
    match r {
        RawRolling::Cdt { friction } | RawRolling::Epsd { friction, .. } => *friction,
        RawRolling::None => 0.001,
    }
}

/// E* of two soil grains, Pa, as the engine mixes it.
fn soil_e_star(raw: &RawScene) -> Option<f64> {
    let materials = raw.resolved_materials().ok()?;
    let m = materials.iter().find(|m| m.name == "soil")?;
    Some(m.e_star_with(m))
}

/// Changes to a packing's geometry; `None`: the paper scene's.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PackingSpec {
    /// Face angle from the horizontal, degrees.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub face_angle_deg: Option<f64>,
    /// Radii uniform in R (1 ± spread).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius_spread: Option<f64>,
    /// Left wall, m.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub left_wall_x_m: Option<f64>,
}

impl PackingSpec {
    /// True when it changes nothing.
    pub fn is_default(&self) -> bool {
        *self == PackingSpec::default()
    }

    /// The geometry it gives.
    pub fn geometry(&self) -> PackingGeometry {
        let d = PackingGeometry::default();
        PackingGeometry {
            face_angle_deg: self.face_angle_deg.unwrap_or(d.face_angle_deg),
            radius_spread: self.radius_spread.unwrap_or(d.radius_spread),
            left_wall_x: self.left_wall_x_m.unwrap_or(d.left_wall_x),
        }
    }

    /// The `slope-sim prepare` flags that give it.
    pub fn prepare_flags(&self) -> Vec<String> {
        let mut v = Vec::new();
        if let Some(a) = self.face_angle_deg {
            v.extend(["--face-angle".to_string(), format!("{a}")]);
        }
        if let Some(s) = self.radius_spread {
            v.extend(["--radius-spread".to_string(), format!("{s}")]);
        }
        if let Some(x) = self.left_wall_x_m {
            v.extend(["--left-wall".to_string(), format!("{}mm", x * 1e3)]);
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_default_variant_leaves_the_condition_scene_alone() {
        for c in Condition::ALL {
            let mut a = crate::presets::paper_base();
            c.apply(&mut a);
            let mut b = a.clone();
            Variant::default().edit_model(&mut b);
            assert_eq!(a, b);
        }
    }

    #[test]
    fn each_knob_changes_its_part_only() {
        let mut base = crate::presets::paper_base();
        Condition::Soil.apply(&mut base);
        let v = Variant {
            local_damping: Some(0.1),
            bond_strength_factor: Some(3.0),
            rolling: Some(RollingLaw::C),
            normal: Some(NormalLaw::Hooke),
            ..Variant::default()
        };
        let mut raw = base.clone();
        v.edit_model(&mut raw);
        assert_eq!(raw.run.local_damping, base.run.local_damping);
        let edit = |_: &mut RawScene| {};
        let setup = v.setup(Condition::Soil, -0.0625, &edit);
        assert_eq!(setup.local_damping, Some(0.1));
        assert_eq!(setup.dt_fraction, None);
        let (b0, b1) = (base.bonds.as_ref().unwrap(), raw.bonds.as_ref().unwrap());
        assert_eq!(b1.normal_strength, 3.0 * b0.normal_strength);
        assert_eq!(b1.shear_strength, 3.0 * b0.shear_strength);
        assert_eq!(b1.normal_stiffness, b0.normal_stiffness);
        assert!(matches!(
            raw.contact.rolling,
            RawRolling::Epsd { friction, .. } if friction == 0.001
        ));
        // Hooke matched to Hertz at the stated force: the same overlap there.
        let RawNormal::Hooke { stiffness } = raw.contact.normal else {
            panic!("not Hooke: {:?}", raw.contact.normal)
        };
        let e_star = soil_e_star(&raw).unwrap();
        let delta = HOOKE_MATCH_FORCE_N / stiffness;
        let hertz = 4.0 / 3.0 * e_star * (0.5 * paper::RADIUS).sqrt() * delta.powf(1.5);
        assert!((hertz / HOOKE_MATCH_FORCE_N - 1.0).abs() < 1e-9);
        assert_eq!(raw.walls, base.walls);
    }

    #[test]
    fn bad_values_are_named() {
        let v = Variant {
            dt_fraction: Some(1.5),
            ..Variant::default()
        };
        assert!(v.check().unwrap_err().contains("dt_fraction"));
        let v = Variant {
            local_damping: Some(1.0),
            ..Variant::default()
        };
        assert!(v.check().unwrap_err().contains("local_damping"));
    }

    #[test]
    fn only_changed_keys_are_written() {
        let v = Variant {
            plate_width_m: Some(0.02),
            ..Variant::default()
        };
        assert_eq!(
            serde_json::to_string(&v).unwrap(),
            r#"{"plate_width_m":0.02}"#
        );
        let back: Variant = serde_json::from_str(r#"{"plate_width_m":0.02}"#).unwrap();
        assert_eq!(back, v);
        assert!(serde_json::from_str::<Variant>(r#"{"plate_wdth_m":0.02}"#).is_err());
    }
}

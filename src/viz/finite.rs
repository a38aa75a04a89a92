//! The last guard of the viewer topics: every float of a scene update is
//! finite before it is written (the inputs already passed
//! [`crate::record::finite`]; this catches arithmetic that would not).

use crate::record::RecordError;
use foxglove::messages::{Color, Pose, SceneEntity, SceneUpdate, Vector3};

struct Check<'a> {
    topic: &'a str,
    log_time: u64,
}

impl Check<'_> {
    fn value(&self, what: &dyn Fn() -> String, v: f64) -> Result<(), RecordError> {
        if v.is_finite() {
            return Ok(());
        }
        Err(RecordError::Viewer {
            topic: self.topic.into(),
            reason: format!(
                "non-finite value {v} in {} at log time {} ns (not written)",
                what(),
                self.log_time
            ),
        })
    }

    fn pose(&self, what: &dyn Fn() -> String, p: &Option<Pose>) -> Result<(), RecordError> {
        let Some(p) = p else { return Ok(()) };
        if let Some(v) = &p.position {
            self.vector(&|| format!("{}.pose.position", what()), v)?;
        }
        if let Some(q) = &p.orientation {
            for v in [q.x, q.y, q.z, q.w] {
                self.value(&|| format!("{}.pose.orientation", what()), v)?;
            }
        }
        Ok(())
    }

    fn vector(&self, what: &dyn Fn() -> String, v: &Vector3) -> Result<(), RecordError> {
        for x in [v.x, v.y, v.z] {
            self.value(what, x)?;
        }
        Ok(())
    }

    fn color(&self, what: &dyn Fn() -> String, c: &Option<Color>) -> Result<(), RecordError> {
        let Some(c) = c else { return Ok(()) };
        for x in [c.r, c.g, c.b, c.a] {
            self.value(&|| format!("{}.color", what()), x)?;
        }
        Ok(())
    }

    /// A sphere or a cube: pose, size and colour.
    fn solid(
        &self,
        what: &dyn Fn() -> String,
        pose: &Option<Pose>,
        size: &Option<Vector3>,
        color: &Option<Color>,
    ) -> Result<(), RecordError> {
        self.pose(what, pose)?;
        if let Some(v) = size {
            self.vector(&|| format!("{}.size", what()), v)?;
        }
        self.color(what, color)
    }

    fn entity(&self, e: &SceneEntity) -> Result<(), RecordError> {
        for (k, s) in e.spheres.iter().enumerate() {
            self.solid(
                &|| format!("{}.spheres[{k}]", e.id),
                &s.pose,
                &s.size,
                &s.color,
            )?;
        }
        for (k, c) in e.cubes.iter().enumerate() {
            self.solid(
                &|| format!("{}.cubes[{k}]", e.id),
                &c.pose,
                &c.size,
                &c.color,
            )?;
        }
        for (k, l) in e.lines.iter().enumerate() {
            let what = || format!("{}.lines[{k}]", e.id);
            self.pose(&what, &l.pose)?;
            self.value(&|| format!("{}.thickness", what()), l.thickness)?;
            self.color(&what, &l.color)?;
            for (m, p) in l.points.iter().enumerate() {
                for x in [p.x, p.y, p.z] {
                    self.value(&|| format!("{}.points[{m}]", what()), x)?;
                }
            }
            for c in &l.colors {
                self.color(&what, &Some(*c))?;
            }
        }
        for (k, t) in e.texts.iter().enumerate() {
            let what = || format!("{}.texts[{k}]", e.id);
            self.pose(&what, &t.pose)?;
            self.value(&|| format!("{}.font_size", what()), t.font_size)?;
            self.color(&what, &t.color)?;
        }
        Ok(())
    }
}

/// Every float of `u` (poses, sizes, colours, line points and widths) is
/// finite; otherwise a [`RecordError::Viewer`] that names the field.
pub fn scene_update(topic: &str, log_time: u64, u: &SceneUpdate) -> Result<(), RecordError> {
    let c = Check { topic, log_time };
    u.entities.iter().try_for_each(|e| c.entity(e))
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::messages::{LinePrimitive, Point3};

    #[test]
    fn nan_in_a_line_point_is_named() {
        let mut e = SceneEntity {
            id: "force_chains".into(),
            ..Default::default()
        };
        e.lines.push(LinePrimitive {
            points: vec![
                Point3::default(),
                Point3 {
                    x: 0.0,
                    y: f64::NAN,
                    z: 0.0,
                },
            ],
            ..Default::default()
        });
        let mut u = SceneUpdate {
            entities: vec![e],
            ..Default::default()
        };
        let err = scene_update("/viz/force_chains", 7, &u)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("force_chains.lines[0].points[1]") && err.contains("NaN"),
            "{err}"
        );
        u.entities[0].lines[0].points[1].y = 0.0;
        scene_update("/viz/force_chains", 7, &u).unwrap();
    }
}

//! When the slip surface forms: the mechanism read at every frame, each on
//! the displacement since the first frame, and the first frame from which
//! every later frame reads a face slip; and the reading at the developed
//! instant, when the plate has pushed a declared distance.

use super::mechanism::{detect, Mechanism, MechanismClass, MechanismOptions, PlateWindow};
use super::reference::Reference;
use serde::Serialize;

/// The mechanism over a run.
#[derive(Debug, Clone)]
pub struct MechanismSeries {
    /// Frame times, s.
    pub times: Vec<f64>,
    /// The class at every frame.
    pub classes: Vec<MechanismClass>,
    /// The reading at the last frame.
    pub last: Option<Mechanism>,
    /// The first frame from which every later frame reads a face slip.
    pub formed: Option<Formation>,
    /// The reading when the plate has pushed [`DEVELOPED_PUSH_M`].
    pub developed: Option<Developed>,
}

/// The plate's push at the developed instant, m: 10 mm, 0.4 of its 25 mm
/// stroke (0.2 s at the paper's 0.05 m/s).
pub const DEVELOPED_PUSH_M: f64 = 0.010;

/// The reading at the developed instant: the first frame at which the plate
/// has pushed [`DEVELOPED_PUSH_M`] since the first frame, or the last frame
/// when the run ends before (`reached` false).
#[derive(Debug, Clone, Serialize)]
pub struct Developed {
    /// Index of the frame.
    pub frame: usize,
    /// Its time, s.
    pub time_s: f64,
    /// The plate's push since the first frame, m.
    pub push_m: f64,
    /// Whether the plate had pushed the full distance by then.
    pub reached: bool,
    /// The reading at that frame.
    pub mechanism: Mechanism,
}

/// The face slip when it formed.
#[derive(Debug, Clone, Serialize)]
pub struct Formation {
    /// Index of the frame.
    pub frame: usize,
    /// Its time, s.
    pub time_s: f64,
    /// The reading at that frame.
    pub mechanism: Mechanism,
}

/// Reads `frames` (time, positions) against the first; `plate_at(t)` is the
/// plate's footprint at the first frame and its displacement since then.
pub fn read_series(
    r: &Reference,
    frames: &[(f64, &[[f64; 2]])],
    plate_at: &dyn Fn(f64) -> PlateWindow,
    o: &MechanismOptions,
) -> MechanismSeries {
    let readings: Vec<Mechanism> = frames
        .iter()
        .map(|(t, pos)| detect(r, pos, plate_at(*t), o))
        .collect();
    let classes: Vec<MechanismClass> = readings.iter().map(|m| m.class).collect();
    // the start of the last run of face slips that reaches the end
    let formed = classes
        .iter()
        .rposition(|c| *c != MechanismClass::FaceSlip)
        .map_or(0, |k| k + 1);
    let formed = (formed < readings.len()).then(|| Formation {
        frame: formed,
        time_s: frames[formed].0,
        mechanism: readings[formed].clone(),
    });
    let push: Vec<f64> = frames
        .iter()
        .map(|(t, _)| plate_at(*t).displacement)
        .collect();
    let reached = push.iter().position(|&p| p >= DEVELOPED_PUSH_M);
    let developed = reached
        .or(readings.len().checked_sub(1))
        .map(|k| Developed {
            frame: k,
            time_s: frames[k].0,
            push_m: push[k],
            reached: reached.is_some(),
            mechanism: readings[k].clone(),
        });
    MechanismSeries {
        times: frames.iter().map(|f| f.0).collect(),
        classes,
        last: readings.last().cloned(),
        formed,
        developed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::synthetic_field::{field, small_slope, small_slope_plate, FieldKind};

    #[test]
    fn formation_is_the_first_frame_of_the_last_run_of_face_slips() {
        // a hexagonal slope; the block slides in from frame 3 on, after a
        // flicker at frame 1
        let reference = small_slope();
        let plate = small_slope_plate();
        let slide = field(
            &reference,
            FieldKind::Block { angle_deg: 45.0 },
            plate,
            0.0,
            1,
        )
        .current;
        let rest = reference.pos.clone();
        let frames: Vec<(f64, &[[f64; 2]])> = (0..6)
            .map(|k| {
                let p: &[[f64; 2]] = if k == 1 || k >= 3 { &slide } else { &rest };
                (k as f64 * 1e-3, p)
            })
            .collect();
        let o = MechanismOptions::default();
        // the plate pushes 4 mm per frame: 10 mm first at frame 3
        let pushed = |t: f64| PlateWindow {
            displacement: 4.0 * t,
            ..plate.window(&reference)
        };
        let s = read_series(&reference, &frames, &pushed, &o);
        let d = s.developed.as_ref().expect("developed");
        assert_eq!((d.frame, d.reached, d.time_s), (3, true, 3e-3));
        let s = read_series(&reference, &frames, &|_| plate.window(&reference), &o);
        // 5 mm at every frame: never 10 mm, so the last frame, flagged
        let d = s.developed.as_ref().expect("developed");
        assert_eq!((d.frame, d.reached, d.push_m), (5, false, 0.005));
        assert_eq!(s.classes[1], MechanismClass::FaceSlip);
        assert_eq!(s.classes[2], MechanismClass::None);
        let f = s.formed.expect("formed");
        assert_eq!((f.frame, f.time_s), (3, 3e-3));
        assert!((f.mechanism.angle_deg.unwrap() - 45.0).abs() < 3.0);
        // never a face slip at the end: not formed
        let frames: Vec<(f64, &[[f64; 2]])> = vec![(0.0, &slide), (1e-3, &rest)];
        assert!(
            read_series(&reference, &frames, &|_| plate.window(&reference), &o)
                .formed
                .is_none()
        );
    }
}

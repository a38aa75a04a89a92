//! The mechanism reading on fields with a known answer, prescribed on the
//! committed packing (docs/paper-study.md, "Validation of the slip reading"):
//! a rigid block sliding along a plane at 20–70° from the plate's crest-side
//! edge at setbacks 2.5–32.5 mm, with 10 % and 30 % noise; a punch; a smooth
//! elastic field; a block heaving on the plateau side. The mutant test runs
//! the reading without its dip-toward-face rule and shows the validation
//! fails.

use slope::kinematics::mechanism::{detect, MechanismClass, MechanismOptions, Reference};
use slope::kinematics::synthetic_field::{field, FieldKind, FieldPlate};
use slope::record::{Record, Topic};
use slope::replay::{Log, Window};

const PACKED: &str = "recordings/paper-packed/packed.mcap";
const ANGLES: [f64; 6] = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0];
const SETBACKS_MM: [f64; 4] = [2.5, 12.5, 22.5, 32.5];
const SEEDS: u64 = 3;

fn reference() -> Reference {
    let log = Log::open(PACKED).unwrap();
    let radius = log.scene().radius.clone();
    let mut msgs = log.messages(Window::ALL, &[Topic::Checkpoint]).unwrap();
    let mut pos = None;
    while let Some(m) = msgs.next_stamped() {
        if let (_, Record::Checkpoint(c)) = m.unwrap() {
            pos = Some(
                c.x.iter()
                    .zip(&c.y)
                    .map(|(&x, &y)| [x, y])
                    .collect::<Vec<_>>(),
            );
        }
    }
    Reference::new(&pos.unwrap(), &radius).unwrap()
}

fn plate(setback_mm: f64) -> FieldPlate {
    FieldPlate {
        setback: setback_mm * 1e-3,
        width: 0.010,
        push: 0.010,
    }
}

/// Whether the prescribed wedge is at least one grain thick: the crest
/// corner lies at least 1 d above its plane (setback · sin θ ≥ d). Thinner
/// wedges (every plane at 2.5 mm from the crest) are below what 3 mm grains
/// can resolve; their readings are listed in the docs, not asserted.
fn resolvable(r: &Reference, angle_deg: f64, setback_mm: f64) -> bool {
    setback_mm * 1e-3 * angle_deg.to_radians().sin() >= r.profile.d
}

/// (angle, setback, seed, class, measured angle) of every resolvable block
/// case, and the (angle, setback) pairs left out as too thin.
#[allow(clippy::type_complexity)]
fn block_cases(
    r: &Reference,
    noise: f64,
    o: &MechanismOptions,
) -> (
    Vec<(f64, f64, u64, MechanismClass, Option<f64>)>,
    Vec<(f64, f64)>,
) {
    let (mut out, mut thin) = (Vec::new(), Vec::new());
    for &a in &ANGLES {
        for &s in &SETBACKS_MM {
            let p = plate(s);
            let kind = FieldKind::Block { angle_deg: a };
            if !resolvable(r, a, s) {
                thin.push((a, s));
                continue;
            }
            for seed in 1..=SEEDS {
                let f = field(r, kind, p, noise, seed);
                let m = detect(r, &f.current, p.window(r), o);
                out.push((a, s, seed, m.class, m.angle_deg));
            }
        }
    }
    (out, thin)
}

#[test]
fn block_angles_within_two_degrees_at_ten_percent_noise() {
    let r = reference();
    let (cases, thin) = block_cases(&r, 0.10, &MechanismOptions::default());
    // only the planes at the setback nearest the crest are too thin
    assert!(
        thin.iter().all(|&(_, s)| s == 2.5) && thin.len() == ANGLES.len(),
        "too thin: {thin:?}"
    );
    let mut worst: f64 = 0.0;
    for (a, s, seed, class, got) in &cases {
        assert_eq!(
            *class,
            MechanismClass::FaceSlip,
            "θ = {a}°, setback {s} mm, seed {seed}"
        );
        let err = got.unwrap() - a;
        worst = worst.max(err.abs());
        assert!(
            err.abs() <= 2.0,
            "θ = {a}°, setback {s} mm, seed {seed}: read {got:?}"
        );
    }
    eprintln!(
        "{} block cases at 10 % noise, worst error {worst:.2}°; left out as thinner than a grain: {thin:?}",
        cases.len()
    );
}

#[test]
fn block_error_distribution_at_thirty_percent_noise() {
    // The distribution goes to the docs (slope-topo validate-mechanism); here
    // it must at least classify and stay near the answer.
    let r = reference();
    let (cases, _) = block_cases(&r, 0.30, &MechanismOptions::default());
    let errs: Vec<f64> = cases
        .iter()
        .filter(|(_, _, _, c, _)| *c == MechanismClass::FaceSlip)
        .map(|(a, _, _, _, g)| g.expect("a face slip reads an angle") - a)
        .collect();
    let face = errs.len();
    let mut abs: Vec<f64> = errs.iter().map(|e| e.abs()).collect();
    abs.sort_by(f64::total_cmp);
    let p90 = abs[(abs.len() * 9 / 10).min(abs.len() - 1)];
    eprintln!(
        "30 % noise: {face}/{} face slips, median |error| {:.2}°, 90th percentile {p90:.2}°, max {:.2}°",
        cases.len(),
        abs[abs.len() / 2],
        abs[abs.len() - 1]
    );
    assert!(
        face as f64 >= 0.9 * cases.len() as f64,
        "only {face} of {} read as face slip",
        cases.len()
    );
    assert!(p90 <= 5.0, "90th percentile of |error| {p90:.2}°");
}

#[test]
fn punch_and_elastic_and_plateau_fields_get_their_class() {
    let r = reference();
    let o = MechanismOptions::default();
    for s in SETBACKS_MM {
        let p = plate(s);
        for noise in [0.0, 0.10] {
            let punch = detect(
                &r,
                &field(&r, FieldKind::Punch { depth_d: 6.0 }, p, noise, 7).current,
                p.window(&r),
                &o,
            );
            assert_eq!(
                punch.class,
                MechanismClass::Punching,
                "punch at {s} mm: {}",
                punch.reason
            );
            let deep = detect(
                &r,
                &field(&r, FieldKind::Punch { depth_d: 100.0 }, p, noise, 7).current,
                p.window(&r),
                &o,
            );
            assert_eq!(
                deep.class,
                MechanismClass::Punching,
                "crack to the floor at {s} mm: {}",
                deep.reason
            );
            let el = detect(
                &r,
                &field(&r, FieldKind::Elastic { decay_d: 5.0 }, p, noise, 7).current,
                p.window(&r),
                &o,
            );
            assert_eq!(
                el.class,
                MechanismClass::None,
                "elastic at {s} mm: {}",
                el.reason
            );
            for a in [30.0, 45.0] {
                let h = detect(
                    &r,
                    &field(&r, FieldKind::PlateauHeave { angle_deg: a }, p, noise, 7).current,
                    p.window(&r),
                    &o,
                );
                assert_eq!(
                    h.class,
                    MechanismClass::PlateauSide,
                    "heave {a}° at {s} mm: {}",
                    h.reason
                );
            }
        }
    }
}

/// Without the dip-toward-face rule the reading takes the longer walk along
/// the surface as the slip, so a plateau-side heave is read as a face slip.
#[test]
fn mutant_without_the_dip_rule_fails_the_validation() {
    let r = reference();
    let mutant = MechanismOptions {
        dip_toward_face: false,
        ..MechanismOptions::default()
    };
    let mut wrong = 0;
    let mut total = 0;
    for s in SETBACKS_MM {
        let p = plate(s);
        for a in [30.0, 45.0] {
            let h = detect(
                &r,
                &field(&r, FieldKind::PlateauHeave { angle_deg: a }, p, 0.1, 7).current,
                p.window(&r),
                &mutant,
            );
            total += 1;
            wrong += (h.class != MechanismClass::PlateauSide) as usize;
        }
    }
    assert!(
        wrong == total,
        "the mutant still classed {} of {total} heaves right",
        total - wrong
    );
}

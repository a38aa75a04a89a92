//! The mechanism reading on fields with a known answer, prescribed on the
//! committed packing (docs/paper-study.md, Readings, "The slip surface"):
//!
//! - planes through the plate's crest-side edge at 20–70°, setbacks
//!   2.5–32.5 mm, 10 % and 30 % noise; a punch; a smooth elastic field; a
//!   block heaving on the plateau side;
//! - the shapes the runs show, with the plate at the study's positions A–D:
//!   circular arcs, vertical drops that curve toward the face, thin slabs
//!   along the face, floor exits, a bearing failure with a face slip, and a
//!   slow block beside a fast punch; with their exit points, kinds, depths
//!   and both angles;
//! - smooth fields read at the second level;
//! - one mutant per rule of the reading, each failing cases the reading
//!   passes.

use slope::kinematics::mechanism::{
    detect, ExitKind, Mechanism, MechanismClass, MechanismOptions, Mutant,
};
use slope::kinematics::reference::Reference;
use slope::kinematics::synthetic_field::{field, FieldKind, FieldPlate, Known};
use slope::record::{Record, Topic};
use slope::replay::{Log, Window};

const PACKED: &str = "recordings/paper-packed/packed.mcap";
const ANGLES: [f64; 6] = [20.0, 30.0, 40.0, 50.0, 60.0, 70.0];
const SETBACKS_MM: [f64; 4] = [2.5, 12.5, 22.5, 32.5];
const SEEDS: u64 = 3;
/// The study's plate centres A–D, m, and its plate width, m.
const POSITIONS: [(&str, f64); 4] = [
    ("A", -0.0525),
    ("B", -0.0625),
    ("C", -0.0725),
    ("D", -0.0825),
];
const WIDTH: f64 = 0.010;
/// What a case must read to pass: the class, the exit kind, and the exit
/// within 2 d of the known one (the exit is read midway between two grains,
/// which lie up to 2.6 d apart along the committed packing's face).
const EXIT_TOL_D: f64 = 2.0;
/// The median error of the least-squares angle over a family, at most.
const FIT_TOL_DEG: f64 = 3.0;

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
        width: WIDTH,
        push: 0.010,
    }
}

/// The plate centred at `x_centre` (m) on `r`'s slope.
fn plate_at(r: &Reference, x_centre: f64) -> FieldPlate {
    let p = &r.profile;
    let edge = x_centre + p.face_side * 0.5 * WIDTH;
    plate(p.face_side * (p.crest[0] - edge) * 1e3)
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
            let read = |kind| detect(&r, &field(&r, kind, p, noise, 7).current, p.window(&r), &o);
            let punch = read(FieldKind::Punch { depth_d: 6.0 });
            assert_eq!(
                punch.class,
                MechanismClass::Punching,
                "punch at {s} mm: {}",
                punch.reason
            );
            let deep = read(FieldKind::Punch { depth_d: 100.0 });
            assert_eq!(
                deep.class,
                MechanismClass::Punching,
                "crack to the floor at {s} mm: {}",
                deep.reason
            );
            let el = read(FieldKind::Elastic { decay_d: 5.0 });
            assert_eq!(
                el.class,
                MechanismClass::None,
                "elastic at {s} mm: {}",
                el.reason
            );
            for a in [30.0, 45.0] {
                let h = read(FieldKind::PlateauHeave { angle_deg: a });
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

/// A field of one of the shapes the runs show, with its answer.
struct Case {
    family: &'static str,
    position: &'static str,
    kind: FieldKind,
    plate: FieldPlate,
    noise: f64,
    seed: u64,
}

/// What the reading got on a case.
struct Outcome<'a> {
    case: &'a Case,
    known: Known,
    read: Mechanism,
}

impl Outcome<'_> {
    fn chord_error(&self) -> Option<f64> {
        Some(self.read.angle_deg? - self.known.angle_deg)
    }
    fn fit_error(&self) -> Option<f64> {
        Some(self.read.fit_angle_deg? - self.known.fit_angle_deg)
    }
    fn depth_error(&self) -> Option<f64> {
        Some(self.read.exit_depth_d? - self.known.exit_depth_d)
    }
    fn class_right(&self) -> bool {
        self.read.class == MechanismClass::FaceSlip
    }
    fn kind_right(&self) -> bool {
        self.read.exit_kind == Some(self.known.exit_kind)
    }
    fn exit_error_d(&self) -> Option<f64> {
        let (a, b) = (self.read.exit?, self.known.exit);
        Some((a[0] - b[0]).hypot(a[1] - b[1]) / self.read.d_m)
    }
    /// Class, exit kind and exit point as known.
    fn passes(&self) -> bool {
        self.class_right()
            && self.kind_right()
            && self.exit_error_d().is_some_and(|e| e <= EXIT_TOL_D)
    }
    fn describe(&self) -> String {
        format!(
            "{} at {} {:?} noise {} seed {}: known {:?} exit {:.1} d below the crest, chord {:.1}°; read {} {:?} {:?} d, chord {:?}°",
            self.case.family,
            self.case.position,
            self.case.kind,
            self.case.noise,
            self.case.seed,
            self.known.exit_kind,
            self.known.exit_depth_d,
            self.known.angle_deg,
            self.read.class.as_str(),
            self.read.exit_kind,
            self.read.exit_depth_d.map(|v| (v * 10.0).round() / 10.0),
            self.read.angle_deg.map(|v| (v * 10.0).round() / 10.0),
        )
    }
}

/// The depth of the toe point below the crest, d: an arc to it ends at the
/// face–floor corner.
fn toe_depth_d(r: &Reference) -> f64 {
    slope::kinematics::boundary::exit_depth_d(&r.profile, r.profile.toe)
}

/// The shapes the runs show at positions A–D, `family` by `family`, at the
/// fast shapes' `noise` (the slow block at `slow_noise`).
fn shape_cases(r: &Reference, noise: f64, slow_noise: f64) -> Vec<Case> {
    let toe = toe_depth_d(r);
    let mut kinds: Vec<(&'static str, FieldKind, bool)> = Vec::new();
    for exit_depth_d in [8.0, 14.0, 20.0, toe] {
        for sag in [0.1, 0.2] {
            kinds.push(("circular arc", FieldKind::Arc { exit_depth_d, sag }, false));
        }
    }
    for vertical_d in [1.0, 2.0, 4.0] {
        for radius_d in [6.0, 12.0] {
            kinds.push((
                "vertical, then curving",
                FieldKind::VerticalThenArc {
                    vertical_d,
                    radius_d,
                },
                false,
            ));
        }
    }
    for angle_deg in [60.0, 70.0, 80.0] {
        kinds.push(("floor exit", FieldKind::Block { angle_deg }, false));
    }
    for angle_deg in [30.0, 40.0, 50.0] {
        kinds.push((
            "bearing and face",
            FieldKind::BearingAndFace {
                angle_deg,
                heave_deg: 45.0,
            },
            false,
        ));
        for speed in [0.2, 0.3, 0.5] {
            kinds.push((
                "slow block beside a punch",
                FieldKind::SlowBlock {
                    angle_deg,
                    speed,
                    punch_depth_d: 6.0,
                },
                true,
            ));
        }
    }
    let mut out = Vec::new();
    for (position, x) in POSITIONS {
        let p = plate_at(r, x);
        let mut here = kinds.clone();
        if position == "A" {
            // a slab along the face needs the plate at the crest
            for thickness_d in [2.0, 3.0] {
                for exit_depth_d in [10.0, 20.0, 40.0] {
                    here.push((
                        "thin slab along the face",
                        FieldKind::Slab {
                            thickness_d,
                            exit_depth_d,
                        },
                        false,
                    ));
                }
            }
        }
        for (family, kind, slow) in here {
            for seed in 1..=SEEDS {
                out.push(Case {
                    family,
                    position,
                    kind,
                    plate: p,
                    noise: if slow { slow_noise } else { noise },
                    seed,
                });
            }
        }
    }
    out
}

/// The resolvable cases read with `o`, and those left out as thinner than
/// a grain (one line per shape and position).
fn read_cases<'a>(
    r: &Reference,
    cases: &'a [Case],
    o: &MechanismOptions,
) -> (Vec<Outcome<'a>>, Vec<String>) {
    let mut thin = Vec::new();
    let mut out = Vec::new();
    for c in cases {
        let f = field(r, c.kind, c.plate, c.noise, c.seed);
        let known = f.known.clone().unwrap_or_else(|| {
            panic!(
                "{} at {} {:?}: the shape has no exit",
                c.family, c.position, c.kind
            )
        });
        if !known.resolvable() {
            let line = format!(
                "{} at {} {:?}: thinnest {:.2} d, exit {:.1} d below the crest",
                c.family, c.position, c.kind, known.thinnest_d, known.exit_depth_d
            );
            if !thin.contains(&line) {
                thin.push(line);
            }
            continue;
        }
        let read = detect(r, &f.current, c.plate.window(r), o);
        out.push(Outcome {
            case: c,
            known,
            read,
        });
    }
    (out, thin)
}

/// median and max of |v|.
fn spread(v: impl Iterator<Item = f64>) -> (f64, f64) {
    let mut a: Vec<f64> = v.map(f64::abs).collect();
    if a.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    a.sort_by(f64::total_cmp);
    (a[a.len() / 2], a[a.len() - 1])
}

/// The families of `outcomes`, in their first order.
fn families(outcomes: &[Outcome]) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    for o in outcomes {
        if !out.contains(&o.case.family) {
            out.push(o.case.family);
        }
    }
    out
}

/// The docs' validation table row of each family.
fn table(outcomes: &[Outcome], thin: &[String]) -> String {
    let mut s = String::new();
    for fam in families(outcomes) {
        let of: Vec<&Outcome> = outcomes.iter().filter(|o| o.case.family == fam).collect();
        let noise = of[0].case.noise;
        let read: Vec<&&Outcome> = of.iter().filter(|o| o.class_right()).collect();
        let (cm, cx) = spread(read.iter().filter_map(|o| o.chord_error()));
        let (fm, fx) = spread(read.iter().filter_map(|o| o.fit_error()));
        let (dm, dx) = spread(read.iter().filter_map(|o| o.depth_error()));
        let (em, ex) = spread(read.iter().filter_map(|o| o.exit_error_d()));
        let kinds: Vec<ExitKind> = of.iter().map(|o| o.known.exit_kind).collect();
        let count = |k: ExitKind| kinds.iter().filter(|&&x| x == k).count();
        s += &format!(
            "| {fam} | {:.0} % | {} (face {}, toe {}, floor {}) | {} | {} | {cm:.2}° / {cx:.2}° | {fm:.2}° / {fx:.2}° | {dm:.2} / {dx:.2} | {em:.2} / {ex:.2} |\n",
            noise * 100.0,
            of.len(),
            count(ExitKind::Face),
            count(ExitKind::Toe),
            count(ExitKind::Floor),
            read.len(),
            read.iter().filter(|o| o.kind_right()).count(),
        );
    }
    // the near-plate descriptor: the line to where the trace crosses 1 d
    let mut shallow: Vec<f64> = outcomes
        .iter()
        .filter_map(|o| o.read.angle_shallow_deg)
        .collect();
    shallow.sort_by(f64::total_cmp);
    if let (Some(lo), Some(hi)) = (shallow.first(), shallow.last()) {
        s += &format!(
            "1 d descriptor over the face slips: median {:.1}°, 10th–90th percentile {:.1}–{:.1}°, range {lo:.1}–{hi:.1}°\n",
            shallow[shallow.len() / 2],
            shallow[shallow.len() / 10],
            shallow[shallow.len() * 9 / 10]
        );
    }
    s + &format!(
        "left out as thinner than a grain ({} shapes, each at {SEEDS} seeds):\n{}\n",
        thin.len(),
        thin.join("\n")
    )
}

#[test]
fn shapes_the_runs_show_read_their_class_exit_and_angles() {
    let r = reference();
    let o = MechanismOptions::default();
    for (noise, slow_noise) in [(0.10, 0.02), (0.30, 0.10)] {
        let cases = shape_cases(&r, noise, slow_noise);
        let (outcomes, thin) = read_cases(&r, &cases, &o);
        eprintln!("{}", table(&outcomes, &thin));
        let failing: Vec<String> = outcomes
            .iter()
            .filter(|o| !o.passes())
            .map(|o| o.describe())
            .collect();
        if noise <= 0.10 {
            // every resolvable case at 10 % noise (2 % for the slow block)
            assert!(
                failing.is_empty(),
                "{} of {} cases fail:\n{}",
                failing.len(),
                outcomes.len(),
                failing.join("\n")
            );
            for fam in families(&outcomes) {
                let (median, _) = spread(
                    outcomes
                        .iter()
                        .filter(|o| o.case.family == fam)
                        .filter_map(|o| o.fit_error()),
                );
                assert!(
                    median <= FIT_TOL_DEG,
                    "{fam}: median fit error {median:.2}°"
                );
            }
        } else {
            // at 30 % the fast shapes still read their class in nine cases of
            // ten and their chord within 5° in nine of ten
            let fast: Vec<&Outcome> = outcomes
                .iter()
                .filter(|o| !matches!(o.case.kind, FieldKind::SlowBlock { .. }))
                .collect();
            let classed = fast.iter().filter(|o| o.class_right()).count();
            assert!(
                classed as f64 >= 0.9 * fast.len() as f64,
                "{classed} of {} fast shapes read as face slips at 30 % noise",
                fast.len()
            );
            let (_, worst) = spread(fast.iter().filter_map(|o| o.chord_error()));
            let mut errs: Vec<f64> = fast
                .iter()
                .filter_map(|o| o.chord_error())
                .map(f64::abs)
                .collect();
            errs.sort_by(f64::total_cmp);
            let p90 = errs[errs.len() * 9 / 10];
            assert!(
                p90 <= 5.0,
                "90th percentile chord error {p90:.2}°, max {worst:.2}°"
            );
        }
    }
}

/// The elastic fields (decay 4–6 d) at the four positions, five seeds.
fn elastic_cases() -> Vec<(f64, f64, u64)> {
    let mut out = Vec::new();
    for decay in [4.0, 5.0, 6.0] {
        for (_, x) in POSITIONS {
            for seed in 1..=5 {
                out.push((decay, x, seed));
            }
        }
    }
    out
}

/// How many elastic fields at `noise` read as face slips with `o`.
fn elastic_face_slips(r: &Reference, noise: f64, o: &MechanismOptions) -> usize {
    elastic_cases()
        .into_iter()
        .filter(|&(decay_d, x, seed)| {
            let p = plate_at(r, x);
            let f = field(r, FieldKind::Elastic { decay_d }, p, noise, seed);
            detect(r, &f.current, p.window(r), o).class == MechanismClass::FaceSlip
        })
        .count()
}

/// The second level's guard, by the cases: a smooth field read at a level
/// near the grain-scale scatter looks localised (the grains that pass are
/// those the noise lifted, the ones that fail those it lowered), so the
/// second level stays at least 4 scatters up; at 2 and 3 scatters the
/// elastic fields read as face slips.
#[test]
fn smooth_fields_are_no_slip_at_the_second_level() {
    let r = reference();
    let n = elastic_cases().len();
    for noise in [0.02, 0.05, 0.10] {
        let o = MechanismOptions::default();
        assert_eq!(elastic_face_slips(&r, noise, &o), 0, "noise {noise}");
        let at = |scatters: f64| {
            let o = MechanismOptions {
                slow_fraction: scatters * noise,
                scatter_ratio: 0.0,
                ..MechanismOptions::default()
            };
            elastic_face_slips(&r, noise, &o)
        };
        let (two, three) = (at(2.0), at(3.0));
        eprintln!(
            "noise {noise}: elastic fields read as face slips at the second level of 2 scatters {two}, of 3 scatters {three}, of the reading's (max(U/8, 4 scatters)) 0, of {n}"
        );
        assert!(two > 0, "noise {noise}: 2 scatters did not mislead");
    }
}

/// A mutant fails at least one case that the reading passes.
fn fails_where_the_reading_passes(
    r: &Reference,
    cases: &[Case],
    mutant: Mutant,
) -> (usize, usize, Vec<String>) {
    let (real, _) = read_cases(r, cases, &MechanismOptions::default());
    let o = MechanismOptions {
        mutant: Some(mutant),
        ..MechanismOptions::default()
    };
    let (bad, _) = read_cases(r, cases, &o);
    let lost: Vec<String> = real
        .iter()
        .zip(&bad)
        .filter(|(a, b)| a.passes() && !b.passes())
        .map(|(_, b)| b.describe())
        .collect();
    (real.iter().filter(|o| o.passes()).count(), real.len(), lost)
}

/// The cases of `families` at `noise` (the slow block at `slow_noise`).
fn family_cases(r: &Reference, families: &[&str], noise: f64, slow_noise: f64) -> Vec<Case> {
    shape_cases(r, noise, slow_noise)
        .into_iter()
        .filter(|c| families.contains(&c.family))
        .collect()
}

#[test]
fn each_rule_earns_its_place() {
    let r = reference();
    // rules 1–3 and the second level, on the shapes
    let checks: [(Mutant, &[&str], f64, f64); 4] = [
        (
            Mutant::NoNeighbourhood,
            &["thin slab along the face", "circular arc"],
            0.30,
            0.02,
        ),
        (Mutant::NoRim, &["circular arc"], 0.10, 0.02),
        (Mutant::NoFloorWalk, &["floor exit"], 0.10, 0.02),
        (Mutant::OneLevel, &["slow block beside a punch"], 0.10, 0.02),
    ];
    for (mutant, families, noise, slow) in checks {
        let cases = family_cases(&r, families, noise, slow);
        let (passed, of, lost) = fails_where_the_reading_passes(&r, &cases, mutant);
        eprintln!(
            "{mutant:?} on {families:?}: the reading passes {passed} of {of}, the mutant fails {} of them; e.g. {}",
            lost.len(),
            lost.first().map_or("", String::as_str)
        );
        assert!(
            !lost.is_empty(),
            "{mutant:?} passes every case the reading passes"
        );
    }
    // rule 4 and the second level's guards, on smooth fields
    for (mutant, noise) in [
        (Mutant::NoJump, 0.10),
        (Mutant::NoScatterGuard, 0.10),
        (Mutant::FaceSideOnly, 0.02),
    ] {
        let o = MechanismOptions {
            mutant: Some(mutant),
            ..MechanismOptions::default()
        };
        let real = elastic_face_slips(&r, noise, &MechanismOptions::default());
        let bad = elastic_face_slips(&r, noise, &o);
        eprintln!(
            "{mutant:?}: elastic fields at {:.0} % noise read as face slips: {bad} of {} (the reading: {real})",
            noise * 100.0,
            elastic_cases().len()
        );
        assert!(real == 0 && bad > 0, "{mutant:?}: {bad} face slips");
    }
    // rule 5: without the dip toward the face a plateau-side heave is read as
    // a face slip
    let mutant = MechanismOptions {
        mutant: Some(Mutant::NoDip),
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
    eprintln!("NoDip: {wrong} of {total} plateau-side heaves read as something else");
    assert!(
        wrong == total,
        "the mutant still classed {} of {total} heaves right",
        total - wrong
    );
}

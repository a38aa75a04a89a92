//! Stability at the extremes (issue 8, item 2): every case gives a result or
//! a clear error, never a panic, a hang or a NaN in a log. Each case records
//! through the real path (`slope-sim record` on a scene file), then reads the
//! log back: `verify` (CRCs, indexes, decoding, finite values), every message
//! decoded and checked finite, and `slope-topo verify` on the file.
//!
//! Expectations come from physics, not from our own output: velocity Verlet
//! is exact for a constant force (free fall), conserves a modified energy on
//! a linear system (so the kinetic energy of a bonded layer started at its
//! rest positions never exceeds its initial value below the limit), a Hertz
//! sphere at rest overlaps by (3 m g / 4 E* sqrt R)^(2/3), and a frictionless
//! contact carries no tangential force.

use slope::presets::{self, paper};
use slope::record::{pb, Record, Topic};
use slope::replay::{verify, Log, Window};
use std::path::{Path, PathBuf};
use std::process::Command;

const SOIL: &str = r#"
[[material]]
name = "soil"
density = DENSITY
shear_modulus = SHEAR
poisson_ratio = NU

[[material]]
name = "rigid"
density = 7850.0
youngs_modulus = inf
poisson_ratio = 0.3
"#;

fn materials(density: f64, shear: f64) -> String {
    SOIL.replace("DENSITY", &format!("{density:e}"))
        .replace("SHEAR", &format!("{shear:e}"))
        .replace("NU", &format!("{:e}", paper::SOIL_POISSON_RATIO))
}

/// What `slope-sim record` did.
struct Run {
    ok: bool,
    stderr: String,
    log: PathBuf,
}

fn record(dir: &Path, name: &str, scene: &str, args: &[&str]) -> Run {
    let scene_path = dir.join(format!("{name}.toml"));
    std::fs::write(&scene_path, scene).unwrap();
    let log = dir.join(format!("{name}.mcap"));
    let out = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args(["record", "-q", "--scene"])
        .arg(&scene_path)
        .arg("--out")
        .arg(&log)
        .args(args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        !stderr.contains("panicked"),
        "{name}: slope-sim panicked:\n{stderr}"
    );
    assert!(
        out.status.code() == Some(0) || out.status.code() == Some(2),
        "{name}: exit {:?} (0 = done, 2 = a clear error expected):\n{stderr}",
        out.status.code()
    );
    Run {
        ok: out.status.success(),
        stderr,
        log,
    }
}

/// Everything a log holds, after checking it like `slope-topo verify` and
/// decoding every message with a finite check.
fn read_back(path: &Path) -> Vec<Record> {
    let report = verify(path).unwrap();
    assert!(report.ok(), "{report}");
    let out = Command::new(env!("CARGO_BIN_EXE_slope-topo"))
        .arg("verify")
        .arg(path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "slope-topo verify {}: {}{}",
        path.display(),
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let log = Log::open(path).unwrap();
    let mut all = Vec::new();
    for m in log.messages(Window::ALL, &Topic::ALL).unwrap() {
        let r = m.unwrap();
        r.check_finite()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        all.push(r);
    }
    assert!(matches!(all.first(), Some(Record::Scene(_))));
    all
}

/// Record a run that must complete, and read its log back.
fn record_ok(dir: &Path, name: &str, scene: &str, args: &[&str]) -> (Run, Vec<Record>) {
    let run = record(dir, name, scene, args);
    assert!(run.ok, "{name}: {}", run.stderr);
    assert_eq!(status(&run.log), "complete");
    let recs = read_back(&run.log);
    (run, recs)
}

fn status(path: &Path) -> String {
    Log::open(path).unwrap().run_status().unwrap()["status"].clone()
}

fn scene_of(records: &[Record]) -> &pb::Scene {
    match &records[0] {
        Record::Scene(s) => s,
        _ => unreachable!(),
    }
}

/// The messages of one kind: `of!(records, Particles)`.
macro_rules! of {
    ($records:expr, $kind:ident) => {
        $records
            .iter()
            .filter_map(|r| match r {
                Record::$kind(m) => Some(m),
                _ => None,
            })
            .collect::<Vec<_>>()
    };
}

fn particles(records: &[Record]) -> Vec<&pb::ParticleFrame> {
    of!(records, Particles)
}

fn contacts(records: &[Record]) -> Vec<&pb::ContactFrame> {
    of!(records, Contacts)
}

fn stats(records: &[Record]) -> Vec<&pb::FrameStats> {
    of!(records, Stats)
}

fn checkpoint(records: &[Record]) -> &pb::Checkpoint {
    records
        .iter()
        .rev()
        .find_map(|r| match r {
            Record::Checkpoint(c) => Some(c),
            _ => None,
        })
        .expect("a checkpoint at the end of the run")
}

/// The step a watchdog error names: `step N (t = ...`.
fn failing_step(stderr: &str) -> u64 {
    let at = stderr
        .find(" (t = ")
        .unwrap_or_else(|| panic!("no `step N (t = ...)` in:\n{stderr}"));
    let head = &stderr[..at];
    let digits: String = head
        .chars()
        .rev()
        .take_while(|c| c.is_ascii_digit())
        .collect();
    assert!(
        head[..head.len() - digits.len()].ends_with("step "),
        "{stderr}"
    );
    digits.chars().rev().collect::<String>().parse().unwrap()
}

// ---------------------------------------------------------------------------
// dt from 0.5x to 2x the stability limit.

const R: f64 = paper::RADIUS;

/// A free bonded hexagonal layer (paper bond constants, no gravity, no
/// damping), 1 % apart so no Hertz contact acts, with small random
/// velocities and spins. Its critical step is the bond-graph limit
/// 2/omega_max: the exact stability limit of velocity Verlet on this linear
/// system.
fn bonded_layer(dt_fraction: f64) -> String {
    let (cols, rows) = (10, 6);
    let spacing = 2.0 * R * 1.01;
    let mut rng = slope::geom::rng::SplitMix64::new(1);
    let (mut pos, mut vel, mut omega) = (Vec::new(), Vec::new(), Vec::new());
    for row in 0..rows {
        for col in 0..cols {
            let x = col as f64 * spacing + if row % 2 == 1 { 0.5 * spacing } else { 0.0 };
            let y = row as f64 * spacing * 3f64.sqrt() / 2.0;
            pos.push(format!("[{x:e}, {y:e}]"));
            vel.push(format!(
                "[{:e}, {:e}]",
                1e-3 * rng.signed(),
                1e-3 * rng.signed()
            ));
            omega.push(format!("{:e}", rng.signed()));
        }
    }
    format!(
        r#"name = "bonded-layer"
gravity = [0.0, 0.0]
[run]
duration = 1.0
dt_fraction = {dt_fraction}
{mat}
[contact]
normal = {{ model = "hertz" }}
damping = {{ model = "none" }}
tangential = {{ model = "mindlin", friction = 0.5 }}
rolling = {{ model = "none" }}
[[particles]]
kind = "list"
material = "soil"
radius = {R:e}
positions = [{}]
velocities = [{}]
omegas = [{}]
[bonds]
{bonds}"#,
        pos.join(", "),
        vel.join(", "),
        omega.join(", "),
        mat = materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS),
        bonds = toml::to_string(&presets::paper_bonds()).unwrap(),
    )
}

#[test]
fn dt_below_the_bond_limit_is_stable_and_keeps_kinetic_energy_bounded() {
    let dir = tempfile::tempdir().unwrap();
    for fraction in [0.5, 0.9] {
        let (run, recs) = record_ok(
            dir.path(),
            &format!("layer-{fraction}"),
            &bonded_layer(fraction),
            &["--duration", "3ms", "--frame-interval", "0.05ms"],
        );
        let scene = scene_of(&recs);
        assert!(scene.dt_bond > 0.0 && scene.dt_bond < scene.dt_rayleigh);
        assert!((scene.dt / scene.dt_critical - fraction).abs() < 1e-12);
        // Velocity Verlet on a linear system conserves, mode by mode,
        // v^2 + w^2 (1 - (w dt / 2)^2) x^2; started at the rest positions the
        // kinetic energy can never exceed its initial value. What is not
        // linear here (bond rotation, amplitudes ~1e-8 m against 3 mm
        // spacing) is of relative order 1e-5.
        let st = stats(&recs);
        let ke0 = st[0].kinetic_energy;
        let ke_max = st.iter().map(|s| s.kinetic_energy).fold(0.0, f64::max);
        assert!(ke0 > 0.0);
        eprintln!(
            "dt = {fraction} of the limit: max KE / KE0 = {:.6}",
            ke_max / ke0
        );
        assert!(
            ke_max <= ke0 * (1.0 + 1e-4),
            "dt = {fraction}: kinetic energy rose to {ke_max:e} from {ke0:e}"
        );
        assert!(st.last().unwrap().n_bonds_broken == 0);
        assert_eq!(status(&run.log), "complete");
    }
}

#[test]
fn dt_above_the_limit_is_refused_with_the_limit_named() {
    let dir = tempfile::tempdir().unwrap();
    // In the scene file, and by --dt-fraction.
    let in_scene = record(dir.path(), "layer-1.5", &bonded_layer(1.5), &[]);
    let by_flag = record(
        dir.path(),
        "layer-flag",
        &bonded_layer(0.5),
        &["--dt-fraction", "2"],
    );
    for (run, ratio) in [(&in_scene, "1.50"), (&by_flag, "2.00")] {
        assert!(!run.ok);
        assert!(
            run.stderr
                .contains(&format!("{ratio} x the stability limit"))
                && run.stderr.contains("bond")
                && run.stderr.contains("--force"),
            "{}",
            run.stderr
        );
    }
    // An unbonded pile: the limit is the Rayleigh step, also for an absolute dt.
    let pile = |dt: &str| {
        format!(
            "[run]\n{dt}\n{}\n[[particles]]\nkind = \"hex_lattice\"\nmaterial = \"soil\"\nradius = 1.5e-3\nspacing = 3.03e-3\norigin = [1.6e-3, 1.6e-3]\ncolumns = 5\nrows = 3\n",
            materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS)
        )
    };
    let run = record(dir.path(), "pile-2x", &pile("dt_fraction = 2.0"), &[]);
    assert!(!run.ok && run.stderr.contains("2.00 x the stability limit"));
    let run = record(dir.path(), "pile-dt", &pile("dt = 1e-4"), &[]);
    // Rayleigh step of a 3 mm soil grain: pi R sqrt(rho/G) / (0.1631 nu + 0.8766).
    let nu = paper::SOIL_POISSON_RATIO;
    let rayleigh =
        std::f64::consts::PI * R * (paper::SOIL_DENSITY / paper::SOIL_SHEAR_MODULUS).sqrt()
            / (0.1631 * nu + 0.8766);
    let named = format!("stability limit {rayleigh:.4e} s");
    assert!(
        !run.ok && run.stderr.contains(&named),
        "want `{named}` in {}",
        run.stderr
    );
}

#[test]
fn dt_above_the_limit_with_force_is_stopped_at_the_first_bad_step() {
    let dir = tempfile::tempdir().unwrap();
    for fraction in ["1.1", "2"] {
        let run = record(
            dir.path(),
            &format!("layer-force-{fraction}"),
            &bonded_layer(0.5),
            &[
                "--dt-fraction",
                fraction,
                "--force",
                "--duration",
                "5ms",
                "--frame-interval",
                "step",
            ],
        );
        assert!(
            !run.ok,
            "dt = {fraction} x the limit must blow up (|amplification| > 1 above 2/omega_max)"
        );
        assert!(
            run.stderr.contains("critical step") || run.stderr.contains("critical "),
            "{}",
            run.stderr
        );
        let bad = failing_step(&run.stderr);
        eprintln!(
            "dt = {fraction} x the limit, forced: stopped at step {bad}: {}",
            run.stderr.lines().last().unwrap_or("")
        );
        let recs = read_back(&run.log);
        assert_eq!(status(&run.log), "failed");
        // Every step was recorded, the last one being the step before the
        // bad one: the watchdog let no step through that breaks its checks
        // (finite state; overlap within run.overlap_limit; kinetic energy
        // within twice what was put in, here the initial kinetic energy plus
        // the watchdog's floor of 1 cm/s per particle: no gravity, no plate,
        // no contact or bond energy at the start).
        let st = stats(&recs);
        assert_eq!(st.last().unwrap().step + 1, bad, "{}", run.stderr);
        assert!(st.iter().all(|s| s.max_overlap_ratio <= 0.2));
        let mass: f64 = scene_of(&recs).mass.iter().sum();
        let budget = st[0].kinetic_energy + 0.5 * mass * 1e-4;
        for s in &st {
            assert!(
                s.kinetic_energy <= 2.0 * budget,
                "step {} went through with kinetic energy {:e} J > 2 x {budget:e} J",
                s.step,
                s.kinetic_energy
            );
        }
        // The instability grows by |lambda| >= 2.4 per step at 1.1x: it
        // shows within a few hundred steps, not at the end of the run.
        assert!(bad < 1000, "stopped only at step {bad}");
    }
}

// ---------------------------------------------------------------------------
// Stiffness x1000, density x1/1000: a sphere at rest on a rigid floor sits at
// the Hertz overlap, and a pile runs to the end with a finite log.

fn sphere_on_floor(density: f64, shear: f64) -> String {
    format!(
        r#"name = "sphere-on-floor"
[run]
duration = 1.0
dt_fraction = 0.2
{mat}
[contact]
normal = {{ model = "hertz" }}
damping = {{ model = "tsuji", restitution = 0.1 }}
tangential = {{ model = "mindlin", friction = 0.5 }}
rolling = {{ model = "none" }}
[[particles]]
kind = "list"
material = "soil"
radius = {R:e}
positions = [[0.0, {R:e}]]
[[walls]]
name = "floor"
from = [-0.01, 0.0]
to = [0.01, 0.0]
material = "rigid"
"#,
        mat = materials(density, shear)
    )
}

/// Static Hertz overlap of a sphere on a rigid plane: m g = 4/3 E* sqrt(R) d^(3/2).
fn hertz_rest_overlap(density: f64, shear: f64) -> f64 {
    let nu = paper::SOIL_POISSON_RATIO;
    let e = 2.0 * shear * (1.0 + nu);
    let e_star = e / (1.0 - nu * nu);
    let m = density * 4.0 / 3.0 * std::f64::consts::PI * R.powi(3);
    (3.0 * m * 9.81 / (4.0 * e_star * R.sqrt())).powf(2.0 / 3.0)
}

fn check_rest_overlap(name: &str, density: f64, shear: f64) -> f64 {
    let dir = tempfile::tempdir().unwrap();
    // About 40 periods of the contact oscillation sqrt(S_n / m) for every case
    // (the period scales like the Rayleigh step).
    let rayleigh = std::f64::consts::PI * R * (density / shear).sqrt()
        / (0.1631 * paper::SOIL_POISSON_RATIO + 0.8766);
    let duration = format!("{:e}", 4e4 * rayleigh);
    let (_, recs) = record_ok(
        dir.path(),
        name,
        &sphere_on_floor(density, shear),
        // --full-frames: the contact overlap is recorded only on request.
        &[
            "--duration",
            &duration,
            "--frame-interval",
            &duration,
            "--full-frames",
        ],
    );
    let scene = scene_of(&recs);
    assert!((scene.dt_rayleigh / rayleigh - 1.0).abs() < 1e-12);
    let c = contacts(&recs);
    let last = c.last().unwrap();
    assert_eq!(
        last.overlap.len(),
        1,
        "{name}: the sphere touches the floor"
    );
    let want = hertz_rest_overlap(density, shear);
    let got = last.overlap[0] as f64;
    eprintln!(
        "{name}: rest overlap {got:e} m, Hertz {want:e} m, relative error {:.2e}",
        got / want - 1.0
    );
    // The log stores f32 (relative 6e-8); damping at e = 0.1 leaves the
    // oscillation at e^-(40 periods) of its amplitude.
    assert!(
        (got / want - 1.0).abs() < 1e-5,
        "{name}: rest overlap {got:e} m, Hertz {want:e} m"
    );
    // The weight is carried: F_n = m g.
    let m = scene.mass[0];
    assert!((last.force_n[0] as f64 / (m * 9.81) - 1.0).abs() < 1e-5);
    scene.dt_rayleigh
}

#[test]
fn stiffness_x1000_and_density_x1_1000_keep_hertz_statics() {
    let (rho, g) = (paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS);
    let base = check_rest_overlap("base", rho, g);
    let stiff = check_rest_overlap("stiff-x1000", rho, 1e3 * g);
    let light = check_rest_overlap("light-x1_1000", rho / 1e3, g);
    // The Rayleigh step scales like sqrt(rho / G).
    assert!((base / stiff - 1000f64.sqrt()).abs() < 1e-9);
    assert!((base / light - 1000f64.sqrt()).abs() < 1e-9);
    // And the overlaps by (m / E)^(2/3): 1/100 in both cases.
    let ratio = hertz_rest_overlap(rho, g) / hertz_rest_overlap(rho, 1e3 * g);
    assert!((ratio - 100.0).abs() < 1e-9);
}

/// The example scene of the repository with its material and plate edited.
fn plate_on_pile(edit: impl Fn(String) -> String) -> String {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("recordings/scenes/plate-on-pile.toml"),
    )
    .unwrap();
    edit(text)
}

#[test]
fn pile_with_stiffness_x1000_or_density_x1_1000_runs_with_a_finite_log() {
    let dir = tempfile::tempdir().unwrap();
    for (name, from, to) in [
        (
            "pile-stiff",
            "shear_modulus = 469e6",
            "shear_modulus = 469e9",
        ),
        ("pile-light", "density = 2000.0", "density = 2.0"),
    ] {
        let scene = plate_on_pile(|t| {
            assert!(t.contains(from));
            t.replace(from, to)
        });
        let (run, recs) = record_ok(
            dir.path(),
            name,
            &scene,
            &["--duration", "1ms", "--frame-interval", "0.25ms"],
        );
        let s = scene_of(&recs);
        // 0.2 of a Rayleigh step 31.6x shorter than the base scene's.
        assert!((s.dt / s.dt_critical - 0.2).abs() < 1e-12);
        assert_eq!(particles(&recs).len(), 5);
        assert_eq!(status(&run.log), "complete");
    }
}

// ---------------------------------------------------------------------------
// Plate 100x faster.

#[test]
fn plate_100x_faster_moves_kinematically_and_ends_with_a_result_or_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let scene = plate_on_pile(|t| {
        assert!(t.contains("velocity = [0.0, -0.02]"));
        t.replace("velocity = [0.0, -0.02]", "velocity = [0.0, -2.0]")
    });
    let run = record(
        dir.path(),
        "fast-plate",
        &scene,
        &["--duration", "10ms", "--frame-interval", "0.5ms"],
    );
    let recs = read_back(&run.log);
    eprintln!(
        "fast plate: {}",
        if run.ok {
            "complete"
        } else {
            run.stderr.lines().last().unwrap_or("")
        }
    );
    if !run.ok {
        assert!(
            run.stderr.contains("overlaps") || run.stderr.contains("unstable"),
            "{}",
            run.stderr
        );
        assert_eq!(status(&run.log), "failed");
    }
    // The plate is kinematic: its bottom is at y0 - 2 m/s * t whatever the grains do.
    let plates: Vec<&pb::PlateFrame> = of!(recs, Plate);
    assert!(plates.len() >= 2);
    for p in &plates {
        let want = 0.0268 - 2.0 * p.time;
        assert!(
            (p.y_bottom - want).abs() < 1e-12,
            "t = {}: plate at {} m, want {want} m",
            p.time,
            p.y_bottom
        );
    }
    // It meets the pile and the pile pushes back.
    assert!(plates.last().unwrap().force_y > 0.0);
}

// ---------------------------------------------------------------------------
// Zero friction: no tangential force, so no torque and no spin.

#[test]
fn zero_friction_gives_no_tangential_force_and_no_spin() {
    let dir = tempfile::tempdir().unwrap();
    for (name, from, to) in [
        (
            "mindlin-mu0",
            r#"tangential = { model = "mindlin", friction = 0.5 }"#,
            r#"tangential = { model = "mindlin", friction = 0.0 }"#,
        ),
        (
            "tangential-none",
            r#"tangential = { model = "mindlin", friction = 0.5 }"#,
            r#"tangential = { model = "none" }"#,
        ),
    ] {
        let scene = plate_on_pile(|t| {
            assert!(t.contains(from));
            t.replace(from, to).replace(
                r#"rolling = { model = "cdt", friction = 0.001 }"#,
                r#"rolling = { model = "none" }"#,
            )
        });
        let (_, recs) = record_ok(
            dir.path(),
            name,
            &scene,
            &["--duration", "20ms", "--frame-interval", "2ms"],
        );
        let c = contacts(&recs);
        assert!(
            c.last().unwrap().force_t.len() > 300,
            "{name}: a loaded pile"
        );
        for f in &c {
            assert!(
                f.force_t.iter().all(|&t| t == 0.0),
                "{name}: tangential force at t = {}",
                f.time
            );
        }
        // Normal forces act through the centres: no torque, no spin.
        let ck = checkpoint(&recs);
        assert!(ck.omega.iter().all(|&w| w == 0.0), "{name}");
        assert!(ck.torque.iter().all(|&t| t == 0.0), "{name}");
    }
    // A sphere sliding on a frictionless floor keeps its speed (x = x0 + v t).
    let slider = sphere_on_floor(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS)
        .replace("friction = 0.5", "friction = 0.0")
        .replace(
            "positions = [[0.0, 1.5e-3]]",
            "positions = [[-5e-3, 1.5e-3]]\nvelocities = [[1.0, 0.0]]",
        );
    assert!(slider.contains("velocities"));
    let (_, recs) = record_ok(dir.path(), "slider", &slider, &["--duration", "5ms"]);
    let ck = checkpoint(&recs);
    assert_eq!(ck.vx[0], 1.0);
    assert_eq!(ck.omega[0], 0.0);
    let t = ck.step as f64 * scene_of(&recs).dt;
    assert!((ck.x[0] - (-5e-3 + t)).abs() < 1e-15 * ck.step as f64);
}

// ---------------------------------------------------------------------------
// Zero and one particle.

#[test]
fn zero_particles_are_refused_with_the_fix() {
    // Nothing to simulate is an input error, not an empty log (issue 23).
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "name = \"empty\"\n{}\n[[walls]]\nfrom = [0.0, 0.0]\nto = [1.0, 0.0]\nmaterial = \"rigid\"\n",
        materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS)
    );
    let run = record(
        dir.path(),
        "empty",
        &scene,
        &["--duration", "1ms", "--frame-interval", "0.1ms"],
    );
    assert!(!run.ok);
    assert!(
        run.stderr.contains("add a [[particles]] group"),
        "{}",
        run.stderr
    );
    assert!(!run.log.exists());
}

#[test]
fn one_particle_falls_as_y0_minus_g_t2_over_2() {
    let dir = tempfile::tempdir().unwrap();
    let y0 = 0.1;
    let scene = format!(
        "name = \"one\"\n[run]\ndt = 1e-5\n{}\n[[particles]]\nkind = \"list\"\nmaterial = \"soil\"\nradius = 1.5e-3\npositions = [[0.0, {y0}]]\n",
        materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS)
    );
    let (_, recs) = record_ok(
        dir.path(),
        "one",
        &scene,
        &["--duration", "100ms", "--frame-interval", "10ms"],
    );
    let dt = scene_of(&recs).dt;
    assert_eq!(dt, 1e-5);
    // Velocity Verlet integrates a constant force exactly: after n steps
    // y = y0 - g (n dt)^2 / 2 and vy = -g n dt, up to round-off of a few ulps per step.
    let ck = checkpoint(&recs);
    let n = ck.step as f64;
    assert_eq!(ck.step, 10_000);
    let t = n * dt;
    let ulp = f64::EPSILON * y0;
    assert!(
        (ck.y[0] - (y0 - 0.5 * 9.81 * t * t)).abs() < 4.0 * n * ulp,
        "y = {}",
        ck.y[0]
    );
    assert!((ck.vy[0] + 9.81 * t).abs() < 4.0 * n * f64::EPSILON * 9.81 * t);
    assert_eq!((ck.x[0], ck.vx[0], ck.omega[0]), (0.0, 0.0, 0.0));
    // Every frame (f32 in the log) follows the parabola to f32 precision.
    for f in particles(&recs) {
        let t = f.step as f64 * dt;
        let want = y0 - 0.5 * 9.81 * t * t;
        assert!(
            (f.y[0] as f64 - want).abs() <= 1e-7 * y0,
            "t = {t}: y = {}, want {want}",
            f.y[0]
        );
        assert!((f.vy[0] as f64 + 9.81 * t).abs() <= 1e-6 * (9.81 * t).max(1e-30));
    }
}

// ---------------------------------------------------------------------------
// Particles placed overlapping.

fn overlapping_pair(overlap_fraction: f64, extra_run: &str) -> String {
    let d = 2.0 * R * (1.0 - 0.5 * overlap_fraction);
    format!(
        "name = \"overlap\"\ngravity = [0.0, 0.0]\n[run]\ndt_fraction = 0.05\n{extra_run}\n{}\n[contact]\ndamping = {{ model = \"none\" }}\n[[particles]]\nkind = \"list\"\nmaterial = \"soil\"\nradius = {R:e}\npositions = [[0.0, 0.0], [{d:e}, 0.0]]\n",
        materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS)
    )
}

#[test]
fn overlapping_particles_are_refused_or_pushed_apart_with_their_elastic_energy() {
    let dir = tempfile::tempdir().unwrap();
    // 10 % of a radius: refused by the scene check, which names the pair and the key.
    let run = record(dir.path(), "refused", &overlapping_pair(0.1, ""), &[]);
    assert!(!run.ok);
    assert!(
        run.stderr.contains("particles 0 and 1")
            && run.stderr.contains("run.initial_overlap_limit"),
        "{}",
        run.stderr
    );
    // Allowed (1 % of a radius, the default limit, and 10 % when raised):
    // the pair flies apart, keeps zero momentum and turns the Hertz energy
    // 8/15 E* sqrt(R*) d^(5/2) into kinetic energy (no damping).
    for (name, fraction, extra) in [
        ("one-percent", 0.01, ""),
        ("ten-percent", 0.1, "initial_overlap_limit = 0.2"),
    ] {
        let (_, recs) = record_ok(
            dir.path(),
            name,
            &overlapping_pair(fraction, extra),
            &["--duration", "1ms", "--frame-interval", "0.1ms"],
        );
        let ck = checkpoint(&recs);
        let m = scene_of(&recs).mass[0];
        assert!(
            (ck.vx[0] + ck.vx[1]).abs() <= 1e-12 * ck.vx[1].abs(),
            "momentum"
        );
        assert!(
            ck.vx[1] > 0.0 && ck.x[1] - ck.x[0] > 2.0 * R,
            "{name}: apart"
        );
        let nu = paper::SOIL_POISSON_RATIO;
        let e_star = 2.0 * paper::SOIL_SHEAR_MODULUS * (1.0 + nu) / (2.0 * (1.0 - nu * nu));
        let delta = fraction * R;
        let u0 = 8.0 / 15.0 * e_star * (0.5 * R).sqrt() * delta.powf(2.5);
        let ke = 0.5 * m * (ck.vx[0].powi(2) + ck.vx[1].powi(2));
        eprintln!("{name}: KE / Hertz energy - 1 = {:.2e}", ke / u0 - 1.0);
        // Velocity Verlet's energy error at dt = 0.05 of the Rayleigh step is O((w dt)^2) ~ 1e-4.
        assert!(
            (ke / u0 - 1.0).abs() < 1e-3,
            "{name}: KE {ke:e} J, Hertz energy {u0:e} J"
        );
    }
}

// ---------------------------------------------------------------------------
// Regression: bonds formed between moving particles started pre-stressed by
// one step's motion (k v dt), which the layer above turned into kinetic
// energy above its initial value (found by the dt sweep at 0.9).

#[test]
fn bonds_start_stress_free_where_they_form_also_between_moving_particles() {
    use slope::config::{parse_toml, Scene};
    use slope::sim::{World, WorldOptions};
    for t_bond in ["0.0", "1e-5"] {
        let text = bonded_layer(0.5).replace("t_bond = 0.0", &format!("t_bond = {t_bond}"));
        let scene = Scene::resolve(parse_toml(&text, "<layer>").unwrap()).unwrap();
        let mut w = World::new(scene, WorldOptions::default()).unwrap();
        while w.bonds.is_none() {
            w.step().unwrap();
        }
        let bonds = w.bonds.as_ref().unwrap();
        assert!(
            bonds.len() > 100,
            "t_bond = {t_bond}: {} bonds",
            bonds.len()
        );
        assert!(w.p.vel.iter().all(|v| v.norm() > 0.0));
        assert!(
            bonds
                .force_n
                .iter()
                .chain(&bonds.force_t)
                .chain(&bonds.moment)
                .all(|&f| f == 0.0),
            "t_bond = {t_bond}: bond forces must be zero where the bonds form"
        );
        // One step later they carry the motion since: k v dt, not zero.
        w.step().unwrap();
        assert!(w.bonds.as_ref().unwrap().force_n.iter().any(|&f| f != 0.0));
    }
}

// ---------------------------------------------------------------------------
// Regression: a hex lattice of 1e8 x 1e8 sites ran out of memory (or hung)
// while being generated, and a random fill over a huge region panicked
// (its placement grid had more cells than fit in memory).

fn resolve_text(text: &str) -> Result<slope::config::Scene, slope::config::ConfigError> {
    slope::config::Scene::resolve(slope::config::parse_toml(text, "<inline>")?)
}

#[test]
fn huge_particle_counts_and_regions_get_errors_or_results_not_panics() {
    let mat = materials(paper::SOIL_DENSITY, paper::SOIL_SHEAR_MODULUS);
    let hex = |cols: &str, rows: &str| {
        format!("{mat}\n[[particles]]\nkind = \"hex_lattice\"\nmaterial = \"soil\"\nradius = 1e-3\nspacing = 3e-3\norigin = [0.0, 0.0]\ncolumns = {cols}\nrows = {rows}\n")
    };
    for (cols, rows) in [
        ("100000000", "100000000"),
        ("18446744073709551615", "2"),
        ("5000000", "3"),
    ] {
        let e = resolve_text(&hex(cols, rows)).unwrap_err().to_string();
        assert!(
            e.contains("particles[0].columns x rows") && e.contains("at most 10000000 particles"),
            "{e}"
        );
    }
    // Counts add up over groups.
    let two = format!(
        "{}\n{}",
        hex("3000", "3000"),
        hex("1000", "1001").replace(&mat, "")
    );
    let e = resolve_text(&two).unwrap_err().to_string();
    assert!(
        e.contains("particles[1]") && e.contains("(9000000 in the groups before"),
        "{e}"
    );
    let fill = |region: &str, count: &str| {
        format!("{mat}\n[[particles]]\nkind = \"random_fill\"\nmaterial = \"soil\"\nradius = 1e-3\nregion = {region}\ncount = {count}\n")
    };
    let scene = resolve_text(&fill("[-1e150, -1e150, 1e150, 1e150]", "3")).unwrap();
    assert_eq!(scene.particles.len(), 3);
    let e = resolve_text(&fill("[0.0, 0.0, 1.0, 1.0]", "10000001"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("particles[0].count") && e.contains("at most"),
        "{e}"
    );
    // Still exact where the region is small: 200 grains in a 5 cm box do not overlap.
    let scene = resolve_text(&fill("[0.0, 0.0, 0.05, 0.05]", "200")).unwrap();
    let p = &scene.particles.position;
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = ((p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2)).sqrt();
            assert!(d >= 2e-3, "{i} and {j} overlap");
        }
    }
}

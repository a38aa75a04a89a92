//! The state after N steps is bit-identical for 1, 2 and 3 threads (each
//! thread sums its own particles' contacts in contact order, see `sim::reduce`).
use slope::config::Scene;
use slope::presets;
use slope::sim::{World, WorldOptions};

mod common;

fn run(threads: usize, steps: u64) -> World {
    run_pile(2000, threads, steps)
}

fn run_pile(n: usize, threads: usize, steps: u64) -> World {
    let mut raw = presets::lattice_pile(n);
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.2);
    let scene = Scene::resolve(raw).unwrap();
    let mut w = World::new(
        scene,
        WorldOptions {
            threads,
            contact_events: true,
            ..WorldOptions::default()
        },
    )
    .unwrap();
    w.run_steps(steps).unwrap();
    w
}

#[test]
fn one_and_two_threads_give_identical_bytes() {
    let (a, b) = (run(1, 1500), run(2, 1500));
    assert_eq!(a.threads(), 1);
    assert_eq!(b.threads(), 2);
    assert!(
        a.pairs.i.len() > 2 * 512,
        "too few pairs ({}) to exercise the chunks",
        a.pairs.i.len()
    );
    let bits = |w: &World| -> Vec<u64> {
        let mut v = common::state_bits(w);
        v.extend(w.pairs.hist.iter().map(|h| h.tangential.to_bits()));
        v
    };
    // The pile has moved (it settles from the lattice), so the comparison is not vacuous.
    assert!(a.p.vel.iter().any(|v| v.norm() > 0.0));
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.rebuilds, b.rebuilds);
}

#[test]
fn bonded_slope_under_the_plate_is_identical_for_one_and_two_threads() {
    let run = |threads: usize, every_step_outputs: bool| {
        // 1 m/s: deep enough in 3000 steps to break bonds on the committed packing.
        let mut w = common::packed_slope_under_plate(
            1.0,
            WorldOptions {
                threads,
                ..WorldOptions::default()
            },
        );
        w.set_contact_outputs_every_step(every_step_outputs);
        w.run_steps(3000).unwrap();
        w
    };
    let (a, b, c) = (run(1, true), run(2, true), run(3, false));
    let ba = a.bonds.as_ref().unwrap();
    assert!(ba.len() > 2 * 512, "enough bonds for parallel chunks");
    assert!(
        ba.broken > 0,
        "bonds break, so the parallel break path is exercised"
    );
    assert!(
        a.plate.as_ref().unwrap().force.norm() > 0.0,
        "the plate presses on the slope"
    );
    assert_eq!(common::state_bits(&a), common::state_bits(&b));
    // Three threads (other chunk bounds), contact outputs skipped: same state.
    assert_eq!(common::state_bits(&a), common::state_bits(&c));
}

/// Fewer particles than threads, or than a block of the energy sum: some
/// members own nothing, one owns a partial block. Same bytes, same energy.
#[test]
fn tiny_scenes_on_more_threads_than_blocks() {
    for n in [1, 2, 63, 65, 130] {
        let a = run_pile(n, 1, 300);
        for threads in [2, 3] {
            let b = run_pile(n, threads, 300);
            assert_eq!(b.threads(), threads);
            assert_eq!(
                common::state_bits(&a),
                common::state_bits(&b),
                "{n} particles, {threads} threads"
            );
            assert_eq!(
                a.last.kinetic_energy.to_bits(),
                b.last.kinetic_energy.to_bits(),
                "{n} particles"
            );
        }
    }
}

/// The lane kernels run on AVX2 where the CPU has it and on the baseline
/// instruction set otherwise (`SLOPE_SIMD=base` forces the latter): a log
/// must not depend on which, so that it does not depend on the machine.
#[test]
fn the_baseline_and_the_avx2_kernels_record_the_same_log() {
    let dir = tempfile::tempdir().unwrap();
    let packed = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("recordings/paper-packed/packed.mcap");
    let record = |simd: Option<&str>, name: &str| {
        let out = dir.path().join(name);
        let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_slope-sim"));
        cmd.arg("record")
            .arg("--from")
            .arg(&packed)
            .args(["--load-position", "B", "--duration", "14ms"])
            .args(["--frame-interval", "2ms", "--threads", "1", "-q", "--out"])
            .arg(&out);
        match simd {
            Some(v) => cmd.env("SLOPE_SIMD", v),
            None => cmd.env_remove("SLOPE_SIMD"),
        };
        let o = cmd.output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let bytes = std::fs::read(&out).unwrap();
        let mut topics: std::collections::BTreeMap<String, Vec<Vec<u8>>> = Default::default();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            topics
                .entry(m.channel.topic.clone())
                .or_default()
                .push(m.data.into_owned());
        }
        topics
    };
    let base = record(Some("base"), "base.mcap");
    let wide = record(None, "wide.mcap");
    for topic in [
        "/dem/particles",
        "/dem/contacts",
        "/dem/bonds",
        "/dem/events",
        "/dem/plate",
        "/dem/checkpoint",
    ] {
        assert!(!base[topic].is_empty(), "{topic} recorded");
        assert!(
            base[topic] == wide[topic],
            "{topic} differs between the kernels"
        );
    }
    // The run broke bonds, so the break path is compared too.
    assert!(!base["/dem/events"].is_empty());
}

/// `slope-sim bench --phases` times the parts of each step: that changes no
/// result, and the parts it reports fit inside the steps they belong to.
#[test]
fn timing_the_phases_changes_no_bits_and_the_parts_fit_the_steps() {
    let plain = run_pile(500, 2, 400);
    let mut raw = presets::lattice_pile(500);
    raw.run.dt = None;
    raw.run.dt_fraction = Some(0.2);
    let mut timed = World::new(
        Scene::resolve(raw).unwrap(),
        WorldOptions {
            threads: 2,
            contact_events: true,
            ..WorldOptions::default()
        },
    )
    .unwrap();
    assert!(timed.phase_times().is_none(), "off by default");
    timed.run_steps(100).unwrap();
    timed.set_phase_timing(true);
    timed.run_steps(300).unwrap();
    assert_eq!(common::state_bits(&plain), common::state_bits(&timed));
    let t = timed.phase_times().expect("timing is on").clone();
    assert_eq!(t.steps, 300, "only the steps after switching it on");
    assert_eq!(t.force_member_s.len(), 2, "one entry per member");
    let parts = t.kick_s + t.rebuild_s + t.force_pass_s;
    assert!(t.kick_s > 0.0 && t.force_pass_s > 0.0);
    assert!(
        parts <= t.step_s,
        "parts {parts} s exceed the steps' {} s",
        t.step_s
    );
    let slowest = t.force_member_s.iter().copied().fold(0.0, f64::max);
    assert!(t.force_slowest_s >= slowest && t.force_slowest_s <= t.force_pass_s);
    timed.set_phase_timing(false);
    assert!(timed.phase_times().is_none());
}

//! Run N steps + checkpoint + resume + N steps gives the same bytes as 2N
//! steps, with bonds, a moving plate, contact history and rolling friction;
//! also through a log file (McapSink → checkpoint → restore).
use slope::config::{parse_toml, Scene};
use slope::record::{McapOptions, McapSink, Sink};
use slope::runs::record::{record, RecordPlan};
use slope::runs::start::read_checkpoint;
use slope::sim::{World, WorldOptions};
use std::sync::atomic::AtomicBool;

mod common;

fn scene() -> Scene {
    Scene::resolve(common::pile_under_plate()).unwrap()
}

fn bits(w: &World) -> Vec<u64> {
    common::state_bits(w)
}

#[test]
fn resume_gives_the_same_bytes_as_an_uninterrupted_run() {
    let n = 4000;
    let mut a = World::new(scene(), WorldOptions::default()).unwrap();
    a.run_steps(2 * n).unwrap();
    let mut b = World::new(scene(), WorldOptions::default()).unwrap();
    b.run_steps(n).unwrap();
    let ck = b.checkpoint();
    let raw = parse_toml(&ck.scene_toml, "checkpoint").unwrap();
    let mut c = World::restore(Scene::resolve(raw).unwrap(), &ck, WorldOptions::default()).unwrap();
    c.run_steps(n).unwrap();
    // The run is not trivial: the plate has pressed into the bonded block.
    assert!(a
        .bonds
        .as_ref()
        .unwrap()
        .force_n
        .iter()
        .any(|f| f.abs() > 1e-3));
    assert!(a.plate.as_ref().unwrap().force.norm() > 0.0);
    assert_eq!(bits(&a), bits(&c));
}

/// A restore on a team (whose split of the work is keyed on the neighbour
/// lists) continues bit for bit like one thread straight through.
#[test]
fn resume_on_two_threads_gives_the_bytes_of_one_thread() {
    let n = 3000;
    let two = WorldOptions {
        threads: 2,
        ..WorldOptions::default()
    };
    let mut a = World::new(scene(), WorldOptions::default()).unwrap();
    a.run_steps(2 * n).unwrap();
    let mut b = World::new(scene(), two).unwrap();
    b.run_steps(n).unwrap();
    let ck = b.checkpoint();
    let raw = parse_toml(&ck.scene_toml, "checkpoint").unwrap();
    let mut c = World::restore(Scene::resolve(raw).unwrap(), &ck, two).unwrap();
    assert_eq!(c.threads(), 2);
    c.run_steps(n).unwrap();
    assert_eq!(bits(&a), bits(&c));
}

#[test]
fn resume_through_a_log_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("first.mcap");
    let n = 3000;
    let mut a = World::new(scene(), WorldOptions::default()).unwrap();
    a.run_steps(2 * n).unwrap();
    let mut b = World::new(scene(), WorldOptions::default()).unwrap();
    let end = n as f64 * b.dt();
    let mut sink = McapSink::create(&path, McapOptions::default()).unwrap();
    let plan = RecordPlan {
        end_time: end - 0.1 * b.dt(),
        frame_interval: 1e-3,
        dense_start: None,
        checkpoint_every: None,
        progress: false,
    };
    let report = record(
        &mut b,
        &mut sink as &mut dyn Sink,
        &plan,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(report.steps, n);
    let ck = read_checkpoint(&path, None).unwrap();
    assert_eq!(ck.step, n);
    let raw = parse_toml(&ck.scene_toml, "checkpoint").unwrap();
    let mut c = World::restore(
        Scene::resolve(raw).unwrap(),
        &ck,
        WorldOptions {
            threads: 2,
            ..WorldOptions::default()
        },
    )
    .unwrap();
    c.run_steps(n).unwrap();
    assert_eq!(bits(&a), bits(&c));
}

//! `record` writes the per-contact outputs only at frame steps (and at an
//! interrupt); every frame must still equal what a world that writes them at
//! every step has at that step.

mod common;

use slope::config::Scene;
use slope::record::{MemorySink, Record, TopicSet};
use slope::runs::record::{record, RecordPlan};
use slope::sim::{World, WorldOptions};
use std::sync::atomic::AtomicBool;

#[test]
fn frames_equal_a_world_that_writes_outputs_every_step() {
    let scene = || Scene::resolve(common::pile_under_plate()).unwrap();
    for threads in [1, 2] {
        let opts = WorldOptions {
            threads,
            ..WorldOptions::default()
        };
        let mut w = World::new(scene(), opts).unwrap();
        let dt = w.dt();
        // Frames every 37 steps: most steps skip the outputs.
        let plan = RecordPlan {
            end_time: 400.0 * dt,
            frame_interval: 37.0 * dt,
            dense_start: None,
            checkpoint_every: None,
            progress: false,
        };
        let mut sink = MemorySink::new(TopicSet::all());
        record(&mut w, &mut sink, &plan, &AtomicBool::new(false)).unwrap();
        let recorded: Vec<_> = sink
            .records
            .iter()
            .filter_map(|r| match r {
                Record::Contacts(c) => Some(c.clone()),
                _ => None,
            })
            .collect();
        let stats: Vec<_> = sink
            .records
            .iter()
            .filter_map(|r| match r {
                Record::Stats(s) => {
                    Some((s.step, s.n_contacts, s.mean_force_n, s.max_overlap_ratio))
                }
                _ => None,
            })
            .collect();
        assert!(recorded.len() >= 10, "{} frames", recorded.len());
        assert!(
            recorded.iter().any(|c| c.force_n.iter().any(|&f| f > 0.0)),
            "the plate loads the pile, so the frames carry forces"
        );
        // The reference: every step writes the outputs.
        let mut r = World::new(scene(), opts).unwrap();
        let mut k = 0;
        for (c, s) in recorded.iter().zip(&stats) {
            while r.step < c.step {
                r.step().unwrap();
            }
            let mut want = r.contact_frame();
            want.time = c.time;
            assert_eq!(
                &want, c,
                "contact frame at step {} ({threads} threads)",
                c.step
            );
            let st = r.stats_frame(0.0);
            assert_eq!(
                (
                    st.step,
                    st.n_contacts,
                    st.mean_force_n,
                    st.max_overlap_ratio
                ),
                *s
            );
            k += 1;
        }
        assert_eq!(k, recorded.len());
    }
}

/// A dense start puts frames every `i` until `until`, then every interval,
/// each at the step nearest its time.
#[test]
fn a_dense_start_records_denser_frames_first() {
    let mut w = World::new(
        Scene::resolve(common::pile_under_plate()).unwrap(),
        WorldOptions::default(),
    )
    .unwrap();
    let dt = w.dt();
    let plan = RecordPlan {
        end_time: 100.0 * dt,
        frame_interval: 20.0 * dt,
        dense_start: Some((5.0 * dt, 30.0 * dt)),
        checkpoint_every: None,
        progress: false,
    };
    let mut sink = MemorySink::new(TopicSet::all());
    record(&mut w, &mut sink, &plan, &AtomicBool::new(false)).unwrap();
    let steps: Vec<u64> = sink
        .records
        .iter()
        .filter_map(|r| match r {
            Record::Particles(p) => Some(p.step),
            _ => None,
        })
        .collect();
    assert_eq!(
        steps,
        vec![0, 5, 10, 15, 20, 25, 30, 50, 70, 90],
        "{steps:?}"
    );
}

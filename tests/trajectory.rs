//! The accuracy study end to end on a tiny case: the table, the figure, and
//! the one error the physics fixes exactly (threads change no bit).
use slope::study::trajectory::{self, variant::Variant, AccuracyOptions};
use std::path::PathBuf;

#[test]
fn a_tiny_accuracy_study_writes_its_table_and_threads_cost_no_accuracy() {
    let out = std::env::temp_dir().join(format!("slope-accuracy-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let args = AccuracyOptions {
        from: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("recordings/paper-packed/packed.mcap"),
        load_x_m: slope::presets::paper::load_position("B").unwrap(),
        duration: "5ms".into(),
        finest: 0.1,
        out: out.clone(),
        only: vec!["dt-0.7".into(), "threads-2".into()],
        smooth: "1ms".into(),
        reuse: false,
        quiet: true,
    };
    let rows = trajectory::run(&args).expect("study runs");
    let names: Vec<String> = rows.iter().map(|r| r.variant.name()).collect();
    // dt-0.7 is the default (paper::LOADING_DT_FRACTION), which the threads row runs at.
    assert_eq!(names, ["dt-0.1", "dt-0.7", "threads-2"]);
    for r in &rows {
        assert_eq!(r.m.outcome, "complete", "{}", r.variant.name());
        assert!(r.m.monitor_vy.len() >= 2 && r.m.plate_force.len() >= 2);
    }
    // A coarser dt changes the plate curve a little, but not by nothing.
    let coarse = &rows[1];
    let e = coarse.err_plate.expect("plate error");
    assert!(e > 0.0 && e < 0.05, "dt 0.7 plate error {e}");
    // No bond breaks in these 5 ms (the first at B is at 12.7 ms), so the
    // error before the first break is the error over the whole run.
    assert!(rows[0].m.breaks.is_empty());
    assert_eq!(coarse.err_plate_pre_break, coarse.err_plate);
    // Two threads against one at the same dt: bit-identical, so zero error
    // against the reference is the same as dt-0.7's, to the last bit.
    let two = &rows[2];
    assert_eq!(two.variant, Variant::Threads(2));
    assert_eq!(two.m.plate_force, coarse.m.plate_force);
    assert_eq!(two.m.monitor_vy, coarse.m.monitor_vy);
    for f in ["accuracy.csv", "accuracy.md", "pareto.svg"] {
        let p = out.join(f);
        assert!(
            std::fs::metadata(&p)
                .map(|m| m.len() > 100)
                .unwrap_or(false),
            "{f}"
        );
    }
    let md = std::fs::read_to_string(out.join("accuracy.md")).unwrap();
    assert_eq!(
        md.lines()
            .filter(|l| l.starts_with("| dt fraction") || l.starts_with("| threads"))
            .count(),
        3
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn unknown_variant_names_the_known_ones() {
    let args = AccuracyOptions {
        from: PathBuf::from("recordings/paper-packed/packed.mcap"),
        load_x_m: slope::presets::paper::load_position("B").unwrap(),
        duration: "1ms".into(),
        finest: 0.05,
        out: std::env::temp_dir().join("slope-accuracy-unknown"),
        only: vec!["dt-0.3".into()],
        smooth: "1ms".into(),
        reuse: false,
        quiet: true,
    };
    let e = trajectory::run(&args).unwrap_err().to_string();
    assert!(
        e.contains("dt-0.3") && e.contains("dt-0.4") && e.contains("threads-2"),
        "{e}"
    );
}

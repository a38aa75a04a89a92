//! `slope-sim bench` end to end on a short settle (the figures themselves
//! belong to docs/benchmarks.md, not to a test).
mod common;

use std::process::Command;

#[test]
fn bench_phases_prints_one_row_per_segment_with_one_part_per_thread() {
    let o = Command::new(env!("CARGO_BIN_EXE_slope-sim"))
        .args([
            "bench",
            "--settle",
            "200",
            "--steps",
            "200",
            "--threads",
            "1,2",
        ])
        .args(["--scaling", "--phases"])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{out}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let table = common::table_rows(&out, "| threads | segment | step |");
    assert_eq!(table.len(), 4, "2 thread counts x 2 segments:\n{out}");
    for cells in &table {
        let threads: usize = cells[0].parse().unwrap();
        common::check_phases_cells(cells, threads);
    }
}

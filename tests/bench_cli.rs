//! `slope-sim bench` end to end on a short settle (the figures themselves
//! belong to the README, not to a test).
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
    let table: Vec<&str> = out
        .lines()
        .skip_while(|l| !l.starts_with("| threads | segment | step |"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .collect();
    assert_eq!(table.len(), 4, "2 thread counts x 2 segments:\n{out}");
    for row in &table {
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let threads: usize = cells[0].parse().unwrap();
        let members = cells[6].split(" / ").count();
        assert_eq!(members, threads, "one force-phase part per thread: {row}");
        let step: f64 = cells[2].parse().unwrap();
        assert!(step > 0.0, "{row}");
        let parts: f64 = [3, 4, 5, 7, 8]
            .iter()
            .map(|&c| cells[c].parse::<f64>().unwrap())
            .sum();
        // Each cell is rounded to 0.1 us.
        assert!(
            (parts - step).abs() <= 0.3,
            "the parts add up to the step: {row}"
        );
    }
}

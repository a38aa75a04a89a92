//! The fast subset of `slope-sim verify` (Chung & Ooi 1-8, static column,
//! energy, rolling friction, momentum): every check within its tolerance.
use slope::verification::{format_table, run_suite, Level};

#[test]
fn fast_verification_suite_passes() {
    let rows = run_suite(Level::Fast);
    let table = format_table(&rows);
    assert!(rows.len() > 50, "suite ran only {} checks", rows.len());
    let failed: Vec<_> = rows.iter().filter(|r| !r.pass()).collect();
    assert!(failed.is_empty(), "verification failures:\n{table}");
}

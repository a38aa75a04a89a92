//! The built-in verification suite (`slope-sim verify`, docs/verification.md):
//! each case runs a small scene and compares one measured quantity with an
//! analytic or rigid-body value. The cases are Chung & Ooi (2011, Granular
//! Matter 13:643) tests 1–8 (`chung_ooi`), a static column, energy and
//! momentum conservation, the rolling-friction stopping distance and local
//! damping (`mechanics`), and the parallel bonds (`bonds`), built from the
//! scenes and materials of `fixtures`. This module holds the row type, the
//! table of cases, the runner and the printed table.

mod bonds;
mod chung_ooi;
mod fixtures;
mod mechanics;

/// One row of the verification table.
#[derive(Debug, Clone)]
pub struct CaseResult {
    /// Case name.
    pub case: String,
    /// Quantity checked.
    pub quantity: String,
    /// Analytic value.
    pub expected: f64,
    /// Simulated value.
    pub measured: f64,
    /// |measured - expected| / |expected| (absolute error when expected = 0).
    pub error: f64,
    /// Allowed error.
    pub tolerance: f64,
    /// True when the error is a relative one.
    pub relative: bool,
}

impl CaseResult {
    fn rel(case: &str, quantity: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        let error = ((measured - expected) / expected).abs();
        CaseResult {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            measured,
            error,
            tolerance,
            relative: true,
        }
    }
    fn abs(case: &str, quantity: &str, expected: f64, measured: f64, tolerance: f64) -> Self {
        CaseResult {
            case: case.into(),
            quantity: quantity.into(),
            expected,
            measured,
            error: (measured - expected).abs(),
            tolerance,
            relative: false,
        }
    }
    /// Within tolerance (NaN fails).
    pub fn pass(&self) -> bool {
        self.error <= self.tolerance
    }
}

/// How much to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Level {
    /// A subset of angles/speeds, short runs (for `cargo test`).
    Fast,
    /// Every case of the suite.
    Full,
}

/// A case: pushes its rows of the table, run at the given level.
type Case = fn(&mut Vec<CaseResult>, Level);

/// Every case of the suite, in the order of the printed table.
const CASES: [Case; 21] = [
    chung_ooi::test1,
    chung_ooi::test2,
    chung_ooi::test3,
    chung_ooi::test4,
    chung_ooi::test5,
    chung_ooi::test6,
    chung_ooi::test7,
    chung_ooi::test8,
    mechanics::static_column,
    mechanics::energy_conservation,
    mechanics::rolling_distance,
    mechanics::momentum,
    bonds::bond_pair_cases,
    bonds::bond_rigid_rotation,
    bonds::bond_overlap_at_creation,
    bonds::bond_chain_wave,
    bonds::bond_damped_pair,
    mechanics::local_damping_free_fall,
    bonds::bond_lattice_energy,
    bonds::bond_damped_lattice_stability,
    bonds::bond_critical_step,
];

/// Run the suite.
pub fn run_suite(level: Level) -> Vec<CaseResult> {
    let mut out = Vec::new();
    for case in CASES {
        case(&mut out, level);
    }
    out
}

/// The table as text.
pub fn format_table(rows: &[CaseResult]) -> String {
    let mut s = format!(
        "{:<58} {:<34} {:>13} {:>13} {:>10} {:>10} {}\n",
        "case", "quantity", "expected", "measured", "error", "tolerance", "pass"
    );
    for r in rows {
        s += &format!(
            "{:<58} {:<34} {:>13.6e} {:>13.6e} {:>10.2e} {:>10.1e} {}\n",
            r.case,
            r.quantity,
            r.expected,
            r.measured,
            r.error,
            r.tolerance,
            if r.pass() { "ok" } else { "FAIL" }
        );
    }
    let failed = rows.iter().filter(|r| !r.pass()).count();
    s += &format!("{} checks, {} passed, {} failed (errors are relative, except where the expected value is 0: absolute)\n", rows.len(), rows.len() - failed, failed);
    s
}

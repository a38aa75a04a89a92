//! Where a step's wall time goes, for `slope-sim bench --phases` and
//! `slope-sim record --phases`: the parts of the step and each team
//! member's share of the force phase.
//! Off by default; on, a step reads the clock five more times (the
//! members' own times are always measured, for the balance).

use std::time::Instant;

/// Wall time of each part of the steps since timing was switched on
/// ([`crate::sim::World::set_phase_timing`]), summed over the steps.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhaseTimes {
    /// Steps timed.
    pub steps: u64,
    /// Whole steps, s.
    pub step_s: f64,
    /// The first half kick and drift, s (on a team: the whole phase,
    /// starting and joining the members included).
    pub kick_s: f64,
    /// Neighbour-list rebuilds, s.
    pub rebuild_s: f64,
    /// The force pass from start to end, s: its parallel phase, the serial
    /// work around it and, on one thread, the second half kick.
    pub force_pass_s: f64,
    /// The slowest member's part of the force phase, s.
    pub force_slowest_s: f64,
    /// Each member's part of the force phase, s (one entry per member).
    pub force_member_s: Vec<f64>,
}

impl PhaseTimes {
    /// Add one force phase's member times.
    pub(crate) fn add_members(&mut self, seconds: &[f64]) {
        if self.force_member_s.len() != seconds.len() {
            self.force_member_s = vec![0.0; seconds.len()];
        }
        for (sum, s) in self.force_member_s.iter_mut().zip(seconds) {
            *sum += s;
        }
        self.force_slowest_s += seconds.iter().copied().fold(0.0, f64::max);
    }

    /// Add one step's clock readings: start, after the kick, after the
    /// rebuild check, after the force pass, at the end.
    pub(crate) fn add_step(&mut self, t: [Instant; 5]) {
        let s = |a: usize, b: usize| (t[b] - t[a]).as_secs_f64();
        self.steps += 1;
        self.kick_s += s(0, 1);
        self.rebuild_s += s(1, 2);
        self.force_pass_s += s(2, 3);
        self.step_s += s(0, 4);
    }

    /// Microseconds per step of `seconds` (0 without steps).
    pub fn per_step_us(&self, seconds: f64) -> f64 {
        if self.steps == 0 {
            0.0
        } else {
            seconds * 1e6 / self.steps as f64
        }
    }

    /// The cells of one row of the `--phases` tables, µs per step, in the
    /// order of [`TABLE_COLUMNS`]: the step, its first half kick, the
    /// rebuilds, the force phase's slowest member, every member's part, the
    /// force pass outside its phase, and the rest of the step.
    pub fn table_cells(&self) -> String {
        let us = |x: f64| self.per_step_us(x);
        let members: Vec<String> = self
            .force_member_s
            .iter()
            .map(|&m| format!("{:.1}", us(m)))
            .collect();
        let rest = self.step_s - self.kick_s - self.rebuild_s - self.force_pass_s;
        format!(
            "{:.1} | {:.1} | {:.1} | {:.1} | {} | {:.1} | {:.1}",
            us(self.step_s),
            us(self.kick_s),
            us(self.rebuild_s),
            us(self.force_slowest_s),
            members.join(" / "),
            us(self.force_pass_s - self.force_slowest_s),
            us(rest)
        )
    }
}

/// The columns of [`PhaseTimes::table_cells`].
pub const TABLE_COLUMNS: &str =
    "step | first half kick | rebuilds | force phase | members | serial in force pass | rest";

/// The Markdown rule under a header of `leading` columns, then
/// [`TABLE_COLUMNS`], then `trailing` columns.
pub fn table_rule(leading: usize, trailing: usize) -> String {
    let n = leading + TABLE_COLUMNS.split(" | ").count() + trailing;
    format!("|{}", "---|".repeat(n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_parts_add_up_per_step() {
        let t0 = Instant::now();
        let at = |us: u64| t0 + Duration::from_micros(us);
        let mut p = PhaseTimes::default();
        p.add_step([at(0), at(5), at(6), at(46), at(50)]);
        p.add_step([at(100), at(103), at(103), at(143), at(150)]);
        p.add_members(&[30e-6, 35e-6]);
        p.add_members(&[36e-6, 32e-6]);
        assert_eq!(p.steps, 2);
        assert!((p.per_step_us(p.kick_s) - 4.0).abs() < 1e-9);
        assert!((p.per_step_us(p.rebuild_s) - 0.5).abs() < 1e-9);
        assert!((p.per_step_us(p.force_pass_s) - 40.0).abs() < 1e-9);
        assert!((p.per_step_us(p.step_s) - 50.0).abs() < 1e-9);
        assert!((p.per_step_us(p.force_slowest_s) - 35.5).abs() < 1e-9);
        assert!((p.per_step_us(p.force_member_s[0]) - 33.0).abs() < 1e-9);
        assert!((p.per_step_us(p.force_member_s[1]) - 33.5).abs() < 1e-9);
        assert_eq!(PhaseTimes::default().per_step_us(1.0), 0.0);
        // Rest: (50 + 50) - (4 + 0.5 + 40) * 2 = 11 us over 2 steps.
        assert_eq!(
            p.table_cells(),
            "50.0 | 4.0 | 0.5 | 35.5 | 33.0 / 33.5 | 4.5 | 5.5"
        );
        assert_eq!(
            p.table_cells().split(" | ").count(),
            TABLE_COLUMNS.split(" | ").count()
        );
        assert_eq!(
            table_rule(2, 1),
            "|---|---|---|---|---|---|---|---|---|---|"
        );
    }
}

//! Running a study's jobs: a few at a time, and none started after Ctrl-C
//! or the study's deadline (`--deadline`); a running job always finishes,
//! so its record is whole.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// When a study may start another job: not after Ctrl-C, not after its deadline.
pub struct Gate<'a> {
    /// Ctrl-C.
    pub stop: &'a AtomicBool,
    /// No job starts after this instant.
    pub deadline: Option<Instant>,
}

impl Gate<'_> {
    /// Whether a job may start now.
    pub fn open(&self) -> bool {
        !self.stop.load(Ordering::SeqCst) && !self.past_deadline()
    }

    /// Whether the deadline has passed.
    pub fn past_deadline(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Why jobs were left: `deadline` or `interrupted`.
    pub fn reason(&self) -> &'static str {
        if self.past_deadline() {
            "deadline"
        } else {
            "interrupted"
        }
    }
}

/// Runs `f` on items `0..n`, `jobs` at a time, while the gate is open.
pub fn pool(n: usize, jobs: usize, gate: &Gate, f: &(dyn Fn(usize) + Sync)) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1).min(n) {
            s.spawn(|| loop {
                if !gate.open() {
                    break;
                }
                let k = next.fetch_add(1, Ordering::SeqCst);
                if k >= n {
                    break;
                }
                f(k);
            });
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn the_gate_closes_at_the_deadline_and_on_ctrl_c() {
        let stop = AtomicBool::new(false);
        let g = Gate {
            stop: &stop,
            deadline: Some(Instant::now() + Duration::from_secs(3600)),
        };
        assert!(g.open());
        let past = Gate {
            stop: &stop,
            deadline: Some(Instant::now()),
        };
        assert!(!past.open() && past.reason() == "deadline");
        stop.store(true, Ordering::SeqCst);
        assert!(!g.open() && g.reason() == "interrupted");
    }

    #[test]
    fn no_job_starts_after_the_deadline_and_the_running_one_finishes() {
        let stop = AtomicBool::new(false);
        let gate = Gate {
            stop: &stop,
            deadline: Some(Instant::now() + Duration::from_millis(1000)),
        };
        let (started, finished) = (AtomicUsize::new(0), AtomicUsize::new(0));
        pool(4, 1, &gate, &|_| {
            started.fetch_add(1, Ordering::SeqCst);
            std::thread::sleep(Duration::from_millis(1200));
            finished.fetch_add(1, Ordering::SeqCst);
        });
        assert_eq!((started.into_inner(), finished.into_inner()), (1, 1));
    }
}

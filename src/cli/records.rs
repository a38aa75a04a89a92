//! The flags every study takes for its records (`--records`, `--deadline`,
//! `--accept-mixed`, `--rerun-stale`), turned into
//! [`RecordsOptions`].

use crate::study::records::RecordsOptions;
use crate::study::StudyError;
use std::path::{Path, PathBuf};

/// Where a study's records go and how it resumes from them (docs/cluster.md,
/// "A study over several stops").
#[derive(Debug, Clone, clap::Args)]
pub struct RecordsArgs {
    /// The committed directory of the study: each finished job writes its record into
    /// `DIR/rows/<level>/` (a few kB), and the summary is written there too. A job whose
    /// record is there is not run again (default: the output directory).
    #[arg(long, value_name = "DIR")]
    pub records: Option<PathBuf>,
    /// Start no job after this much wall time (e.g. 2h30m, 45m, 90s): the running jobs
    /// finish, and the summary says "k of N runs". Run the same command again to go on.
    #[arg(long, value_parser = parse_deadline)]
    pub deadline: Option<std::time::Duration>,
    /// Summarize records that another engine made (a different engine fingerprint) with
    /// this binary's; the summary says so. Without it such a summary is refused.
    #[arg(long)]
    pub accept_mixed: bool,
    /// Run again the jobs whose records another engine made.
    #[arg(long)]
    pub rerun_stale: bool,
}

impl RecordsArgs {
    /// With `--emit-jobs`: the records' directory; the options of a local
    /// run are refused.
    pub fn emitted(&self) -> Result<Option<&Path>, StudyError> {
        let local = [
            ("--deadline", self.deadline.is_some()),
            ("--accept-mixed", self.accept_mixed),
            ("--rerun-stale", self.rerun_stale),
        ];
        if let Some((option, _)) = local.iter().find(|(_, given)| *given) {
            return Err(StudyError::BadOption {
                option,
                text: String::new(),
                reason: "applies to a local run, not to --emit-jobs (collect takes --accept-mixed; rerun stale jobs with the commands collect lists)".into(),
            });
        }
        Ok(self.records.as_deref())
    }

    /// The library's options.
    pub fn options(&self) -> RecordsOptions {
        RecordsOptions {
            dir: self.records.clone(),
            deadline: self.deadline,
            accept_mixed: self.accept_mixed,
            rerun_stale: self.rerun_stale,
        }
    }
}

/// Parses a wall-clock budget: hours, minutes and seconds, e.g. `2h30m`,
/// `45m`, `90s`, `1h5m30s`.
pub fn parse_deadline(text: &str) -> Result<std::time::Duration, String> {
    let bad = || format!("`{text}` is not a wall time; write e.g. 2h30m, 45m or 90s");
    let t = text.trim();
    if t.is_empty() {
        return Err(bad());
    }
    let (mut total, mut num, mut last) = (0.0f64, String::new(), 0usize);
    for c in t.chars() {
        if c.is_ascii_digit() || c == '.' {
            num.push(c);
            continue;
        }
        let (rank, scale) = match c {
            'h' => (1, 3600.0),
            'm' => (2, 60.0),
            's' => (3, 1.0),
            _ => return Err(bad()),
        };
        let v: f64 = num.parse().map_err(|_| bad())?;
        if rank <= last {
            return Err(bad());
        }
        (total, last) = (total + v * scale, rank);
        num.clear();
    }
    if !num.is_empty() || !total.is_finite() {
        return Err(bad());
    }
    Ok(std::time::Duration::from_secs_f64(total))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_deadline_is_hours_minutes_and_seconds() {
        let s = |t: &str| parse_deadline(t).map(|d| d.as_secs_f64());
        assert_eq!(s("2h30m"), Ok(9000.0));
        assert_eq!(s("45m"), Ok(2700.0));
        assert_eq!(s("90s"), Ok(90.0));
        assert_eq!(s("1h5m30s"), Ok(3930.0));
        assert_eq!(s("1.5h"), Ok(5400.0));
        assert_eq!(s("0s"), Ok(0.0));
        for bad in ["", "5", "2x", "30m2h", "h", "1h1h", "-1h"] {
            let e = parse_deadline(bad).unwrap_err();
            assert!(e.contains("write e.g. 2h30m"), "{bad}: {e}");
        }
    }
}

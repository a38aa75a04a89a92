//! `--window a..b` and `--every N` of the commands that read frames
//! (`slope-topo analyze`, `slope-topo export`): which recorded frames a time
//! or a time range selects.

use super::{Log, ReplayError};
use crate::record::{ns_to_time, time_to_ns, Topic};

/// `--window`: one time (the nearest recorded frame) or a range `a..b` (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WindowSpec {
    /// The frame nearest this time, s.
    At(f64),
    /// Every frame with time in `[a, b]`, s.
    Range(f64, f64),
}

impl std::str::FromStr for WindowSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let t = |v: &str| {
            let x = crate::units::parse_time(v)?;
            if x < 0.0 {
                return Err(format!(
                    "`{v}`: a log's times start at 0 s; give a time >= 0, e.g. 0.2s"
                ));
            }
            Ok(x)
        };
        match s.split_once("..") {
            Some((a, b)) => {
                // An open end runs to the start or the end of the log.
                let a = if a.trim().is_empty() { 0.0 } else { t(a)? };
                let b = if b.trim().is_empty() { 1e9 } else { t(b)? };
                if b < a {
                    return Err(format!(
                        "`{s}`: the range end comes before its start; write e.g. 0.2s..1.0s"
                    ));
                }
                Ok(WindowSpec::Range(a, b))
            }
            None => Ok(WindowSpec::At(t(s)?)),
        }
    }
}

impl std::fmt::Display for WindowSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            WindowSpec::At(t) => write!(f, "{t} s"),
            WindowSpec::Range(a, b) => write!(f, "{a} s..{b} s"),
        }
    }
}

/// A window that selects no frame.
#[derive(Debug, thiserror::Error)]
pub enum SelectError {
    /// Reading the log failed, the window lies outside it, or it has no particle frames.
    #[error(transparent)]
    Replay(#[from] ReplayError),
    /// The window lies inside the log but between two recorded frames.
    #[error("window {window} holds no recorded frame; the log's frames span [{first:.6} s, {last:.6} s]")]
    NoFrames {
        /// The window as given.
        window: String,
        /// First frame time, s.
        first: f64,
        /// Last frame time, s.
        last: f64,
    },
}

/// The error for a log without messages on `topic`, naming the topics it has.
pub fn missing_topic(log: &Log, topic: Topic) -> ReplayError {
    let recorded = log
        .topics()
        .iter()
        .filter(|t| t.message_count > 0)
        .map(|t| t.name.as_str())
        .collect::<Vec<_>>()
        .join(", ");
    ReplayError::MissingTopic {
        path: log.path().display().to_string(),
        topic: topic.name(),
        short: topic.short_name(),
        recorded,
    }
}

/// The log times (ns, ascending) of the particle frames `spec` selects,
/// then every `every`th of them (0 counts as 1).
pub fn select_frames(log: &Log, spec: WindowSpec, every: usize) -> Result<Vec<u64>, SelectError> {
    Ok(select(log, spec)?
        .into_iter()
        .step_by(every.max(1))
        .collect())
}

/// The frame times (ns) of the window, before `--every`.
fn select(log: &Log, spec: WindowSpec) -> Result<Vec<u64>, SelectError> {
    let times = log.frame_times(Topic::Particles)?;
    let (Some(&first), Some(&last)) = (times.first(), times.last()) else {
        return Err(missing_topic(log, Topic::Particles).into());
    };
    let (a, b) = log.time_range();
    let outside = |s: f64, e: f64| ReplayError::WindowOutside {
        start_ns: time_to_ns(s).unwrap_or(0),
        end_ns: time_to_ns(e).unwrap_or(u64::MAX),
        log_start_ns: a,
        log_end_ns: b,
    };
    match spec {
        WindowSpec::At(t) => {
            // nearest frame, but only within half a frame interval of the recorded frames
            let gap = if times.len() > 1 {
                (last - first) / (times.len() as u64 - 1)
            } else {
                0
            };
            let tn = time_to_ns(t.max(0.0)).unwrap_or(u64::MAX);
            if t < 0.0 || tn + gap / 2 < first || tn > last.saturating_add(gap / 2) {
                return Err(outside(t, t).into());
            }
            let i = times.partition_point(|&x| x < tn);
            let best = match (i.checked_sub(1).map(|j| times[j]), times.get(i).copied()) {
                (Some(x), Some(y)) => {
                    if tn - x <= y - tn {
                        x
                    } else {
                        y
                    }
                }
                (x, y) => x.or(y).unwrap_or(first),
            };
            Ok(vec![best])
        }
        WindowSpec::Range(s, e) => {
            // frame times jitter a little around the nominal grid (dt need not divide the
            // frame interval): a quarter frame of slack at both ends keeps "..0.1s" inclusive
            let gap = if times.len() > 1 {
                (last - first) / (times.len() as u64 - 1)
            } else {
                0
            };
            let sn = time_to_ns(s.max(0.0)).unwrap_or(0).saturating_sub(gap / 4);
            let en = time_to_ns(e).unwrap_or(u64::MAX).saturating_add(gap / 4);
            let sel: Vec<u64> = times
                .iter()
                .copied()
                .filter(|&x| sn <= x && x <= en)
                .collect();
            if sel.is_empty() {
                if en < first || sn > last {
                    return Err(outside(s, e).into());
                }
                return Err(SelectError::NoFrames {
                    window: spec.to_string(),
                    first: ns_to_time(first),
                    last: ns_to_time(last),
                });
            }
            Ok(sel)
        }
    }
}

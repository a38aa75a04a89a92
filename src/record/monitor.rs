//! The monitoring points of `/dem/stats` (`Scene.monitors`), read the same
//! way from every schema version. Schema v3 writes one
//! [`pb::MonitorReading`] per monitor, its mean absent for an empty disc;
//! schemas v1-v2 wrote `monitor_vx` / `monitor_vy` with 0 for an empty disc
//! and the count beside them in `monitor_count`.

use super::pb;

/// Monitor `k` of `stats`: the particles in its disc and their mean
/// velocity, `None` when the frame has no reading for it. The mean is absent
/// when the disc is empty, also in older logs, whose 0 for an empty disc
/// said nothing about a grain (a v1-v2 frame without counts keeps its means).
pub fn reading(stats: &pb::FrameStats, k: usize) -> Option<pb::MonitorReading> {
    if !stats.monitors.is_empty() {
        return stats.monitors.get(k).copied();
    }
    let (vx, vy) = (*stats.monitor_vx.get(k)?, *stats.monitor_vy.get(k)?);
    let count = stats.monitor_count.get(k).copied();
    let filled = count != Some(0);
    Some(pb::MonitorReading {
        count: count.unwrap_or(0),
        vx: filled.then_some(vx),
        vy: filled.then_some(vy),
    })
}

/// The reading of a disc holding `count` particles whose velocities sum to
/// `sum` (m/s): the mean only when the disc is not empty.
pub fn from_sum(sum: [f64; 2], count: u32) -> pb::MonitorReading {
    let mean = |s: f64| (count > 0).then(|| s / count as f64);
    pb::MonitorReading {
        count,
        vx: mean(sum[0]),
        vy: mean(sum[1]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_disc_has_no_mean_in_any_schema_version() {
        let v3 = pb::FrameStats {
            monitors: vec![from_sum([0.0, 0.0], 0), from_sum([0.5, -1.0], 2)],
            ..Default::default()
        };
        assert_eq!(reading(&v3, 0).unwrap().vy, None);
        let full = reading(&v3, 1).unwrap();
        assert_eq!((full.count, full.vx, full.vy), (2, Some(0.25), Some(-0.5)));
        assert_eq!(reading(&v3, 2), None, "no third monitor");
        // Schema v2: 0 written for the empty disc, the count beside it.
        let v2 = pb::FrameStats {
            monitor_vx: vec![0.0, 0.25],
            monitor_vy: vec![0.0, -0.5],
            monitor_count: vec![0, 2],
            ..Default::default()
        };
        assert_eq!(reading(&v2, 0).unwrap().vy, None, "v2's 0 is no reading");
        assert_eq!(reading(&v2, 1), Some(full));
        // Without counts, the means are all there is.
        let uncounted = pb::FrameStats {
            monitor_vy: vec![-0.2],
            monitor_vx: vec![0.1],
            ..Default::default()
        };
        assert_eq!(reading(&uncounted, 0).unwrap().vy, Some(-0.2));
    }
}

//! Closest points on segments and boxes (particle–wall and particle–plate geometry).

/// Distance from `p` to the segment a–b and the closest point on it.
#[inline]
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> (f64, [f64; 2]) {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let len2 = abx * abx + aby * aby;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = [a[0] + t * abx, a[1] + t * aby];
    (((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2)).sqrt(), c)
}

/// Closest point on the boundary of the axis-aligned box [x0, x1] × [y0, y1]
/// to `p` when `p` is outside, or the nearest face point when inside.
/// Returns (signed distance: negative inside, closest point).
#[inline]
pub fn box_distance(p: [f64; 2], x0: f64, x1: f64, y0: f64, y1: f64) -> (f64, [f64; 2]) {
    let cx = p[0].clamp(x0, x1);
    let cy = p[1].clamp(y0, y1);
    if cx != p[0] || cy != p[1] {
        let d = ((p[0] - cx).powi(2) + (p[1] - cy).powi(2)).sqrt();
        return (d, [cx, cy]);
    }
    // Inside: push out through the nearest face.
    let faces = [
        (p[0] - x0, [x0, p[1]]),
        (x1 - p[0], [x1, p[1]]),
        (p[1] - y0, [p[0], y0]),
        (y1 - p[1], [p[0], y1]),
    ];
    let mut best = faces[0];
    for f in &faces[1..] {
        if f.0 < best.0 {
            best = *f;
        }
    }
    (-best.0, best.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn segment_cases() {
        let (d, c) = segment_distance([0.5, 1.0], [0.0, 0.0], [1.0, 0.0]);
        assert_eq!((d, c), (1.0, [0.5, 0.0]));
        let (d, c) = segment_distance([2.0, 0.0], [0.0, 0.0], [1.0, 0.0]);
        assert_eq!((d, c), (1.0, [1.0, 0.0]));
    }
    #[test]
    fn box_cases() {
        let (d, c) = box_distance([0.5, -1.0], 0.0, 1.0, 0.0, 1.0);
        assert_eq!((d, c), (1.0, [0.5, 0.0]));
        let (d, c) = box_distance([0.5, 0.1], 0.0, 1.0, 0.0, 1.0);
        assert!((d + 0.1).abs() < 1e-15 && c == [0.5, 0.0]);
    }
}

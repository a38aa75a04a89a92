//! Quantities with units at the command line: SI inside, `mm`, `ms`, `us`
//! and `s` accepted at the edges.

/// Parse a time: `0.6s`, `600ms`, `2us`, `1e-3` (seconds).
pub fn parse_time(text: &str) -> Result<f64, String> {
    parse_with(
        text,
        &[
            ("ms", 1e-3),
            ("us", 1e-6),
            ("µs", 1e-6),
            ("ns", 1e-9),
            ("s", 1.0),
        ],
        "time",
        "0.6s, 600ms or 0.6",
    )
}

/// Parse a length: `52.5mm`, `0.05m`, `0.05` (metres).
pub fn parse_length(text: &str) -> Result<f64, String> {
    parse_with(
        text,
        &[("mm", 1e-3), ("um", 1e-6), ("cm", 1e-2), ("m", 1.0)],
        "length",
        "52.5mm or 0.0525",
    )
}

fn parse_with(text: &str, units: &[(&str, f64)], what: &str, example: &str) -> Result<f64, String> {
    let t = text.trim();
    let (num, scale) = units
        .iter()
        .find_map(|(u, s)| t.strip_suffix(u).map(|n| (n.trim(), *s)))
        .unwrap_or((t, 1.0));
    match num.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v * scale),
        _ => Err(format!("`{text}` is not a {what}; write e.g. {example}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn times_and_lengths() {
        assert_eq!(parse_time("0.6s").unwrap(), 0.6);
        assert!((parse_time("600ms").unwrap() - 0.6).abs() < 1e-15);
        assert_eq!(parse_time("2").unwrap(), 2.0);
        assert!(parse_time("abc").is_err());
        assert!(parse_time("nan").is_err());
        assert!((parse_length("52.5mm").unwrap() - 0.0525).abs() < 1e-15);
    }
}

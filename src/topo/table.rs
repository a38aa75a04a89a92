//! The numeric CSV tables `slope-topo ph` reads (points, distance matrices,
//! edges): one row per line, values separated by commas or whitespace, `#`
//! starts a comment, and an optional header line (a first line with no number).

use super::TopoError;
use anyhow::{Context, Result};
use std::path::Path;

/// A numeric table read from CSV: `rows × cols` values, row-major.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Number of columns (0 when there are no rows).
    pub cols: usize,
    /// Values, row-major.
    pub values: Vec<f64>,
    /// 1-based source line of each row.
    pub lines: Vec<usize>,
}

impl Table {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.lines.len()
    }
}

/// Parses CSV text (see the module doc). `file` names the source in errors.
pub fn parse_table(text: &str, file: &str) -> Result<Table, TopoError> {
    let err = |line: usize, message: String| TopoError::Parse {
        file: file.to_string(),
        line,
        message,
    };
    let mut t = Table {
        cols: 0,
        values: Vec::new(),
        lines: Vec::new(),
    };
    let mut first = true;
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        let body = raw.split('#').next().unwrap_or("").trim();
        if body.is_empty() {
            continue;
        }
        let fields: Vec<&str> = if body.contains(',') {
            body.split(',').map(str::trim).collect()
        } else {
            body.split_whitespace().collect()
        };
        if first && fields.iter().all(|f| f.parse::<f64>().is_err()) {
            first = false;
            continue; // header
        }
        first = false;
        if t.lines.is_empty() {
            t.cols = fields.len();
        } else if fields.len() != t.cols {
            return Err(err(
                line,
                format!(
                    "row has {} values but the first row (line {}) has {}; every row needs the same number of columns",
                    fields.len(),
                    t.lines[0],
                    t.cols
                ),
            ));
        }
        for (c, f) in fields.iter().enumerate() {
            let v: f64 = f.parse().map_err(|_| {
                err(
                    line,
                    if f.is_empty() {
                        format!("column {} is empty; give a number", c + 1)
                    } else {
                        format!(
                            "value '{f}' in column {} is not a number; fix or remove the line",
                            c + 1
                        )
                    },
                )
            })?;
            if !v.is_finite() {
                return Err(err(
                    line,
                    format!(
                        "value '{f}' in column {} is not finite; give a finite number",
                        c + 1
                    ),
                ));
            }
            t.values.push(v + 0.0);
        }
        t.lines.push(line);
    }
    Ok(t)
}

/// Reads and parses a CSV file.
pub fn read_table(path: &Path) -> Result<Table> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(parse_table(&text, &path.display().to_string())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_comments_and_separators() {
        let t = parse_table("# cloud\nx,y\n1, 2\n\n3 4 # tail\n", "f.csv");
        // mixing separators per line is allowed
        let t = t.unwrap();
        assert_eq!(
            (t.cols, t.values.clone(), t.lines.clone()),
            (2, vec![1.0, 2.0, 3.0, 4.0], vec![3, 5])
        );
    }

    #[test]
    fn errors_name_line_and_value() {
        let e = parse_table("1,2\n3,abc\n", "p.csv")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.csv:2") && e.contains("'abc'"), "{e}");
        let e = parse_table("1,2\n3\n", "p.csv").unwrap_err().to_string();
        assert!(
            e.contains("p.csv:2") && e.contains("same number of columns"),
            "{e}"
        );
        let e = parse_table("1,NaN\n", "p.csv").unwrap_err().to_string();
        assert!(e.contains("not finite"), "{e}");
        let e = parse_table("1,,2\n", "p.csv").unwrap_err().to_string();
        assert!(e.contains("empty"), "{e}");
    }
}

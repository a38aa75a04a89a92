//! `index.html` of a study: the claims table, each condition's statistics,
//! the study's figures, every run's row, and (for a study of one packing)
//! every figure of every run, all linked relative to the study directory
//! (the page works when the directory is moved or served). Plain HTML and
//! CSS, no scripts.

use crate::plot::svg::escape;
use std::fmt::Write as _;

/// A figure on the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Path relative to the study directory.
    pub path: String,
    /// Caption.
    pub caption: String,
}

/// A data file linked from the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Path relative to the study directory.
    pub path: String,
    /// Link text.
    pub label: String,
}

/// A table: headers and rows of cells (plain text).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Column headers.
    pub headers: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

/// A titled part of the page.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Paragraphs above the tables.
    pub text: Vec<String>,
    /// Tables.
    pub tables: Vec<Table>,
    /// Data files.
    pub links: Vec<Link>,
    /// Figures.
    pub figures: Vec<Figure>,
}

/// Everything on the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Page {
    /// Title.
    pub title: String,
    /// (label, value) lines about the study: command, packings, times, version.
    pub meta: Vec<(String, String)>,
    /// The parts, in order.
    pub sections: Vec<Section>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1400px;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:.3em .6em;text-align:left;vertical-align:top}\
th{background:#eee}dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}\
dt{font-weight:bold}dd{margin:0}figure{display:inline-block;margin:.5em;vertical-align:top;max-width:46%}\
figure img{max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}\
code{background:#f4f4f4;padding:0 .2em}";

fn table(s: &mut String, t: &Table) {
    s.push_str("<table>\n<thead><tr>");
    for h in &t.headers {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for r in &t.rows {
        s.push_str("<tr>");
        for c in r {
            let _ = write!(s, "<td>{}</td>", escape(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
}

/// The page as HTML.
pub fn index_html(p: &Page) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>",
        escape(&p.title)
    );
    let _ = writeln!(s, "<h1>{}</h1>", escape(&p.title));
    s.push_str("<dl>\n");
    for (k, v) in &p.meta {
        let _ = writeln!(s, "<dt>{}</dt><dd>{}</dd>", escape(k), escape(v));
    }
    s.push_str("</dl>\n");
    for sec in &p.sections {
        let _ = writeln!(s, "<h2>{}</h2>", escape(&sec.title));
        for t in &sec.text {
            let _ = writeln!(s, "<p>{}</p>", escape(t));
        }
        for t in &sec.tables {
            table(&mut s, t);
        }
        if !sec.links.is_empty() {
            let items: Vec<String> = sec
                .links
                .iter()
                .map(|l| format!("<a href=\"{}\">{}</a>", escape(&l.path), escape(&l.label)))
                .collect();
            let _ = writeln!(s, "<p>Data: {}</p>", items.join(" · "));
        }
        for f in &sec.figures {
            let _ = writeln!(
                s,
                "<figure><a href=\"{p}\"><img src=\"{p}\" alt=\"{c}\"></a><figcaption>{c}</figcaption></figure>",
                p = escape(&f.path),
                c = escape(&f.caption)
            );
        }
    }
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_holds_every_table_and_figure_escaped() {
        let page = Page {
            title: "t <1>".into(),
            meta: vec![("command".into(), "slope-sim study paper".into())],
            sections: vec![Section {
                title: "Runs".into(),
                text: vec!["a & b".into()],
                tables: vec![Table {
                    headers: vec!["position".into()],
                    rows: vec![vec!["B".into()], vec!["D".into()]],
                }],
                links: vec![],
                figures: vec![Figure {
                    path: "runs/literal/D/kinematics/speed_0.010s.svg".into(),
                    caption: "speed & more".into(),
                }],
            }],
        };
        let h = index_html(&page);
        assert_eq!(h.matches("<tr><td>").count(), 2);
        assert_eq!(h.matches("<img ").count(), 1);
        assert!(h.contains("src=\"runs/literal/D/kinematics/speed_0.010s.svg\""));
        assert!(
            h.contains("speed &amp; more") && h.contains("t &lt;1&gt;") && h.contains("a &amp; b")
        );
    }
}

//! `index.html` of a study: the table, the overview figure, and every figure
//! of every position, linked relative to the study directory (the page works
//! when the directory is moved or served). Plain HTML and CSS, no scripts.

use super::table::{Row, HEADERS};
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

/// One load position's part of the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Index into the rows.
    pub row: usize,
    /// Its figures, in order.
    pub figures: Vec<Figure>,
    /// Its data files.
    pub links: Vec<Link>,
}

/// Everything on the page.
#[derive(Debug, Clone, PartialEq)]
pub struct Page<'a> {
    /// Title.
    pub title: String,
    /// (label, value) lines about the run: command, source, times, version.
    pub meta: Vec<(String, String)>,
    /// The table.
    pub rows: &'a [Row],
    /// Figures across positions.
    pub overview: Vec<Figure>,
    /// Files of the whole study (summary.csv, …).
    pub links: Vec<Link>,
    /// One per position.
    pub sections: Vec<Section>,
}

const STYLE: &str = "body{font-family:sans-serif;margin:1.5em auto;max-width:1400px;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:.3em .6em;text-align:left}\
th{background:#eee}td.num{font-variant-numeric:tabular-nums}dl{display:grid;grid-template-columns:max-content auto;gap:.2em 1em}\
dt{font-weight:bold}dd{margin:0}figure{display:inline-block;margin:.5em;vertical-align:top;max-width:46%}\
figure img{max-width:100%;height:auto;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}\
.notes li{margin:.2em 0}code{background:#f4f4f4;padding:0 .2em}";

fn figure(s: &mut String, f: &Figure) {
    let _ = writeln!(
        s,
        "<figure><a href=\"{p}\"><img src=\"{p}\" alt=\"{c}\"></a><figcaption>{c}</figcaption></figure>",
        p = escape(&f.path),
        c = escape(&f.caption)
    );
}

fn links(s: &mut String, ls: &[Link]) {
    if ls.is_empty() {
        return;
    }
    let items: Vec<String> = ls
        .iter()
        .map(|l| format!("<a href=\"{}\">{}</a>", escape(&l.path), escape(&l.label)))
        .collect();
    let _ = writeln!(s, "<p>Data: {}</p>", items.join(" · "));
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

    s.push_str("<h2>Results</h2>\n<table id=\"summary\">\n<thead><tr>");
    for h in HEADERS {
        let _ = write!(s, "<th>{}</th>", escape(h));
    }
    s.push_str("</tr></thead>\n<tbody>\n");
    for r in p.rows {
        s.push_str("<tr>");
        for (k, c) in r.cells().iter().enumerate() {
            let class = if k == 0 { "" } else { " class=\"num\"" };
            let _ = write!(s, "<td{class}>{}</td>", escape(c));
        }
        s.push_str("</tr>\n");
    }
    s.push_str("</tbody>\n</table>\n");
    s.push_str(
        "<p>Every value in the table is measured from this study's logs: the slip angle (of the surface at \
         the last frame, and of the first surface found, at the onset of failure) and the time the \
         surface forms by the slip detection of <code>slope-topo kinematics</code>, the early warning by \
         <code>slope-topo analyze</code> (lead = formation time − trigger time; positive means the warning came \
         first), E's peaks from the mean y-velocity of the particles near E. Only the paper's angle column is \
         quoted (Zhang et al., §3.3).</p>\n",
    );
    let notes: Vec<String> = p
        .rows
        .iter()
        .flat_map(|r| {
            r.notes()
                .into_iter()
                .map(move |n| format!("{}: {n}", r.position))
        })
        .collect();
    if !notes.is_empty() {
        s.push_str("<ul class=\"notes\">\n");
        for n in notes {
            let _ = writeln!(s, "<li>{}</li>", escape(&n));
        }
        s.push_str("</ul>\n");
    }
    links(&mut s, &p.links);
    if !p.overview.is_empty() {
        s.push_str("<h2>All positions</h2>\n");
        for f in &p.overview {
            figure(&mut s, f);
        }
    }
    for sec in &p.sections {
        let Some(r) = p.rows.get(sec.row) else {
            continue;
        };
        let _ = writeln!(
            s,
            "<h2 id=\"position-{l}\">Position {l} (x = {x:.1} mm)</h2>\n<p>Recording: {st}.</p>",
            l = escape(&r.position),
            x = r.x_m * 1e3,
            st = escape(&r.run_status)
        );
        links(&mut s, &sec.links);
        for f in &sec.figures {
            figure(&mut s, f);
        }
    }
    s.push_str("</body>\n</html>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn page_has_a_row_per_position_and_every_figure() {
        let rows = vec![Row::new("B", -0.0625), Row::new("D", -0.0825)];
        let page = Page {
            title: "t <1>".into(),
            meta: vec![("command".into(), "slope-sim study paper".into())],
            rows: &rows,
            overview: vec![Figure {
                path: "E_velocity.svg".into(),
                caption: "E".into(),
            }],
            links: vec![],
            sections: vec![Section {
                row: 1,
                figures: vec![Figure {
                    path: "D/kinematics/speed_0.010s.svg".into(),
                    caption: "speed & more".into(),
                }],
                links: vec![],
            }],
        };
        let h = index_html(&page);
        assert_eq!(h.matches("<tr><td>").count(), 2);
        assert_eq!(h.matches("<img ").count(), 2);
        assert!(h.contains("src=\"D/kinematics/speed_0.010s.svg\""));
        assert!(h.contains("speed &amp; more") && h.contains("t &lt;1&gt;"));
        assert!(h.contains("<td class=\"num\">none</td>"), "D's paper angle");
    }
}

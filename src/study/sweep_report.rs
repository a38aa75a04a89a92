//! A sweep's files: `rows.csv` (every run, with its level and its packing's
//! ψ6), `packings.csv`, `levels.json`, `levels.md` (the table a user reads),
//! `effects.svg` (the tornado of each level's change against the base with
//! its interval: A − C, C − A exit depth and D's face-slip rate), `scatter.svg` (the between-packing angle sd
//! per position and level); and the machine's part: `walls.md` and
//! `walls.json` (each level's wall time, the rule's pick) and `pareto.svg`
//! (wall time against the change); with accuracy rule v2, `floor.md` and
//! `floor.json`. The same records give the same bytes in
//! every file but the machine's three.

use super::figures::COLORS;
use super::floor_rule::{floor_md, pick_text, FloorTable};
use super::order::PackingOrder;
use super::records::Provenance;
use super::row::to_csv;
use super::sweep::{Sweep, SweepRow};
use super::sweep_stats::{Kind, LevelSummary, LevelTable, StatRow, Walls};
use super::StudyError;
use crate::plot::charts::title;
use crate::plot::svg::{Color, Document, Style, TextAnchor, TextStyle};
use crate::plot::{Axes, Rect};
use std::path::Path;

fn write_file(path: &Path, text: &str) -> Result<(), StudyError> {
    Ok(crate::files::write_text(path, text)?)
}

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |x| x.to_string())
}

/// `rows.csv`: the level, the factor and the packing's ψ6 before each run's columns.
pub fn rows_csv(rows: &[SweepRow]) -> String {
    let runs: Vec<_> = rows.iter().map(|r| r.row.clone()).collect();
    let csv = to_csv(&runs);
    let mut lines = csv.lines();
    let mut out = format!(
        "level,factor,psi6_mean,psi6_above_0_9,{}\n",
        lines.next().unwrap_or_default()
    );
    for (r, line) in rows.iter().zip(lines) {
        out += &format!(
            "{},{},{},{},{line}\n",
            r.level,
            r.factor,
            opt(r.psi6_mean),
            opt(r.psi6_above_0_9)
        );
    }
    out
}

fn unit(k: Kind) -> &'static str {
    match k {
        Kind::Angle => "°",
        Kind::Rate => "",
        Kind::Time => " s",
        Kind::Velocity => " m/s",
        Kind::Count => "",
        Kind::Depth => " d",
    }
}

fn num(k: Kind, v: f64) -> String {
    match k {
        Kind::Angle => format!("{v:.1}"),
        Kind::Rate => format!("{v:.2}"),
        Kind::Time => format!("{v:.4}"),
        Kind::Velocity => format!("{v:.4}"),
        Kind::Count => format!("{v:.1}"),
        Kind::Depth => format!("{v:.1}"),
    }
}

fn with_ci(k: Kind, m: Option<f64>, ci: Option<(f64, f64)>) -> String {
    match (m, ci) {
        (Some(m), Some((lo, hi))) => {
            format!("{}{} [{}, {}]", num(k, m), unit(k), num(k, lo), num(k, hi))
        }
        (Some(m), None) => format!("{}{}", num(k, m), unit(k)),
        _ => "–".into(),
    }
}

fn stat<'a>(l: &'a LevelSummary, name: &str) -> Option<&'a StatRow> {
    l.stats.iter().find(|s| s.statistic == name)
}

fn reported<'a>(l: &'a LevelSummary, name: &str) -> Option<&'a StatRow> {
    l.reported.iter().find(|s| s.statistic == name)
}

fn runs_cell(l: &LevelSummary) -> String {
    if l.runs == l.planned {
        format!("{} ({})", l.runs, l.failed)
    } else {
        format!("{} of {} ({})", l.runs, l.planned, l.failed)
    }
}

/// `levels.md`: the headline table (angles, A − C, D's face-slip rate,
/// pooled sd, each with its change against the base), then every statistic.
pub fn levels_md(s: &Sweep, t: &LevelTable, prov: &Provenance) -> String {
    let mut md = format!(
        "# {}\n\n{}Condition `{}`, packings of seeds {}, one-at-a-time around `{}`; every change is paired by packing, with its bootstrap 95 % interval (rates: Wilson's for the level).\n\n",
        s.spec.title,
        prov.markdown(),
        s.condition.name(),
        s.spec.seeds,
        s.spec.base.name
    );
    md += "| level | factor | runs (failed) | A − C | change | C − A exit depth | change | D face slip | change | pooled angle sd | ψ6 |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
    for l in &t.levels {
        let ac = stat(l, "A - C");
        let depth = reported(l, "C - A exit depth");
        let d = stat(l, "face slip D");
        let rate = |r: Option<&StatRow>| match r {
            Some(r) => format!(
                "{} of {} {}",
                (r.mean.unwrap_or(0.0) * r.n as f64).round(),
                r.n,
                r.ci.map_or(String::new(), |(lo, hi)| format!("[{lo:.2}, {hi:.2}]"))
            ),
            None => "–".into(),
        };
        let mean_and_change = |r: Option<&StatRow>| match r {
            Some(r) => (
                with_ci(r.kind, r.mean, r.ci),
                with_ci(r.kind, r.change, r.change_ci),
            ),
            None => ("–".into(), "–".into()),
        };
        let (ac_mean, ac_change) = mean_and_change(ac);
        let (depth_mean, depth_change) = mean_and_change(depth);
        md += &format!(
            "| `{}` | {} | {} | {ac_mean} | {ac_change} | {depth_mean} | {depth_change} | {} | {} | {} | {} |\n",
            l.level,
            l.factor,
            runs_cell(l),
            rate(d),
            d.map_or("–".into(), |r| with_ci(Kind::Rate, r.change, r.change_ci)),
            l.pooled_angle_sd.map_or("–".into(), |v| format!("{v:.1}°")),
            l.psi6_mean.map_or("–".into(), |v| format!("{v:.3}")),
        );
    }
    if let Some(rule) = &t.rule {
        md += &format!(
            "\nRule (declared in the spec): {rule}. The pick, the fastest level that passes, is in `walls.md` with each level's wall time (the machine's).\n\n| level | passes | why |\n|---|---|---|\n"
        );
        for l in &t.levels {
            if let Some((ok, why)) = &l.rule {
                md += &format!(
                    "| `{}` | {} | {} |\n",
                    l.level,
                    if *ok { "yes" } else { "no" },
                    why
                );
            }
        }
    }
    md += "\n## Every statistic\n\n";
    md += &stats_table(t, |l| &l.stats);
    md += &reported_md(t);
    md += "\n## Model parts of each level\n\n";
    for l in &t.levels {
        md += &format!("- `{}`: {}\n", l.level, l.model);
    }
    md
}

/// The statistics table of one list: a row per level and statistic.
fn stats_table(t: &LevelTable, list: impl Fn(&LevelSummary) -> &[StatRow]) -> String {
    let mut md = String::from(
        "| level | statistic | n | mean [95 %] | sd | pairs | change [95 %] |\n|---|---|---|---|---|---|---|\n",
    );
    for l in &t.levels {
        for r in list(l) {
            md += &format!(
                "| `{}` | {} | {} | {} | {} | {} | {} |\n",
                l.level,
                r.statistic,
                r.n,
                with_ci(r.kind, r.mean, r.ci),
                r.sd.map_or("–".into(), |v| num(r.kind, v)),
                r.paired_n,
                with_ci(r.kind, r.change, r.change_ci)
            );
        }
    }
    md
}

/// The part of `levels.md` reported beside the rule's statistics: exit
/// depths and angles by exit kind, then the class counts.
fn reported_md(t: &LevelTable) -> String {
    let mut md = String::from(
        "\n## Reported beside them, in no rule\n\nThe exit depth below the crest (face slips; C − A paired within a packing over face slips of one exit kind at both), and the angle by exit kind (docs/paper-study.md, Sensitivity).\n\n",
    );
    md += &stats_table(t, |l| &l.reported);
    md += "\n## Classes\n\nRuns of each class at the last frame, face slips by their exit kind at formation.\n\n| level | position | runs of each class |\n|---|---|---|\n";
    for l in &t.levels {
        let mut positions: Vec<&str> = Vec::new();
        for c in &l.classes {
            if !positions.contains(&c.position.as_str()) {
                positions.push(&c.position);
            }
        }
        for p in positions {
            let cells: Vec<String> = l
                .classes
                .iter()
                .filter(|c| c.position == p)
                .map(|c| format!("{} {}", c.class, c.runs))
                .collect();
            md += &format!("| `{}` | {p} | {} |\n", l.level, cells.join(", "));
        }
    }
    md
}

/// `walls.md`: each level's wall time on one core per run, and with a
/// rule its pick, the fastest level that passes. With accuracy rule v2
/// (`floor`), the v1 rule's pick is reported beside the declared one.
pub fn walls_md(
    s: &Sweep,
    t: &LevelTable,
    w: &Walls,
    floor: Option<&FloorTable>,
    prov: &Provenance,
) -> String {
    let mut md = format!(
        "# {}: wall times\n\n{}The summed wall time of each level's runs, one core each, as the runs noted it on the machines that ran them.\n\n| level | runs | wall (core-s) | passes the rule |\n|---|---|---|---|\n",
        s.spec.title,
        prov.markdown()
    );
    for (l, lw) in t.levels.iter().zip(&w.levels) {
        md += &format!(
            "| `{}` | {} | {} | {} |\n",
            l.level,
            runs_cell(l),
            lw.wall_s.map_or("–".into(), |w| format!("{w:.0}")),
            match &l.rule {
                Some((true, _)) => "yes",
                Some((false, _)) => "no",
                None => "–",
            }
        );
    }
    let v1_pick = w.pick.as_deref().unwrap_or("none passes");
    match (t.rule.is_some(), floor) {
        (true, None) => {
            md += &format!(
                "\nPick (the fastest level that passes the rule of `levels.md`): **{v1_pick}**.\n"
            )
        }
        (true, Some(f)) => {
            md += &format!(
                "\nThe spec's pick is accuracy rule v2's (`floor.md`): **{}**. Reported beside it, the fastest level that passes the v1 rule of `levels.md`: {v1_pick}.\n",
                pick_text(f)
            )
        }
        (false, _) => {}
    }
    md
}

/// `packings.csv`: each packing's hexatic order.
pub fn packings_csv(order: &[PackingOrder]) -> String {
    let mut s = String::from("packing,seed,psi6_mean,psi6_above_0_9\n");
    for o in order {
        s += &format!(
            "{},{},{},{}\n",
            o.packing, o.seed, o.psi6_mean, o.psi6_above_0_9
        );
    }
    s
}

/// One bar of an interval panel: a name, a value and its interval.
type Bar = (String, Option<f64>, Option<(f64, f64)>);

/// One panel of horizontal interval bars, a row per level, with a zero line.
fn interval_panel(doc: &mut Document, r: Rect, title: &str, xlabel: &str, items: &[Bar]) {
    let lo = items
        .iter()
        .filter_map(|i| i.2.map(|c| c.0).or(i.1))
        .fold(0.0f64, f64::min);
    let hi = items
        .iter()
        .filter_map(|i| i.2.map(|c| c.1).or(i.1))
        .fold(0.0f64, f64::max);
    let pad = 0.1 * (hi - lo).max(1e-9);
    let n = items.len().max(1) as f64;
    // Rows from the top in the given order: row k's centre at n − k − ½.
    let a = Axes::new(r, (lo - pad, hi + pad), (0.0, n));
    let ts = TextStyle {
        size: 13.0,
        anchor: TextAnchor::Middle,
        ..Default::default()
    };
    doc.text(r.x + r.w / 2.0, r.y - 10.0, title, &ts);
    doc.line(
        a.px(0.0),
        r.y,
        a.px(0.0),
        r.y + r.h,
        &Style::stroke(Color(150, 150, 150), 1.0),
    );
    let ls = TextStyle {
        size: 11.0,
        anchor: TextAnchor::End,
        ..Default::default()
    };
    for (k, (name, m, ci)) in items.iter().enumerate() {
        let y = a.py(n - k as f64 - 0.5);
        doc.text(r.x - 6.0, y + 4.0, name, &ls);
        if let Some((l, h)) = ci {
            let c = if *l > 0.0 || *h < 0.0 {
                COLORS[3]
            } else {
                COLORS[0]
            };
            doc.line(a.px(*l), y, a.px(*h), y, &Style::stroke(c, 3.0));
        }
        if let Some(m) = m {
            doc.circle(a.px(*m), y, 4.0, &Style::fill(Color::BLACK));
        }
    }
    a.frame(doc);
    a.x_axis(doc, xlabel);
}

/// `effects.svg`: the tornado of each level's change against the base, a
/// row per level: A − C, C − A exit depth (which the geometry does not set)
/// and D's face-slip rate; red where the interval excludes 0.
pub fn effects_svg(t: &LevelTable) -> String {
    let levels: Vec<&LevelSummary> = t.levels.iter().skip(1).collect();
    let h = 28.0 * levels.len().max(1) as f64;
    let (left, w, gap) = (200.0, 330.0, 200.0);
    let mut doc = Document::new(left + 3.0 * w + 2.0 * gap + 60.0, h + 110.0);
    let items =
        |find: for<'a> fn(&'a LevelSummary, &str) -> Option<&'a StatRow>, name: &str| -> Vec<Bar> {
            levels
                .iter()
                .map(|l| {
                    let s = find(l, name);
                    (
                        l.level.clone(),
                        s.and_then(|s| s.change),
                        s.and_then(|s| s.change_ci),
                    )
                })
                .collect()
        };
    let panels: [(&str, &str, Vec<Bar>); 3] = [
        (
            "change of A − C against the base (95 %)",
            "degrees",
            items(stat, "A - C"),
        ),
        (
            "change of C − A exit depth (95 %)",
            "grain diameters d",
            items(reported, "C - A exit depth"),
        ),
        (
            "change of D's face-slip rate (95 %)",
            "rate",
            items(stat, "face slip D"),
        ),
    ];
    for (k, (title, xlabel, bars)) in panels.iter().enumerate() {
        let r = Rect {
            x: left + k as f64 * (w + gap),
            y: 40.0,
            w,
            h,
        };
        interval_panel(&mut doc, r, title, xlabel, bars);
    }
    doc.finish()
}

/// `scatter.svg`: the between-packing sd of the angle at each position, per
/// level: which factor carries the scatter.
pub fn scatter_svg(t: &LevelTable) -> String {
    let n = t.levels.len().max(1);
    let (left, top, w, h) = (70.0, 50.0, 60.0 * n as f64 + 40.0, 360.0);
    let mut doc = Document::new(left + w + 160.0, top + h + 180.0);
    let max = t
        .levels
        .iter()
        .flat_map(|l| l.stats.iter())
        .filter(|s| s.kind == Kind::Angle && s.statistic.starts_with("angle "))
        .filter_map(|s| s.sd)
        .fold(1.0f64, f64::max);
    let a = Axes::new(
        Rect {
            x: left,
            y: top,
            w,
            h,
        },
        (-0.5, n as f64 - 0.5),
        (0.0, 1.1 * max),
    );
    title(
        &mut doc,
        left + w / 2.0,
        25.0,
        "Between-packing sd of the slip angle, per position and level",
    );
    let positions = ["A", "B", "C", "D"];
    for (k, l) in t.levels.iter().enumerate() {
        for (pi, p) in positions.iter().enumerate() {
            if let Some(sd) = stat(l, &format!("angle {p}")).and_then(|s| s.sd) {
                doc.circle(
                    a.px(k as f64 - 0.2 + 0.13 * pi as f64),
                    a.py(sd),
                    4.5,
                    &Style::fill(COLORS[pi]),
                );
            }
        }
        let ls = TextStyle {
            size: 11.0,
            anchor: TextAnchor::End,
            rotate: -45.0,
            ..Default::default()
        };
        doc.text(a.px(k as f64), top + h + 14.0, &l.level, &ls);
    }
    for (pi, p) in positions.iter().enumerate() {
        let y = top + 20.0 + 20.0 * pi as f64;
        doc.circle(left + w + 30.0, y, 5.0, &Style::fill(COLORS[pi]));
        doc.text(left + w + 42.0, y + 4.0, p, &TextStyle::default());
    }
    a.frame(&mut doc);
    a.y_axis(&mut doc, "sd of the angle over packings (°)");
    doc.finish()
}

/// `pareto.svg`: each level's wall time (x, log) against its A − C change
/// with the interval (y).
pub fn pareto_svg(t: &LevelTable, w: &Walls) -> String {
    // (log10 wall, the level's bar)
    let pts: Vec<(f64, Bar)> = t
        .levels
        .iter()
        .zip(&w.levels)
        .filter_map(|(l, lw)| {
            let s = stat(l, "A - C");
            Some((
                lw.wall_s?.max(1e-3).log10(),
                (
                    l.level.clone(),
                    s.and_then(|s| s.change),
                    s.and_then(|s| s.change_ci),
                ),
            ))
        })
        .collect();
    let (left, top, w, h) = (80.0, 50.0, 620.0, 380.0);
    let mut doc = Document::new(left + w + 40.0, top + h + 70.0);
    let xs = pts.iter().map(|p| p.0);
    let (x0, x1) = (
        xs.clone().fold(f64::INFINITY, f64::min) - 0.1,
        xs.fold(f64::NEG_INFINITY, f64::max) + 0.1,
    );
    let ys = pts
        .iter()
        .flat_map(|(_, b)| [b.1, b.2.map(|c| c.0), b.2.map(|c| c.1)])
        .flatten();
    let y0 = ys.clone().fold(0.0f64, f64::min);
    let y1 = ys.fold(0.0f64, f64::max);
    let pad = 0.1 * (y1 - y0).max(1e-9);
    let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (0.0, 1.0) };
    let a = Axes::new(
        Rect {
            x: left,
            y: top,
            w,
            h,
        },
        (x0, x1),
        (y0 - pad, y1 + pad),
    );
    title(
        &mut doc,
        left + w / 2.0,
        25.0,
        "Wall time against the change of A − C from the reference (95 %)",
    );
    doc.line(
        left,
        a.py(0.0),
        left + w,
        a.py(0.0),
        &Style::stroke(Color(150, 150, 150), 1.0),
    );
    for (k, (x, (name, m, ci))) in pts.iter().enumerate() {
        let c = COLORS[k % COLORS.len()];
        if let Some((lo, hi)) = ci {
            doc.line(
                a.px(*x),
                a.py(*lo),
                a.px(*x),
                a.py(*hi),
                &Style::stroke(c, 2.0),
            );
        }
        if let Some(m) = m {
            doc.circle(a.px(*x), a.py(*m), 4.5, &Style::fill(c));
            doc.text(a.px(*x) + 7.0, a.py(*m) - 6.0, name, &TextStyle::default());
        }
    }
    a.frame(&mut doc);
    a.x_axis(&mut doc, "log10 wall time of the level's runs (core-s)");
    a.y_axis(&mut doc, "change of A − C (°)");
    doc.finish()
}

/// What a sweep's summary is made of.
pub struct Summary<'a> {
    /// Every run's row with a record.
    pub rows: &'a [SweepRow],
    /// The statistics per level.
    pub table: &'a LevelTable,
    /// The wall times and the v1 rule's pick.
    pub walls: &'a Walls,
    /// Accuracy rule v2's reading, with such a rule.
    pub floor: Option<&'a FloorTable>,
    /// Each packing's order.
    pub order: &'a [PackingOrder],
}

/// Writes every file of a sweep's summary into `d`.
pub fn write(d: &Path, s: &Sweep, sum: &Summary, prov: &Provenance) -> Result<(), StudyError> {
    let Summary {
        rows,
        table: t,
        walls: w,
        floor,
        order,
    } = *sum;
    crate::files::create_dir(d).map_err(StudyError::OutputDir)?;
    let json = |v: serde_json::Value| serde_json::to_string_pretty(&v).unwrap_or_default() + "\n";
    write_file(&d.join("rows.csv"), &rows_csv(rows))?;
    write_file(&d.join("packings.csv"), &packings_csv(order))?;
    write_file(
        &d.join("levels.json"),
        &json(serde_json::json!({
            "records": prov.json(),
            "levels": t.levels,
            "rule": t.rule,
        })),
    )?;
    write_file(&d.join("levels.md"), &levels_md(s, t, prov))?;
    write_file(&d.join("effects.svg"), &effects_svg(t))?;
    write_file(&d.join("scatter.svg"), &scatter_svg(t))?;
    write_file(&d.join("walls.md"), &walls_md(s, t, w, floor, prov))?;
    write_file(
        &d.join("walls.json"),
        &json(serde_json::to_value(w).unwrap_or_default()),
    )?;
    if s.spec.rule.is_some() {
        write_file(&d.join("pareto.svg"), &pareto_svg(t, w))?;
    }
    if let Some(f) = floor {
        write_file(
            &d.join("floor.md"),
            &format!("# {}\n\n{}{}", s.spec.title, prov.markdown(), floor_md(f)),
        )?;
        write_file(
            &d.join("floor.json"),
            &json(serde_json::json!({ "records": prov.json(), "floor_rule": f })),
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::sweep_stats::StatRow;

    fn level(name: &str, change: f64) -> LevelSummary {
        let stat = |statistic: &str| StatRow {
            statistic: statistic.into(),
            kind: Kind::Angle,
            n: 8,
            mean: Some(change),
            ci: Some((change - 1.0, change + 1.0)),
            sd: Some(1.0),
            paired_n: 8,
            change: Some(change),
            change_ci: Some((change - 1.0, change + 1.0)),
        };
        LevelSummary {
            level: name.into(),
            factor: "f".into(),
            model: String::new(),
            runs: 8,
            planned: 8,
            failed: 0,
            pooled_angle_sd: None,
            stats: vec![stat("A - C"), stat("face slip D")],
            reported: vec![stat("C - A exit depth")],
            classes: Vec::new(),
            psi6_mean: None,
            rule: None,
        }
    }

    #[test]
    fn the_effects_rows_lie_in_their_panel_from_the_top_in_order() {
        let names = ["first", "second", "third", "fourth"];
        let mut levels = vec![level("base", 0.0)];
        levels.extend(names.iter().enumerate().map(|(k, n)| level(n, k as f64)));
        let svg = effects_svg(&LevelTable { levels, rule: None });
        let panel = (40.0, 40.0 + 28.0 * names.len() as f64);
        let ys: Vec<f64> = names
            .iter()
            .map(|n| {
                let end = svg.find(&format!(">{n}</text>")).unwrap();
                let start = svg[..end].rfind("<text").unwrap();
                let tag = &svg[start..end];
                let y = tag.split("y=\"").nth(1).unwrap().split('"').next().unwrap();
                y.parse::<f64>().unwrap()
            })
            .collect();
        for (n, y) in names.iter().zip(&ys) {
            assert!(
                *y > panel.0 && *y < panel.1 + 4.0,
                "{n} drawn at y = {y}, outside its panel {panel:?}"
            );
        }
        assert!(ys.windows(2).all(|w| w[0] < w[1]), "not in order: {ys:?}");
    }
}

//! A study's outputs from its records: `rows.csv`, `summary.json`,
//! `summary.md`, `angles.svg` (and for one packing E's velocity figures),
//! the summary, and `index.html`. The same records give the same bytes: no
//! wall time (the command prints it), no path of the machine in the rows or
//! the summary, so a study collected from a scheduler's jobs writes the
//! summary of the same study run locally, byte for byte, a study resumed
//! from its records the summary of one run without a stop, and collecting
//! twice writes the same page. The page links each run's own figures
//! where its run directory (the cache) still holds them.

use super::claims::{self, RunFacts};
use super::figures::{self, Curve};
use super::html::{self, Figure, Link, Page, Section, Table};
use super::options::StudyOptions;
use super::records::{Done, Provenance};
use super::row::{to_csv, RunRow};
use super::summary::{self, ConditionSummary};
use super::StudyError;
use crate::record::CODE_VERSION;
use serde_json::json;
use std::path::Path;

fn write_file(path: &Path, text: &str) -> Result<(), StudyError> {
    Ok(crate::files::write_text(path, text)?)
}

fn rel(base: &Path, path: &Path) -> String {
    let p = path.strip_prefix(base).unwrap_or(path);
    p.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// The SVG files of `dir`, by name.
fn svgs(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    v.sort();
    v
}

fn deg(v: Option<f64>) -> String {
    v.map_or("–".into(), |a| format!("{a:.1}°"))
}

fn sec(v: Option<f64>) -> String {
    v.map_or("–".into(), |t| format!("{t:.3} s"))
}

fn peak(t: Option<f64>, v: Option<f64>) -> String {
    match (t, v) {
        (Some(t), Some(v)) => format!("{:+.1} mm/s at {t:.3} s", v * 1e3),
        _ => "–".into(),
    }
}

/// The table of every run.
fn runs_table(rows: &[RunRow]) -> Table {
    Table {
        headers: [
            "condition",
            "packing",
            "position",
            "mechanism (last frame)",
            "slip angle at formation",
            "formed",
            "1 d / 3 d",
            "at the last frame",
            "bond line",
            "paper",
            "E grains (left)",
            "E up",
            "E down",
            "warning",
            "lead",
            "recording",
        ]
        .map(String::from)
        .to_vec(),
        rows: rows
            .iter()
            .map(|r| {
                vec![
                    r.condition.clone(),
                    r.seed.map_or("given".into(), |s| s.to_string()),
                    r.position.clone(),
                    r.class.clone().unwrap_or_else(|| "n/a".into()),
                    deg(r.angle_deg),
                    sec(r.formed_s),
                    format!("{} / {}", deg(r.angle_1d_deg), deg(r.angle_3d_deg)),
                    deg(r.final_angle_deg),
                    deg(r.bond_line_deg),
                    r.paper_angle_deg()
                        .map_or("none".into(), |a| format!("{a:.0}°")),
                    format!(
                        "{} ({})",
                        r.e_grains.map_or("–".into(), |n| n.to_string()),
                        r.e_left_at_end.map_or("–".into(), |n| n.to_string())
                    ),
                    peak(r.e_up_s, r.e_up_m_s),
                    peak(r.e_down_s, r.e_down_m_s),
                    match (&r.warning_s, &r.warning_note) {
                        (Some(t), _) => format!("{t:.3} s ({})", r.warning_indicators.join(", ")),
                        (None, Some(n)) => n.clone(),
                        (None, None) => "no trigger".into(),
                    },
                    r.lead_s.map_or("–".into(), |l| format!("{l:+.3} s")),
                    if r.problems.is_empty() {
                        r.run_status.clone()
                    } else {
                        format!("{}; {}", r.run_status, r.problems.join("; "))
                    },
                ]
            })
            .collect(),
    }
}

fn claims_table(table: &[claims::ClaimV2]) -> Table {
    Table {
        headers: [
            "condition",
            "the paper's claim",
            "null or control",
            "measured",
            "p (Holm)",
            "verdict",
        ]
        .map(String::from)
        .to_vec(),
        rows: table
            .iter()
            .map(|c| {
                vec![
                    c.condition.clone(),
                    c.claim.clone(),
                    c.null.clone(),
                    c.measured.clone(),
                    c.tests_text(),
                    c.verdict.as_str().to_uppercase(),
                ]
            })
            .collect(),
    }
}

fn positions_table(c: &ConditionSummary) -> Table {
    Table {
        headers: [
            "position",
            "runs",
            "mechanisms at the last frame",
            "face slips (Wilson 95 %)",
            "angle at formation: mean [bootstrap 95 %] (n)",
            "sd",
            "paper",
        ]
        .map(String::from)
        .to_vec(),
        rows: c
            .positions
            .iter()
            .map(|p| {
                vec![
                    p.position.clone(),
                    p.runs.to_string(),
                    p.classes
                        .iter()
                        .map(|(k, v)| format!("{k} {v}"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    match p.face_slip.ci {
                        Some((lo, hi)) => {
                            format!("{}/{} [{lo:.2}, {hi:.2}]", p.face_slip.k, p.face_slip.n)
                        }
                        None => "–".into(),
                    },
                    match (p.angle.mean, p.angle.ci) {
                        (Some(m), Some((lo, hi))) => {
                            format!("{m:.1}° [{lo:.1}, {hi:.1}] ({})", p.angle.n)
                        }
                        (Some(m), None) => format!("{m:.1}° ({})", p.angle.n),
                        _ => format!("– ({})", p.angle.n),
                    },
                    p.angle.sd.map_or("–".into(), |s| format!("{s:.1}°")),
                    p.paper_deg.map_or("no slip".into(), |a| format!("{a:.0}°")),
                ]
            })
            .collect(),
    }
}

/// Writes every output of the study: the summary (`rows.csv`,
/// `summary.md`, `summary.json`, `angles.svg`, and for one packing the E
/// velocity figures) into `o.out` and the records' directory, and
/// `index.html` into `o.out`. `missing`: the planned runs without a result
/// (label and reason), which no statistic holds.
pub fn write(
    o: &StudyOptions,
    done: &[Done],
    missing: &[String],
    prov: &Provenance,
    interrupted: bool,
) -> Result<(), StudyError> {
    let rows: Vec<RunRow> = done.iter().map(|d| d.row().clone()).collect();
    let rows = rows.as_slice();
    let lacks = (!missing.is_empty()).then(|| {
        format!(
            "{} of {} planned runs have no result and are in no statistic: {}.",
            missing.len(),
            prov.planned,
            missing.join(" | ")
        )
    });
    let summaries: Vec<ConditionSummary> = o
        .conditions
        .iter()
        .map(|c| {
            let of: Vec<&RunRow> = rows.iter().filter(|r| r.condition == c.name()).collect();
            summary::summarize(c.name(), &of)
        })
        .collect();
    let claims_v2 = o.ensemble().then(|| {
        let facts: Vec<(&ConditionSummary, Vec<RunFacts>)> = summaries
            .iter()
            .map(|s| {
                let of = rows.iter().filter(|r| r.condition == s.condition);
                (s, of.map(RunFacts::of).collect())
            })
            .collect();
        claims::table(&facts)
    });
    let e_figures = if o.ensemble() {
        Vec::new()
    } else {
        e_figures(o, done)
    };
    let s = Summary {
        rows,
        lacks: lacks.as_deref(),
        summaries: &summaries,
        claims_v2: claims_v2.as_ref(),
        e_figures: &e_figures,
    };
    write_summary(o, &s, missing, prov, interrupted)?;
    let page = Page {
        title: "slope: the paper's load positions A–D (Zhang et al.)".into(),
        meta: page_meta(o, prov, interrupted),
        sections: sections(o, &s),
    };
    write_file(&o.out.join("index.html"), &html::index_html(&page))
}

/// What the summary files and the page are made of.
struct Summary<'a> {
    rows: &'a [RunRow],
    /// The runs without a result, in words.
    lacks: Option<&'a str>,
    summaries: &'a [ConditionSummary],
    /// The claims table (an ensemble only).
    claims_v2: Option<&'a Vec<claims::ClaimV2>>,
    /// `(condition, file name, svg)` of E's curves (one packing only).
    e_figures: &'a [(&'static str, String, String)],
}

/// E's curves at every position, per condition (one packing: the page's overview).
fn e_figures(o: &StudyOptions, done: &[Done]) -> Vec<(&'static str, String, String)> {
    let mut e_figures = Vec::new();
    for c in &o.conditions {
        let curves: Vec<Curve> = done
            .iter()
            .filter(|d| d.row().condition == c.name())
            .filter_map(|d| {
                let r = d.row();
                Some(Curve {
                    position: r.position.clone(),
                    points: d
                        .record
                        .body
                        .e_curve
                        .as_ref()?
                        .iter()
                        .map(|(t, v)| (*t, v.unwrap_or(f64::NAN)))
                        .collect(),
                    up: r.e_up_s.zip(r.e_up_m_s),
                    down: r.e_down_s.zip(r.e_down_m_s),
                })
            })
            .collect();
        if !curves.is_empty() {
            e_figures.push((
                c.name(),
                format!("E_velocity_{}.svg", c.name()),
                figures::e_velocity_svg("E", &curves),
            ));
        }
    }
    e_figures
}

/// `rows.csv`, `summary.md`, `summary.json`, `angles.svg` and E's figures,
/// into the output directory and the records' directory.
fn write_summary(
    o: &StudyOptions,
    s: &Summary,
    missing: &[String],
    prov: &Provenance,
    interrupted: bool,
) -> Result<(), StudyError> {
    let ensemble = o.ensemble();
    let mut md = prov.markdown();
    if let Some(l) = s.lacks {
        md.push_str(&format!("Missing: {l}\n\n"));
    }
    if !ensemble {
        md.push_str("One packing: every value is one draw of the packing, not a statistic. Run with --seeds for an ensemble.\n\n");
    }
    if let Some(t) = s.claims_v2 {
        md.push_str(&claims::markdown(t));
    }
    md.push_str(&summary::markdown(s.summaries));
    let summary_json = serde_json::to_string_pretty(&json!({
        "study": "paper",
        "conditions": o.conditions.iter().map(|c| c.name()).collect::<Vec<_>>(),
        "seeds": o.seeds,
        "positions": o.positions.iter().map(|p| &p.letter).collect::<Vec<_>>(),
        "duration_s": o.duration,
        "frame_interval_s": o.frame_interval,
        "e_smoothing_s": o.smooth,
        "one_draw": !ensemble,
        "code_version": CODE_VERSION,
        "records": prov.json(),
        "interrupted": interrupted,
        "missing": missing,
        "summaries": s.summaries,
        "claims_v2": s.claims_v2,
    }))
    .unwrap_or_default()
        + "\n";
    let angles = figures::angles_svg(s.summaries, s.rows);
    let out = o.out.as_path();
    let mut dirs = vec![out];
    if o.records_dir() != out {
        dirs.push(o.records_dir());
    }
    for dir in dirs {
        crate::files::create_dir(dir).map_err(StudyError::OutputDir)?;
        write_file(&dir.join("rows.csv"), &to_csv(s.rows))?;
        write_file(&dir.join("summary.md"), &md)?;
        write_file(&dir.join("summary.json"), &summary_json)?;
        write_file(&dir.join("angles.svg"), &angles)?;
        for (_, name, svg) in s.e_figures {
            write_file(&dir.join(name), svg)?;
        }
    }
    Ok(())
}

/// The page's sections: missing runs, the claims (or the one-packing
/// note), each condition, the figures, every run's table, and each run.
fn sections(o: &StudyOptions, s: &Summary) -> Vec<Section> {
    let mut sections = Vec::new();
    if let Some(l) = s.lacks {
        sections.push(Section {
            title: "Missing runs".into(),
            text: vec![
                l.to_string(),
                "`slope-sim study collect DIR` lists the command that reruns each.".into(),
            ],
            ..Default::default()
        });
    }
    if let Some(table) = s.claims_v2 {
        sections.push(Section {
            title: "The paper's claims".into(),
            text: vec![
                "Each claim of Zhang et al. against the ensemble, per condition: its declared null or control, the measured value with its 95 % interval, each test's p and its Holm-adjusted p over the whole table, and the verdict of the rule stated in docs/paper-study.md (Claims table v2), fixed before the runs.".into(),
            ],
            tables: vec![claims_table(table)],
            ..Default::default()
        });
    } else {
        sections.push(Section {
            title: "One packing".into(),
            text: vec!["Every value below is one draw of one packing, not a statistic: a single run's angle is mostly its packing. Run the study with --seeds for an ensemble and the claims table.".into()],
            ..Default::default()
        });
    }
    sections.extend(s.summaries.iter().map(condition_section));
    let mut overview = vec![Figure {
        path: "angles.svg".into(),
        caption: "Slip angle at formation of every packing with a face slip, per position and condition, with the mean, its 95 % interval and the paper's angles".into(),
    }];
    for (c, name, _) in s.e_figures {
        overview.push(Figure {
            path: name.clone(),
            caption: format!("E's tagged mean y-velocity at every position, `{c}` (paper Fig. 4)"),
        });
    }
    sections.push(Section {
        title: "Figures".into(),
        figures: overview,
        links: ["rows.csv", "summary.md", "summary.json", "jobs.txt"]
            .iter()
            .map(|f| Link {
                path: f.to_string(),
                label: f.to_string(),
            })
            .collect(),
        ..Default::default()
    });
    sections.push(Section {
        title: "Every run".into(),
        text: vec!["The slip angle is read from the displacement field (the boundary between the block moving with the plate's push and the soil at rest, from the plate's crest-side edge to where it leaves the slope; docs/paper-study.md, Readings), at the frame it forms; the bond line is the second, separately labelled reading. E is the mean y-velocity of the grains tagged in its disc at the start of loading. The lead is the slip's formation minus the warning's trigger (positive: the warning came first).".into()],
        tables: vec![runs_table(s.rows)],
        ..Default::default()
    });
    sections.extend(s.rows.iter().filter_map(|r| run_section(o, r)));
    sections
}

/// A condition's section: its paired differences, spread test and failed
/// runs, and its positions' table.
fn condition_section(c: &ConditionSummary) -> Section {
    let mut text = vec![];
    for (k, d) in &c.differences {
        if let (Some(m), Some((lo, hi))) = (d.mean, d.ci) {
            text.push(format!(
                "Paired per packing, {k}: {m:+.1}° [{lo:+.1}, {hi:+.1}] (n = {}).",
                d.n
            ));
        }
    }
    if let Some((d, p)) = c.ks_uniform {
        text.push(format!("Pooled angles against a uniform spread on 0–90°: Kolmogorov–Smirnov D = {d:.3}, p = {p:.3}."));
    }
    if !c.failed.is_empty() {
        text.push(format!(
            "Runs that did not run through: {}.",
            c.failed.join(" | ")
        ));
    }
    Section {
        title: format!(
            "Condition `{}`: {} runs, {} packing(s)",
            c.condition, c.runs, c.packings
        ),
        text,
        tables: vec![positions_table(c)],
        ..Default::default()
    }
}

/// A run's section: its figures and files where its run directory still
/// holds them (`None`: a row of an unknown condition).
fn run_section(o: &StudyOptions, r: &RunRow) -> Option<Section> {
    let c = crate::presets::paper::Condition::parse(&r.condition).ok()?;
    let out = o.out.as_path();
    let ensemble = o.ensemble();
    let dir = o.run_dir(c, r.seed, &r.position);
    let kin = dir.join("kinematics");
    let an = dir.join("analysis");
    let mut figs = Vec::new();
    let names: Vec<String> = if ensemble {
        vec![
            "mechanism_formation.svg".into(),
            "mechanism_final.svg".into(),
        ]
    } else {
        svgs(&kin)
    };
    for n in names {
        let p = kin.join(&n);
        if p.is_file() {
            figs.push(Figure {
                path: rel(out, &p),
                caption: format!(
                    "{} {} {}: {}",
                    r.condition,
                    r.seed.map_or("".into(), |s| format!("seed {s}")),
                    r.position,
                    n.trim_end_matches(".svg").replace('_', " ")
                ),
            });
        }
    }
    if !ensemble {
        for n in svgs(&an) {
            figs.push(Figure {
                path: rel(out, &an.join(&n)),
                caption: format!(
                    "{} {}: {}",
                    r.condition,
                    r.position,
                    n.trim_end_matches(".svg").replace('_', " ")
                ),
            });
        }
    }
    let links = [
        "run.mcap",
        "row.json",
        "kinematics/kinematics.json",
        "analysis/summary.json",
    ]
    .iter()
    .filter(|f| dir.join(f).is_file())
    .map(|f| Link {
        path: rel(out, &dir.join(f)),
        label: f.to_string(),
    })
    .collect();
    Some(Section {
        title: format!(
            "{} {}{} (x = {:.1} mm)",
            r.condition,
            r.seed.map_or(String::new(), |s| format!("seed {s}, ")),
            r.position,
            r.x_m * 1e3
        ),
        text: vec![format!("Recording: {}.", r.run_status)],
        links,
        figures: figs,
        ..Default::default()
    })
}

/// The page's header lines: the command, conditions, packings, loading,
/// code version and records (and an interruption).
fn page_meta(o: &StudyOptions, prov: &Provenance, interrupted: bool) -> Vec<(String, String)> {
    vec![
        ("command".into(), o.command.clone()),
        (
            "conditions".into(),
            o.conditions
                .iter()
                .map(|c| c.name())
                .collect::<Vec<_>>()
                .join(", "),
        ),
        (
            "packings".into(),
            match &o.seeds {
                Some(s) => format!(
                    "{} (rain seeds {})",
                    s.len(),
                    s.iter()
                        .map(|x| x.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
                None => o
                    .from
                    .as_ref()
                    .map_or("one, prepared with seed 1".into(), |p| {
                        format!("one, {}", p.display())
                    }),
            },
        ),
        (
            "loading".into(),
            format!(
                "{} s per run, frames every {} ms, E's peaks on a {} ms moving average",
                o.duration,
                o.frame_interval * 1e3,
                o.smooth * 1e3
            ),
        ),
        ("code version".into(), CODE_VERSION.to_string()),
        ("records".into(), prov.page_line()),
    ]
    .into_iter()
    .chain(interrupted.then(|| {
        (
            "interrupted".into(),
            "Ctrl-C: the runs finished so far".into(),
        )
    }))
    .collect()
}

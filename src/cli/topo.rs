//! `slope-topo ph`: barcodes of a point cloud, distance matrix or filtered
//! graph read from CSV ([`crate::topo::table`] says what CSV means here).

use crate::topo::barcode::{Barcode, JavaPlex};
use crate::topo::located::Located;
use crate::topo::rips::{self, RipsOptions};
use crate::topo::table::read_table;
use crate::topo::{self, TopoError};
use anyhow::{Context, Result};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Output format of `ph`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// `{"dim0": [[birth, death|null], …], …}`
    Json,
    /// `dim,birth,death` rows, `inf` for infinite deaths
    Csv,
    /// A readable listing with counts
    Text,
}

/// Arguments of `slope-topo ph`.
#[derive(Debug, Clone, clap::Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["points", "distance_matrix", "edges"])))]
pub struct PhArgs {
    /// Point cloud: one point per row (2 columns use the grid; any dimension works).
    #[arg(long, value_name = "FILE.csv")]
    pub points: Option<PathBuf>,
    /// Full symmetric distance matrix (diagonal = vertex births, normally 0).
    #[arg(long, value_name = "FILE.csv")]
    pub distance_matrix: Option<PathBuf>,
    /// Filtered graph (flag complex): rows `u,v,value` with 0-based vertex ids.
    #[arg(long, value_name = "FILE.csv")]
    pub edges: Option<PathBuf>,
    /// With --edges: vertex birth values, one per row (also fixes the vertex count).
    #[arg(long, value_name = "FILE.csv", requires = "edges")]
    pub vertex_births: Option<PathBuf>,
    /// Highest homology dimension (0, 1 or 2).
    #[arg(long, default_value_t = 1)]
    pub max_dim: usize,
    /// Distance threshold t, edges with d ≤ t; default: the enclosing radius (full filtration).
    #[arg(long, allow_negative_numbers = true)]
    pub threshold: Option<f64>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Json)]
    pub format: Format,
    /// Write the barcode here instead of standard output.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// Also draw the barcode as an SVG figure.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Quantise like JavaPlex: values rounded down to multiples of MAXF/DIVISIONS.
    #[arg(long, value_name = "MAXF,DIVISIONS", value_parser = parse_javaplex)]
    pub javaplex: Option<JavaPlex>,
    /// Time the computation K times (after one warm-up) and report on stderr.
    #[arg(long, value_name = "K")]
    pub bench_repeat: Option<usize>,
    /// Also locate each H1 bar: its birth edge, death triangle, death edge and a
    /// cycle through the birth edge, as 0-based input row ids (JSON `h1_bars`, or the text listing).
    #[arg(long, conflicts_with = "javaplex")]
    pub generators: bool,
}

fn parse_javaplex(s: &str) -> Result<JavaPlex, String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected MAXF,DIVISIONS such as 3,1000, got '{s}'"))?;
    let max_filtration: f64 = a
        .trim()
        .parse()
        .map_err(|_| format!("MAXF '{a}' is not a number"))?;
    let divisions: u32 = b
        .trim()
        .parse()
        .map_err(|_| format!("DIVISIONS '{b}' is not a positive integer"))?;
    if !(max_filtration.is_finite() && max_filtration > 0.0) || divisions == 0 {
        return Err(format!("need MAXF > 0 and DIVISIONS ≥ 1, got '{s}'"));
    }
    Ok(JavaPlex {
        max_filtration,
        divisions,
    })
}

/// The computation `ph` runs, separated from parsing so it can be timed alone.
enum Input {
    Points2d(Vec<[f64; 2]>),
    PointsNd(Vec<f64>, usize),
    Matrix(usize, Vec<f64>),
    Graph(topo::FilteredGraph),
}

impl Input {
    fn compute(&self, opts: &RipsOptions) -> Result<Barcode, TopoError> {
        match self {
            Input::Points2d(p) => rips::barcodes(p, opts),
            Input::PointsNd(c, d) => rips::barcodes_nd(c, *d, opts),
            Input::Matrix(n, d) => rips::barcodes_distance_matrix(*n, d, opts),
            Input::Graph(g) => topo::flag::barcodes(&Self::cut(g, opts)?, opts.max_dim),
        }
    }

    /// [`Input::compute`] with the H1 bars located.
    fn locate(&self, opts: &RipsOptions) -> Result<Located, TopoError> {
        let graph = match self {
            Input::Points2d(p) => rips::graph_2d(p, opts)?,
            Input::PointsNd(c, d) => rips::graph_nd(c, *d, opts)?,
            Input::Matrix(n, d) => rips::graph_distance_matrix(*n, d, opts)?,
            Input::Graph(g) => {
                return topo::flag::barcodes_located(&Self::cut(g, opts)?, opts.max_dim)
            }
        };
        Ok(topo::located::locate(&graph, opts.max_dim))
    }

    /// A graph's edges with value ≤ the threshold, if one is given.
    fn cut(g: &topo::FilteredGraph, opts: &RipsOptions) -> Result<topo::FilteredGraph, TopoError> {
        let Some(t) = opts.threshold else {
            return Ok(g.clone());
        };
        if t.is_nan() || t < 0.0 {
            return Err(TopoError::NegativeThreshold(t));
        }
        let mut cut = g.clone();
        cut.edges.retain(|e| e.2 <= t);
        Ok(cut)
    }
}

fn load_input(args: &PhArgs) -> Result<Input> {
    if let Some(p) = &args.points {
        let t = read_table(p)?;
        let name = p.display();
        if t.rows() == 0 {
            anyhow::bail!(
                "{name}: no points found; the file needs one point per line, e.g. '0.5,1.25'"
            );
        }
        return Ok(if t.cols == 2 {
            Input::Points2d(t.values.chunks_exact(2).map(|c| [c[0], c[1]]).collect())
        } else {
            Input::PointsNd(t.values, t.cols)
        });
    }
    if let Some(p) = &args.edges {
        return load_graph(p, args.vertex_births.as_deref()).map(Input::Graph);
    }
    let Some(p) = &args.distance_matrix else {
        anyhow::bail!("give --points FILE.csv, --distance-matrix FILE.csv or --edges FILE.csv");
    };
    let t = read_table(p)?;
    let name = p.display();
    if t.rows() == 0 {
        anyhow::bail!("{name}: no rows found; a distance matrix needs n rows of n values");
    }
    if t.cols != t.rows() {
        return Err(TopoError::NotSquare {
            rows: t.rows(),
            row: 1,
            cols: t.cols,
        })
        .with_context(|| format!("{name}: need n rows of n values"));
    }
    Ok(Input::Matrix(t.rows(), t.values))
}

/// Reads `u,v,value` rows (and optional births) into a [`topo::FilteredGraph`].
fn load_graph(path: &Path, births: Option<&Path>) -> Result<topo::FilteredGraph> {
    let t = read_table(path)?;
    let name = path.display();
    if t.rows() > 0 && t.cols != 3 {
        anyhow::bail!(
            "{name}:{}: an edge row needs 3 values 'u,v,value', got {}",
            t.lines[0],
            t.cols
        );
    }
    let mut edges = Vec::with_capacity(t.rows());
    for (r, row) in t.values.chunks_exact(3).enumerate() {
        let id = |x: f64| -> Result<u32> {
            if x < 0.0 || x.fract() != 0.0 || x > u32::MAX as f64 {
                anyhow::bail!(
                    "{name}:{}: vertex id {x} is not a non-negative integer; ids are 0-based row numbers",
                    t.lines[r]
                );
            }
            Ok(x as u32)
        };
        let (u, v) = (id(row[0])?, id(row[1])?);
        if u == v {
            anyhow::bail!(
                "{name}:{}: edge {u}-{v} is a self-loop; remove the row",
                t.lines[r]
            );
        }
        edges.push((u, v, row[2]));
    }
    let max_id = edges
        .iter()
        .map(|e| e.0.max(e.1) as usize + 1)
        .max()
        .unwrap_or(0);
    let vertex_birth = match births {
        Some(bp) => {
            let b = read_table(bp)?;
            if b.rows() > 0 && b.cols != 1 {
                anyhow::bail!(
                    "{}: need one birth value per row, got {} columns",
                    bp.display(),
                    b.cols
                );
            }
            if b.rows() < max_id {
                anyhow::bail!(
                    "{}: {} births, but {name} uses vertex {}; give a birth for every vertex",
                    bp.display(),
                    b.rows(),
                    max_id - 1
                );
            }
            b.values
        }
        None => vec![0.0; max_id],
    };
    if vertex_birth.is_empty() {
        anyhow::bail!("{name}: no edges found; give rows 'u,v,value' (and --vertex-births for isolated vertices)");
    }
    Ok(topo::FilteredGraph {
        vertex_birth,
        edges,
    })
}

/// Runs `slope-topo ph`.
pub fn run(args: &PhArgs) -> Result<()> {
    let opts = RipsOptions {
        max_dim: args.max_dim,
        threshold: args.threshold,
    };
    let input = load_input(args)?;
    let src = args
        .points
        .as_ref()
        .or(args.distance_matrix.as_ref())
        .or(args.edges.as_ref())
        .map(|p| p.display().to_string())
        .unwrap_or_default();
    if args.generators && args.format == Format::Csv {
        anyhow::bail!("--generators: the CSV table has no columns for the bars' places; use --format json or text");
    }
    let context = || format!("computing barcodes of {src}");
    let (mut barcode, located) = if args.generators {
        let l = input.locate(&opts).with_context(context)?;
        (l.barcode, Some(l.h1))
    } else {
        (input.compute(&opts).with_context(context)?, None)
    };
    if let Some(k) = args.bench_repeat {
        let mut ms: Vec<f64> = (0..k.max(1))
            .map(|_| {
                let t0 = Instant::now();
                if args.generators {
                    std::hint::black_box(input.locate(&opts)).ok();
                } else {
                    std::hint::black_box(input.compute(&opts)).ok();
                }
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        eprintln!(
            "bench: repeats={} median_ms={:.3} min_ms={:.3}",
            ms.len(),
            ms[ms.len() / 2],
            ms[0]
        );
    }
    if let Some(q) = args.javaplex {
        barcode = barcode.javaplex(q);
    }
    let text = match (args.format, &located) {
        (Format::Json, None) => barcode.to_json().to_string() + "\n",
        (Format::Json, Some(h1)) => {
            let mut j = barcode.to_json();
            j["h1_bars"] = serde_json::to_value(h1)?;
            j.to_string() + "\n"
        }
        (Format::Csv, _) => barcode.to_csv(),
        (Format::Text, None) => barcode.to_text(),
        (Format::Text, Some(h1)) => barcode.to_text() + &topo::located::to_text(h1),
    };
    match &args.out {
        Some(p) => {
            std::fs::write(p, text).with_context(|| format!("cannot write {}", p.display()))?
        }
        None => {
            let r = std::io::stdout().lock().write_all(text.as_bytes());
            match r {
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {}
                r => r.context("cannot write to standard output")?,
            }
        }
    }
    if let Some(p) = &args.plot {
        let opts = crate::plot::barcode::BarcodePlot {
            title: Some(src.clone()),
            x_max: args.threshold.filter(|t| t.is_finite()),
            ..Default::default()
        };
        let svg = crate::plot::barcode::barcode_svg(&barcode, &opts);
        std::fs::write(p, svg).with_context(|| format!("cannot write {}", p.display()))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn javaplex_arg() {
        assert_eq!(
            parse_javaplex("3,1000"),
            Ok(JavaPlex {
                max_filtration: 3.0,
                divisions: 1000
            })
        );
        assert!(parse_javaplex("3").is_err());
        assert!(parse_javaplex("0,10").is_err());
        assert!(parse_javaplex("3,x").is_err());
    }
}

//! Persistence engine benchmark: Rips H0+H1 at t=3 on the committed dense packings
//! (compute only: neighbour grid + reduction, no file parsing).
//! `cargo bench --bench ph`; `tools/bench_ph.py` runs the side-by-side with GUDHI.
use slope::topo::table::parse_table;
use slope::topo::{rips, RipsOptions};
use std::time::Instant;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ph");
    let opts = RipsOptions {
        max_dim: 1,
        threshold: Some(3.0),
    };
    println!("| case | n | median ms | min ms | H1 bars |");
    println!("|---|---|---|---|---|");
    for case in ["packing300", "packing1000", "packing2500"] {
        let text = std::fs::read_to_string(dir.join(format!("{case}.points.csv")))
            .expect("reference data");
        let t = parse_table(&text, case).expect("valid CSV");
        let pts: Vec<[f64; 2]> = t.values.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let b = rips::barcodes(&pts, &opts).expect("valid input");
        let mut ms: Vec<f64> = (0..15)
            .map(|_| {
                let t0 = Instant::now();
                std::hint::black_box(rips::barcodes(std::hint::black_box(&pts), &opts).ok());
                t0.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        ms.sort_by(f64::total_cmp);
        println!(
            "| {case} | {} | {:.2} | {:.2} | {} |",
            pts.len(),
            ms[ms.len() / 2],
            ms[0],
            b.count(1)
        );
    }
}

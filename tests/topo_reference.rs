//! Our engine against GUDHI's f64 barcodes (tests/data/ph, made by
//! tools/gen_ph_refs.py), compared with the rule of tools/compare_barcodes.py:
//! bars of length ≤ tol are ignored, the rest must match one-to-one (maximum
//! bipartite matching) with |Δ| ≤ atol + rtol·max(|x|,|y|), rtol 1e-6, atol 1e-9, and
//! infinite bars must match in number and birth.
use slope::topo::table::parse_table;
use slope::topo::{rips, Bar, Barcode, RipsOptions};
use std::path::Path;

const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-9;

fn tol(x: f64, y: f64) -> f64 {
    ATOL + RTOL * x.abs().max(y.abs())
}

fn close(x: f64, y: f64) -> bool {
    (x - y).abs() <= tol(x, y)
}

/// Number of `reference` items left unmatched by a maximum matching (Kuhn).
fn unmatched(reference: &[Vec<f64>], cand: &[Vec<f64>]) -> usize {
    let mut order: Vec<usize> = (0..cand.len()).collect();
    let key = |v: &Vec<f64>| *v.last().unwrap_or(&0.0);
    order.sort_by(|&a, &b| key(&cand[a]).total_cmp(&key(&cand[b])));
    let keys: Vec<f64> = order.iter().map(|&j| key(&cand[j])).collect();
    let adj: Vec<Vec<usize>> = reference
        .iter()
        .map(|r| {
            let k = key(r);
            let w = 2.0 * tol(k, k) + 1e-300;
            let lo = keys.partition_point(|&x| x < k - w);
            let hi = keys.partition_point(|&x| x <= k + w);
            order[lo..hi]
                .iter()
                .copied()
                .filter(|&j| r.iter().zip(&cand[j]).all(|(a, b)| close(*a, *b)))
                .collect()
        })
        .collect();
    let mut owner: Vec<Option<usize>> = vec![None; cand.len()];
    fn augment(
        i: usize,
        adj: &[Vec<usize>],
        owner: &mut [Option<usize>],
        seen: &mut [bool],
    ) -> bool {
        for &j in &adj[i] {
            if !seen[j] {
                seen[j] = true;
                if owner[j].is_none_or(|o| augment(o, adj, owner, seen)) {
                    owner[j] = Some(i);
                    return true;
                }
            }
        }
        false
    }
    let mut missing = 0;
    for i in 0..reference.len() {
        let mut seen = vec![false; cand.len()];
        if !augment(i, &adj, &mut owner, &mut seen) {
            missing += 1;
        }
    }
    missing
}

fn split(bars: &[Bar]) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let fin = bars
        .iter()
        .filter(|b| !b.is_infinite() && b.death - b.birth > tol(b.birth, b.death))
        .map(|b| vec![b.birth, b.death])
        .collect();
    let inf = bars
        .iter()
        .filter(|b| b.is_infinite())
        .map(|b| vec![b.birth])
        .collect();
    (fin, inf)
}

/// `Ok` or a description of the first mismatching dimension.
pub fn compare(reference: &Barcode, cand: &Barcode) -> Result<(), String> {
    for k in 0..reference.dims.len().max(cand.dims.len()) {
        let empty = Vec::new();
        let (rf, ri) = split(reference.dims.get(k).unwrap_or(&empty));
        let (cf, ci) = split(cand.dims.get(k).unwrap_or(&empty));
        let (a, b) = (unmatched(&rf, &cf), unmatched(&cf, &rf));
        if a > 0 || b > 0 || rf.len() != cf.len() {
            return Err(format!(
                "H{k}: ref {} finite, cand {}; unmatched ref {a}, cand {b}",
                rf.len(),
                cf.len()
            ));
        }
        if ri.len() != ci.len() || unmatched(&ri, &ci) > 0 {
            return Err(format!(
                "H{k}: infinite bars differ: ref {}, cand {}",
                ri.len(),
                ci.len()
            ));
        }
    }
    Ok(())
}

#[test]
fn engine_matches_gudhi_references() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ph");
    let mut cases: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/data/ph exists")
        .filter_map(|e| {
            let p = e.ok()?.path();
            let name = p
                .file_name()?
                .to_str()?
                .strip_suffix(".gudhi.json")?
                .to_string();
            Some(name)
        })
        .collect();
    cases.sort();
    assert!(
        cases.len() >= 10,
        "expected the committed reference cases, found {cases:?}"
    );
    let mut failures = Vec::new();
    for name in &cases {
        let json: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join(format!("{name}.gudhi.json"))).unwrap(),
        )
        .unwrap();
        let reference = Barcode::from_json(&json).unwrap();
        let text = std::fs::read_to_string(dir.join(format!("{name}.points.csv"))).unwrap();
        let t = parse_table(&text, name).unwrap();
        let pts: Vec<[f64; 2]> = t.values.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        let opts = RipsOptions {
            max_dim: json["max_dim"].as_u64().unwrap() as usize,
            threshold: json["threshold"].as_f64(),
        };
        let ours = rips::barcodes(&pts, &opts).unwrap();
        match compare(&reference, &ours) {
            Ok(()) => eprintln!("{name}: MATCH ({} points)", pts.len()),
            Err(e) => failures.push(format!("{name}: {e}")),
        }
    }
    assert!(failures.is_empty(), "mismatches:\n{}", failures.join("\n"));
}

#[test]
fn compare_rule_detects_differences() {
    let a = Barcode {
        dims: vec![vec![Bar::new(0.0, 1.0), Bar::new(0.0, f64::INFINITY)]],
    };
    let b = Barcode {
        dims: vec![vec![
            Bar::new(0.0, 1.0 + 1e-7),
            Bar::new(0.0, f64::INFINITY),
        ]],
    };
    let c = Barcode {
        dims: vec![vec![Bar::new(0.0, 1.001), Bar::new(0.0, f64::INFINITY)]],
    };
    let d = Barcode {
        dims: vec![vec![Bar::new(0.0, 1.0), Bar::new(0.0, 1e-12)]],
    };
    assert!(compare(&a, &b).is_ok());
    assert!(compare(&a, &c).is_err());
    assert!(compare(&a, &d).is_err(), "infinite count");
}

/// The located H1 bars against GUDHI's `flag_persistence_generators`
/// (`tests/data/ph/*.gudhi-gen.json`, tools/gen_ph_refs.py). Where every edge
/// value is distinct the pairing is unique and the (birth edge, death edge)
/// pairs must be GUDHI's exactly; with ties, the bars (values) must match and
/// the edges are not compared (they are not unique; tools/compare_generators.py
/// checks each against its values).
#[test]
fn located_bars_match_gudhi_generators() {
    use slope::topo::{flag, FilteredGraph};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/ph");
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).unwrap();
    let table = |name: &str| parse_table(&read(name), name).unwrap();
    let mut cases: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| {
            let p = e.ok()?.path();
            Some(
                p.file_name()?
                    .to_str()?
                    .strip_suffix(".gudhi-gen.json")?
                    .to_string(),
            )
        })
        .collect();
    cases.sort();
    let mut unique = 0;
    let mut failures = Vec::new();
    for name in &cases {
        let r: serde_json::Value =
            serde_json::from_str(&read(&format!("{name}.gudhi-gen.json"))).unwrap();
        let max_dim = r["max_dim"].as_u64().unwrap() as usize;
        let threshold = r["threshold"].as_f64();
        let located = if r["input"] == "points" {
            let t = table(&format!("{name}.points.csv"));
            let pts: Vec<[f64; 2]> = t.values.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
            rips::barcodes_located(&pts, &RipsOptions { max_dim, threshold }).unwrap()
        } else {
            let e = table(&format!("{name}.edges.csv"));
            let g = FilteredGraph {
                vertex_birth: table(&format!("{name}.births.csv")).values,
                edges: e
                    .values
                    .chunks_exact(3)
                    .map(|c| (c[0] as u32, c[1] as u32, c[2]))
                    .collect(),
            };
            flag::barcodes_located(&g, max_dim).unwrap()
        };
        if let Err(e) = compare(&Barcode::from_json(&r).unwrap(), &located.barcode) {
            failures.push(format!("{name}: bars: {e}"));
        }
        let edges = |key: &str| -> Vec<Vec<u32>> {
            let mut v: Vec<Vec<u32>> = r[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| {
                    x.as_array()
                        .unwrap()
                        .iter()
                        .map(|i| i.as_u64().unwrap() as u32)
                        .collect()
                })
                .collect();
            v.sort();
            v
        };
        let (fin, ess) = (edges("finite"), edges("essential"));
        let mut our_fin: Vec<Vec<u32>> = vec![];
        let mut our_ess: Vec<Vec<u32>> = vec![];
        for b in &located.h1 {
            match b.death_edge {
                Some(d) => our_fin.push([b.birth_edge, d].concat()),
                None => our_ess.push(b.birth_edge.to_vec()),
            }
        }
        our_fin.sort();
        our_ess.sort();
        if (our_fin.len(), our_ess.len()) != (fin.len(), ess.len()) {
            failures.push(format!(
                "{name}: {} finite and {} infinite located bars, GUDHI {} and {}",
                our_fin.len(),
                our_ess.len(),
                fin.len(),
                ess.len()
            ));
        } else if r["unique"] == true {
            unique += 1;
            if our_fin != fin || our_ess != ess {
                failures.push(format!(
                    "{name}: unique pairing, but the edges differ from GUDHI's"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    assert!(
        unique >= 6 && cases.len() >= 12,
        "{unique} unique of {} cases",
        cases.len()
    );
}

//! Property tests: the Ripser-style engine against the textbook boundary-matrix
//! reduction on small random inputs, with ties and vertex births.
use proptest::prelude::*;
use slope::topo::neighbors::NeighborGraph;
use slope::topo::{reduce, reduce_naive, Bar, Barcode};

fn sorted(b: &Barcode) -> Vec<Vec<(u64, u64)>> {
    b.dims
        .iter()
        .map(|bars| {
            let mut v: Vec<(u64, u64)> = bars
                .iter()
                .map(|x: &Bar| (x.birth.to_bits(), x.death.to_bits()))
                .collect();
            v.sort_unstable();
            v
        })
        .collect()
}

fn check(g: &NeighborGraph, max_dim: usize) -> Result<(), TestCaseError> {
    let fast = reduce::compute(g, max_dim).cleaned();
    let slow = reduce_naive::compute(g, max_dim).cleaned();
    prop_assert_eq!(
        sorted(&fast),
        sorted(&slow),
        "fast {:?}\nnaive {:?}",
        fast,
        slow
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Integer lattice points: many exact ties and duplicates.
    #[test]
    fn lattice_points(pts in prop::collection::vec((0i32..5, 0i32..5), 0..11), t in 0.0f64..5.0, dim in 0usize..=2) {
        let p: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x as f64, y as f64]).collect();
        check(&NeighborGraph::from_points_2d(&p, t).unwrap(), dim)?;
    }

    /// Generic float points.
    #[test]
    fn float_points(pts in prop::collection::vec((0.0f64..3.0, 0.0f64..3.0), 1..12), t in 0.5f64..4.5, dim in 1usize..=2) {
        let p: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        check(&NeighborGraph::from_points_2d(&p, t).unwrap(), dim)?;
    }

    /// Random graphs: few distinct values (ties), vertex births, negative values.
    #[test]
    fn random_graphs(
        n in 1usize..10,
        raw in prop::collection::vec((0u32..10, 0u32..10, -3i32..4), 0..40),
        births in prop::collection::vec(-3i32..2, 10),
        dim in 0usize..=2,
    ) {
        let edges: Vec<(u32, u32, f64)> = raw.iter()
            .filter(|&&(u, v, _)| (u as usize) < n && (v as usize) < n && u != v)
            .map(|&(u, v, w)| (u, v, w as f64 * 0.5))
            .collect();
        let b: Vec<f64> = births[..n].iter().map(|&x| x as f64).collect();
        check(&NeighborGraph::from_edges(&b, &edges), dim)?;
    }

    /// Complete graphs with random values (dense coboundaries, long reductions).
    #[test]
    fn complete_graphs(n in 3usize..9, vals in prop::collection::vec(0u32..6, 36)) {
        let mut edges = Vec::new();
        let mut k = 0;
        for u in 0..n as u32 {
            for v in 0..u {
                edges.push((u, v, vals[k % vals.len()] as f64));
                k += 1;
            }
        }
        check(&NeighborGraph::from_edges(&vec![0.0; n], &edges), 2)?;
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// The flag-complex entry point on a cloud's edges gives the Rips barcode.
    #[test]
    fn flag_of_rips_edges_is_rips(pts in prop::collection::vec((0.0f64..6.0, 0.0f64..6.0), 1..40), t in 0.5f64..3.0) {
        use slope::topo::{flag, rips, FilteredGraph, RipsOptions};
        let p: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        let mut g = FilteredGraph::new(p.len());
        for i in 0..p.len() {
            for j in 0..i {
                let d = slope::topo::neighbors::dist2d(&p[i], &p[j]);
                if d <= t {
                    g.add_edge(i as u32, j as u32, d);
                }
            }
        }
        let a = flag::barcodes(&g, 2).unwrap();
        let b = rips::barcodes(&p, &RipsOptions { max_dim: 2, threshold: Some(t) }).unwrap();
        prop_assert_eq!(sorted(&a), sorted(&b));
    }
}

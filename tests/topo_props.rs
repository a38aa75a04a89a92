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

/// The located H1 bars of `g` against the barcode and the graph: the same
/// bars as the plain engine, a birth edge of the birth value, a death
/// triangle of the death value whose death edge has that value, and a closed
/// cycle through the birth edge of earlier edges. `value(a, b)` is the edge
/// value in the caller's ids.
fn check_located(
    g: &NeighborGraph,
    max_dim: usize,
    value: &dyn Fn(u32, u32) -> Option<f64>,
) -> Result<(), TestCaseError> {
    use slope::topo::located;
    let l = located::locate(g, max_dim);
    prop_assert_eq!(&l.barcode, &reduce::compute(g, max_dim).cleaned());
    let bars: Vec<Bar> = l.h1.iter().map(|b| b.bar()).collect();
    prop_assert_eq!(&bars[..], l.barcode.dims.get(1).map_or(&[][..], |v| &v[..]));
    for b in &l.h1 {
        let [u, v] = b.birth_edge;
        prop_assert!(u < v);
        prop_assert_eq!(value(u, v), Some(b.birth), "{:?}", b);
        match (b.death, b.death_triangle, b.death_edge) {
            (Some(d), Some([x, y, z]), Some([p, q])) => {
                let e = [value(x, y), value(x, z), value(y, z)];
                prop_assert!(e.iter().all(Option::is_some), "{:?}", b);
                let top = e
                    .iter()
                    .flatten()
                    .copied()
                    .fold(f64::NEG_INFINITY, f64::max);
                prop_assert_eq!(top, d, "{:?}", b);
                prop_assert!([x, y, z].contains(&p) && [x, y, z].contains(&q) && p < q);
                prop_assert_eq!(value(p, q), Some(d));
            }
            (None, None, None) => {}
            _ => prop_assert!(false, "death, triangle and edge disagree: {:?}", b),
        }
        let c = &b.cycle;
        prop_assert!(c.len() >= 3 && c[0] == u && c[c.len() - 1] == v, "{:?}", b);
        let mut seen = c.clone();
        seen.sort_unstable();
        seen.dedup();
        prop_assert_eq!(seen.len(), c.len(), "a simple cycle: {:?}", b);
        for w in c.windows(2) {
            let d = value(w[0], w[1]);
            prop_assert!(d.is_some_and(|d| d <= b.birth), "{:?}", b);
        }
    }
    Ok(())
}

/// With distinct edge values the pairing is unique: the located bars' birth
/// edges and death edges equal the textbook reduction's.
fn check_pairs_against_naive(g: &NeighborGraph) -> Result<(), TestCaseError> {
    use slope::topo::located;
    let edge = |v: &[u32]| [v[0].min(v[1]), v[0].max(v[1])];
    let mut naive: Vec<([u32; 2], Option<[u32; 2]>)> = reduce_naive::pairs(g, 1)
        .into_iter()
        .filter(|p| p.dim == 1 && p.death.as_ref().is_none_or(|d| d.0 > p.birth.0))
        .map(|p| {
            let death = p.death.map(|(d, t)| {
                // the triangle's edge of its value (unique: values are distinct)
                let sides = [[t[0], t[1]], [t[0], t[2]], [t[1], t[2]]];
                let s = sides
                    .into_iter()
                    .find(|s| g.edge_value(s[0], s[1]) == Some(d))
                    .unwrap();
                edge(&s)
            });
            (edge(&p.birth.1), death)
        })
        .collect();
    let mut ours: Vec<([u32; 2], Option<[u32; 2]>)> = located::locate(g, 1)
        .h1
        .into_iter()
        .map(|b| (b.birth_edge, b.death_edge))
        .collect();
    naive.sort_unstable();
    ours.sort_unstable();
    prop_assert_eq!(ours, naive);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    /// Lattice points (ties everywhere), through the grid's renumbering.
    #[test]
    fn located_lattice_points(pts in prop::collection::vec((0i32..5, 0i32..5), 0..12), t in 0.0f64..5.0, dim in 0usize..=2) {
        let p: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x as f64, y as f64]).collect();
        let g = NeighborGraph::from_points_2d(&p, t).unwrap();
        let value = |a: u32, b: u32| {
            let d = slope::topo::neighbors::dist2d(&p[a as usize], &p[b as usize]);
            (a != b && d <= t).then_some(d)
        };
        check_located(&g, dim, &value)?;
    }

    /// Random graphs with ties, vertex births and negative values.
    #[test]
    fn located_random_graphs(
        n in 1usize..10,
        raw in prop::collection::vec((0u32..10, 0u32..10, -3i32..4), 0..40),
        births in prop::collection::vec(-3i32..2, 10),
        dim in 1usize..=2,
    ) {
        let edges: Vec<(u32, u32, f64)> = raw.iter()
            .filter(|&&(u, v, _)| (u as usize) < n && (v as usize) < n && u != v)
            .map(|&(u, v, w)| (u, v, w as f64 * 0.5))
            .collect();
        let b: Vec<f64> = births[..n].iter().map(|&x| x as f64).collect();
        let g = NeighborGraph::from_edges(&b, &edges);
        check_located(&g, dim, &|a, b| g.edge_value(a, b))?;
    }

    /// Float points (distinct distances): the pairing is the naive reduction's.
    #[test]
    fn located_pairs_are_unique_with_distinct_values(pts in prop::collection::vec((0.0f64..3.0, 0.0f64..3.0), 3..14), t in 0.8f64..4.5) {
        let p: Vec<[f64; 2]> = pts.iter().map(|&(x, y)| [x, y]).collect();
        // the flag graph in input ids (no renumbering), so the naive pairs share them
        let mut edges = Vec::new();
        for i in 0..p.len() {
            for j in 0..i {
                let d = slope::topo::neighbors::dist2d(&p[i], &p[j]);
                if d <= t {
                    edges.push((i as u32, j as u32, d));
                }
            }
        }
        let g = NeighborGraph::from_edges(&vec![0.0; p.len()], &edges);
        check_located(&g, 1, &|a, b| g.edge_value(a, b))?;
        check_pairs_against_naive(&g)?;
    }
}

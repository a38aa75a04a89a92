//! Textbook persistence (Edelsbrunner–Letscher–Zomorodian 2002): the explicit
//! boundary matrix of the whole flag complex, reduced column by column. Slow and
//! obviously correct; the test oracle for [`super::reduce`].

use super::barcode::{Bar, Barcode};
use super::neighbors::NeighborGraph;

/// Barcodes of the flag complex of `g` in dimensions `0..=max_dim`, built from all
/// cliques up to dimension `max_dim + 1`. Meant for small inputs.
pub fn compute(g: &NeighborGraph, max_dim: usize) -> Barcode {
    let mut out = Barcode::empty(max_dim);
    for p in pairs(g, max_dim) {
        let d = p.death.as_ref().map_or(f64::INFINITY, |x| x.0);
        if d > p.birth.0 {
            out.dims[p.dim].push(Bar::new(p.birth.0, d));
        }
    }
    out
}

/// A persistence pair of the reduction: (value, vertices) of the simplex that
/// creates a class and of the one that kills it (`None`: it never dies).
#[derive(Debug, Clone, PartialEq)]
pub struct Pair {
    /// Homology dimension.
    pub dim: usize,
    /// The creator.
    pub birth: (f64, Vec<u32>),
    /// The killer.
    pub death: Option<(f64, Vec<u32>)>,
}

/// Every persistence pair in dimensions `0..=max_dim`, zero-length ones
/// included, in the order of the creators' filtration positions.
pub fn pairs(g: &NeighborGraph, max_dim: usize) -> Vec<Pair> {
    let n = g.num_vertices() as u32;
    // (value, dim, vertices)
    let mut simplices: Vec<(f64, usize, Vec<u32>)> = Vec::new();
    for u in 0..n {
        simplices.push((g.vertex_birth[u as usize], 0, vec![u]));
    }
    // grow cliques one vertex at a time, new vertices above the current maximum
    let mut frontier: Vec<(f64, Vec<u32>)> = (0..n)
        .map(|u| (g.vertex_birth[u as usize], vec![u]))
        .collect();
    for dim in 1..=max_dim + 1 {
        let mut next = Vec::new();
        for (val, s) in &frontier {
            let top = *s.last().unwrap_or(&0);
            let (ids, _) = g.row(top);
            for &w in ids.iter().filter(|&&w| w > top) {
                let mut v = *val;
                let mut ok = true;
                for &x in s {
                    match g.edge_value(x, w) {
                        Some(d) => v = v.max(d),
                        None => {
                            ok = false;
                            break;
                        }
                    }
                }
                if ok {
                    let mut t = s.clone();
                    t.push(w);
                    next.push((v, t));
                }
            }
        }
        for (v, s) in &next {
            simplices.push((*v, dim, s.clone()));
        }
        frontier = next;
    }
    // filtration order: value, then dimension (faces first), then vertices
    simplices.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let pos: std::collections::HashMap<Vec<u32>, usize> = simplices
        .iter()
        .enumerate()
        .map(|(i, s)| (s.2.clone(), i))
        .collect();
    let mut columns: Vec<Vec<usize>> = simplices
        .iter()
        .map(|(_, dim, s)| {
            if *dim == 0 {
                return Vec::new();
            }
            let mut c: Vec<usize> = (0..s.len())
                .map(|r| {
                    let f: Vec<u32> = s
                        .iter()
                        .enumerate()
                        .filter(|&(i, _)| i != r)
                        .map(|(_, &x)| x)
                        .collect();
                    pos[&f]
                })
                .collect();
            c.sort_unstable();
            c
        })
        .collect();
    let mut low_owner: Vec<Option<usize>> = vec![None; simplices.len()];
    let mut paired = vec![false; simplices.len()];
    let mut killer: Vec<Option<usize>> = vec![None; simplices.len()];
    for j in 0..columns.len() {
        while let Some(&low) = columns[j].last() {
            match low_owner[low] {
                Some(k) => {
                    let other = columns[k].clone();
                    columns[j] = sym_diff(&columns[j], &other);
                }
                None => break,
            }
        }
        if let Some(&low) = columns[j].last() {
            low_owner[low] = Some(j);
            paired[low] = true;
            paired[j] = true;
            killer[low] = Some(j);
        }
    }
    let simplex = |i: usize| (simplices[i].0, simplices[i].2.clone());
    (0..simplices.len())
        .filter(|&i| simplices[i].1 <= max_dim && (killer[i].is_some() || !paired[i]))
        .map(|i| Pair {
            dim: simplices[i].1,
            birth: simplex(i),
            death: killer[i].map(simplex),
        })
        .collect()
}

fn sym_diff(a: &[usize], b: &[usize]) -> Vec<usize> {
    let (mut i, mut j) = (0, 0);
    let mut out = Vec::with_capacity(a.len() + b.len());
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => {
                out.push(a[i]);
                i += 1;
            }
            std::cmp::Ordering::Greater => {
                out.push(b[j]);
                j += 1;
            }
            std::cmp::Ordering::Equal => {
                i += 1;
                j += 1;
            }
        }
    }
    out.extend_from_slice(&a[i..]);
    out.extend_from_slice(&b[j..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_has_one_loop() {
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]];
        let g = NeighborGraph::from_points_2d(&pts, 3.0).unwrap();
        let b = compute(&g, 1).cleaned();
        assert_eq!(b.dims[0].len(), 4);
        assert_eq!(b.dims[1], vec![Bar::new(1.0, 2f64.sqrt())]);
    }

    #[test]
    fn octahedron_from_six_ring() {
        let pts: Vec<[f64; 2]> = (0..6)
            .map(|i| {
                let a = i as f64 * std::f64::consts::PI / 3.0;
                [a.cos(), a.sin()]
            })
            .collect();
        let g = NeighborGraph::from_points_2d(&pts, 10.0).unwrap();
        let b = compute(&g, 2).cleaned();
        assert_eq!(b.dims[2].len(), 1);
        assert!((b.dims[2][0].birth - 3f64.sqrt()).abs() < 1e-12);
        assert!((b.dims[2][0].death - 2.0).abs() < 1e-12);
    }
}

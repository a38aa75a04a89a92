//! Vietoris–Rips barcodes of point clouds and distance matrices.
//!
//! Edges are the pairs with `d ≤ t` (inclusive, as ripser, GUDHI and JavaPlex).
//! Without a threshold, `t` is the enclosing radius `min_i max_j d(i,j)`: from there
//! on the complex is a cone, so the barcode equals the full filtration's (Bauer 2021,
//! §5.5) at a fraction of the cost.

use super::barcode::Barcode;
use super::located::{self, Located};
use super::neighbors::{dist2d, euclid, NeighborGraph};
use super::{reduce, TopoError};

/// Options of a Rips computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RipsOptions {
    /// Highest homology dimension (0, 1 or 2).
    pub max_dim: usize,
    /// Distance threshold `t` (edges with `d ≤ t`); `None` = enclosing radius.
    pub threshold: Option<f64>,
}

impl Default for RipsOptions {
    fn default() -> Self {
        RipsOptions {
            max_dim: 1,
            threshold: None,
        }
    }
}

impl RipsOptions {
    fn validate(&self, n: usize) -> Result<(), TopoError> {
        if self.max_dim > 2 {
            return Err(TopoError::MaxDim(self.max_dim));
        }
        reduce::check_size(n, self.max_dim)?;
        match self.threshold {
            Some(t) if t.is_nan() => Err(TopoError::NonFinite {
                what: "threshold".into(),
            }),
            Some(t) if t < 0.0 => Err(TopoError::NegativeThreshold(t)),
            _ => Ok(()),
        }
    }

    /// The threshold if finite, else `None` (∞ means the full filtration).
    fn finite_threshold(&self) -> Option<f64> {
        self.threshold.filter(|t| t.is_finite())
    }
}

fn check_finite(coords: &[f64], dim: usize) -> Result<(), TopoError> {
    match coords.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(TopoError::NonFinite {
            what: format!("coordinate {} of point {}", i % dim.max(1), i / dim.max(1)),
        }),
        None => Ok(()),
    }
}

/// Barcodes of the Rips filtration of 2D points (uniform-grid neighbour search).
pub fn barcodes(points: &[[f64; 2]], opts: &RipsOptions) -> Result<Barcode, TopoError> {
    Ok(reduce::compute(&graph_2d(points, opts)?, opts.max_dim).cleaned())
}

/// [`barcodes`] with the H1 bars located ([`located`]); vertex
/// ids are indices into `points`.
pub fn barcodes_located(points: &[[f64; 2]], opts: &RipsOptions) -> Result<Located, TopoError> {
    Ok(located::locate(&graph_2d(points, opts)?, opts.max_dim))
}

/// The sparse 1-skeleton used by [`barcodes`] (vertices renumbered in grid order).
pub fn graph_2d(points: &[[f64; 2]], opts: &RipsOptions) -> Result<NeighborGraph, TopoError> {
    opts.validate(points.len())?;
    check_finite(points.as_flattened(), 2)?;
    let t = match opts.finite_threshold() {
        Some(t) => t,
        None => enclosing_radius(points.len(), |i, j| dist2d(&points[i], &points[j])),
    };
    NeighborGraph::from_points_2d(points, t)
}

/// Barcodes of the Rips filtration of points in any dimension (`coords` row-major,
/// `dim` coordinates per point); brute-force neighbour search.
pub fn barcodes_nd(coords: &[f64], dim: usize, opts: &RipsOptions) -> Result<Barcode, TopoError> {
    Ok(reduce::compute(&graph_nd(coords, dim, opts)?, opts.max_dim).cleaned())
}

/// The 1-skeleton used by [`barcodes_nd`] (2D points go through [`graph_2d`]).
pub fn graph_nd(
    coords: &[f64],
    dim: usize,
    opts: &RipsOptions,
) -> Result<NeighborGraph, TopoError> {
    opts.validate(coords.len().checked_div(dim).unwrap_or(0))?;
    if dim == 0 {
        return Ok(NeighborGraph::from_edges(&[], &[]));
    }
    if dim == 2 {
        let pts: Vec<[f64; 2]> = coords.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
        return graph_2d(&pts, opts);
    }
    check_finite(coords, dim)?;
    let n = coords.len().checked_div(dim).unwrap_or(0);
    let p = |i: usize| &coords[i * dim..(i + 1) * dim];
    let t = match opts.finite_threshold() {
        Some(t) => t,
        None => enclosing_radius(n, |i, j| euclid(p(i), p(j))),
    };
    Ok(NeighborGraph::from_points_brute(coords, dim.max(1), t))
}

/// Barcodes of the Rips filtration of a full `n × n` distance matrix (row-major).
/// The diagonal holds vertex births (ripser's convention; 0 for plain Rips).
pub fn barcodes_distance_matrix(
    n: usize,
    d: &[f64],
    opts: &RipsOptions,
) -> Result<Barcode, TopoError> {
    Ok(reduce::compute(&graph_distance_matrix(n, d, opts)?, opts.max_dim).cleaned())
}

/// The 1-skeleton used by [`barcodes_distance_matrix`].
pub fn graph_distance_matrix(
    n: usize,
    d: &[f64],
    opts: &RipsOptions,
) -> Result<NeighborGraph, TopoError> {
    opts.validate(n)?;
    if d.len() != n * n {
        return Err(TopoError::NotSquare {
            rows: n,
            row: 0,
            cols: d.len().checked_div(n).unwrap_or(0),
        });
    }
    for i in 0..n {
        for j in 0..n {
            let v = d[i * n + j];
            if !v.is_finite() {
                return Err(TopoError::NonFinite {
                    what: format!("distance d({i},{j})"),
                });
            }
            if v < 0.0 {
                return Err(TopoError::NegativeDistance { i, j, value: v });
            }
            if v != d[j * n + i] {
                return Err(TopoError::Asymmetric {
                    i,
                    j,
                    a: v,
                    b: d[j * n + i],
                });
            }
        }
    }
    let t = match opts.finite_threshold() {
        Some(t) => t,
        None => enclosing_radius(n, |i, j| d[i * n + j].max(d[i * n + i]).max(d[j * n + j])),
    };
    Ok(NeighborGraph::from_distance_matrix(n, d, t))
}

/// Barcodes of many clouds (e.g. the frames of a run): one engine per cloud,
/// clouds spread over threads with rayon (feature `parallel`), since threads inside
/// one frame do not pay off (notes/topology.md §1).
pub fn barcodes_batch(
    clouds: &[Vec<[f64; 2]>],
    opts: &RipsOptions,
) -> Vec<Result<Barcode, TopoError>> {
    #[cfg(feature = "parallel")]
    {
        use rayon::prelude::*;
        clouds.par_iter().map(|c| barcodes(c, opts)).collect()
    }
    #[cfg(not(feature = "parallel"))]
    {
        clouds.iter().map(|c| barcodes(c, opts)).collect()
    }
}

/// `min_i max_j d(i, j)`; 0 for fewer than two points.
pub fn enclosing_radius(n: usize, d: impl Fn(usize, usize) -> f64) -> f64 {
    if n < 2 {
        return 0.0;
    }
    (0..n)
        .map(|i| {
            (0..n)
                .filter(|&j| j != i)
                .map(|j| d(i, j))
                .fold(0.0, f64::max)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn ring(k: usize) -> Vec<[f64; 2]> {
        // unit chord: radius 1 / (2 sin(π/k))
        let r = 0.5 / (PI / k as f64).sin();
        (0..k)
            .map(|i| {
                let a = 2.0 * PI * i as f64 / k as f64;
                [r * a.cos(), r * a.sin()]
            })
            .collect()
    }

    #[test]
    fn k_ring_deaths() {
        // a regular k-ring of unit chords dies at sin(⌈k/3⌉π/k)/sin(π/k) (notes §2)
        for k in 4..=10usize {
            let b = barcodes(&ring(k), &RipsOptions::default()).unwrap();
            let want = ((k.div_ceil(3)) as f64 * PI / k as f64).sin() / (PI / k as f64).sin();
            assert_eq!(b.dims[1].len(), 1, "k={k}: {:?}", b.dims[1]);
            let bar = b.dims[1][0];
            assert!((bar.birth - 1.0).abs() < 1e-12, "k={k}");
            assert!(
                (bar.death - want).abs() < 1e-12,
                "k={k}: {} vs {want}",
                bar.death
            );
            assert_eq!(b.dims[0].len(), k);
        }
    }

    #[test]
    fn known_values_table() {
        let want = [1.414, 1.618, 1.732, 2.247, 2.414, 2.532, 3.078];
        for (k, w) in (4..=10).zip(want) {
            let b = barcodes(&ring(k), &RipsOptions::default()).unwrap();
            assert!((b.dims[1][0].death - w).abs() < 5e-4, "k={k}");
        }
    }

    #[test]
    fn square_lattice_threshold_one_has_infinite_loops() {
        // the gudhi persistence_dim_max trap: 9 infinite H1 bars, no triangles at t=1
        let pts: Vec<[f64; 2]> = (0..4)
            .flat_map(|i| (0..4).map(move |j| [i as f64, j as f64]))
            .collect();
        let opts = RipsOptions {
            max_dim: 1,
            threshold: Some(1.0),
        };
        let b = barcodes(&pts, &opts).unwrap();
        assert_eq!(b.dims[1].len(), 9);
        assert!(b.dims[1].iter().all(|x| x.is_infinite() && x.birth == 1.0));
        assert_eq!(b.dims[0].iter().filter(|x| x.is_infinite()).count(), 1);
    }

    #[test]
    fn six_ring_octahedron_h2() {
        let opts = RipsOptions {
            max_dim: 2,
            threshold: None,
        };
        let pts: Vec<[f64; 2]> = (0..6)
            .map(|i| {
                let a = i as f64 * PI / 3.0;
                [a.cos(), a.sin()]
            })
            .collect();
        let b = barcodes(&pts, &opts).unwrap();
        assert_eq!(b.dims[2].len(), 1);
        assert!((b.dims[2][0].birth - 3f64.sqrt()).abs() < 1e-12);
        assert!((b.dims[2][0].death - 2.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_inputs() {
        let o = RipsOptions::default();
        let b = barcodes(&[], &o).unwrap();
        assert_eq!(b.count(0), 0);
        let b = barcodes(&[[1.0, 2.0]], &o).unwrap();
        assert_eq!(b.dims[0], vec![super::super::Bar::new(0.0, f64::INFINITY)]);
        let b = barcodes(&[[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]], &o).unwrap();
        assert_eq!(b.count(0), 1, "duplicates give zero-length bars only");
        assert!(matches!(
            barcodes(&[[f64::NAN, 0.0]], &o),
            Err(TopoError::NonFinite { .. })
        ));
        let neg = RipsOptions {
            threshold: Some(-1.0),
            ..o
        };
        assert!(matches!(
            barcodes(&[[0.0, 0.0]], &neg),
            Err(TopoError::NegativeThreshold(_))
        ));
    }

    #[test]
    fn batch_equals_one_by_one() {
        let clouds: Vec<Vec<[f64; 2]>> = (4..=10).map(ring).collect();
        let o = RipsOptions::default();
        let batch = barcodes_batch(&clouds, &o);
        for (c, b) in clouds.iter().zip(batch) {
            assert_eq!(b.unwrap(), barcodes(c, &o).unwrap());
        }
    }

    #[test]
    fn distance_matrix_matches_points() {
        let pts = ring(7);
        let n = pts.len();
        let d: Vec<f64> = (0..n * n)
            .map(|k| dist2d(&pts[k / n], &pts[k % n]))
            .collect();
        let o = RipsOptions::default();
        assert_eq!(
            barcodes_distance_matrix(n, &d, &o).unwrap(),
            barcodes(&pts, &o).unwrap()
        );
        let flat: Vec<f64> = pts.iter().flat_map(|p| [p[0], p[1], 0.0]).collect();
        let b3 = barcodes_nd(&flat, 3, &o).unwrap();
        assert_eq!(b3.count(1), 1);
    }
}

//! Barcodes of a general filtered flag complex: a graph with vertex births and
//! edge values. A simplex enters at the largest value of its edges and vertices.
//!
//! The force-chain filtration (superlevel sets of the normal force, Kramár et al.
//! PRE 87, 042207, 2013) is the sublevel filtration of a transformed value such as
//! `−|f_n|`; negative values are fine.

use super::barcode::Barcode;
use super::located::{self, Located};
use super::neighbors::NeighborGraph;
use super::{reduce, TopoError};

/// A graph filtration: vertex `i` is born at `vertex_birth[i]`, edge `(u, v, w)` at
/// `max(w, birth u, birth v)`. A repeated edge keeps its smallest value.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FilteredGraph {
    /// Birth value of each vertex.
    pub vertex_birth: Vec<f64>,
    /// Undirected edges `(u, v, value)`.
    pub edges: Vec<(u32, u32, f64)>,
}

impl FilteredGraph {
    /// `n` vertices born at 0 and no edges.
    pub fn new(n: usize) -> Self {
        FilteredGraph {
            vertex_birth: vec![0.0; n],
            edges: Vec::new(),
        }
    }

    /// Adds edge `{u, v}` with value `w`.
    pub fn add_edge(&mut self, u: u32, v: u32, w: f64) {
        self.edges.push((u, v, w));
    }

    /// Checks vertex ids, loops and finiteness.
    pub fn validate(&self) -> Result<(), TopoError> {
        let n = self.vertex_birth.len();
        if let Some(i) = self.vertex_birth.iter().position(|b| !b.is_finite()) {
            return Err(TopoError::NonFinite {
                what: format!("birth of vertex {i}"),
            });
        }
        for (e, &(u, v, w)) in self.edges.iter().enumerate() {
            for x in [u, v] {
                if x as usize >= n {
                    return Err(TopoError::VertexOutOfRange {
                        edge: e,
                        vertex: x,
                        n,
                    });
                }
            }
            if u == v {
                return Err(TopoError::SelfLoop { edge: e, vertex: u });
            }
            if !w.is_finite() {
                return Err(TopoError::NonFinite {
                    what: format!("value of edge {e} ({u}, {v})"),
                });
            }
        }
        Ok(())
    }

    /// The CSR neighbour lists the engine runs on.
    pub fn neighbor_graph(&self) -> Result<NeighborGraph, TopoError> {
        self.validate()?;
        Ok(NeighborGraph::from_edges(&self.vertex_birth, &self.edges))
    }
}

/// Barcodes of the flag complex of `graph` in dimensions `0..=max_dim` (≤ 2).
pub fn barcodes(graph: &FilteredGraph, max_dim: usize) -> Result<Barcode, TopoError> {
    Ok(reduce::compute(&checked_graph(graph, max_dim)?, max_dim).cleaned())
}

/// [`barcodes`] with the H1 bars located ([`located`]).
pub fn barcodes_located(graph: &FilteredGraph, max_dim: usize) -> Result<Located, TopoError> {
    Ok(located::locate(&checked_graph(graph, max_dim)?, max_dim))
}

fn checked_graph(graph: &FilteredGraph, max_dim: usize) -> Result<NeighborGraph, TopoError> {
    if max_dim > 2 {
        return Err(TopoError::MaxDim(max_dim));
    }
    reduce::check_size(graph.vertex_birth.len(), max_dim)?;
    graph.neighbor_graph()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::topo::Bar;

    #[test]
    fn four_cycle_with_births() {
        let mut g = FilteredGraph::new(4);
        g.vertex_birth = vec![0.0, 0.5, 0.0, 0.2];
        g.add_edge(0, 1, 1.0);
        g.add_edge(1, 2, 1.0);
        g.add_edge(2, 3, 2.0);
        g.add_edge(3, 0, 3.0);
        let b = barcodes(&g, 1).unwrap();
        assert_eq!(
            b.dims[0],
            vec![
                Bar::new(0.0, 1.0),
                Bar::new(0.0, f64::INFINITY),
                Bar::new(0.2, 2.0),
                Bar::new(0.5, 1.0)
            ]
        );
        assert_eq!(b.dims[1], vec![Bar::new(3.0, f64::INFINITY)]);
    }

    #[test]
    fn negative_values_superlevel() {
        // strongest contacts first: value = −force
        let mut g = FilteredGraph::new(3);
        g.vertex_birth = vec![-5.0, -5.0, -1.0];
        g.add_edge(0, 1, -5.0);
        g.add_edge(1, 2, -1.0);
        let b = barcodes(&g, 1).unwrap();
        assert_eq!(b.dims[0], vec![Bar::new(-5.0, f64::INFINITY)]);
    }

    #[test]
    fn rejects_bad_graphs() {
        let mut g = FilteredGraph::new(2);
        g.add_edge(0, 2, 1.0);
        assert!(matches!(
            barcodes(&g, 1),
            Err(TopoError::VertexOutOfRange { vertex: 2, .. })
        ));
        let mut g = FilteredGraph::new(2);
        g.add_edge(1, 1, 1.0);
        assert!(matches!(barcodes(&g, 1), Err(TopoError::SelfLoop { .. })));
        let mut g = FilteredGraph::new(2);
        g.add_edge(0, 1, f64::NAN);
        assert!(matches!(barcodes(&g, 1), Err(TopoError::NonFinite { .. })));
        assert!(matches!(
            barcodes(&FilteredGraph::new(1), 3),
            Err(TopoError::MaxDim(3))
        ));
    }
}

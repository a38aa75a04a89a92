//! Persistent homology: the persistence engine and barcodes.
//!
//! One engine ([`reduce`]) computes Vietoris–Rips barcodes of point clouds ([`rips`])
//! and of any filtered flag complex given by a graph with vertex births and edge
//! values ([`flag`], e.g. the force-chain filtration). It follows Ripser
//! (U. Bauer, *Ripser: efficient computation of Vietoris–Rips persistence
//! barcodes*, J. Appl. Comput. Topol. 5 (2021) 391–423):
//!
//! 1. **Threshold** `d ≤ t` (inclusive) with sparse neighbour lists; without a
//!    threshold the enclosing radius `min_i max_j d(i,j)`, past which Rips is a cone.
//! 2. **Combinatorial number system** ([`binomial`]): simplices are u64 indices.
//! 3. **One total order**: value ascending, index descending.
//! 4. **H0 by union-find** ([`union_find`]), elder rule with vertex births.
//! 5. **Persistent cohomology** (de Silva, Morozov, Vejdemo-Johansson, *Dualities in
//!    persistent (co)homology*, Inverse Problems 27 (2011)): reduce coboundaries.
//! 6. **Clearing** (Chen & Kerber, *Persistent homology computation with a twist*,
//!    EuroCG 2011): known pivots never become columns.
//! 7. **Implicit matrices**: coboundaries are enumerated from neighbour rows
//!    ([`neighbors`]); only V is stored.
//! 8. **Apparent and emergent pairs**: zero-persistence pairs found by local tests.
//!
//! On request ([`located`]) each H1 bar also gets its birth edge, death
//! triangle and death edge, recorded from the reduction's columns and pivots at
//! one push per bar; the plain path records nothing.
//!
//! Values are f64 throughout. `reduce_naive` (feature `testkit`) is the
//! textbook boundary-matrix reduction, the test oracle. [`barcode`] holds the
//! output type, its JSON form and JavaPlex quantisation; [`table`] reads the CSV tables of `slope-topo ph`
//! (whose arguments are in `crate::cli::topo`).

pub mod barcode;
pub mod binomial;
pub mod flag;
pub mod located;
pub mod neighbors;
pub mod reduce;
#[cfg(any(test, feature = "testkit"))]
pub mod reduce_naive;
pub mod rips;
pub mod table;
pub mod union_find;

pub use barcode::{Bar, Barcode, JavaPlex};
pub use flag::FilteredGraph;
pub use located::{Located, LocatedBar};
pub use rips::RipsOptions;

/// Errors of the persistence engine and its inputs.
#[derive(Debug, thiserror::Error)]
pub enum TopoError {
    /// A non-finite number where a finite one is required.
    #[error("{what} is not finite (NaN or infinity); give finite numbers")]
    NonFinite {
        /// What was not finite, with its position.
        what: String,
    },
    /// A negative distance threshold.
    #[error("threshold {0} is negative; give a threshold ≥ 0, or none for the enclosing radius")]
    NegativeThreshold(f64),
    /// A homology dimension beyond what the engine computes.
    #[error("max dimension {0} is not supported; use 0, 1 or 2")]
    MaxDim(usize),
    /// An edge endpoint that is not a vertex.
    #[error("edge {edge} has endpoint {vertex}, but the graph has only {n} vertices (0..{n})")]
    VertexOutOfRange {
        /// Edge position in the input list.
        edge: usize,
        /// The offending endpoint.
        vertex: u32,
        /// Number of vertices.
        n: usize,
    },
    /// An edge from a vertex to itself.
    #[error("edge {edge} is a self-loop at vertex {vertex}; a flag complex has no loops")]
    SelfLoop {
        /// Edge position in the input list.
        edge: usize,
        /// The vertex.
        vertex: u32,
    },
    /// A distance matrix that is not square.
    #[error("distance matrix is not square: {rows} rows but row {row} has {cols} values")]
    NotSquare {
        /// Number of rows.
        rows: usize,
        /// First offending row (1-based).
        row: usize,
        /// Its number of values.
        cols: usize,
    },
    /// A distance matrix with `d(i,j) ≠ d(j,i)`.
    #[error("distance matrix is not symmetric: d({i},{j}) = {a} but d({j},{i}) = {b}")]
    Asymmetric {
        /// Row (0-based).
        i: usize,
        /// Column (0-based).
        j: usize,
        /// `d(i,j)`.
        a: f64,
        /// `d(j,i)`.
        b: f64,
    },
    /// A negative distance.
    #[error("distance matrix has a negative entry d({i},{j}) = {value}; distances must be ≥ 0")]
    NegativeDistance {
        /// Row (0-based).
        i: usize,
        /// Column (0-based).
        j: usize,
        /// The value.
        value: f64,
    },
    /// Too many vertices for u64 simplex indices in the requested dimension.
    #[error("{n} vertices are too many for dimension {max_dim}: simplex indices C(n, {k}) overflow 63 bits; lower --max-dim or split the cloud")]
    TooLarge {
        /// Number of vertices.
        n: usize,
        /// Requested homology dimension.
        max_dim: usize,
        /// Simplex size whose count overflows.
        k: usize,
    },
    /// The input file could not be parsed.
    #[error("{file}:{line}: {message}")]
    Parse {
        /// File name.
        file: String,
        /// 1-based line number (0 for the whole file).
        line: usize,
        /// What is wrong and how to fix it.
        message: String,
    },
}

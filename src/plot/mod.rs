//! Hand-written SVG figures, no plotting dependency.
//!
//! [`svg`] is a tiny document builder (lines, rects, circles, polylines, text,
//! arrow markers); [`axes`] maps data to pixels and draws frames, ticks and labels;
//! [`colormap`] has viridis; [`barcode`] draws persistence barcodes in the style of
//! the paper (one panel per dimension, infinite bars end in an arrow).

pub mod axes;
pub mod barcode;
pub mod charts;
pub mod colormap;
pub mod svg;

pub use axes::{Axes, Rect};
pub use colormap::viridis;
pub use svg::{Color, Document, Style, TextAnchor, TextStyle};

//! The planar DEM engine.

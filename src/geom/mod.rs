//! Geometry and randomness that every stage shares and none owns: the
//! seedable generators, closest points on segments and boxes, and the
//! uniform cell grid of 2D points. Nothing here knows a scene, a log or a
//! force law, so the scene checks (`config`), the engine (`sim`) and the
//! analysis all build on it without importing each other.

pub mod grid;
pub mod rng;
pub mod segment;

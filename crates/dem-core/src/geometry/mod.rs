//! Plane geometry: vectors, polygon properties, the convex clip behind the overlap force,
//! and the Voronoi tessellation of the rock.

pub mod clip;
pub mod polygon;
pub mod rng;
pub mod segment;
pub mod vec2;
pub mod voronoi;

pub use segment::segments_cross;
pub use vec2::Vec2;

//! dem-core: the physics of hydrofrac, a 2D discrete element simulator of hydraulic fracturing
//! (Voronoi polygons joined by Timoshenko beams, overlap repulsion, border stresses, a pressurised
//! fluid with Darcy leak-off). Pure Rust; the Python bindings live in `crates/py-bindings`.
//!
//! Layers, each using only those before it: [`error`], [`codec`] (the checkpoint byte format) ->
//! [`geometry`] -> [`model`] -> [`physics`], [`fluid`] -> [`pipeline`].

pub mod codec;
pub mod error;
pub mod fluid;
pub mod geometry;
pub mod model;
pub mod physics;
pub mod pipeline;

pub use error::{DemError, Result};
pub use model::{FluidModel, Params};
pub use pipeline::{Phase, Simulation, StopReason};

//! The model: parameters and state as plain arrays (polygons, beams, border elements) plus
//! the fixed connectivity of the sides.

pub mod beams;
pub mod bodies;
pub mod borders;
pub mod params;
pub mod spec;
pub mod topology;
pub mod values;

use crate::error::{DemError, Result};
use crate::geometry::clip::MAX_VERTICES;
use crate::geometry::polygon::is_convex_ccw;
use crate::geometry::voronoi::Tessellation;
pub use beams::{Beams, BreakMode};
pub use bodies::Bodies;
pub use borders::Borders;
pub use params::{BondRestState, Boundary, ChordRule, ContactLaw, FluidModel, FluidOutline, Loading, Params, ThresholdDistribution, WellWall};
pub use topology::Topology;
pub use spec::{param_spec, Domain, ParamSpec, PARAM_SPEC};
pub use values::Value;

/// Everything that describes the rock at rest: parameters, polygons, beams, borders, sides.
#[derive(Clone, Debug)]
pub struct Model {
    pub params: Params,
    pub tessellation: Tessellation,
    pub bodies: Bodies,
    pub beams: Beams,
    pub borders: Borders,
    pub topology: Topology,
}

impl Model {
    /// Polygons from the tessellation, one stress-free beam per shared side, border elements
    /// for the non-zero stresses.
    pub fn new(params: Params, tessellation: Tessellation) -> Result<Model> {
        params.validate()?;
        let polygons: Vec<_> = (0..tessellation.n_cells()).map(|c| tessellation.cell_polygon(c)).collect();
        if polygons.is_empty() {
            return Err(DemError::Geometry("no polygons".into()));
        }
        for (c, p) in polygons.iter().enumerate() {
            if p.len() < 3 || p.len() > MAX_VERTICES {
                return Err(DemError::Geometry(format!(
                    "polygon {c} has {} vertices (allowed 3..={MAX_VERTICES})",
                    p.len()
                )));
            }
            if !is_convex_ccw(p) || !p.iter().all(|v| v.is_finite()) {
                return Err(DemError::Geometry(format!("polygon {c} is not convex and counter-clockwise")));
            }
        }
        let bodies = Bodies::from_polygons(&polygons, params.density, params.thickness);
        let mut topology = Topology::build(&tessellation, &bodies);
        let mut beams = Beams::default();
        for h in 0..topology.owner.len() {
            let (c, Some(g)) = (topology.owner[h], topology.twin[h]) else { continue };
            let d = topology.owner[g];
            if c < d {
                let k_c = h - bodies.vertex_start[c];
                let k_d = g - bodies.vertex_start[d];
                let side = (bodies.vertex(c, (k_c + 1) % bodies.n_vertices(c)) - bodies.vertex(c, k_c)).norm();
                topology.beam[h] = Some(beams.len());
                topology.beam[g] = Some(beams.len());
                beams.push(&bodies, &params, (c, d), (k_c, k_d), side);
            }
        }
        beams.draw_threshold_factors(&params);
        let borders = Borders::new(tessellation.domain, &params);
        Ok(Model { params, tessellation, bodies, beams, borders, topology })
    }
}

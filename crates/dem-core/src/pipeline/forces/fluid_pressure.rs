//! The fluid's pressure on the fracture faces, Eq. (8).

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, NO_BODY};
use crate::fluid::region::{half_edge_end, half_edge_start};
use crate::geometry::Vec2;

/// The wet sides: one item per wet side of a present polygon, `p * side * h` along the side's
/// normal into the rock, at the side's midpoint.
#[derive(Default)]
pub struct FluidPressure {
    /// The wet half-edge of each item.
    sides: Vec<usize>,
}

impl ForceStage for FluidPressure {
    fn name(&self) -> &'static str {
        "fluid_pressure"
    }

    fn energy_kind(&self) -> EnergyKind {
        EnergyKind::None
    }

    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64 {
        let (bodies, topology, region) = (world.bodies, world.topology, world.region);
        if world.pressure == 0.0 {
            loads.declare(std::iter::empty());
            return 0.0;
        }
        self.sides.clear();
        self.sides.extend(region.boundary_half_edges(topology, bodies));
        loads.declare(self.sides.iter().map(|&h| [topology.owner[h], NO_BODY]));
        let force_per_length = world.pressure * world.params.thickness;
        for (k, &h) in self.sides.iter().enumerate() {
            let c = topology.owner[h];
            let (a, b) = (half_edge_start(topology, bodies, h), half_edge_end(topology, bodies, h));
            // The left normal of a counter-clockwise side points into its polygon.
            let f = (b - a).perp() * force_per_length;
            let midpoint: Vec2 = (a + b) * 0.5;
            loads.load[k] = Some(Load {
                force_on_first: f,
                torque_on_first: (midpoint - bodies.position[c]).cross(f),
                torque_on_second: 0.0,
            });
        }
        0.0
    }
}

//! Repulsion between the polygons and the four border elements (the tectonic stress).

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, NO_BODY};
use crate::model::Borders;
use crate::physics::contact::{contact_stiffness, overlap_repulsion};

/// The border candidates of the neighbour list: one item per (border element, polygon near
/// it), acting on the polygon. Also sets each border element's net inward force (its load at
/// the current stress ramp minus the polygons' reaction, plus the far field's push), which the
/// integrator moves it by.
#[derive(Default)]
pub struct BorderElements {
    /// The neighbour-list build the items were declared from.
    generation: u64,
}

impl ForceStage for BorderElements {
    fn name(&self) -> &'static str {
        "border_elements"
    }

    fn energy_kind(&self) -> EnergyKind {
        EnergyKind::Overlap
    }

    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64 {
        let (bodies, params, candidates) = (world.bodies, world.params, &world.neighbors.border_candidates);
        if self.generation != world.neighbors.generation {
            loads.declare((0..4).flat_map(|s| candidates[s].iter().map(|&(i, _)| [i, NO_BODY])));
            self.generation = world.neighbors.generation;
        }
        let borders = &mut *world.borders;
        let (mut energy, mut item) = (0.0, 0);
        for s in 0..4 {
            borders.force[s] = 0.0;
            let wall = borders.polygon(s);
            let wall_centre = (wall[0] + wall[2]) * 0.5;
            let inward = Borders::inward_normal(s);
            let mut reaction = 0.0;
            for &(i, reference_length) in &candidates[s] {
                let k =
                    contact_stiffness(params.granular_modulus, params.thickness, bodies.equal_radius[i], f64::INFINITY);
                let law = params.contact_law;
                let contact = overlap_repulsion(
                    bodies.vertices(i),
                    bodies.position[i],
                    &wall,
                    wall_centre,
                    k,
                    reference_length,
                    law,
                    params.contact_chord,
                );
                loads.load[item] = contact.map(|c| {
                    let on_body = -c.force_on_second;
                    reaction += c.force_on_second.dot(inward);
                    energy += c.energy;
                    Load {
                        force_on_first: on_body,
                        torque_on_first: (c.point - bodies.position[i]).cross(on_body),
                        torque_on_second: 0.0,
                    }
                });
                item += 1;
            }
            if borders.active[s] {
                let (far_field, far_field_energy) = borders.far_field_force(s);
                energy += far_field_energy;
                borders.force[s] = borders.load(s, world.stress_ramp[s], params.thickness) + reaction + far_field;
            }
        }
        energy
    }
}

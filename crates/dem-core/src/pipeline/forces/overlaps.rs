//! Overlap repulsion between polygons, Eq. (5), of every candidate pair of the neighbour list,
//! and, when `contact_friction > 0`, the tangential friction of each contact
//! (physics::friction; its anchors live in the simulation's `ContactHistory`).

use rayon::prelude::*;

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, MIN_PARALLEL_CHUNK};
use crate::geometry::Vec2;
use crate::physics::contact::{contact_stiffness_of_curvature, overlap_repulsion, ContactResponse};
use crate::physics::friction::{tangential_force, Pose};

/// The candidate pairs: one item per pair `(i, j)`, acting on both at the chord's midpoint.
#[derive(Default)]
pub struct OverlapContacts {
    /// Overlap-energy estimate of each pair of the last evaluation (J).
    pair_energy: Vec<f64>,
    /// The neighbour-list build the items were declared from.
    generation: u64,
}

/// The load of a contact whose force on the second polygon is `on_second`, acting at its point.
fn pair_load(contact: &ContactResponse, on_second: Vec2, first: Vec2, second: Vec2) -> Load {
    let on_first = -on_second;
    Load {
        force_on_first: on_first,
        torque_on_first: (contact.point - first).cross(on_first),
        torque_on_second: (contact.point - second).cross(on_second),
    }
}

impl ForceStage for OverlapContacts {
    fn name(&self) -> &'static str {
        "overlap_contacts"
    }

    fn energy_kind(&self) -> EnergyKind {
        EnergyKind::Overlap
    }

    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64 {
        let (bodies, params, neighbors) = (world.bodies, world.params, world.neighbors);
        if self.generation != neighbors.generation || loads.len() != neighbors.pairs.len() {
            loads.declare(neighbors.pairs.iter().map(|&(i, j)| [i, j]));
            self.pair_energy.resize(loads.len(), 0.0);
            self.generation = neighbors.generation;
        }
        let repulsion = |i: usize, j: usize, reference_length: f64, inverse_radius_sum: f64| {
            let k = contact_stiffness_of_curvature(params.granular_modulus, params.thickness, inverse_radius_sum);
            let c = overlap_repulsion(
                bodies.vertices(i),
                bodies.position[i],
                bodies.vertices(j),
                bodies.position[j],
                k,
                reference_length,
                params.contact_law,
                params.contact_chord,
            );
            (k, c)
        };
        let items = loads
            .load
            .par_iter_mut()
            .zip(self.pair_energy.par_iter_mut())
            .with_min_len(MIN_PARALLEL_CHUNK)
            .zip(neighbors.pairs.par_iter())
            .zip(neighbors.pair_reference_length.par_iter().zip(neighbors.pair_inverse_radius_sum.par_iter()));
        let friction = params.contact_friction;
        if friction > 0.0 {
            let contacts = &mut *world.contacts;
            contacts.align(neighbors);
            let anchors = contacts.anchors_mut();
            debug_assert_eq!(anchors.len(), neighbors.pairs.len(), "align lays one anchor slot per pair");
            let pose = |i: usize| Pose { position: bodies.position[i], angle: bodies.angle[i] };
            items.zip(anchors.par_iter_mut()).for_each(
                |((((out, energy), &(i, j)), (&reference_length, &inverse_radius_sum)), anchors)| {
                    let (k, contact) = repulsion(i, j, reference_length, inverse_radius_sum);
                    let Some(c) = contact else {
                        *anchors = None;
                        *out = None;
                        return;
                    };
                    let shear_stiffness = params.contact_shear_ratio * k * reference_length;
                    let (tangential, spring_energy) =
                        tangential_force(anchors, &c, pose(i), pose(j), shear_stiffness, friction);
                    *energy = c.energy + spring_energy;
                    *out = Some(pair_load(&c, c.force_on_second + tangential, bodies.position[i], bodies.position[j]));
                },
            );
        } else {
            world.contacts.clear();
            items.for_each(|(((out, energy), &(i, j)), (&reference_length, &inverse_radius_sum))| {
                *out = repulsion(i, j, reference_length, inverse_radius_sum).1.map(|c| {
                    *energy = c.energy;
                    pair_load(&c, c.force_on_second, bodies.position[i], bodies.position[j])
                });
            });
        }
        loads.load.iter().zip(&self.pair_energy).filter(|(l, _)| l.is_some()).map(|(_, &e)| e).sum()
    }
}

//! Overlap repulsion between polygons, Eq. (5), of every candidate pair of the neighbour list.

use rayon::prelude::*;

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, MIN_PARALLEL_CHUNK};
use crate::physics::contact::{contact_stiffness_of_curvature, overlap_repulsion};

/// The candidate pairs: one item per pair `(i, j)`, acting on both at the chord's midpoint.
#[derive(Default)]
pub struct OverlapContacts {
    /// Overlap-energy estimate of each pair of the last evaluation (J).
    pair_energy: Vec<f64>,
    /// The neighbour-list build the items were declared from.
    generation: u64,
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
        loads
            .load
            .par_iter_mut()
            .zip(self.pair_energy.par_iter_mut())
            .with_min_len(MIN_PARALLEL_CHUNK)
            .zip(neighbors.pairs.par_iter())
            .zip(neighbors.pair_reference_length.par_iter().zip(neighbors.pair_inverse_radius_sum.par_iter()))
            .for_each(|(((out, energy), &(i, j)), (&reference_length, &inverse_radius_sum))| {
                let k = contact_stiffness_of_curvature(params.granular_modulus, params.thickness, inverse_radius_sum);
                let (pi, pj) = (bodies.position[i], bodies.position[j]);
                *out = overlap_repulsion(
                    bodies.vertices(i),
                    pi,
                    bodies.vertices(j),
                    pj,
                    k,
                    reference_length,
                    params.contact_law,
                )
                .map(|c| {
                    *energy = c.energy;
                    let on_first = -c.force_on_second;
                    Load {
                        force_on_first: on_first,
                        torque_on_first: (c.point - pi).cross(on_first),
                        torque_on_second: (c.point - pj).cross(c.force_on_second),
                    }
                });
            });
        loads.load.iter().zip(&self.pair_energy).filter(|(l, _)| l.is_some()).map(|(_, &e)| e).sum()
    }
}

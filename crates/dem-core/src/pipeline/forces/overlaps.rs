//! Overlap repulsion between polygons, Eq. (5), of every candidate pair of the neighbour list.

use rayon::prelude::*;

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, MIN_PARALLEL_CHUNK};
use crate::geometry::clip::{overlap, overlap_pair, Overlap};
use crate::physics::contact::{contact_stiffness_of_curvature, repulsion_of};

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
        // Two pairs per item, clipped in lockstep (`clip::overlap_pair`): each result lands in
        // its own pair's slot, bitwise what the one-pair clip gives, so the sums below (in pair
        // order) are unchanged.
        let response = |ov: &Option<Overlap>, i: usize, j: usize, reference_length: f64, inverse_radius_sum: f64| {
            let k = contact_stiffness_of_curvature(params.granular_modulus, params.thickness, inverse_radius_sum);
            ov.map(|ov| {
                let c = repulsion_of(&ov, k, reference_length, params.contact_law);
                let on_first = -c.force_on_second;
                let load = Load {
                    force_on_first: on_first,
                    torque_on_first: (c.point - bodies.position[i]).cross(on_first),
                    torque_on_second: (c.point - bodies.position[j]).cross(c.force_on_second),
                };
                (load, c.energy)
            })
        };
        let pair = |&(i, j): &(usize, usize)| (bodies.vertices(i), bodies.position[i], bodies.vertices(j), bodies.position[j]);
        loads
            .load
            .par_chunks_mut(2)
            .zip(self.pair_energy.par_chunks_mut(2))
            .with_min_len(MIN_PARALLEL_CHUNK / 2)
            .zip(neighbors.pairs.par_chunks(2))
            .zip(neighbors.pair_reference_length.par_chunks(2).zip(neighbors.pair_inverse_radius_sum.par_chunks(2)))
            .for_each(|(((out, energy), ij), (reference_length, inverse_radius_sum))| {
                let ovs = match ij {
                    [p, q] => overlap_pair(pair(p), pair(q)),
                    _ => {
                        let (a, ca, b, cb) = pair(&ij[0]);
                        [overlap(a, ca, b, cb), None]
                    }
                };
                for m in 0..ij.len() {
                    let (i, j) = ij[m];
                    out[m] = response(&ovs[m], i, j, reference_length[m], inverse_radius_sum[m]).map(|(load, e)| {
                        energy[m] = e;
                        load
                    });
                }
            });
        loads.load.iter().zip(&self.pair_energy).filter(|(l, _)| l.is_some()).map(|(_, &e)| e).sum()
    }
}

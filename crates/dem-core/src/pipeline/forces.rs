//! Force stages. Parallel stages write one result per beam or pair into scratch arrays and then
//! gather per polygon in a fixed order, so the sums are bitwise the same at any thread count.

use rayon::prelude::*;

use super::neighbors::NeighborList;
use crate::fluid::region::{half_edge_end, half_edge_start, FluidRegion};
use crate::geometry::Vec2;
use crate::model::{Beams, Bodies, Borders, Params, Topology};
use crate::physics::beam::{beam_response, BeamResponse, BeamState};
use crate::physics::contact::{contact_stiffness, contact_stiffness_of_curvature, overlap_repulsion, ContactResponse};

/// Work per rayon task: below this, splitting costs more than it saves.
const MIN_PARALLEL_CHUNK: usize = 256;

/// Per-polygon list of its beams (CSR), each `(beam, polygon is body_j)`, ascending by beam.
#[derive(Clone, Debug, Default)]
pub struct BeamIncidence {
    pub start: Vec<usize>,
    pub entries: Vec<(usize, bool)>,
}

impl BeamIncidence {
    pub fn build(n_bodies: usize, beams: &Beams) -> Self {
        let mut start = vec![0usize; n_bodies + 1];
        for b in 0..beams.len() {
            start[beams.body_i[b] + 1] += 1;
            start[beams.body_j[b] + 1] += 1;
        }
        for i in 0..n_bodies {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut entries = vec![(0, false); start[n_bodies]];
        for b in 0..beams.len() {
            let (i, j) = (beams.body_i[b], beams.body_j[b]);
            entries[fill[i]] = (b, false);
            fill[i] += 1;
            entries[fill[j]] = (b, true);
            fill[j] += 1;
        }
        BeamIncidence { start, entries }
    }
}

/// What one beam does to its two polygons (the gather needs only this; the strains and the
/// energy are written straight into the beam arrays by the parallel pass).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamLoad {
    /// Force on polygon i (the force on j is its opposite).
    pub force_i: Vec2,
    pub torque_i: f64,
    pub torque_j: f64,
}

/// Scratch memory of the force stages (not state: recomputed every step).
#[derive(Clone, Debug, Default)]
pub struct ForceScratch {
    pub beam: Vec<BeamLoad>,
    pub contact: Vec<Option<ContactResponse>>,
    /// Strain energy of the beams and overlap-energy estimate of the last evaluation (J).
    pub beam_energy: f64,
    pub contact_energy: f64,
}

/// Starts every force from the external load.
pub fn reset_forces(bodies: &mut Bodies) {
    bodies.force.clone_from(&bodies.external_force);
    bodies.torque.clone_from(&bodies.external_torque);
}

/// Beam forces (co-rotational Timoshenko) of every intact beam, gathered per polygon.
///
/// One parallel pass writes, per beam, its load into scratch and its strains and energy into
/// the beam arrays (a broken beam gets zeros, as `BeamResponse::default()`); the total energy is
/// then summed in beam order and the loads gathered per polygon in incidence order.
pub fn beam_forces(bodies: &mut Bodies, beams: &mut Beams, incidence: &BeamIncidence, scratch: &mut ForceScratch) {
    scratch.beam.resize(beams.len(), BeamLoad::default());
    {
        let bodies = &*bodies;
        let Beams {
            body_i,
            body_j,
            rest_length,
            rest_direction,
            rest_angle_i,
            rest_angle_j,
            stiffness,
            intact,
            strain_tensile,
            strain_shear,
            end_rotation,
            energy,
            ..
        } = beams;
        let (body_i, body_j, rest_length, rest_direction) = (&*body_i, &*body_j, &*rest_length, &*rest_direction);
        let (rest_angle_i, rest_angle_j, stiffness, intact) = (&*rest_angle_i, &*rest_angle_j, &*stiffness, &*intact);
        scratch
            .beam
            .par_iter_mut()
            .zip(strain_tensile.par_iter_mut())
            .zip(strain_shear.par_iter_mut())
            .zip(end_rotation.par_iter_mut())
            .zip(energy.par_iter_mut())
            .with_min_len(MIN_PARALLEL_CHUNK)
            .enumerate()
            .for_each(|(b, ((((load, tensile), shear), rotation), energy))| {
                let r = if intact[b] {
                    let (i, j) = (body_i[b], body_j[b]);
                    let state = BeamState {
                        position_i: bodies.position[i],
                        position_j: bodies.position[j],
                        rotation_i: bodies.angle[i] - rest_angle_i[b],
                        rotation_j: bodies.angle[j] - rest_angle_j[b],
                        rest_length: rest_length[b],
                        rest_direction: rest_direction[b],
                    };
                    beam_response(&state, &stiffness[b])
                } else {
                    BeamResponse::default()
                };
                *load = BeamLoad { force_i: r.force_i, torque_i: r.torque_i, torque_j: r.torque_j };
                *tensile = r.strain_tensile;
                *shear = r.strain_shear;
                *rotation = r.end_rotation;
                *energy = r.energy;
            });
    }
    let mut energy = 0.0;
    for &e in &beams.energy {
        energy += e;
    }
    scratch.beam_energy = energy;
    let results = &scratch.beam;
    let intact = &beams.intact;
    gather_per_polygon(&mut bodies.force, &mut bodies.torque, |i, force, torque| {
        for &(b, is_j) in &incidence.entries[incidence.start[i]..incidence.start[i + 1]] {
            if !intact[b] {
                continue;
            }
            let r = &results[b];
            if is_j {
                *force -= r.force_i;
                *torque += r.torque_j;
            } else {
                *force += r.force_i;
                *torque += r.torque_i;
            }
        }
    });
}

/// Lets every polygon add its own contributions to its force and torque, in parallel over
/// polygons; each polygon sums its list in a fixed order, so the result does not depend on the
/// thread count.
fn gather_per_polygon(force: &mut [Vec2], torque: &mut [f64], add: impl Fn(usize, &mut Vec2, &mut f64) + Sync + Send) {
    force
        .par_iter_mut()
        .zip(torque.par_iter_mut())
        .with_min_len(MIN_PARALLEL_CHUNK)
        .enumerate()
        .for_each(|(i, (force, torque))| add(i, force, torque));
}

/// Overlap repulsion, Eq. (5), of every candidate pair, gathered per polygon.
pub fn overlap_contacts(bodies: &mut Bodies, params: &Params, neighbors: &NeighborList, scratch: &mut ForceScratch) {
    scratch.contact.resize(neighbors.pairs.len(), None);
    {
        let bodies = &*bodies;
        scratch
            .contact
            .par_iter_mut()
            .with_min_len(MIN_PARALLEL_CHUNK)
            .zip(neighbors.pairs.par_iter())
            .zip(neighbors.pair_reference_length.par_iter().zip(neighbors.pair_inverse_radius_sum.par_iter()))
            .for_each(|((out, &(i, j)), (&reference_length, &inverse_radius_sum))| {
                let k = contact_stiffness_of_curvature(params.granular_modulus, params.thickness, inverse_radius_sum);
                *out = overlap_repulsion(
                    bodies.vertices(i),
                    bodies.position[i],
                    bodies.vertices(j),
                    bodies.position[j],
                    k,
                    reference_length,
                    params.contact_law,
                );
            });
    }
    scratch.contact_energy = scratch.contact.iter().flatten().map(|c| c.energy).sum();
    let results = &scratch.contact;
    let positions = &bodies.position;
    gather_per_polygon(&mut bodies.force, &mut bodies.torque, |i, force, torque| {
        let lever_origin = positions[i];
        for &(p, is_second) in &neighbors.body_pairs[neighbors.body_pair_start[i]..neighbors.body_pair_start[i + 1]] {
            let Some(c) = &results[p] else { continue };
            let f = if is_second { c.force_on_second } else { -c.force_on_second };
            *force += f;
            *torque += (c.point - lever_origin).cross(f);
        }
    });
}

/// Repulsion between polygons and the border elements; fills `borders.force` with the net
/// inward force (load at `ramp` minus reaction) and returns the overlap-energy estimate.
pub fn border_elements(bodies: &mut Bodies, borders: &mut Borders, params: &Params, neighbors: &NeighborList, ramp: f64) -> f64 {
    let mut energy = 0.0;
    for s in 0..4 {
        borders.force[s] = 0.0;
        if !borders.active[s] {
            continue;
        }
        let wall = borders.polygon(s);
        let wall_centre = (wall[0] + wall[2]) * 0.5;
        let inward = Borders::inward_normal(s);
        let mut reaction = 0.0;
        for &(i, reference_length) in &neighbors.border_candidates[s] {
            let k = contact_stiffness(params.granular_modulus, params.thickness, bodies.equal_radius[i], f64::INFINITY);
            let law = params.contact_law;
            let Some(c) = overlap_repulsion(bodies.vertices(i), bodies.position[i], &wall, wall_centre, k, reference_length, law)
            else {
                continue;
            };
            let on_body = -c.force_on_second;
            bodies.force[i] += on_body;
            bodies.torque[i] += (c.point - bodies.position[i]).cross(on_body);
            reaction += c.force_on_second.dot(inward);
            energy += c.energy;
        }
        borders.force[s] = borders.load(s, ramp, params.thickness) + reaction;
    }
    energy
}

/// Eq. (8): pressure `p` on every wet side of a present polygon, `p * side * h` along the
/// side's normal into the rock, at the side's midpoint.
pub fn fluid_pressure(bodies: &mut Bodies, topology: &Topology, region: &FluidRegion, pressure: f64, thickness: f64) {
    if pressure == 0.0 {
        return;
    }
    let wet: Vec<usize> = region.boundary_half_edges(topology, bodies).collect();
    for h in wet {
        let (a, b) = (half_edge_start(topology, bodies, h), half_edge_end(topology, bodies, h));
        // The left normal of a counter-clockwise side points into its polygon.
        let f = (b - a).perp() * (pressure * thickness);
        let c = topology.owner[h];
        let midpoint: Vec2 = (a + b) * 0.5;
        bodies.force[c] += f;
        bodies.torque[c] += (midpoint - bodies.position[c]).cross(f);
    }
}

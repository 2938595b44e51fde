//! Beam forces (co-rotational Timoshenko, Eq. 2) of every intact beam.

use rayon::prelude::*;

use super::{EnergyKind, ForceStage, ForceWorld, ItemLoads, Load, MIN_PARALLEL_CHUNK};
use crate::model::Beams;
use crate::physics::beam::{beam_response, BeamResponse, BeamState};

/// The beams: one item per beam, acting on its two polygons. One parallel pass writes each
/// beam's load, and its strains and energy into the beam arrays (read by the breaking rule);
/// a broken beam gets zeros (`BeamResponse::default()`) and no load. Before the bonds form
/// (settling with `bond_rest_state = "settled"`) the stage does nothing.
pub struct BeamForces;

impl ForceStage for BeamForces {
    fn name(&self) -> &'static str {
        "beam_forces"
    }

    fn energy_kind(&self) -> EnergyKind {
        EnergyKind::Strain
    }

    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64 {
        let beams = &mut *world.beams;
        // The beam set never changes (broken beams stay as items with no load).
        if loads.len() != beams.len() {
            loads.declare((0..beams.len()).map(|b| [beams.body_i[b], beams.body_j[b]]));
        }
        if !world.bonds_formed {
            loads.load.iter_mut().for_each(|l| *l = None);
            return 0.0;
        }
        let bodies = world.bodies;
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
        loads
            .load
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
                *load = intact[b].then_some(Load {
                    force_on_first: r.force_i,
                    torque_on_first: r.torque_i,
                    torque_on_second: r.torque_j,
                });
                *tensile = r.strain_tensile;
                *shear = r.strain_shear;
                *rotation = r.end_rotation;
                *energy = r.energy;
            });
        let mut total = 0.0;
        for &e in energy.iter() {
            total += e;
        }
        total
    }
}

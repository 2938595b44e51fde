//! Force stages: one interface for every force law, and the deterministic gather written once.
//!
//! A force stage ([`ForceStage`]) evaluates its law on its items — beams, candidate pairs, border
//! candidates, wet sides — at the current positions, and writes one [`Load`] per item into its
//! [`ItemLoads`]; it returns its energy. [`ForceStages`] runs the registered stages in order,
//! times each under its name and gathers the loads per polygon ([`ItemLoads::gather`]): every
//! polygon adds the loads of its items in item order, so the sums are bitwise the same at any
//! thread count. A new law is one file here plus one line in [`ForceStages::standard`]
//! (docs/ARCHITECTURE.md, "Adding a force law").

mod beams;
mod borders;
mod fluid_pressure;
mod overlaps;
#[cfg(test)]
mod tests;

use std::time::Instant;

use rayon::prelude::*;

pub use beams::BeamForces;
pub use borders::BorderElements;
pub use fluid_pressure::FluidPressure;
pub use overlaps::OverlapContacts;

use super::contact_history::ContactHistory;
use super::neighbors::NeighborList;
use crate::fluid::region::FluidRegion;
use crate::geometry::Vec2;
use crate::model::{Beams, Bodies, Borders, Params, Topology};

/// Work per rayon task: below this, splitting costs more than it saves.
pub(crate) const MIN_PARALLEL_CHUNK: usize = 256;
/// Below this many items the gather is a serial pass in item order (bitwise the same sums as
/// the parallel per-polygon gather, without building its incidence lists).
const MIN_PARALLEL_GATHER: usize = 1024;

/// What one item does to the polygons it acts on: `force_on_first` and `torque_on_first` on its
/// first polygon; the opposite force and `torque_on_second` on its second, if it has one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Load {
    pub force_on_first: Vec2,
    pub torque_on_first: f64,
    pub torque_on_second: f64,
}

/// What a stage's energy is, for the read-outs: beam strain energy, or the overlap-energy
/// estimate of contacts (between polygons or with the border elements).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnergyKind {
    Strain,
    Overlap,
    /// No stored energy (the fluid pressure does external work).
    None,
}

/// Everything a force stage may read, and the model state it may write besides the forces
/// (the beams' strains, the border elements' net force).
pub struct ForceWorld<'a> {
    pub bodies: &'a Bodies,
    pub beams: &'a mut Beams,
    pub borders: &'a mut Borders,
    pub params: &'a Params,
    pub topology: &'a Topology,
    pub neighbors: &'a NeighborList,
    /// The anchors of the frictional contacts (empty while `contact_friction` is 0).
    pub contacts: &'a mut ContactHistory,
    pub region: &'a FluidRegion,
    /// Fluid pressure in the fracture (Pa).
    pub pressure: f64,
    /// Fraction of each border element's load (sigma length h) applied now, by side (ramps up
    /// while settling).
    pub stress_ramp: [f64; 4],
    /// False while settling when the bonds form in the settled packing (docs/MODEL.md §2a).
    pub bonds_formed: bool,
}

/// One force law applied to all its items.
pub trait ForceStage: Send + Sync {
    /// Its name in `stage_times()`, the profile and `stage_energies()`.
    fn name(&self) -> &'static str;
    /// What its energy counts as.
    fn energy_kind(&self) -> EnergyKind;
    /// Evaluates the law at the current positions: declares the items' polygons when they may
    /// have changed ([`ItemLoads::declare`]), writes every item's load (`None`: the item acts
    /// on nothing now) and returns the stage's energy (J).
    fn compute(&mut self, world: &mut ForceWorld<'_>, loads: &mut ItemLoads) -> f64;
}

/// No polygon: the second end of an item acting on one polygon (a border element, the fluid).
pub const NO_BODY: usize = usize::MAX;

/// A stage's items (the polygons each acts on) and their loads of the last evaluation.
#[derive(Clone, Debug, Default)]
pub struct ItemLoads {
    /// `[first, second or NO_BODY]` of every item.
    ends: Vec<[usize; 2]>,
    declared: Vec<[usize; 2]>,
    /// One load per item; `None` acts on nothing.
    pub load: Vec<Option<Load>>,
    /// Per polygon, its items `(item, polygon is the second end)` ascending (CSR); built for
    /// the parallel gather when the items change.
    incidence_start: Vec<usize>,
    incidence: Vec<(usize, bool)>,
    incidence_stale: bool,
}

impl ItemLoads {
    /// Declares the items; the incidence lists are rebuilt only when they differ from the last.
    pub fn declare(&mut self, items: impl IntoIterator<Item = [usize; 2]>) {
        self.declared.clear();
        self.declared.extend(items);
        if self.declared != self.ends {
            std::mem::swap(&mut self.declared, &mut self.ends);
            self.incidence_stale = true;
        }
        self.load.resize(self.ends.len(), None);
    }

    pub fn len(&self) -> usize {
        self.ends.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// The polygons of item `k`.
    pub fn ends(&self, k: usize) -> [usize; 2] {
        self.ends[k]
    }

    fn rebuild_incidence(&mut self, n_bodies: usize) {
        let start = &mut self.incidence_start;
        start.clear();
        start.resize(n_bodies + 1, 0);
        for e in &self.ends {
            for &body in e.iter().filter(|&&b| b != NO_BODY) {
                start[body + 1] += 1;
            }
        }
        for i in 0..n_bodies {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        self.incidence.clear();
        self.incidence.resize(start[n_bodies], (0, false));
        for (k, e) in self.ends.iter().enumerate() {
            for (end, &body) in e.iter().enumerate().filter(|(_, &b)| b != NO_BODY) {
                self.incidence[fill[body]] = (k, end == 1);
                fill[body] += 1;
            }
        }
        self.incidence_stale = false;
    }

    /// Adds every item's load to its polygons' force and torque. Each polygon receives its
    /// items' loads in item order, serially for few items or in parallel over polygons.
    pub fn gather(&mut self, force: &mut [Vec2], torque: &mut [f64]) {
        if self.ends.len() < MIN_PARALLEL_GATHER {
            for (e, load) in self.ends.iter().zip(&self.load) {
                let Some(l) = load else { continue };
                force[e[0]] += l.force_on_first;
                torque[e[0]] += l.torque_on_first;
                if e[1] != NO_BODY {
                    force[e[1]] -= l.force_on_first;
                    torque[e[1]] += l.torque_on_second;
                }
            }
            return;
        }
        if self.incidence_stale || self.incidence_start.len() != force.len() + 1 {
            self.rebuild_incidence(force.len());
        }
        let (start, incidence, loads) = (&self.incidence_start, &self.incidence, &self.load);
        force.par_iter_mut().zip(torque.par_iter_mut()).with_min_len(MIN_PARALLEL_CHUNK).enumerate().for_each(
            |(i, (force, torque))| {
                for &(k, is_second) in &incidence[start[i]..start[i + 1]] {
                    let Some(l) = &loads[k] else { continue };
                    if is_second {
                        *force -= l.force_on_first;
                        *torque += l.torque_on_second;
                    } else {
                        *force += l.force_on_first;
                        *torque += l.torque_on_first;
                    }
                }
            },
        );
    }
}

/// The registered force stages, their loads, energies and times.
pub struct ForceStages {
    stages: Vec<Box<dyn ForceStage>>,
    loads: Vec<ItemLoads>,
    /// Energy of each stage's last evaluation (J).
    pub energy: Vec<f64>,
    /// Wall time spent in each stage (s).
    pub seconds: Vec<f64>,
}

impl ForceStages {
    /// The model's force laws, in the order they are applied: beams (Eq. 2), overlap
    /// repulsion (Eq. 5), border elements (tectonic stress), fluid pressure (Eq. 8).
    pub fn standard() -> Self {
        Self::new(vec![
            Box::new(BeamForces),
            Box::new(OverlapContacts::default()),
            Box::new(BorderElements::default()),
            Box::new(FluidPressure::default()),
        ])
    }

    pub fn new(stages: Vec<Box<dyn ForceStage>>) -> Self {
        let n = stages.len();
        ForceStages { stages, loads: vec![ItemLoads::default(); n], energy: vec![0.0; n], seconds: vec![0.0; n] }
    }

    /// Adds a stage after the others.
    pub fn push(&mut self, stage: Box<dyn ForceStage>) {
        self.stages.push(stage);
        self.loads.push(ItemLoads::default());
        self.energy.push(0.0);
        self.seconds.push(0.0);
    }

    /// Forces and torques of the current positions: the external load, then every stage's
    /// loads gathered in stage order.
    pub fn compute(&mut self, world: &mut ForceWorld<'_>, force: &mut [Vec2], torque: &mut [f64]) {
        force.copy_from_slice(&world.bodies.external_force);
        torque.copy_from_slice(&world.bodies.external_torque);
        for (k, stage) in self.stages.iter_mut().enumerate() {
            let start = Instant::now();
            let loads = &mut self.loads[k];
            self.energy[k] = stage.compute(world, loads);
            loads.gather(force, torque);
            self.seconds[k] += start.elapsed().as_secs_f64();
        }
    }

    /// Sum of the energies of the stages of `kind` (J), in stage order.
    pub fn energy_of(&self, kind: EnergyKind) -> f64 {
        let mut sum = 0.0;
        for (stage, &e) in self.stages.iter().zip(&self.energy) {
            if stage.energy_kind() == kind {
                sum += e;
            }
        }
        sum
    }

    /// (name, J) of every stage.
    pub fn named_energies(&self) -> Vec<(&'static str, f64)> {
        self.stages.iter().map(|s| s.name()).zip(self.energy.iter().copied()).collect()
    }

    /// (name, s) of every stage.
    pub fn named_seconds(&self) -> Vec<(&'static str, f64)> {
        self.stages.iter().map(|s| s.name()).zip(self.seconds.iter().copied()).collect()
    }

    /// Names of the stages, in order.
    pub fn names(&self) -> Vec<&'static str> {
        self.stages.iter().map(|s| s.name()).collect()
    }
}

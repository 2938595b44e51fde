//! The fluid stages of the step and their read-outs: the fluid region and its breakdown, the
//! leak-off, the pressure law, the start of the fluid at t = 0, pre-cut cracks.

use super::Simulation;
use crate::error::{DemError, Result};
use crate::fluid::pressure::pressure;
use crate::fluid::region::FluidRegion;
use crate::geometry::{segments_cross, Vec2};
use crate::model::{BondRestState, FluidModel, Model, WellWall};
use crate::pipeline::neighbors::NeighborList;
use crate::pipeline::run_state::{Breakdown, Phase};

impl Simulation {
    pub(super) fn fluid_active(&self) -> bool {
        self.region.hole.is_some()
    }

    /// Spreads the fluid into newly broken connected cracks, walks the boundary, and updates
    /// the fracture volume. A walk that does not close (broken side topology) is an error: the
    /// area it would give means nothing.
    pub(super) fn update_fluid_region(&mut self, broke: bool) -> Result<bool> {
        if !self.fluid_active() {
            return Ok(false);
        }
        let m = &self.model;
        let spread = broke && self.region.spread(&m.topology, &m.bodies, &m.beams);
        self.region.walk(&m.topology, &m.bodies);
        if self.region.open_loops > 0 {
            return Err(DemError::FluidRegion(format!(
                "{} boundary walk(s) do not close at step {} (broken side topology); the fracture area is not defined",
                self.region.open_loops, self.state.step
            )));
        }
        self.state.fracture_volume = m.params.thickness * (self.region.area - self.region.initial_area);
        // The column's breakdown (docs/MODEL.md §9a). Only the column law has one: a stiff rock
        // under injection stores far less than the hole (fig11-cal: V < h A0 to the end), and
        // its breakdown is the first break of the ramp (hydrofrac.analysis).
        let column = m.params.fluid_model == FluidModel::Column;
        if column && self.state.breakdown.is_none() && !self.state.breakdown_unknown && self.region.broken_down() {
            self.state.breakdown = Some(Breakdown { time: self.state.time, pressure: self.state.peak_pressure });
        }
        Ok(spread)
    }

    /// Leak-off rate from the cached conductance; re-rasterizes the fluid region every
    /// `leakoff_every` steps or when it spread.
    pub(super) fn update_leakoff(&mut self, spread: bool, ticks: u64) -> Result<()> {
        if !self.fluid_active() {
            return Ok(());
        }
        let Some(solver) = self.leakoff.as_mut() else { return Ok(()) };
        let p = &self.model.params;
        // The step counter was advanced by the clock stage: step - 1 is this step's index.
        if spread || (self.state.step - 1) % p.leakoff_every == 0 || self.state.leakoff_loops.is_empty() {
            let loops = self.region.loop_points(&self.model.topology, &self.model.bodies);
            solver.update(&loops)?;
            self.state.conductance = solver.conductance();
            self.state.leakoff_loops = loops;
        }
        // (h k / mu) (p - p_res) G in this order: the steady rate is bitwise what it always was.
        let darcy = p.thickness * p.permeability / p.viscosity;
        let excess = self.state.pressure - p.reservoir_pressure;
        let dt = p.dt;
        self.state.q_lost = if p.pore_storage > 0.0 {
            darcy * self.advance_pore_pressure(excess, ticks)?
        } else {
            darcy * excess * self.state.conductance
        };
        self.state.lost_volume += self.state.q_lost * (ticks as f64 * dt);
        Ok(())
    }

    /// Transient leak-off: advances the pore pressure by whole `pore_time_step`s of the fluid
    /// time passed (backward Euler, the fluid at `excess = p - p_res`) and returns the flux out
    /// of the fluid region at that pressure, in units of `h k / mu` (Pa).
    fn advance_pore_pressure(&mut self, excess: f64, ticks: u64) -> Result<f64> {
        let Some(solver) = self.leakoff.as_mut() else { return Ok(0.0) };
        let p = &self.model.params;
        if self.state.pore_excess.is_empty() {
            self.state.pore_excess = vec![0.0; solver.grid().len()];
        }
        let step_ticks = ((p.pore_time_step / p.dt).round() as u64).max(1);
        let step = step_ticks as f64 * p.dt;
        let spacing = solver.grid().spacing;
        let shift = spacing * spacing * p.pore_storage * p.viscosity / (p.permeability * step);
        self.state.pore_pending_ticks += ticks;
        while self.state.pore_pending_ticks >= step_ticks {
            solver.advance_pore_pressure(&mut self.state.pore_excess, excess, shift)?;
            self.state.pore_pending_ticks -= step_ticks;
        }
        Ok(solver.transient_loss(&self.state.pore_excess, excess))
    }

    /// Nodes of the leak-off grid (0 without leak-off).
    pub(crate) fn leakoff_grid_nodes(&self) -> usize {
        self.leakoff.as_ref().map_or(0, |s| s.grid().len())
    }

    /// Eq. (9) or (14) at the current fluid time, volume and lost volume.
    pub(super) fn update_pressure(&mut self) {
        if self.state.phase == Phase::Running && self.fluid_active() {
            let s = &self.state;
            let pumped = s.pumped_volume(self.model.params.column_pump_rate);
            self.state.pressure = pressure(&self.model.params, s.time, s.fracture_volume, s.lost_volume, pumped);
            self.state.peak_pressure = self.state.peak_pressure.max(self.state.pressure);
        }
    }

    /// t = 0: removes the polygon nearest the hole point with its beams and wets its sides.
    pub(super) fn start_fluid(&mut self) -> Result<()> {
        if self.state.phase == Phase::Settling && self.model.params.bond_rest_state == BondRestState::Settled {
            self.cement_bonds();
        }
        self.state.phase = Phase::Running;
        let m = &mut self.model;
        m.borders.engage_far_field();
        if m.params.fluid_model == FluidModel::None {
            return Ok(());
        }
        let hole = hole_polygon(m)?;
        if on_domain_edge(m, hole) {
            return Err(DemError::FluidRegion(format!(
                "the polygon nearest the hole point ({hole}) lies on the domain edge after settling: the fluid would \
                 leave the domain at once"
            )));
        }
        m.bodies.active[hole] = false;
        m.bodies.velocity[hole] = Vec2::ZERO;
        m.bodies.angular_velocity[hole] = 0.0;
        for b in 0..m.beams.len() {
            if m.beams.body_i[b] == hole || m.beams.body_j[b] == hole {
                m.beams.intact[b] = false;
                m.beams.removed[b] = true;
            }
        }
        self.region = FluidRegion::start(&m.topology, &m.bodies, hole, m.params.fluid_outline);
        // Beams broken while settling (or cut before t = 0) that touch the hole take the fluid now.
        self.region.spread(&m.topology, &m.bodies, &m.beams);
        self.region.walk(&m.topology, &m.bodies);
        self.region.initial_area = self.region.area;
        self.state.fracture_volume = 0.0;
        self.state.pressure = pressure(&m.params, 0.0, 0.0, 0.0, 0.0);
        self.state.peak_pressure = self.state.pressure;
        self.seal_well()?;
        // The hole's neighbours lost their partner: rebuild the neighbour list.
        self.neighbors = NeighborList::new(self.neighbors.skin);
        self.state.forces_stale = true;
        Ok(())
    }

    /// Pre-cuts a crack along the segment `a`-`b`: removes (without logging a break) every
    /// intact beam whose line of centres crosses the segment — the beams a crack along that line
    /// would break — and lets the fluid into the cut where it touches the fluid region.
    /// Returns how many beams were cut.
    pub fn cut(&mut self, a: Vec2, b: Vec2) -> usize {
        let m = &mut self.model;
        let mut cut = 0;
        for k in 0..m.beams.len() {
            if !m.beams.intact[k] {
                continue;
            }
            let p = m.bodies.position[m.beams.body_i[k]];
            let q = m.bodies.position[m.beams.body_j[k]];
            if segments_cross(a, b, p, q) {
                m.beams.intact[k] = false;
                m.beams.removed[k] = true;
                cut += 1;
            }
        }
        if self.region.hole.is_some() {
            self.region.spread(&m.topology, &m.bodies, &m.beams);
            self.region.walk(&m.topology, &m.bodies);
            self.state.fracture_volume = m.params.thickness * (self.region.area - self.region.initial_area);
            // Re-rasterize the leak-off grid on the next step.
            self.state.leakoff_loops.clear();
        }
        self.state.forces_stale = true;
        cut
    }

    /// The fluid loops as point lists (first = the one through the hole's first side).
    pub fn fracture_loops(&self) -> Vec<Vec<Vec2>> {
        self.region.loop_points(&self.model.topology, &self.model.bodies)
    }

    /// Pore pressure per leak-off node (Pa) and the grid, when leak-off is on. The nodes of a
    /// sealed well's wall hold no pore fluid; they report the well's pressure (drawn as part of
    /// the well on the map).
    pub fn pore_pressure(&self) -> Option<(Vec<f64>, crate::fluid::leakoff::Grid)> {
        let solver = self.leakoff.as_ref()?;
        if self.state.leakoff_loops.is_empty() {
            return None;
        }
        let p = &self.model.params;
        let dp = self.state.pressure - p.reservoir_pressure;
        let mut field: Vec<f64> = if self.state.pore_excess.is_empty() {
            solver.unit_field().iter().map(|u| p.reservoir_pressure + dp * u).collect()
        } else {
            let fluid = solver.fluid_mask();
            self.state.pore_excess.iter().zip(fluid).map(|(&w, &f)| p.reservoir_pressure + if f { dp } else { w }).collect()
        };
        // The same expression as the open fluid nodes', so the well and its wall agree to the bit.
        for (value, &sealed) in field.iter_mut().zip(solver.sealed_mask()) {
            if sealed {
                *value = p.reservoir_pressure + dp;
            }
        }
        Some((field, solver.grid()))
    }

    /// Seals the well's wall on the leak-off grid when `well_wall = "sealed"`: the outline of the
    /// polygon removed at t = 0, which stays where it was cut (docs/MODEL.md §9).
    fn seal_well(&mut self) -> Result<()> {
        if self.model.params.well_wall != WellWall::Sealed {
            return Ok(());
        }
        if let (Some(solver), Some(hole)) = (self.leakoff.as_mut(), self.region.hole) {
            solver.seal(self.model.bodies.vertices(hole))?;
        }
        Ok(())
    }

    /// Restores the leak-off solver from the loops it was last rasterized from.
    pub(crate) fn refresh_leakoff(&mut self) -> Result<()> {
        self.seal_well()?;
        if let Some(solver) = self.leakoff.as_mut() {
            if !self.state.leakoff_loops.is_empty() {
                solver.update(&self.state.leakoff_loops)?;
                self.state.conductance = solver.conductance();
            }
        }
        Ok(())
    }

    /// Numeric factorizations of the leak-off problem so far (each change of the fluid's grid
    /// nodes costs one; 0 without leak-off). Not checkpointed: it counts this process's.
    pub fn leakoff_factorizations(&self) -> usize {
        self.leakoff.as_ref().map_or(0, |solver| solver.factorizations())
    }

    /// Volume injected so far: q t for the injection model, what the pump put into the column
    /// for the column law (docs/MODEL.md §9a), 0 otherwise.
    pub fn injected_volume(&self) -> f64 {
        match self.model.params.fluid_model {
            FluidModel::Injection => self.model.params.injection_rate * self.state.time,
            FluidModel::Column => self.state.pumped_volume(self.model.params.column_pump_rate),
            _ => 0.0,
        }
    }
}

/// The present polygon nearest the hole point (the domain centre by default): the one removed at
/// t = 0. Ties go to the lower index.
pub(super) fn hole_polygon(m: &Model) -> Result<usize> {
    let d = m.tessellation.domain;
    let target = match m.params.hole {
        Some([x, y]) => Vec2::new(x, y),
        None => Vec2::new(0.5 * (d[0] + d[2]), 0.5 * (d[1] + d[3])),
    };
    (0..m.bodies.len())
        .filter(|&i| m.bodies.active[i])
        .min_by(|&a, &b| {
            let da = (m.bodies.position[a] - target).norm2();
            let db = (m.bodies.position[b] - target).norm2();
            da.total_cmp(&db).then(a.cmp(&b))
        })
        .ok_or_else(|| DemError::Geometry("no polygon to remove for the hole".into()))
}

/// Whether polygon `i` has a side on the domain edge (the fluid region's walk cannot close
/// around a hole open to the outside).
pub(super) fn on_domain_edge(m: &Model, i: usize) -> bool {
    m.tessellation.edge_labels[i].iter().any(|l| matches!(l, crate::geometry::voronoi::SideLabel::Border(_)))
}

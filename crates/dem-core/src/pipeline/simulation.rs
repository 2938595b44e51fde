//! The simulation: model + run state + scratch, and the step as a short list of named stages.
//!
//! One step (`Simulation::step_once`) runs, in this order, each stage timed under its name
//! (`timers::Stage`):
//!
//! 1. `drift` — positions from the half-step velocities (velocity Verlet, Eq. (7)), with the
//!    step's damping (`damping_now`, chosen once for the drift and the kick);
//! 2. `neighbors` — the Verlet list, rebuilt only when something moved half a skin;
//! 3. the force stages at the new positions (pipeline::forces, each timed under its name):
//!    `beam_forces` (Eq. 2), `overlap_contacts` (Eq. 5), `border_elements` (tectonic stress),
//!    `fluid_pressure` (Eq. 8);
//! 4. `kick` — velocities from the new forces, with the damping of Eq. (6) (with the rock
//!    near rest in quasi-static loading, `quasi_static_damping_factor` of it: `damping_now`);
//! 5. `breaking` — Eq. (4) on the strains of the force stage, and the beams whose static
//!    fatigue damage reached 1 (physics::breaking; docs/MODEL.md §3a);
//! 6. `fluid_region` — the fluid enters newly broken connected sides; boundary walk; V; the
//!    breakdown (V >= h A0, docs/MODEL.md §9a);
//! 7. `fluid_clock` — how far the fluid time advances this step (1 dt in dynamic loading; up
//!    to `quasi_static_max_speedup` dt in quasi-static loading, pipeline::loading); the end of
//!    settling (t = 0) is decided here; never past the next fatigue break; then (timed under
//!    `breaking`) the fatigue damage of the fluid time it advanced;
//! 8. `leakoff` — Darcy loss rate, Eqs. (10)-(13), integrated over the fluid-time step;
//! 9. `pressure_law` — Eq. (9) (with the column pump's volume) or (14) at the new fluid time;
//! 10. `stop_rules` — end time, target volume, breakthrough, equilibrium (pipeline::stop_rules);
//!     an equilibrium before the breakdown starts the column pump instead, if it has one.
//!
//! Breaking follows the kick so that a break acts from the next step's forces on, and the
//! pressure law follows the leak-off so that Eq. (14) sees this step's V_lost.
//!
//! The fluid stages (6, 8, 9) and the start of the fluid at t = 0 are in `simulation/fluid.rs`;
//! the rest measures the quasi-static clock (7) judges are in `simulation/rest.rs`.

mod fluid;
mod rest;

use fluid::{hole_polygon, on_domain_edge};

use super::contact_history::ContactHistory;
use super::forces::{EnergyKind, ForceStage, ForceStages, ForceWorld};
use super::integrate;
use super::loading::FluidClock;
use super::neighbors::NeighborList;
pub use super::run_state::{Breakdown, Phase, RunState};
use super::stop_rules::{self, StopInputs};
pub use super::stop_rules::StopReason;
use super::timers::{Stage, StageTimers};
use crate::error::{DemError, Result};
use crate::fluid::leakoff::{LeakoffSolver, OuterBoundary};
use crate::fluid::region::FluidRegion;
use crate::geometry::voronoi::{self, Tessellation};
use crate::model::{BondRestState, FluidModel, Model, Params};
pub use crate::physics::breaking::BreakEvent;
use crate::physics::breaking::{accumulate_fatigue, break_beams, fatigue_horizon};
use crate::physics::stability::critical_time_step;

/// A polygon moving more than this fraction of its size in one step is divergence.
const MAX_MOVE_FRACTION: f64 = 0.1;
/// Settled border elements carry their load to this relative accuracy.
const SETTLE_FORCE_TOLERANCE: f64 = 1e-3;
/// Steps between the settling checks.
const SETTLE_CHECK_EVERY: u64 = 100;

/// The whole simulation.
pub struct Simulation {
    pub model: Model,
    pub state: RunState,
    pub region: FluidRegion,
    pub neighbors: NeighborList,
    /// The anchors of the frictional contacts (docs/MODEL.md §13).
    pub contacts: ContactHistory,
    pub timers: StageTimers,
    pub critical_dt: f64,
    forces: ForceStages,
    /// Mean polygon size sqrt(area) (m): with the load it makes the force scale of the
    /// quasi-static loading's rest test.
    mean_size: f64,
    leakoff: Option<LeakoffSolver>,
}

impl Simulation {
    /// A simulation on the Voronoi tessellation of an `nx x ny` lattice.
    pub fn from_lattice(params: Params, nx: usize, ny: usize, cell: f64, jitter: f64, seed: u64) -> Result<Self> {
        params.validate()?;
        // The pump starts when the equilibrium rule fires (docs/MODEL.md §9a). Checked here, not
        // in `validate`: a running simulation may switch the rule off later (update_stop_rules).
        if params.column_pump_rate > 0.0 && !params.stop_at_equilibrium {
            return Err(DemError::param(
                "column_pump_rate",
                format!(
                    "starts when the equilibrium rule fires: needs stop_at_equilibrium = true, got {} (or set column_pump_rate = 0)",
                    params.column_pump_rate
                ),
            ));
        }
        let tess = voronoi::tessellate(nx, ny, cell, jitter, seed)?;
        Simulation::new(params, tess)
    }

    /// A simulation on a given tessellation.
    pub fn new(params: Params, tessellation: Tessellation) -> Result<Self> {
        let model = Model::new(params, tessellation)?;
        let critical_dt = critical_time_step(&model);
        let p = &model.params;
        if p.dt > critical_dt && !p.force_dt {
            return Err(DemError::param(
                "dt",
                format!(
                    "{:e} s is above the critical time step {critical_dt:.3e} s estimated from the stiffest \
                     beam/contact; use dt <= {critical_dt:.3e} (or force_dt = true)",
                    p.dt
                ),
            ));
        }
        let mean_size = model.bodies.area.iter().map(|a| a.sqrt()).sum::<f64>() / model.bodies.len() as f64;
        let skin = p.neighbor_skin.unwrap_or(0.05 * mean_size);
        let leakoff = if p.leakoff && p.fluid_model != FluidModel::None {
            Some(LeakoffSolver::new(model.tessellation.domain, p.leakoff_spacing, OuterBoundary::Rectangle)?)
        } else {
            None
        };
        let settling = model.borders.any_loaded();
        let mut sim = Simulation {
            state: RunState {
                step: 0,
                time: 0.0,
                fluid_ticks: 0,
                settle_time: 0.0,
                settle_steps: 0,
                cement_steps: None,
                clock: FluidClock::default(),
                phase: if settling { Phase::Settling } else { Phase::Running },
                stop_reason: None,
                pressure: 0.0,
                fracture_volume: 0.0,
                lost_volume: 0.0,
                q_lost: 0.0,
                conductance: 0.0,
                dissipated_energy: 0.0,
                events: Vec::new(),
                forces_stale: true,
                equilibrium_samples: Vec::new(),
                leakoff_loops: Vec::new(),
                pore_excess: Vec::new(),
                pore_pending_ticks: 0,
                beam_energy: 0.0,
                contact_energy: 0.0,
                breakdown: None,
                pump_start: None,
                peak_pressure: 0.0,
                breakdown_unknown: false,
            },
            region: FluidRegion::default(),
            neighbors: NeighborList::new(skin),
            contacts: ContactHistory::default(),
            timers: StageTimers::default(),
            critical_dt,
            forces: ForceStages::standard(),
            mean_size,
            leakoff,
            model,
        };
        if sim.model.params.fluid_model != FluidModel::None && on_domain_edge(&sim.model, hole_polygon(&sim.model)?) {
            let (field, why) = match sim.model.params.hole {
                Some(_) => ("hole", "the polygon nearest this point"),
                None => ("nx", "with so few polygons the centre polygon"),
            };
            return Err(DemError::param(
                field,
                format!("{why} lies on the domain edge, so the fluid would leave the domain at once (allowed: a hole point \
                         whose polygon has no side on the edge, nx, ny >= 3)"),
            ));
        }
        if !settling {
            sim.start_fluid()?;
        }
        Ok(sim)
    }

    pub fn params(&self) -> &Params {
        &self.model.params
    }

    /// Advances up to `n` steps; stops early when a stop rule fires. Returns the steps done.
    ///
    /// The steps run inside a rayon pool of `rayon::current_num_threads()` workers (so
    /// `RAYON_NUM_THREADS` and an enclosing `ThreadPool::install` decide), entered once per call:
    /// the parallel stages then start from a worker instead of waking the pool every stage.
    pub fn step(&mut self, n: u64) -> Result<u64> {
        self.run_steps(n, f64::INFINITY, false)
    }

    /// Advances up to `n` steps, returning early when a stop rule fires, when the phase changes
    /// (settling ends) or when the fluid time reaches `until` (s). `until` only returns control:
    /// it does not cut a step, so in quasi-static loading the step that reaches it may pass it
    /// (the clock lands only on multiples of `quasi_static_sync_every` and on `t_end`, whatever
    /// the caller asks for; docs/MODEL.md §11). Returns the steps done.
    pub fn advance(&mut self, n: u64, until: f64) -> Result<u64> {
        self.run_steps(n, until, true)
    }

    fn run_steps(&mut self, n: u64, until: f64, stop_at_phase_change: bool) -> Result<u64> {
        let pool = shared_pool()?;
        pool.install(|| {
            for done in 0..n {
                let phase = self.state.phase;
                if phase == Phase::Stopped || (phase == Phase::Running && self.state.time >= until - 0.5 * self.model.params.dt) {
                    return Ok(done);
                }
                self.step_once()?;
                if stop_at_phase_change && self.state.phase != phase {
                    return Ok(done + 1);
                }
            }
            Ok(n)
        })
    }

    /// One step: the stages of the module doc, in order.
    fn step_once(&mut self) -> Result<()> {
        let dt = self.model.params.dt;
        let damping = self.damping_now();
        if self.state.forces_stale {
            self.compute_forces();
        }
        let step = self.state.step;
        let remap = self.state.phase == Phase::Settling && self.model.params.settle_remap;
        let bodies = &mut self.model.bodies;
        let borders = &mut self.model.borders;
        self.timers.time(Stage::Drift, || -> Result<()> {
            integrate::drift(bodies, damping, dt, step, MAX_MOVE_FRACTION)?;
            let faces_before = remap.then(|| borders.faces());
            integrate::drift_borders(borders, dt);
            if let Some(before) = faces_before {
                integrate::remap_with_borders(bodies, before, borders.faces());
            }
            bodies.update_world_vertices();
            Ok(())
        })?;
        self.compute_forces();
        let bodies = &mut self.model.bodies;
        let borders = &mut self.model.borders;
        let dissipated = self.timers.time(Stage::Kick, || {
            integrate::kick_borders(borders, dt);
            integrate::kick(bodies, damping, dt)
        });
        self.state.dissipated_energy += dissipated;
        let broke = self.timed(Stage::Breaking, Self::break_beams);
        let spread = self.timed(Stage::FluidRegion, |sim| sim.update_fluid_region(broke))?;
        let ticks = self.timed(Stage::FluidClock, |sim| sim.advance_clock(broke))?;
        // Static fatigue over the fluid time this step advanced; its breaks come in the next
        // step's breaking stage (docs/MODEL.md §3a).
        self.timed(Stage::Breaking, |sim| {
            let m = &mut sim.model;
            accumulate_fatigue(&mut m.beams, &m.params, ticks as f64 * m.params.dt)
        });
        self.timed(Stage::Leakoff, |sim| sim.update_leakoff(spread, ticks))?;
        self.timed(Stage::PressureLaw, Self::update_pressure);
        self.timed(Stage::StopRules, Self::apply_stop_rules);
        Ok(())
    }

    /// The polygons' damping of this step: `damping`, except where the quasi-static clock found
    /// the rock near rest at the last step (`FluidClock::near_rest`: no break for the quiet
    /// steps, a lag within a few tolerances). There the damping decides nothing but how fast
    /// the rock creeps to its equilibrium, and the paper's overdamped lattice relaxes its slow
    /// modes ~8x faster at a tenth of its damping (docs/MODEL.md §11). Chosen once at the start
    /// of the step, for its drift and its kick; a break clears the flag, so the steps after a
    /// break, its ringing, keep `damping` (the breaking step itself ran at the reduced one).
    fn damping_now(&self) -> f64 {
        let p = &self.model.params;
        let near_rest = p.loading == crate::model::Loading::QuasiStatic && self.state.phase == Phase::Running && self.state.clock.near_rest;
        if near_rest { p.damping * p.quasi_static_damping_factor } else { p.damping }
    }

    /// Runs one stage on the whole simulation, timed under `stage`.
    #[inline]
    fn timed<T>(&mut self, stage: Stage, f: impl FnOnce(&mut Self) -> T) -> T {
        let start = std::time::Instant::now();
        let out = f(self);
        self.timers.seconds[stage as usize] += start.elapsed().as_secs_f64();
        out
    }

    /// Forces of the current positions: the neighbour list, then the force stages.
    fn compute_forces(&mut self) {
        let stress_ramp = self.stress_ramp();
        let bonds_formed = self.bonds_formed();
        let m = &mut self.model;
        let neighbors = &mut self.neighbors;
        self.timers.time(Stage::Neighbors, || {
            if neighbors.needs_rebuild(&m.bodies, &m.borders) {
                neighbors.rebuild(&m.bodies, &m.borders, &m.topology);
            }
        });
        // The forces are written apart from the rest of the polygons' state the stages read.
        let (mut force, mut torque) = (std::mem::take(&mut m.bodies.force), std::mem::take(&mut m.bodies.torque));
        let mut world = ForceWorld {
            bodies: &m.bodies,
            beams: &mut m.beams,
            borders: &mut m.borders,
            params: &m.params,
            topology: &m.topology,
            neighbors: &self.neighbors,
            contacts: &mut self.contacts,
            region: &self.region,
            pressure: self.state.pressure,
            stress_ramp,
            bonds_formed,
        };
        self.forces.compute(&mut world, &mut force, &mut torque);
        (m.bodies.force, m.bodies.torque) = (force, torque);
        self.state.beam_energy = self.forces.energy_of(EnergyKind::Strain);
        self.state.contact_energy = self.forces.energy_of(EnergyKind::Overlap);
        self.state.forces_stale = false;
    }

    /// Adds a force law after the standard ones (pipeline::forces): it acts from the next force
    /// evaluation on. A checkpoint stores no stages: a restored simulation has the standard ones.
    pub fn register_force_stage(&mut self, stage: Box<dyn ForceStage>) {
        self.forces.push(stage);
        self.state.forces_stale = true;
    }

    /// (name, seconds) of every stage of the step, in order (the force stages by name).
    pub fn stage_times(&self) -> Vec<(&'static str, f64)> {
        self.timers.named(&self.forces.named_seconds())
    }

    /// (name, J) of the energy of every force stage's last evaluation.
    pub fn stage_energies(&self) -> Vec<(&'static str, f64)> {
        self.forces.named_energies()
    }

    /// Whether the beams act: always, except while settling before they are cemented.
    pub(crate) fn bonds_formed(&self) -> bool {
        self.state.phase != Phase::Settling
            || match self.model.params.bond_rest_state {
                BondRestState::Tessellation => true,
                BondRestState::Settled => false,
                BondRestState::MeanStress => self.state.cement_steps.is_some(),
            }
    }

    /// Time into the current settling stage (s): the whole settling, or for `mean_stress`
    /// since the bonds formed once they have.
    fn settle_stage_time(&self) -> f64 {
        match self.state.cement_steps {
            Some(steps) => (self.state.settle_steps - steps) as f64 * self.model.params.dt,
            None => self.state.settle_time,
        }
    }

    /// Fraction of each border element's load (sigma length h) applied now. While settling it
    /// ramps over `stress_ramp_time`; for `mean_stress` first to the mean stress, then, after
    /// the bonds form, from there to the element's own stress (docs/MODEL.md §2a).
    pub(crate) fn stress_ramp(&self) -> [f64; 4] {
        let p = &self.model.params;
        if self.state.phase != Phase::Settling {
            return [1.0; 4];
        }
        let ramp = if p.stress_ramp_time > 0.0 { (self.settle_stage_time() / p.stress_ramp_time).min(1.0) } else { 1.0 };
        if p.bond_rest_state != BondRestState::MeanStress {
            return [ramp; 4];
        }
        let mean = 0.5 * (p.sigma_x + p.sigma_y);
        self.model.borders.stress.map(|sigma| match (sigma > 0.0, self.state.cement_steps.is_some()) {
            (false, _) => ramp,
            (true, false) => ramp * mean / sigma,
            (true, true) => (mean + (sigma - mean) * ramp) / sigma,
        })
    }

    /// Eq. (4) on every intact beam (physics::breaking); logs each break. Returns whether any broke.
    fn break_beams(&mut self) -> bool {
        let (m, st) = (&mut self.model, &mut self.state);
        break_beams(&mut m.beams, &m.bodies, &m.params, st.time, st.step, &mut st.events) > 0
    }

    /// Advances the step counter and the clocks; ends settling (t = 0) when the rock has
    /// settled. Returns the fluid-time step in units of dt (0 while settling).
    fn advance_clock(&mut self, broke: bool) -> Result<u64> {
        let dt = self.model.params.dt;
        self.state.step += 1;
        match self.state.phase {
            Phase::Settling => {
                self.state.settle_steps += 1;
                self.state.settle_time = self.state.settle_steps as f64 * dt;
                if self.settled() {
                    if self.model.params.bond_rest_state == BondRestState::MeanStress && self.state.cement_steps.is_none() {
                        self.cement_at_mean_stress();
                    } else {
                        self.start_fluid()?;
                    }
                }
                Ok(0)
            }
            Phase::Running => {
                let p = &self.model.params;
                let mut ticks_left = super::loading::ticks_to_landing(self.state.fluid_ticks, p);
                // Never step past the next fatigue break (at the strains of now).
                let horizon = fatigue_horizon(&self.model.beams, p);
                if horizon.is_finite() {
                    ticks_left = ticks_left.min(((horizon / dt).ceil() as u64).max(1));
                }
                let lag = if p.loading == crate::model::Loading::QuasiStatic { self.rest_measures().strain_lag } else { 0.0 };
                let ticks = self.state.clock.advance(p, broke, lag, ticks_left);
                self.state.fluid_ticks += ticks;
                self.state.time = self.state.fluid_ticks as f64 * dt;
                Ok(ticks)
            }
            Phase::Stopped => Ok(0),
        }
    }

    fn settled(&self) -> bool {
        let p = &self.model.params;
        let t = self.settle_stage_time();
        if t < p.stress_ramp_time || self.state.step % SETTLE_CHECK_EVERY != 0 {
            return false;
        }
        let ramp = self.stress_ramp();
        let kinetic = self.model.bodies.kinetic_energy();
        let elastic = self.state.beam_energy + self.state.contact_energy;
        let br = &self.model.borders;
        // An element without stress carries nothing while settling (its far field acts from t = 0).
        let balanced = (0..4).all(|s| {
            !br.active[s]
                || br.fixed[s]
                || br.stress[s] == 0.0
                || br.force[s].abs() <= SETTLE_FORCE_TOLERANCE * br.load(s, ramp[s], p.thickness)
        });
        (balanced && kinetic <= p.settle_tolerance * elastic) || t >= p.stress_ramp_time + p.settle_max_time
    }

    /// The bonds form in the current packing: every beam takes it as its rest state, stress-free
    /// now, while the load already carried stays in the contacts (docs/MODEL.md §2a).
    fn cement_bonds(&mut self) {
        let m = &mut self.model;
        m.beams.set_rest_state_to_current(&m.bodies, &m.params);
        self.state.forces_stale = true;
    }

    /// `mean_stress`: the packing has settled under the mean stress; the bonds form in it, and
    /// settling goes on while the deviator ramps up on the bonded rock.
    fn cement_at_mean_stress(&mut self) {
        self.cement_bonds();
        self.state.cement_steps = Some(self.state.settle_steps);
    }

    fn apply_stop_rules(&mut self) {
        if self.state.phase != Phase::Running {
            return;
        }
        let inputs = StopInputs {
            fluid_active: self.fluid_active(),
            breakthrough: self.region.breakthrough,
            fracture_volume: self.state.fracture_volume,
            time: self.state.time,
            pressure: self.state.pressure,
            n_broken: self.model.beams.n_broken(),
            pumping: self.state.pumping(),
        };
        let (beams, params) = (&self.model.beams, &self.model.params);
        let criticality = || crate::physics::breaking::criticality(beams, params);
        // A break due in the run's last steps would not be taken (it breaks in the next step's
        // breaking stage): not waited for.
        let time_left = params.t_end - self.state.time - 1.5 * params.dt;
        let fatigue_break_due = || fatigue_horizon(beams, params) < time_left;
        match stop_rules::check(params, &inputs, &mut self.state.equilibrium_samples, criticality, fatigue_break_due) {
            Some(StopReason::Equilibrium) if self.pump_may_start() => {
                // The column's p0 did not break this rock: pump it up from here (docs/MODEL.md §9a).
                self.state.pump_start = Some(self.state.time);
                self.state.equilibrium_samples.clear();
            }
            Some(r) => {
                self.state.stop_reason = Some(r);
                self.state.phase = Phase::Stopped;
            }
            None => {}
        }
    }

    /// The rock came to rest under the column before the breakdown, and the
    /// column has a pump that has not run yet.
    fn pump_may_start(&self) -> bool {
        let p = &self.model.params;
        p.fluid_model == FluidModel::Column
            && p.column_pump_rate > 0.0
            && self.state.pump_start.is_none()
            && self.state.breakdown.is_none()
            && !self.state.breakdown_unknown
    }

    // ----- read-outs -------------------------------------------------------------------

    /// Beam strain energy plus the overlap-energy estimate of the current positions (J). Forces
    /// stale since the state was set are computed in the shared pool (an error if its threads
    /// cannot start, as in a step).
    pub fn elastic_energy(&mut self) -> Result<f64> {
        if self.state.forces_stale {
            shared_pool()?.install(|| self.compute_forces());
        }
        Ok(self.state.beam_energy + self.state.contact_energy)
    }

    pub fn kinetic_energy(&self) -> f64 {
        self.model.bodies.kinetic_energy()
    }

    /// Marks the forces stale after the state was assigned from outside.
    pub fn invalidate_forces(&mut self) {
        self.model.bodies.update_world_vertices();
        self.state.forces_stale = true;
    }

}

/// The worker count rayon would use: the enclosing pool's inside one, else `RAYON_NUM_THREADS`
/// (0 or unset: the cores). Read without `rayon::current_num_threads()`, which outside a pool
/// builds rayon's global pool and panics when the system refuses its threads.
fn requested_threads() -> usize {
    if rayon::current_thread_index().is_some() {
        return rayon::current_num_threads();
    }
    std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&n| n > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// One rayon pool per process, sized by [`requested_threads`] when first needed (and again if
/// that changes, e.g. a different `RAYON_NUM_THREADS` inside an enclosing pool).
fn shared_pool() -> Result<std::sync::Arc<rayon::ThreadPool>> {
    use std::sync::{Arc, Mutex};
    static POOL: Mutex<Option<Arc<rayon::ThreadPool>>> = Mutex::new(None);
    let threads = requested_threads();
    let mut guard = POOL.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(pool) = guard.as_ref().filter(|p| p.current_num_threads() == threads) {
        return Ok(pool.clone());
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            let why = format!("cannot start {threads} worker threads: {e} (allowed: fewer, by RAYON_NUM_THREADS or --threads)");
            DemError::param("threads", why)
        })?;
    let pool = Arc::new(pool);
    *guard = Some(pool.clone());
    Ok(pool)
}

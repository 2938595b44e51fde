//! The run state (everything that changes during a run besides the polygons and beams) and
//! its checkpoint section.

use super::loading::FluidClock;
use super::stop_rules::{EquilibriumSample, StopReason};
use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::Vec2;
use crate::model::BreakMode;
use crate::physics::breaking::BreakEvent;

/// Where a run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Border stresses ramping up and the rock settling, before t = 0.
    Settling,
    /// The fluid phase (or the plain rock when there is no fluid).
    Running,
    /// A stop rule fired.
    Stopped,
}

/// Everything that changes during a run besides the polygons and beams.
#[derive(Clone, Debug)]
pub struct RunState {
    pub step: u64,
    /// Fluid time (s), 0 at the start of the fluid phase: always `fluid_ticks * dt`.
    pub time: f64,
    /// Fluid time in units of dt (one per step in dynamic loading).
    pub fluid_ticks: u64,
    /// Time spent settling before t = 0 (s): `settle_steps * dt`.
    pub settle_time: f64,
    pub settle_steps: u64,
    /// `bond_rest_state = "mean_stress"`: the settling step at which the bonds formed (the end
    /// of the mean-stress stage), None before.
    pub cement_steps: Option<u64>,
    /// The quasi-static loading's controller.
    pub clock: FluidClock,
    pub phase: Phase,
    pub stop_reason: Option<StopReason>,
    pub pressure: f64,
    pub fracture_volume: f64,
    pub lost_volume: f64,
    pub q_lost: f64,
    pub conductance: f64,
    pub dissipated_energy: f64,
    pub events: Vec<BreakEvent>,
    /// Forces do not match the positions (after an assignment or the start of the fluid).
    pub forces_stale: bool,
    /// Equilibrium samples, oldest first.
    pub equilibrium_samples: Vec<EquilibriumSample>,
    /// Loops the leak-off grid was last rasterized from (kept so a restore is exact).
    pub leakoff_loops: Vec<Vec<Vec2>>,
    /// Transient leak-off (`pore_storage > 0`): pore pressure above `p_res` at every leak-off
    /// grid node (Pa, row-major); empty for the steady leak-off.
    pub pore_excess: Vec<f64>,
    /// Fluid time (units of dt) not yet taken by a pore-pressure step.
    pub pore_pending_ticks: u64,
    /// Energies of the last force evaluation (J).
    pub beam_energy: f64,
    pub contact_energy: f64,
    /// The column law's breakdown: when the fracture first held as much fluid as the hole
    /// (V >= h A0) or the fluid reached the domain's edge (docs/MODEL.md §9a), and the highest
    /// pressure until then; None before, and for the other laws.
    pub breakdown: Option<Breakdown>,
    /// Fluid time at which the column pump started (`column_pump_rate > 0`: the rock came to
    /// rest before the breakdown; docs/MODEL.md §9a); None if it never did.
    pub pump_start: Option<f64>,
    /// Highest pressure since t = 0 (Pa; 0 before).
    pub peak_pressure: f64,
    /// Restored from a checkpoint that kept no breakdown (version < 5) past the breakdown: its
    /// time and pressure are unknown, and none is recorded later.
    pub breakdown_unknown: bool,
}

/// The breakdown of a run: the fracture holding as much fluid as the hole, or the fluid at the
/// domain's edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Breakdown {
    /// Fluid time (s) at the start of the step it came in.
    pub time: f64,
    /// The breakdown pressure (Pa): the highest the pressure stood before it.
    pub pressure: f64,
}

impl RunState {
    /// Volume pumped into the column so far (0 unless its pump started).
    pub fn pumped_volume(&self, rate: f64) -> f64 {
        crate::fluid::pressure::pumped_volume(rate, self.pump_start, self.breakdown.map(|e| e.time), self.time)
    }

    /// The column pump is running: started and no breakdown yet.
    pub fn pumping(&self) -> bool {
        self.pump_start.is_some() && self.breakdown.is_none()
    }
}

impl Phase {
    fn from_code(code: u64) -> Result<Phase> {
        Ok(match code {
            0 => Phase::Settling,
            1 => Phase::Running,
            2 => Phase::Stopped,
            _ => return Err(corrupt(format!("unknown phase {code}"))),
        })
    }
}

fn stop_reason_from(code: u64) -> Result<Option<StopReason>> {
    Ok(match code {
        0 => Some(StopReason::EndTime),
        1 => Some(StopReason::Equilibrium),
        2 => Some(StopReason::TargetVolume),
        3 => Some(StopReason::Breakthrough),
        u64::MAX => None,
        _ => return Err(corrupt(format!("unknown stop reason {code}"))),
    })
}

/// Checkpoint section of the run state: counters, phase, fluid read-outs, break log,
/// equilibrium samples, leak-off loops (`write_main`), then the clocks (`write_clock`), then
/// (version 2) the transient pore pressure (`write_pore_pressure`).
impl RunState {
    pub(crate) const SECTION: &'static [u8; 8] = b"runstate";
    /// 3: the step the bonds formed at while settling (`write_cement`); 4: the equilibrium
    /// samples' criticalities (`write_equilibrium_criticality`); 5: the breakdown and
    /// the column pump (`write_pump`); 6: static fatigue (`write_fatigue`); 7: whether the
    /// quasi-static clock found the rock near rest (`write_near_rest`).
    pub(crate) const SECTION_VERSION: u64 = 7;

    pub(crate) fn write_main(&self, w: &mut Writer) {
        w.u64(self.step);
        w.f64(self.time);
        w.f64(self.settle_time);
        w.u64(self.phase as u64);
        w.u64(self.stop_reason.map_or(u64::MAX, |r| r as u64));
        for x in [self.pressure, self.fracture_volume, self.lost_volume, self.q_lost, self.conductance, self.dissipated_energy] {
            w.f64(x);
        }
        w.f64(self.beam_energy);
        w.f64(self.contact_energy);
        w.bool(self.forces_stale);
        w.u64(self.events.len() as u64);
        for e in &self.events {
            w.f64(e.time);
            w.u64(e.step);
            w.u64(e.beam as u64);
            w.u64(e.mode as u64);
            w.vec2(e.position);
            w.f64(e.energy);
        }
        w.u64(self.equilibrium_samples.len() as u64);
        for k in &self.equilibrium_samples {
            w.f64(k.time);
            w.f64(k.pressure);
            w.u64(k.n_broken as u64);
        }
        w.u64(self.leakoff_loops.len() as u64);
        self.leakoff_loops.iter().for_each(|l| w.vec2s(l));
    }

    /// Reads what [`RunState::write_main`] wrote; break events must name one of `n_beams` beams.
    pub(crate) fn read_main(&mut self, r: &mut Reader, n_beams: usize) -> Result<()> {
        self.step = r.u64()?;
        self.time = r.f64()?;
        self.settle_time = r.f64()?;
        self.phase = Phase::from_code(r.u64()?)?;
        self.stop_reason = stop_reason_from(r.u64()?)?;
        if self.stop_reason.is_some() != (self.phase == Phase::Stopped) {
            return Err(corrupt("stop reason does not match the phase"));
        }
        self.pressure = r.f64()?;
        self.fracture_volume = r.f64()?;
        self.lost_volume = r.f64()?;
        self.q_lost = r.f64()?;
        self.conductance = r.f64()?;
        self.dissipated_energy = r.f64()?;
        self.beam_energy = r.f64()?;
        self.contact_energy = r.f64()?;
        self.forces_stale = r.bool()?;
        self.events = (0..r.len()?)
            .map(|_| {
                Ok(BreakEvent {
                    time: r.f64()?,
                    step: r.u64()?,
                    beam: r.index(n_beams, "break event beam")?,
                    mode: BreakMode::from_code(r.u64()?)?,
                    position: r.vec2()?,
                    energy: r.f64()?,
                })
            })
            .collect::<Result<_>>()?;
        // The criticalities follow in `write_equilibrium_criticality` (version 4); until read they
        // are unknown, and an unknown sample never counts as steady.
        self.equilibrium_samples = (0..r.len()?)
            .map(|_| {
                Ok(EquilibriumSample {
                    time: r.f64()?,
                    pressure: r.f64()?,
                    n_broken: r.u64()? as usize,
                    criticality: f64::INFINITY,
                })
            })
            .collect::<Result<_>>()?;
        self.leakoff_loops = (0..r.len()?).map(|_| r.vec2s()).collect::<Result<_>>()?;
        Ok(())
    }

    pub(crate) fn write_clock(&self, w: &mut Writer) {
        w.u64(self.fluid_ticks);
        w.u64(self.settle_steps);
        w.u64(self.clock.speedup);
        w.u64(self.clock.quiet_steps);
    }

    /// Reads the clocks; the fluid time must be `fluid_ticks * dt`.
    pub(crate) fn read_clock(&mut self, r: &mut Reader, dt: f64) -> Result<()> {
        self.fluid_ticks = r.u64()?;
        self.settle_steps = r.u64()?;
        self.clock.speedup = r.u64()?;
        self.clock.quiet_steps = r.u64()?;
        if self.clock.speedup == 0 || self.time != self.fluid_ticks as f64 * dt {
            return Err(corrupt("fluid clock does not match the fluid time"));
        }
        Ok(())
    }

    pub(crate) fn write_pore_pressure(&self, w: &mut Writer) {
        w.u64(self.pore_pending_ticks);
        w.u64(self.pore_excess.len() as u64);
        self.pore_excess.iter().for_each(|&x| w.f64(x));
    }

    /// Reads the transient pore pressure; it must have `grid_nodes` values or none.
    pub(crate) fn read_pore_pressure(&mut self, r: &mut Reader, grid_nodes: usize) -> Result<()> {
        self.pore_pending_ticks = r.u64()?;
        let n = r.len()?;
        if n != 0 && n != grid_nodes {
            return Err(corrupt(format!("pore pressure has {n} values for {grid_nodes} leak-off grid nodes")));
        }
        self.pore_excess = (0..n).map(|_| r.f64()).collect::<Result<_>>()?;
        if self.pore_excess.iter().any(|x| !x.is_finite()) {
            return Err(corrupt("pore pressure is not finite"));
        }
        Ok(())
    }

    pub(crate) fn write_cement(&self, w: &mut Writer) {
        w.u64(self.cement_steps.unwrap_or(u64::MAX));
    }

    /// Reads what [`RunState::write_cement`] wrote; it must not lie after the settling steps.
    pub(crate) fn read_cement(&mut self, r: &mut Reader) -> Result<()> {
        let steps = r.u64()?;
        self.cement_steps = (steps != u64::MAX).then_some(steps);
        if self.cement_steps.is_some_and(|s| s > self.settle_steps) {
            return Err(corrupt("bonds formed after the end of settling"));
        }
        Ok(())
    }

    pub(crate) fn write_equilibrium_criticality(&self, w: &mut Writer) {
        w.u64(self.equilibrium_samples.len() as u64);
        self.equilibrium_samples.iter().for_each(|k| w.f64(k.criticality));
    }

    /// Reads what [`RunState::write_equilibrium_criticality`] wrote: one value per sample.
    pub(crate) fn read_equilibrium_criticality(&mut self, r: &mut Reader) -> Result<()> {
        let n = r.len()?;
        if n != self.equilibrium_samples.len() {
            return Err(corrupt(format!("{n} criticalities for {} equilibrium samples", self.equilibrium_samples.len())));
        }
        for k in self.equilibrium_samples.iter_mut() {
            k.criticality = r.f64()?;
            if k.criticality.is_nan() {
                return Err(corrupt("equilibrium sample criticality is NaN"));
            }
        }
        Ok(())
    }

    pub(crate) fn write_pump(&self, w: &mut Writer) {
        w.bool(self.breakdown_unknown);
        w.bool(self.breakdown.is_some());
        let breakdown = self.breakdown.unwrap_or(Breakdown { time: 0.0, pressure: 0.0 });
        w.f64(breakdown.time);
        w.f64(breakdown.pressure);
        w.bool(self.pump_start.is_some());
        w.f64(self.pump_start.unwrap_or(0.0));
        w.f64(self.peak_pressure);
    }

    /// Reads what [`RunState::write_pump`] wrote; neither time may lie after the fluid time,
    /// and a pump cannot have started after the breakdown (it starts only before).
    pub(crate) fn read_pump(&mut self, r: &mut Reader) -> Result<()> {
        self.breakdown_unknown = r.bool()?;
        let has_breakdown = r.bool()?;
        let breakdown = Breakdown { time: r.f64()?, pressure: r.f64()? };
        let has_pump = r.bool()?;
        let start = r.f64()?;
        self.peak_pressure = r.f64()?;
        self.breakdown = has_breakdown.then_some(breakdown);
        self.pump_start = has_pump.then_some(start);
        if !(self.peak_pressure >= self.pressure) {
            return Err(corrupt("peak pressure below the pressure (or NaN)"));
        }
        let after_now = |t: f64| !(t >= 0.0 && t <= self.time);
        if self.breakdown.is_some_and(|e| after_now(e.time) || !e.pressure.is_finite()) {
            return Err(corrupt("breakdown time outside the fluid time (or its pressure not finite)"));
        }
        if self.pump_start.is_some_and(after_now) {
            return Err(corrupt("column pump start outside the fluid time"));
        }
        if self.breakdown_unknown && self.breakdown.is_some() {
            return Err(corrupt("a breakdown both recorded and unknown"));
        }
        if let (Some(t0), Some(e)) = (self.pump_start, self.breakdown) {
            if t0 > e.time {
                return Err(corrupt("the column pump started after the breakdown"));
            }
        }
        Ok(())
    }

    /// Whether the quasi-static clock found the rock near rest at the last step (it selects
    /// the damping of the next one).
    pub(crate) fn write_near_rest(&self, w: &mut Writer) {
        w.bool(self.clock.near_rest);
    }

    /// Reads what [`RunState::write_near_rest`] wrote.
    pub(crate) fn read_near_rest(&mut self, r: &mut Reader) -> Result<()> {
        self.clock.near_rest = r.bool()?;
        Ok(())
    }

    /// The static-fatigue state (docs/MODEL.md §3a): every beam's damage.
    pub(crate) fn write_fatigue(w: &mut Writer, damage: &[f64]) {
        w.f64s(damage);
    }

    /// Reads what [`RunState::write_fatigue`] wrote: `n_beams` damages, each in [0, 1] (1: due
    /// or broken by fatigue).
    pub(crate) fn read_fatigue(r: &mut Reader, n_beams: usize) -> Result<Vec<f64>> {
        let damage = r.exactly(n_beams, "beam fatigue damages", Reader::f64s)?;
        if damage.iter().any(|d| !(0.0..=1.0).contains(d)) {
            return Err(corrupt("beam fatigue damage outside [0, 1] (or NaN)"));
        }
        Ok(damage)
    }

    /// The clocks of a checkpoint that has none (format 01): derived from the stored times.
    pub(crate) fn derive_clock(&mut self, dt: f64) {
        self.fluid_ticks = (self.time / dt).round() as u64;
        self.settle_steps = (self.settle_time / dt).round() as u64;
        self.time = self.fluid_ticks as f64 * dt;
    }
}

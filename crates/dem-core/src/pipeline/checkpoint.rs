//! Checkpoints: the whole dynamic state in a small little-endian binary format, so that a
//! restored simulation continues bitwise identically. The static model (polygons, beams) is
//! rebuilt from the stored parameters and tessellation exactly as at construction.
//!
//! Format 04: the magic, then one section per owner of state, each written and read by its
//! owner with its own format version (`codec::Writer::section`):
//!
//! | section | owner | holds |
//! |---|---|---|
//! | `params` | `model::Params` (values.rs) | every parameter by name |
//! | `tessella` | `geometry::voronoi::Tessellation` | domain, sites, vertices, cells, side labels |
//! | `bodies` | `model::Bodies` | positions, angles, velocities, forces, loads, flags |
//! | `beams` | `model::Beams` | intact/removed, strains, energy, rest state |
//! | `borders` | `model::Borders` | displacement, velocity, net force of each border element |
//! | `fluidreg` | `fluid::region::FluidRegion` | wet flags, hole, A(0), breakthrough |
//! | `runstate` | `pipeline::run_state::RunState` | counters, phase, read-outs, events, clocks, the beams' fatigue damage |
//! | `neighbrs` | `pipeline::neighbors::NeighborList` | the skin |
//! | `contacts` | `pipeline::contact_history::ContactHistory` | anchors of the frictional contacts (absent before friction existed: none) |
//!
//! and an FNV-1a checksum of everything before it, so a flipped or cut byte is refused as such.
//! Every length, index, vertex id, side label and enum code is range-checked as well (unknown
//! codes are refused, never mapped to a default), and a section must be read to its end.
//! Formats 03 and 01 (the same fields in one flat run, without section headers; 01 without
//! checksum, clocks or rest state) are still read.

use super::contact_history::ContactHistory;
use super::neighbors::NeighborList;
use super::simulation::{RunState, Simulation};
use crate::codec::{checksum, corrupt, Reader, Writer};
use crate::error::Result;
use crate::fluid::region::FluidRegion;
use crate::geometry::voronoi::Tessellation;
use crate::model::{Beams, Bodies, Borders, Params};

const MAGIC: &[u8; 8] = b"HFCKPT04";
/// The flat formats: 03 (with checksum, clocks and rest state), 01 (neither).
const MAGIC_V3: &[u8; 8] = b"HFCKPT03";
const MAGIC_V1: &[u8; 8] = b"HFCKPT01";
const NEIGHBORS_SECTION: &[u8; 8] = b"neighbrs";

/// Which layout a checkpoint has.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Layout {
    Sections,
    Flat { with_clock: bool },
}

impl Simulation {
    /// The full state as bytes (format 04).
    pub fn checkpoint(&self) -> Vec<u8> {
        let (m, s) = (&self.model, &self.state);
        let mut w = Writer::default();
        w.0.extend_from_slice(MAGIC);
        w.section(Params::SECTION, Params::SECTION_VERSION, |w| m.params.write_checkpoint(w));
        w.section(Tessellation::SECTION, Tessellation::SECTION_VERSION, |w| m.tessellation.write_checkpoint(w));
        w.section(Bodies::SECTION, Bodies::SECTION_VERSION, |w| m.bodies.write_state(w));
        w.section(Beams::SECTION, Beams::SECTION_VERSION, |w| {
            m.beams.write_state(w);
            m.beams.write_rest_state(w);
        });
        w.section(Borders::SECTION, Borders::SECTION_VERSION, |w| m.borders.write_state(w));
        w.section(FluidRegion::SECTION, FluidRegion::SECTION_VERSION, |w| self.region.write_checkpoint(w));
        w.section(RunState::SECTION, RunState::SECTION_VERSION, |w| {
            s.write_main(w);
            s.write_clock(w);
            s.write_pore_pressure(w);
            s.write_cement(w);
            s.write_equilibrium_criticality(w);
            s.write_pump(w);
            RunState::write_fatigue(w, &m.beams.fatigue_damage);
            s.write_near_rest(w);
        });
        w.section(NEIGHBORS_SECTION, 1, |w| w.f64(self.neighbors.skin));
        w.section(ContactHistory::SECTION, ContactHistory::SECTION_VERSION, |w| self.contacts.write_checkpoint(w));
        let sum = checksum(&w.0);
        w.u64(sum);
        w.0
    }

    /// A simulation from [`Simulation::checkpoint`] bytes (formats 04, 03 and 01).
    pub fn restore(data: &[u8]) -> Result<Simulation> {
        let magic = data.get(..MAGIC.len());
        let (layout, data) = if magic == Some(MAGIC.as_slice()) || magic == Some(MAGIC_V3.as_slice()) {
            let body = data.len().checked_sub(8).filter(|&n| n >= MAGIC.len()).ok_or_else(|| corrupt("truncated data"))?;
            let stored = u64::from_le_bytes(data[body..].try_into().expect("8 bytes"));
            if checksum(&data[..body]) != stored {
                return Err(corrupt("checksum mismatch (the data are damaged or truncated)"));
            }
            let layout = if magic == Some(MAGIC.as_slice()) { Layout::Sections } else { Layout::Flat { with_clock: true } };
            (layout, &data[..body])
        } else if magic == Some(MAGIC_V1.as_slice()) {
            (Layout::Flat { with_clock: false }, data)
        } else {
            return Err(corrupt("not a hydrofrac checkpoint (bad magic)"));
        };
        let mut file = Reader::new(data, MAGIC.len());
        let sim = match layout {
            Layout::Sections => restore_sections(&mut file)?,
            Layout::Flat { with_clock } => restore_flat(&mut file, with_clock)?,
        };
        if !file.is_done() {
            return Err(corrupt("unexpected trailing data"));
        }
        Ok(sim)
    }
}

/// Runs `read` on the payload of the next section, which must be `tag`, and checks that it
/// read all of it.
fn section<T>(file: &mut Reader, tag: &[u8; 8], version: u64, read: impl FnOnce(&mut Reader) -> Result<T>) -> Result<T> {
    versioned_section(file, tag, version, |r, _| read(r))
}

/// As [`section`], for an owner that reads its older versions too: `read` gets the version.
fn versioned_section<T>(
    file: &mut Reader,
    tag: &[u8; 8],
    version: u64,
    read: impl FnOnce(&mut Reader, u64) -> Result<T>,
) -> Result<T> {
    let (found, mut payload) = file.section(tag, 1..=version)?;
    let out = read(&mut payload, found)?;
    payload.finish(&String::from_utf8_lossy(tag).trim_end_matches('\0').to_string())?;
    Ok(out)
}

fn restore_sections(file: &mut Reader) -> Result<Simulation> {
    let params = section(file, Params::SECTION, Params::SECTION_VERSION, Params::read_checkpoint)?;
    let tess = section(file, Tessellation::SECTION, Tessellation::SECTION_VERSION, Tessellation::read_checkpoint)?;
    let mut sim = Simulation::new(params, tess)?;
    let m = &mut sim.model;
    let domain = m.tessellation.domain;
    section(file, Bodies::SECTION, Bodies::SECTION_VERSION, |r| m.bodies.read_state(r, domain))?;
    section(file, Beams::SECTION, Beams::SECTION_VERSION, |r| {
        m.beams.read_state(r)?;
        m.beams.read_rest_state(r, &m.params)
    })?;
    versioned_section(file, Borders::SECTION, Borders::SECTION_VERSION, |r, v| m.borders.read_state(r, v))?;
    sim.region = section(file, FluidRegion::SECTION, FluidRegion::SECTION_VERSION, |r| {
        FluidRegion::read_checkpoint(r, &m.topology, &m.bodies, m.params.fluid_outline)
    })?;
    let (n_beams, dt) = (m.beams.len(), m.params.dt);
    let grid_nodes = sim.leakoff_grid_nodes();
    versioned_section(file, RunState::SECTION, RunState::SECTION_VERSION, |r, version| {
        sim.state.read_main(r, n_beams)?;
        sim.state.read_clock(r, dt)?;
        if version >= 2 {
            sim.state.read_pore_pressure(r, grid_nodes)?;
        }
        if version >= 3 {
            sim.state.read_cement(r)?;
        }
        if version >= 4 {
            sim.state.read_equilibrium_criticality(r)?;
        }
        if version >= 5 {
            sim.state.read_pump(r)?;
        } else {
            assume_no_pump(&mut sim);
        }
        // Before version 6 there was no fatigue: no damage, and the restored parameters have none.
        if version >= 6 {
            sim.model.beams.fatigue_damage = RunState::read_fatigue(r, n_beams)?;
        }
        // Before version 7 the damping was the same near rest: the clock was not near rest.
        if version >= 7 {
            sim.state.read_near_rest(r)?;
        }
        Ok(())
    })?;
    let skin = section(file, NEIGHBORS_SECTION, 1, |r| r.f64())?;
    if !file.is_done() {
        let n_bodies = sim.model.bodies.len();
        sim.contacts = section(file, ContactHistory::SECTION, ContactHistory::SECTION_VERSION, |r| {
            ContactHistory::read_checkpoint(r, n_bodies)
        })?;
    }
    finish_restore(sim, skin)
}

/// Formats 03 and 01: the sections' payloads in one run, in the order params, tessellation,
/// bodies, beams, borders, fluid region, run state, skin, then (03) clocks and rest state.
fn restore_flat(r: &mut Reader, with_clock: bool) -> Result<Simulation> {
    let params = Params::read_checkpoint(r)?;
    let tess = Tessellation::read_checkpoint(r)?;
    let mut sim = Simulation::new(params, tess)?;
    let m = &mut sim.model;
    m.bodies.read_state(r, m.tessellation.domain)?;
    m.beams.read_state(r)?;
    m.borders.read_state(r, 1)?;
    sim.region = FluidRegion::read_checkpoint(r, &m.topology, &m.bodies, m.params.fluid_outline)?;
    sim.state.read_main(r, m.beams.len())?;
    let skin = r.f64()?;
    if with_clock {
        sim.state.read_clock(r, m.params.dt)?;
        m.beams.read_rest_state(r, &m.params)?;
    } else {
        sim.state.derive_clock(m.params.dt);
    }
    assume_no_pump(&mut sim);
    finish_restore(sim, skin)
}

/// A checkpoint from before the column pump (run-state version < 5): no run pumped and none
/// kept its breakdown, so a run already past it has an unknown one; the peak pressure is at
/// least the current one (and, once the fluid has started, p0 for the column, which starts there).
fn assume_no_pump(sim: &mut Simulation) {
    let p = &sim.model.params;
    let started = sim.region.hole.is_some();
    let column_p0 = if started && p.fluid_model == crate::model::FluidModel::Column { p.p0 } else { 0.0 };
    sim.state.peak_pressure = sim.state.pressure.max(column_p0);
    sim.state.breakdown_unknown = started && sim.region.broken_down();
}

fn finish_restore(mut sim: Simulation, skin: f64) -> Result<Simulation> {
    let [x0, y0, x1, y1] = sim.model.tessellation.domain;
    let reach = 10.0 * (x1 - x0).hypot(y1 - y0);
    if !(skin.is_finite() && skin >= 0.0 && skin <= reach) {
        return Err(corrupt(format!("neighbour skin {skin} is not a finite length")));
    }
    sim.neighbors = NeighborList::new(skin);
    sim.refresh_leakoff()?;
    Ok(sim)
}

#[cfg(test)]
mod tests;

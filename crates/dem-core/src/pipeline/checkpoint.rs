//! Checkpoints: the whole dynamic state in a small little-endian binary format, so that a
//! restored simulation continues bitwise identically. The static model (polygons, beams) is
//! rebuilt from the stored parameters and tessellation exactly as at construction.
//!
//! Format 03 ends with an FNV-1a checksum of everything before it, so a flipped or cut byte is
//! refused as such; every length, index, vertex id, side label and enum code is range-checked
//! as well (unknown codes are refused, never mapped to a default). It stores the fluid clock,
//! the quasi-static controller and the beams' rest state too. Format 01 (no checksum, no clock:
//! the clock is derived from the stored times, the rest state is the tessellation's) is still read.

use super::simulation::{BreakEvent, Phase, Simulation, StopReason};
use crate::error::{DemError, Result};
use crate::fluid::region::FluidRegion;
use crate::geometry::voronoi::{Side, SideLabel, Tessellation};
use crate::geometry::clip::MAX_VERTICES;
use crate::geometry::Vec2;
use crate::model::{BreakMode, Params, Value};

const MAGIC: &[u8; 8] = b"HFCKPT03";
/// The first format: no checksum, no clock or rest state.
const MAGIC_V1: &[u8; 8] = b"HFCKPT01";

/// 64-bit FNV-1a of `data` (a corruption check, not a cryptographic hash).
fn checksum(data: &[u8]) -> u64 {
    data.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3))
}

fn corrupt(what: impl Into<String>) -> DemError {
    DemError::Checkpoint(what.into())
}

#[derive(Default)]
struct Writer(Vec<u8>);

impl Writer {
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn bool(&mut self, v: bool) {
        self.0.push(v as u8);
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.0.extend_from_slice(s.as_bytes());
    }
    fn vec2(&mut self, v: Vec2) {
        self.f64(v.x);
        self.f64(v.y);
    }
    fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.f64(x));
    }
    fn vec2s(&mut self, v: &[Vec2]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.vec2(x));
    }
    fn bools(&mut self, v: &[bool]) {
        self.u64(v.len() as u64);
        v.iter().for_each(|&x| self.bool(x));
    }
}

struct Reader<'a> {
    data: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.data.len());
        let end = end.ok_or_else(|| DemError::Checkpoint("truncated data".into()))?;
        let out = &self.data[self.at..end];
        self.at = end;
        Ok(out)
    }
    fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }
    fn len(&mut self) -> Result<usize> {
        // Every element takes at least one byte: a longer count is damage.
        let n = self.u64()?;
        if n > (self.data.len() - self.at) as u64 {
            return Err(corrupt(format!("length {n} longer than the remaining data")));
        }
        Ok(n as usize)
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn bool(&mut self) -> Result<bool> {
        match self.take(1)?[0] {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(corrupt(format!("bad flag byte {b} at offset {}", self.at - 1))),
        }
    }
    /// An index that must be below `n`.
    fn index(&mut self, n: usize, what: &str) -> Result<usize> {
        let i = self.u64()?;
        if i >= n as u64 {
            return Err(corrupt(format!("{what} {i} out of range (0..{n})")));
        }
        Ok(i as usize)
    }
    fn str(&mut self) -> Result<String> {
        let n = self.len()?;
        String::from_utf8(self.take(n)?.to_vec()).map_err(|_| DemError::Checkpoint("bad text".into()))
    }
    fn vec2(&mut self) -> Result<Vec2> {
        Ok(Vec2::new(self.f64()?, self.f64()?))
    }
    fn f64s(&mut self) -> Result<Vec<f64>> {
        (0..self.len()?).map(|_| self.f64()).collect()
    }
    fn vec2s(&mut self) -> Result<Vec<Vec2>> {
        (0..self.len()?).map(|_| self.vec2()).collect()
    }
    fn bools(&mut self) -> Result<Vec<bool>> {
        (0..self.len()?).map(|_| self.bool()).collect()
    }
}

fn write_value(w: &mut Writer, v: &Value) {
    match v {
        Value::Float(x) => {
            w.u64(0);
            w.f64(*x)
        }
        Value::Int(x) => {
            w.u64(1);
            w.u64(*x as u64)
        }
        Value::Bool(x) => {
            w.u64(2);
            w.bool(*x)
        }
        Value::Str(s) => {
            w.u64(3);
            w.str(s)
        }
        Value::Point(p) => {
            w.u64(4);
            w.f64(p[0]);
            w.f64(p[1])
        }
        Value::Null => w.u64(5),
    }
}

fn read_value(r: &mut Reader) -> Result<Value> {
    Ok(match r.u64()? {
        0 => Value::Float(r.f64()?),
        1 => Value::Int(r.u64()? as i64),
        2 => Value::Bool(r.bool()?),
        3 => Value::Str(r.str()?),
        4 => Value::Point([r.f64()?, r.f64()?]),
        5 => Value::Null,
        _ => return Err(DemError::Checkpoint("bad value tag".into())),
    })
}

fn label_code(l: SideLabel) -> u64 {
    match l {
        SideLabel::Cell(c) => 8 + c as u64,
        SideLabel::Border(s) => s as u64,
        SideLabel::Free => 4,
    }
}

fn label_from(code: u64, n_cells: usize, own: usize) -> Result<SideLabel> {
    if code >= 8 && (code - 8 >= n_cells as u64 || code - 8 == own as u64) {
        return Err(corrupt(format!("side label of cell {own}: neighbour {} out of range", code - 8)));
    }
    Ok(match code {
        0 => SideLabel::Border(Side::Left),
        1 => SideLabel::Border(Side::Right),
        2 => SideLabel::Border(Side::Bottom),
        3 => SideLabel::Border(Side::Top),
        4 => SideLabel::Free,
        c if c >= 8 => SideLabel::Cell((c - 8) as usize),
        _ => return Err(DemError::Checkpoint("bad side label".into())),
    })
}

fn break_mode(code: u64) -> Result<BreakMode> {
    Ok(match code {
        0 => BreakMode::Tension,
        1 => BreakMode::Shear,
        2 => BreakMode::Bending,
        _ => return Err(corrupt(format!("unknown break mode {code}"))),
    })
}

fn phase_from(code: u64) -> Result<Phase> {
    Ok(match code {
        0 => Phase::Settling,
        1 => Phase::Running,
        2 => Phase::Stopped,
        _ => return Err(corrupt(format!("unknown phase {code}"))),
    })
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

/// The stored tessellation must describe convex cells over existing vertices and neighbours.
fn check_tessellation(t: &Tessellation) -> Result<()> {
    let [x0, y0, x1, y1] = t.domain;
    if !t.domain.iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
        return Err(corrupt("domain is not a finite rectangle"));
    }
    if t.n_cells() == 0 || t.sites.len() != t.n_cells() {
        return Err(corrupt(format!("{} sites for {} cells", t.sites.len(), t.n_cells())));
    }
    for c in 0..t.n_cells() {
        let k = t.cell_vertices[c].len();
        if !(3..=MAX_VERTICES).contains(&k) {
            return Err(corrupt(format!("cell {c} has {k} vertices (allowed 3..={MAX_VERTICES})")));
        }
    }
    Ok(())
}

impl Simulation {
    /// The full state as bytes.
    pub fn checkpoint(&self) -> Vec<u8> {
        let mut w = Writer::default();
        w.0.extend_from_slice(MAGIC);
        let values = self.model.params.values();
        w.u64(values.len() as u64);
        for (name, v) in &values {
            w.str(name);
            write_value(&mut w, v);
        }
        let t = &self.model.tessellation;
        t.domain.iter().for_each(|&x| w.f64(x));
        w.vec2s(&t.sites);
        w.vec2s(&t.vertices);
        w.u64(t.n_cells() as u64);
        for c in 0..t.n_cells() {
            w.u64(t.cell_vertices[c].len() as u64);
            for k in 0..t.cell_vertices[c].len() {
                w.u64(t.cell_vertices[c][k] as u64);
                w.u64(label_code(t.edge_labels[c][k]));
            }
        }
        let b = &self.model.bodies;
        w.vec2s(&b.position);
        w.f64s(&b.angle);
        w.vec2s(&b.velocity);
        w.f64s(&b.angular_velocity);
        w.vec2s(&b.force);
        w.f64s(&b.torque);
        w.vec2s(&b.external_force);
        w.f64s(&b.external_torque);
        w.bools(&b.active);
        w.bools(&b.fixed);
        let beams = &self.model.beams;
        w.bools(&beams.intact);
        w.bools(&beams.removed);
        w.f64s(&beams.strain_tensile);
        w.f64s(&beams.strain_shear);
        w.f64s(&beams.end_rotation);
        w.f64s(&beams.energy);
        let br = &self.model.borders;
        for s in 0..4 {
            w.f64(br.displacement[s]);
            w.f64(br.velocity[s]);
            w.f64(br.force[s]);
        }
        w.bools(&self.region.wet);
        w.u64(self.region.hole.map_or(u64::MAX, |h| h as u64));
        w.f64(self.region.initial_area);
        w.bool(self.region.breakthrough);
        let s = &self.state;
        w.u64(s.step);
        w.f64(s.time);
        w.f64(s.settle_time);
        w.u64(s.phase as u64);
        w.u64(s.stop_reason.map_or(u64::MAX, |r| r as u64));
        for x in [s.pressure, s.fracture_volume, s.lost_volume, s.q_lost, s.conductance, s.dissipated_energy] {
            w.f64(x);
        }
        w.f64(s.beam_energy);
        w.f64(s.contact_energy);
        w.bool(s.forces_stale);
        w.u64(s.events.len() as u64);
        for e in &s.events {
            w.f64(e.time);
            w.u64(e.step);
            w.u64(e.beam as u64);
            w.u64(e.mode as u64);
            w.vec2(e.position);
            w.f64(e.energy);
        }
        w.u64(s.equilibrium_samples.len() as u64);
        for &(t, p, n) in &s.equilibrium_samples {
            w.f64(t);
            w.f64(p);
            w.u64(n as u64);
        }
        w.u64(s.leakoff_loops.len() as u64);
        s.leakoff_loops.iter().for_each(|l| w.vec2s(l));
        w.f64(self.neighbors.skin);
        // Clocks and the quasi-static controller, then the beams' rest state (it differs from
        // the tessellation's when the bonds formed in the settled packing).
        w.u64(s.fluid_ticks);
        w.u64(s.settle_steps);
        w.u64(s.clock.speedup);
        w.u64(s.clock.quiet_steps);
        w.f64s(&beams.rest_length);
        w.vec2s(&beams.rest_direction);
        w.f64s(&beams.rest_angle_i);
        w.f64s(&beams.rest_angle_j);
        let sum = checksum(&w.0);
        w.u64(sum);
        w.0
    }

    /// A simulation from [`Simulation::checkpoint`] bytes.
    pub fn restore(data: &[u8]) -> Result<Simulation> {
        let magic = data.get(..MAGIC.len());
        let data = if magic == Some(MAGIC.as_slice()) {
            let body = data.len().checked_sub(8).filter(|&n| n >= MAGIC.len()).ok_or_else(|| corrupt("truncated data"))?;
            let stored = u64::from_le_bytes(data[body..].try_into().expect("8 bytes"));
            if checksum(&data[..body]) != stored {
                return Err(corrupt("checksum mismatch (the data are damaged or truncated)"));
            }
            &data[..body]
        } else if magic == Some(MAGIC_V1.as_slice()) {
            data
        } else {
            return Err(corrupt("not a hydrofrac checkpoint (bad magic)"));
        };
        let version_1 = magic == Some(MAGIC_V1.as_slice());
        let mut r = Reader { data, at: MAGIC.len() };
        let mut params = Params::default();
        for _ in 0..r.len()? {
            let name = r.str()?;
            let v = read_value(&mut r)?;
            params.set(&name, &v)?;
        }
        let mut domain = [0.0; 4];
        for x in domain.iter_mut() {
            *x = r.f64()?;
        }
        let sites = r.vec2s()?;
        let vertices = r.vec2s()?;
        let n_cells = r.len()?;
        let (mut cell_vertices, mut edge_labels) = (Vec::with_capacity(n_cells), Vec::with_capacity(n_cells));
        for c in 0..n_cells {
            let k = r.len()?;
            let (mut ids, mut labels) = (Vec::with_capacity(k), Vec::with_capacity(k));
            for _ in 0..k {
                ids.push(r.index(vertices.len(), "vertex id")?);
                labels.push(label_from(r.u64()?, n_cells, c)?);
            }
            cell_vertices.push(ids);
            edge_labels.push(labels);
        }
        let tess = Tessellation { domain, sites, vertices, cell_vertices, edge_labels };
        check_tessellation(&tess)?;
        let mut sim = Simulation::new(params, tess)?;
        let n = sim.model.bodies.len();
        let check = |len: usize, what: &str| {
            if len == n {
                Ok(())
            } else {
                Err(DemError::Checkpoint(format!("{what}: {len} entries for {n} polygons")))
            }
        };
        let b = &mut sim.model.bodies;
        b.position = r.vec2s()?;
        check(b.position.len(), "positions")?;
        b.angle = r.f64s()?;
        b.velocity = r.vec2s()?;
        b.angular_velocity = r.f64s()?;
        b.force = r.vec2s()?;
        b.torque = r.f64s()?;
        b.external_force = r.vec2s()?;
        b.external_torque = r.f64s()?;
        b.active = r.bools()?;
        b.fixed = r.bools()?;
        for len in [
            b.angle.len(),
            b.velocity.len(),
            b.angular_velocity.len(),
            b.force.len(),
            b.torque.len(),
            b.external_force.len(),
            b.external_torque.len(),
            b.active.len(),
            b.fixed.len(),
        ] {
            check(len, "polygon state")?;
        }
        // Positions far outside the domain (ten diagonals) are damage, not rock.
        let [x0, y0, x1, y1] = sim.model.tessellation.domain;
        let (centre, reach) = (Vec2::new(0.5 * (x0 + x1), 0.5 * (y0 + y1)), 10.0 * (x1 - x0).hypot(y1 - y0));
        let near = |p: &Vec2| p.is_finite() && (*p - centre).norm() <= reach;
        if !(b.position.iter().all(near)
            && b.velocity.iter().all(|v| v.is_finite())
            && b.angle.iter().chain(&b.angular_velocity).all(|x| x.is_finite()))
        {
            return Err(corrupt("polygon position or velocity not finite or far outside the domain"));
        }
        b.update_world_vertices();
        let beams = &mut sim.model.beams;
        let n_beams = beams.len();
        beams.intact = r.bools()?;
        beams.removed = r.bools()?;
        beams.strain_tensile = r.f64s()?;
        beams.strain_shear = r.f64s()?;
        beams.end_rotation = r.f64s()?;
        beams.energy = r.f64s()?;
        let beam_lengths = [
            beams.intact.len(),
            beams.removed.len(),
            beams.strain_tensile.len(),
            beams.strain_shear.len(),
            beams.end_rotation.len(),
            beams.energy.len(),
        ];
        if beam_lengths.iter().any(|&len| len != n_beams) {
            return Err(DemError::Checkpoint("beam count does not match".into()));
        }
        let br = &mut sim.model.borders;
        for s in 0..4 {
            br.displacement[s] = r.f64()?;
            br.velocity[s] = r.f64()?;
            br.force[s] = r.f64()?;
        }
        let wet = r.bools()?;
        let hole = r.u64()?;
        let initial_area = r.f64()?;
        let breakthrough = r.bool()?;
        let n_half = sim.model.topology.owner.len();
        // Before t = 0 (settling, or no fluid) the region is empty: no hole, nothing wet.
        let valid_region = if hole == u64::MAX {
            wet.iter().all(|&w| !w) && (wet.is_empty() || wet.len() == n_half)
        } else {
            wet.len() == n_half && hole < n as u64 && !sim.model.bodies.active[hole as usize]
        };
        if !valid_region {
            return Err(corrupt("fluid region does not match the polygons"));
        }
        sim.region = if hole == u64::MAX {
            FluidRegion::default()
        } else {
            let mut region = FluidRegion::from_wet(&sim.model.topology, &sim.model.bodies, hole as usize, wet);
            region.initial_area = initial_area;
            region.breakthrough = breakthrough;
            region.walk(&sim.model.topology, &sim.model.bodies);
            region
        };
        let s = &mut sim.state;
        s.step = r.u64()?;
        s.time = r.f64()?;
        s.settle_time = r.f64()?;
        s.phase = phase_from(r.u64()?)?;
        s.stop_reason = stop_reason_from(r.u64()?)?;
        if s.stop_reason.is_some() != (s.phase == Phase::Stopped) {
            return Err(corrupt("stop reason does not match the phase"));
        }
        s.pressure = r.f64()?;
        s.fracture_volume = r.f64()?;
        s.lost_volume = r.f64()?;
        s.q_lost = r.f64()?;
        s.conductance = r.f64()?;
        s.dissipated_energy = r.f64()?;
        s.beam_energy = r.f64()?;
        s.contact_energy = r.f64()?;
        s.forces_stale = r.bool()?;
        s.events = (0..r.len()?)
            .map(|_| {
                Ok(BreakEvent {
                    time: r.f64()?,
                    step: r.u64()?,
                    beam: r.index(n_beams, "break event beam")?,
                    mode: break_mode(r.u64()?)?,
                    position: r.vec2()?,
                    energy: r.f64()?,
                })
            })
            .collect::<Result<_>>()?;
        s.equilibrium_samples = (0..r.len()?)
            .map(|_| Ok((r.f64()?, r.f64()?, r.u64()? as usize)))
            .collect::<Result<_>>()?;
        s.leakoff_loops = (0..r.len()?).map(|_| r.vec2s()).collect::<Result<_>>()?;
        let skin = r.f64()?;
        if !(skin.is_finite() && skin >= 0.0 && skin <= reach) {
            return Err(corrupt(format!("neighbour skin {skin} is not a finite length")));
        }
        sim.neighbors = super::neighbors::NeighborList::new(skin);
        let dt = sim.model.params.dt;
        let s = &mut sim.state;
        if version_1 {
            s.fluid_ticks = (s.time / dt).round() as u64;
            s.settle_steps = (s.settle_time / dt).round() as u64;
            s.time = s.fluid_ticks as f64 * dt;
        } else {
            s.fluid_ticks = r.u64()?;
            s.settle_steps = r.u64()?;
            s.clock.speedup = r.u64()?;
            s.clock.quiet_steps = r.u64()?;
            if s.clock.speedup == 0 || s.time != s.fluid_ticks as f64 * dt {
                return Err(corrupt("fluid clock does not match the fluid time"));
            }
            let beams = &mut sim.model.beams;
            let rest_length = r.f64s()?;
            let rest_direction = r.vec2s()?;
            let rest_angle_i = r.f64s()?;
            let rest_angle_j = r.f64s()?;
            let lengths = [rest_length.len(), rest_direction.len(), rest_angle_i.len(), rest_angle_j.len()];
            if lengths.iter().any(|&len| len != n_beams)
                || rest_length.iter().any(|&l| !(l.is_finite() && l > 0.0))
                || rest_direction.iter().any(|d| !(d.is_finite() && (d.norm() - 1.0).abs() < 1e-9))
                || rest_angle_i.iter().chain(&rest_angle_j).any(|a| !a.is_finite())
            {
                return Err(corrupt("beam rest state does not match the beams"));
            }
            let params = sim.model.params.clone();
            for b in 0..n_beams {
                beams.stiffness[b] = crate::model::beams::BeamStiffness::new(&params, rest_length[b], beams.side_length[b]);
            }
            (beams.rest_length, beams.rest_direction, beams.rest_angle_i, beams.rest_angle_j) =
                (rest_length, rest_direction, rest_angle_i, rest_angle_j);
        }
        if r.at != data.len() {
            return Err(corrupt(format!("{} bytes of unexpected trailing data", data.len() - r.at)));
        }
        sim.refresh_leakoff()?;
        Ok(sim)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::rng::SplitMix64;
    use crate::model::FluidModel;

    fn stressed(fluid: bool) -> Simulation {
        let mut p = Params::default();
        p.sigma_x = 20e6;
        p.sigma_y = 10e6;
        p.stress_ramp_time = 0.01;
        p.settle_max_time = 0.01;
        if fluid {
            p.fluid_model = FluidModel::Column;
            p.p0 = 30e6;
        }
        Simulation::from_lattice(p, 5, 5, 4.8, 1.0, 3).unwrap()
    }

    fn same_state(a: &Simulation, b: &Simulation) {
        assert_eq!(a.state.step, b.state.step);
        assert_eq!(a.state.phase, b.state.phase);
        let bits = |s: &Simulation| s.model.bodies.position.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>();
        assert_eq!(bits(a), bits(b));
    }

    #[test]
    fn a_checkpoint_taken_while_settling_resumes_bitwise() {
        let mut sim = stressed(true);
        sim.step(20).unwrap();
        assert_eq!(sim.state.phase, Phase::Settling);
        let mut back = Simulation::restore(&sim.checkpoint()).expect("restore while settling");
        // Continue both past t = 0 and compare.
        while sim.state.phase == Phase::Settling {
            sim.step(50).unwrap();
        }
        sim.step(30).unwrap();
        back.step(sim.state.step - back.state.step).unwrap();
        same_state(&sim, &back);
        assert_eq!(sim.region.area.to_bits(), back.region.area.to_bits());
    }

    #[test]
    fn a_region_claimed_before_t0_with_wet_sides_is_refused() {
        let sim = stressed(true);
        let mut bytes = sim.checkpoint();
        // Tamper: replace the empty wet list by one "true" flag, recompute the checksum.
        let body = bytes.len() - 8;
        let text = &bytes[..body];
        // The wet list is written as length 0 followed by the hole u64::MAX: find that pattern.
        // (and A0 = 0.0, no breakthrough, then the step count 0)
        let pattern: Vec<u8> = [&0u64.to_le_bytes()[..], &u64::MAX.to_le_bytes(), &[0u8; 9], &0u64.to_le_bytes()].concat();
        let at = text.windows(pattern.len()).position(|w| w == pattern.as_slice()).expect("empty region in the bytes");
        let mut tampered = text[..at].to_vec();
        tampered.extend_from_slice(&1u64.to_le_bytes());
        tampered.push(1);
        tampered.extend_from_slice(&text[at + 8..]);
        let sum = checksum(&tampered);
        tampered.extend_from_slice(&sum.to_le_bytes());
        bytes = tampered;
        let err = Simulation::restore(&bytes).err().expect("refused");
        assert!(err.to_string().contains("fluid region"), "{err}");
    }

    #[test]
    fn every_damaged_byte_and_cut_is_refused() {
        let mut sim = stressed(true);
        while sim.state.phase == Phase::Settling {
            sim.step(50).unwrap();
        }
        sim.step(20).unwrap();
        let good = sim.checkpoint();
        let mut rng = SplitMix64::new(7);
        for _ in 0..300 {
            let mut bad = good.clone();
            let at = (rng.next_u64() % bad.len() as u64) as usize;
            bad[at] ^= 1 << (rng.next_u64() % 8);
            assert!(Simulation::restore(&bad).is_err(), "flip at {at} accepted");
        }
        for cut in [0, 1, 7, 8, 9, 100, good.len() / 2, good.len() - 9, good.len() - 1] {
            assert!(Simulation::restore(&good[..cut]).is_err(), "cut at {cut} accepted");
        }
    }

    /// Structural damage behind a valid checksum (what a buggy writer could produce): every
    /// length, index and code is checked, so the result is an error or a usable simulation,
    /// never a panic.
    #[test]
    fn damaged_fields_behind_a_valid_checksum_never_panic() {
        let sim = stressed(true);
        let good = sim.checkpoint();
        let body = &good[..good.len() - 8];
        let mut rng = SplitMix64::new(11);
        let mut refused = 0;
        for case in 0..1000 {
            let mut bad = body.to_vec();
            let at = MAGIC.len() + (rng.next_u64() % (bad.len() - MAGIC.len()) as u64) as usize;
            if case % 2 == 0 {
                bad[at] ^= 1 << (rng.next_u64() % 8);
            } else {
                bad[at] = (rng.next_u64() & 0xff) as u8;
            }
            let sum = checksum(&bad);
            bad.extend_from_slice(&sum.to_le_bytes());
            let out = std::panic::catch_unwind(|| Simulation::restore(&bad).map(|mut s| s.step(3)));
            match out {
                Err(_) => panic!("case {case}: restore panicked (byte {at})"),
                Ok(Err(_)) | Ok(Ok(Err(_))) => refused += 1,
                Ok(Ok(Ok(_))) => {}
            }
        }
        assert!(refused > 100, "only {refused} of 1000 damaged checkpoints refused");
    }
}

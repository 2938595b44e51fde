//! Checkpoints: the whole dynamic state in a small little-endian binary format, so that a
//! restored simulation continues bitwise identically. The static model (polygons, beams) is
//! rebuilt from the stored parameters and tessellation exactly as at construction.

use super::simulation::{BreakEvent, Phase, Simulation, StopReason};
use crate::error::{DemError, Result};
use crate::fluid::region::FluidRegion;
use crate::geometry::voronoi::{Side, SideLabel, Tessellation};
use crate::geometry::Vec2;
use crate::model::{BreakMode, Params, Value};

const MAGIC: &[u8; 8] = b"HFCKPT01";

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
        let n = self.u64()? as usize;
        if n > self.data.len() {
            return Err(DemError::Checkpoint("corrupt length".into()));
        }
        Ok(n)
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    fn bool(&mut self) -> Result<bool> {
        Ok(self.take(1)?[0] != 0)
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

fn label_from(code: u64) -> Result<SideLabel> {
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
        for x in [s.pressure, s.fracture_volume, s.lost_volume, s.leak_rate, s.conductance, s.dissipated_energy] {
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
        w.0
    }

    /// A simulation from [`Simulation::checkpoint`] bytes.
    pub fn restore(data: &[u8]) -> Result<Simulation> {
        if data.len() < MAGIC.len() || &data[..MAGIC.len()] != MAGIC {
            return Err(DemError::Checkpoint("not a hydrofrac checkpoint (bad magic)".into()));
        }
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
        for _ in 0..n_cells {
            let k = r.len()?;
            let (mut ids, mut labels) = (Vec::with_capacity(k), Vec::with_capacity(k));
            for _ in 0..k {
                ids.push(r.u64()? as usize);
                labels.push(label_from(r.u64()?)?);
            }
            cell_vertices.push(ids);
            edge_labels.push(labels);
        }
        let tess = Tessellation { domain, sites, vertices, cell_vertices, edge_labels };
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
        if wet.len() != sim.model.topology.owner.len() || (hole != u64::MAX && hole as usize >= n) {
            return Err(DemError::Checkpoint("fluid region does not match the polygons".into()));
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
        s.phase = match r.u64()? {
            0 => Phase::Settling,
            1 => Phase::Running,
            _ => Phase::Stopped,
        };
        s.stop_reason = match r.u64()? {
            0 => Some(StopReason::EndTime),
            1 => Some(StopReason::Equilibrium),
            2 => Some(StopReason::TargetVolume),
            3 => Some(StopReason::Breakthrough),
            _ => None,
        };
        s.pressure = r.f64()?;
        s.fracture_volume = r.f64()?;
        s.lost_volume = r.f64()?;
        s.leak_rate = r.f64()?;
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
                    beam: r.u64()? as usize,
                    mode: BreakMode::from_index(r.u64()? as u8),
                    position: r.vec2()?,
                    energy: r.f64()?,
                })
            })
            .collect::<Result<_>>()?;
        if s.events.iter().any(|e| e.beam >= n_beams) {
            return Err(DemError::Checkpoint("break event of a beam that does not exist".into()));
        }
        s.equilibrium_samples = (0..r.len()?)
            .map(|_| Ok((r.f64()?, r.f64()?, r.u64()? as usize)))
            .collect::<Result<_>>()?;
        s.leakoff_loops = (0..r.len()?).map(|_| r.vec2s()).collect::<Result<_>>()?;
        sim.neighbors = super::neighbors::NeighborList::new(r.f64()?);
        let s = &mut sim.state;
        s.fluid_ticks = r.u64()?;
        s.settle_steps = r.u64()?;
        s.clock.speedup = r.u64()?;
        s.clock.quiet_steps = r.u64()?;
        if s.clock.speedup == 0 || s.time != s.fluid_ticks as f64 * sim.model.params.dt {
            return Err(DemError::Checkpoint("fluid clock does not match the fluid time".into()));
        }
        let beams = &mut sim.model.beams;
        let rest_length = r.f64s()?;
        let rest_direction = r.vec2s()?;
        let rest_angle_i = r.f64s()?;
        let rest_angle_j = r.f64s()?;
        let lengths = [rest_length.len(), rest_direction.len(), rest_angle_i.len(), rest_angle_j.len()];
        if lengths.iter().any(|&len| len != n_beams) || rest_length.iter().any(|&l| !(l.is_finite() && l > 0.0)) {
            return Err(DemError::Checkpoint("beam rest state does not match the beams".into()));
        }
        let params = sim.model.params.clone();
        for b in 0..n_beams {
            beams.stiffness[b] = crate::model::beams::BeamStiffness::new(&params, rest_length[b], beams.side_length[b]);
        }
        (beams.rest_length, beams.rest_direction, beams.rest_angle_i, beams.rest_angle_j) =
            (rest_length, rest_direction, rest_angle_i, rest_angle_j);
        sim.refresh_leakoff()?;
        Ok(sim)
    }
}

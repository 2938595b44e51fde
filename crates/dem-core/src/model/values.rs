//! Parameters by name: the one table that maps config names to [`Params`] fields, used by the
//! Python bindings (dict -> Params) and by checkpoints (Params -> text -> Params).

use super::params::{BondRestState, Boundary, ChordRule, ContactLaw, FluidModel, FluidOutline, Loading, Params, ThresholdDistribution, WellWall};
use crate::codec::{corrupt, Reader, Writer};
use crate::error::{DemError, Result};

/// A config value as it arrives from Python or a checkpoint.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Float(f64),
    Int(i64),
    Bool(bool),
    Str(String),
    Point([f64; 2]),
    Null,
}

impl Value {
    fn float(&self, field: &str) -> Result<f64> {
        match *self {
            Value::Float(v) => Ok(v),
            Value::Int(v) => Ok(v as f64),
            _ => Err(DemError::param(field, format!("must be a number, got {self:?}"))),
        }
    }
    fn boolean(&self, field: &str) -> Result<bool> {
        match *self {
            Value::Bool(v) => Ok(v),
            _ => Err(DemError::param(field, format!("must be true or false, got {self:?}"))),
        }
    }
    fn count(&self, field: &str) -> Result<u64> {
        match *self {
            Value::Int(v) if v >= 0 => Ok(v as u64),
            _ => Err(DemError::param(field, format!("must be an integer >= 0, got {self:?}"))),
        }
    }
}

macro_rules! float_fields {
    ($m:ident) => {
        $m!(thickness, density, young_modulus, shear_modulus, granular_modulus, contact_friction, contact_shear_ratio, damping,
            threshold_tensile, threshold_shear, threshold_angle, threshold_exponent,
            threshold_weibull_modulus, fatigue_time, fatigue_exponent, fatigue_onset, quasi_static_force_tolerance, quasi_static_sync_every, quasi_static_damping_factor, sigma_x, sigma_y, border_width,
            stress_ramp_time, settle_tolerance, settle_max_time, p0, injection_rate, column_pump_rate, column_section,
            fluid_density, gravity, permeability, viscosity, reservoir_pressure, leakoff_spacing, pore_storage, pore_time_step,
            dt, t_end, equilibrium_window, equilibrium_tolerance, target_volume)
    };
}
macro_rules! bool_fields {
    ($m:ident) => {
        $m!(leakoff, force_dt, stop_at_equilibrium, stop_at_breakthrough, settle_remap, quasi_static_local_lag)
    };
}

impl Params {
    /// Sets the field called `name`; unknown names and wrong types name the field.
    pub fn set(&mut self, name: &str, value: &Value) -> Result<()> {
        macro_rules! try_float { ($($f:ident),*) => { $( if name == stringify!($f) { self.$f = value.float(name)?; return Ok(()); } )* }; }
        macro_rules! try_bool { ($($f:ident),*) => { $( if name == stringify!($f) { self.$f = value.boolean(name)?; return Ok(()); } )* }; }
        float_fields!(try_float);
        bool_fields!(try_bool);
        match (name, value) {
            ("leakoff_every", v) => self.leakoff_every = v.count(name)?,
            ("threshold_seed", v) => self.threshold_seed = v.count(name)?,
            ("quasi_static_max_speedup", v) => self.quasi_static_max_speedup = v.count(name)?,
            ("quasi_static_quiet_steps", v) => self.quasi_static_quiet_steps = v.count(name)?,
            ("threshold_distribution", Value::Str(s)) => self.threshold_distribution = ThresholdDistribution::parse(s)?,
            ("bond_rest_state", Value::Str(s)) => self.bond_rest_state = BondRestState::parse(s)?,
            ("loading", Value::Str(s)) => self.loading = Loading::parse(s)?,
            ("boundary", Value::Str(s)) => self.boundary = Boundary::parse(s)?,
            ("well_wall", Value::Str(s)) => self.well_wall = WellWall::parse(s)?,
            ("threshold_distribution" | "bond_rest_state" | "loading" | "boundary" | "well_wall", v) => {
                return Err(DemError::param(name, format!("must be a string, got {v:?}")))
            }
            ("fluid_model", Value::Str(s)) => self.fluid_model = FluidModel::parse(s)?,
            ("contact_law", Value::Str(s)) => self.contact_law = ContactLaw::parse(s)?,
            ("contact_chord", Value::Str(s)) => self.contact_chord = ChordRule::parse(s)?,
            ("fluid_outline", Value::Str(s)) => self.fluid_outline = FluidOutline::parse(s)?,
            ("contact_law" | "contact_chord" | "fluid_outline", v) => return Err(DemError::param(name, format!("must be a string, got {v:?}"))),
            ("fluid_model", v) => return Err(DemError::param(name, format!("must be a string, got {v:?}"))),
            ("hole", Value::Null) => self.hole = None,
            ("hole", Value::Point(p)) => self.hole = Some(*p),
            ("hole", v) => return Err(DemError::param(name, format!("must be [x, y] or None, got {v:?}"))),
            ("neighbor_skin", Value::Null) => self.neighbor_skin = None,
            ("neighbor_skin", v) => self.neighbor_skin = Some(v.float(name)?),
            ("far_field_shear_modulus", Value::Null) => self.far_field_shear_modulus = None,
            ("far_field_shear_modulus", v) => self.far_field_shear_modulus = Some(v.float(name)?),
            _ => return Err(DemError::param(name, "unknown parameter")),
        }
        Ok(())
    }

    /// Every field as (name, value), in a fixed order.
    pub fn values(&self) -> Vec<(&'static str, Value)> {
        let mut out = Vec::new();
        macro_rules! push_float { ($($f:ident),*) => { $( out.push((stringify!($f), Value::Float(self.$f))); )* }; }
        macro_rules! push_bool { ($($f:ident),*) => { $( out.push((stringify!($f), Value::Bool(self.$f))); )* }; }
        float_fields!(push_float);
        bool_fields!(push_bool);
        out.push(("leakoff_every", Value::Int(self.leakoff_every as i64)));
        out.push(("threshold_seed", Value::Int(self.threshold_seed as i64)));
        out.push(("quasi_static_max_speedup", Value::Int(self.quasi_static_max_speedup as i64)));
        out.push(("quasi_static_quiet_steps", Value::Int(self.quasi_static_quiet_steps as i64)));
        out.push(("threshold_distribution", Value::Str(self.threshold_distribution.name().to_string())));
        out.push(("bond_rest_state", Value::Str(self.bond_rest_state.name().to_string())));
        out.push(("loading", Value::Str(self.loading.name().to_string())));
        out.push(("boundary", Value::Str(self.boundary.name().to_string())));
        out.push(("well_wall", Value::Str(self.well_wall.name().to_string())));
        out.push(("contact_law", Value::Str(self.contact_law.name().to_string())));
        out.push(("contact_chord", Value::Str(self.contact_chord.name().to_string())));
        out.push(("fluid_outline", Value::Str(self.fluid_outline.name().to_string())));
        out.push(("fluid_model", Value::Str(self.fluid_model.name().to_string())));
        out.push(("hole", self.hole.map_or(Value::Null, Value::Point)));
        out.push(("neighbor_skin", self.neighbor_skin.map_or(Value::Null, Value::Float)));
        out.push(("far_field_shear_modulus", self.far_field_shear_modulus.map_or(Value::Null, Value::Float)));
        out
    }
}

/// Checkpoint section of the parameters: every field by name (so a field added later reads
/// old checkpoints with its default).
impl Params {
    pub(crate) const SECTION: &'static [u8; 8] = b"params\0\0";
    pub(crate) const SECTION_VERSION: u64 = 1;

    pub(crate) fn write_checkpoint(&self, w: &mut Writer) {
        let values = self.values();
        w.u64(values.len() as u64);
        for (name, v) in &values {
            w.str(name);
            v.write(w);
        }
    }

    pub(crate) fn read_checkpoint(r: &mut Reader) -> Result<Params> {
        let mut params = Params::default();
        for _ in 0..r.len()? {
            let name = r.str()?;
            let v = Value::read(r)?;
            params.set(&name, &v)?;
        }
        Ok(params)
    }
}

impl Value {
    fn write(&self, w: &mut Writer) {
        match self {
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

    fn read(r: &mut Reader) -> Result<Value> {
        Ok(match r.u64()? {
            0 => Value::Float(r.f64()?),
            1 => Value::Int(r.u64()? as i64),
            2 => Value::Bool(r.bool()?),
            3 => Value::Str(r.str()?),
            4 => Value::Point([r.f64()?, r.f64()?]),
            5 => Value::Null,
            tag => return Err(corrupt(format!("unknown parameter value tag {tag}"))),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_value_round_trips() {
        let mut p = Params { hole: Some([1.0, 2.0]), neighbor_skin: Some(0.3), leakoff: true, ..Params::default() };
        p.set("fluid_model", &Value::Str("column".into())).unwrap();
        let mut q = Params::default();
        for (name, v) in p.values() {
            q.set(name, &v).unwrap();
        }
        assert_eq!(p, q);
        assert!(q.set("youngs", &Value::Float(1.0)).unwrap_err().to_string().starts_with("youngs: unknown"));
        assert!(q.set("dt", &Value::Bool(true)).unwrap_err().to_string().starts_with("dt:"));
    }
}

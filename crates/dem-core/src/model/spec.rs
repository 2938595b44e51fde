//! The parameter schema: every parameter's name, unit, allowed values and description, in one
//! table. `Params::validate` checks against it, the bindings export it (`_core.param_spec()`)
//! and the Python `Config` takes its defaults, ranges and descriptions from it, so the three
//! cannot drift apart. Defaults are `Params::default()` (read through the name table).

use super::params::Params;
use super::values::Value;
use crate::error::{DemError, Result};

/// What values a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Domain {
    /// A finite number in the range; each bound inclusive or not (`f64::INFINITY` = none).
    Real { min: f64, min_inclusive: bool, max: f64, max_inclusive: bool },
    /// An integer in `min..=max`.
    Integer { min: u64, max: u64 },
    Flag,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// A point `[x, y]` of finite coordinates.
    Point,
}

/// One parameter of the schema.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamSpec {
    pub name: &'static str,
    /// SI unit ("-" dimensionless, "steps", "dt" for multiples of the time step).
    pub unit: &'static str,
    pub domain: Domain,
    /// May also be "none" (no limit / derived): `None` in Python, `inf` or null in the core.
    pub optional: bool,
    pub description: &'static str,
}

const fn real(min: f64, min_inclusive: bool, max: f64, max_inclusive: bool) -> Domain {
    Domain::Real { min, min_inclusive, max, max_inclusive }
}
const POSITIVE: Domain = real(0.0, false, f64::INFINITY, false);
const NON_NEGATIVE: Domain = real(0.0, true, f64::INFINITY, false);
/// (0, 1]: a strain threshold, or a fraction of another field.
const FRACTION: Domain = real(0.0, false, 1.0, true);
/// A scale of the model (a length, a density) between 1e-30 and 1e30 in SI units: far beyond
/// any rock, and small enough that the products the model forms (mass ~ density cell^2
/// thickness, moment of inertia ~ mass cell^2, stiffness ~ E thickness) stay inside
/// floating-point range, so a typo gets a one-line error instead of a NaN at step 0.
pub const SCALE: Domain = real(SCALE_MIN, true, SCALE_MAX, true);
/// The bounds of [`SCALE`], also the lattice cell's (`geometry::voronoi::tessellate`).
pub const SCALE_MIN: f64 = 1e-30;
/// See [`SCALE_MIN`].
pub const SCALE_MAX: f64 = 1e30;
const SEED: Domain = Domain::Integer { min: 0, max: i64::MAX as u64 };

macro_rules! spec {
    ($name:ident, $unit:literal, $domain:expr, $description:literal) => {
        ParamSpec { name: stringify!($name), unit: $unit, domain: $domain, optional: false, description: $description }
    };
    ($name:ident, $unit:literal, $domain:expr, optional, $description:literal) => {
        ParamSpec { name: stringify!($name), unit: $unit, domain: $domain, optional: true, description: $description }
    };
}

/// Every parameter of the core, grouped as in the config file.
pub const PARAM_SPEC: &[ParamSpec] = &[
    // rock (Table I)
    spec!(thickness, "m", SCALE, "Slab thickness h"),
    spec!(density, "kg/m^3", SCALE, "Rock density"),
    spec!(young_modulus, "Pa", POSITIVE, "Tensile Young modulus E of the beams"),
    spec!(shear_modulus, "Pa", POSITIVE, "Shear modulus G of the beams"),
    spec!(granular_modulus, "Pa", POSITIVE, "Granular modulus Y of the overlap repulsion, Eq. (5)"),
    spec!(contact_law, "-", Domain::Choice(&["energy_conserving", "paper"]),
        "Overlap repulsion magnitude: energy_conserving (Y h A L_chord / (L_c L_ref), equal to Eq. (5) for face \
         contacts of neighbours) or paper (Y h A / L_c as written; not a potential force, see docs/MODEL.md)"),
    spec!(contact_chord, "-", Domain::Choice(&["farthest_pair", "area_gradient"]),
        "Chord of an overlap whose boundaries cross more than twice: farthest_pair (the two crossings farthest \
         apart) or area_gradient (the overlap area's gradient, continuous where a corner grazes a side; \
         docs/MODEL.md §4). Two crossings: the chord joining them either way"),
    spec!(contact_friction, "-", NON_NEGATIVE,
        "Coulomb friction coefficient mu between polygons (tangential spring capped at mu times the normal \
         force, Cundall-Strack; docs/MODEL.md §13); 0 = frictionless, the paper"),
    spec!(contact_shear_ratio, "-", POSITIVE,
        "Tangential over normal stiffness of a polygon contact, k_t = ratio Y h L_ref / L_c (used when contact_friction > 0)"),
    spec!(damping, "N s/m", NON_NEGATIVE, "Viscous damping C of Eq. (6)"),
    spec!(threshold_tensile, "-", FRACTION, "Breaking threshold t_t on the tensile strain, Eq. (4)"),
    spec!(threshold_shear, "-", FRACTION, "Breaking threshold t_s on the shear strain, Eq. (4)"),
    spec!(threshold_angle, "rad", FRACTION, "Breaking threshold t_a on the end rotation, Eq. (4)"),
    spec!(threshold_distribution, "-", Domain::Choice(&["uniform", "power_law", "weibull"]),
        "Per-beam factor on the three thresholds: uniform (the same thresholds for every beam, the paper), \
         power_law (density (r+1) f^r on (0, 1], r = threshold_exponent), weibull (scale 1, modulus \
         threshold_weibull_modulus); drawn from the seed"),
    spec!(threshold_exponent, "-", real(-1.0, false, f64::INFINITY, false), "Exponent r of the power-law threshold distribution"),
    spec!(threshold_weibull_modulus, "-", POSITIVE, "Modulus m of the Weibull threshold distribution"),
    spec!(fatigue_time, "s", NON_NEGATIVE,
        "Static fatigue (subcritical crack growth): a beam held at criticality c >= fatigue_onset (its largest \
         strain of Eq. 4 over the threshold) breaks after fatigue_time * c^-fatigue_exponent of fluid time \
         (damage summed over time); 0 = none (docs/MODEL.md §3a)"),
    spec!(fatigue_exponent, "-", POSITIVE, "Stress-corrosion index n of the fatigue law (rocks ~20-60)"),
    spec!(fatigue_onset, "-", FRACTION, "Criticality below which a beam accumulates no fatigue damage"),
    spec!(threshold_seed, "-", SEED, optional, "Seed of the per-beam threshold factors; none = the rock's seed"),
    spec!(bond_rest_state, "-", Domain::Choice(&["tessellation", "settled", "mean_stress"]),
        "When the beams become stress-free: tessellation (as built, the paper: beams carry the tectonic load \
         too), settled (cemented in the packing settled under the tectonic stress, which then stays in the \
         contacts; beams carry only what the fluid adds) or mean_stress (cemented in the packing settled \
         under the mean of sigma_x and sigma_y; the deviator is then applied to the bonded rock)"),
    // tectonic stress
    spec!(sigma_x, "Pa", NON_NEGATIVE, "Stress on the border elements normal to x, compressive positive"),
    spec!(sigma_y, "Pa", NON_NEGATIVE, "Stress on the border elements normal to y, compressive positive"),
    spec!(border_width, "m", POSITIVE, "Width of the border elements"),
    spec!(boundary, "-", Domain::Choice(&["free", "walls", "elastic"]),
        "What closes the sides: free (sides without stress are free surfaces, the fluid escapes there), walls \
         (a closed box: a border element held in place on the sides without stress, a rigid far field) or \
         elastic (every side's element on a spring, the unbounded rock outside the domain)"),
    spec!(far_field_shear_modulus, "Pa", POSITIVE, optional,
        "Shear modulus of the rock outside the domain for boundary = elastic; none = this lattice's, 0.48 E (measured, docs/MODEL.md §6)"),
    spec!(stress_ramp_time, "s", NON_NEGATIVE, "Time over which the border stress ramps up from zero"),
    spec!(settle_tolerance, "-", POSITIVE, "Settling ends when kinetic < this x elastic energy"),
    spec!(settle_max_time, "s", NON_NEGATIVE, "Settling ends at the latest after this long"),
    spec!(settle_remap, "-", Domain::Flag,
        "While settling, move the polygons' centres with the border elements, affinely along each axis, so that \
         the whole rock compresses with its sides instead of from them (docs/MODEL.md §6)"),
    // fluid
    spec!(fluid_model, "-", Domain::Choice(&["none", "constant", "column", "injection"]),
        "Pressure law: none, constant (p0), column Eq. (9), injection Eq. (14)"),
    spec!(p0, "Pa", NON_NEGATIVE, "Initial (column) or constant pressure p0"),
    spec!(injection_rate, "m^3/s", NON_NEGATIVE, "Injection rate q of Eq. (14)"),
    spec!(column_pump_rate, "m^3/s", NON_NEGATIVE,
        "Column law: rate at which the column is pumped up when the rock comes to rest before its breakdown (the \
         fracture holding as much fluid as the hole, or the fluid at the domain's edge), until it (then shut in); \
         needs stop_at_equilibrium; 0 = never (Eq. 9 as written; docs/MODEL.md §9a)"),
    spec!(column_section, "m^2", POSITIVE, "Pipe cross-section S of Eqs. (9) and (14)"),
    spec!(fluid_density, "kg/m^3", POSITIVE, "Fracturing fluid density rho_f"),
    spec!(gravity, "m/s^2", NON_NEGATIVE, "Gravity g"),
    spec!(fluid_outline, "-", Domain::Choice(&["side_starts", "whole_sides"]),
        "Vertices of the wet sides that outline the fluid area A: side_starts (each side's start, joined to \
         the next side's start) or whole_sides (both ends of every side: independent of the walk's \
         orientation; docs/MODEL.md §9)"),
    spec!(hole, "m", Domain::Point, optional, "Point (x, y) nearest to which the polygon removed at t = 0 lies; none = domain centre"),
    // leak-off
    spec!(leakoff, "-", Domain::Flag, "Solve the Darcy leak-off, Eqs. (11)-(13)"),
    spec!(permeability, "m^2", POSITIVE, "Rock permeability k; 5 mD = 4.934e-15"),
    spec!(viscosity, "Pa s", POSITIVE, "Fluid dynamic viscosity mu"),
    spec!(reservoir_pressure, "Pa", NON_NEGATIVE, "Pore pressure on the domain edge"),
    spec!(leakoff_spacing, "m", POSITIVE, "Node spacing of the leak-off finite-difference grid"),
    spec!(leakoff_every, "steps", Domain::Integer { min: 1, max: i64::MAX as u64 }, "Steps between re-rasterizations of the fluid region"),
    spec!(pore_storage, "1/Pa", NON_NEGATIVE,
        "Pore storage phi c_t (porosity x total compressibility); 0 = incompressible, steady Laplace Eq. (12) (the paper); \
         > 0 = transient leak-off, storage dp/dt = (k/mu) laplacian p (docs/MODEL.md §9)"),
    spec!(pore_time_step, "s", POSITIVE, "Fluid-time step of the transient pore-pressure solve (backward Euler), pore_storage > 0"),
    spec!(well_wall, "-", Domain::Choice(&["open", "sealed"]),
        "Whether the hole's wall leaks: open (it is rock like the fracture faces, the paper) or sealed (a cased \
         and cemented or mud-caked well: only the faces opened by breaking lose fluid; docs/MODEL.md §9)"),
    // numerics and stopping
    spec!(dt, "s", POSITIVE, "Time step"),
    spec!(force_dt, "-", Domain::Flag, "Accept a dt above the critical time step estimate"),
    spec!(neighbor_skin, "m", POSITIVE, optional, "Neighbour-list skin; none = 5% of the mean polygon size"),
    spec!(t_end, "s", POSITIVE, optional, "End time of the fluid phase; none = no limit"),
    spec!(stop_at_equilibrium, "-", Domain::Flag, "Stop when pressure and broken-beam count are steady"),
    spec!(equilibrium_window, "s", POSITIVE, "Window over which the equilibrium must hold"),
    spec!(equilibrium_tolerance, "-", POSITIVE, "Relative pressure change allowed over the window"),
    spec!(target_volume, "m^3", POSITIVE, optional, "Stop when the fracture volume V reaches this; none = no limit"),
    spec!(stop_at_breakthrough, "-", Domain::Flag, "Stop when the fluid reaches the domain edge"),
    spec!(loading, "-", Domain::Choice(&["dynamic", "quasi_static"]),
        "Fluid clock: dynamic (one step of dt advances the fluid time by dt, the paper) or quasi_static (while \
         the rock is at rest a step advances the fluid time by up to quasi_static_max_speedup dt; any break or \
         imbalance, weighted by how near the most strained beam is to its threshold, drops back to dt; \
         docs/MODEL.md)"),
    spec!(quasi_static_max_speedup, "dt", Domain::Integer { min: 1, max: 1_000_000 }, "Largest fluid-time step of the quasi-static loading"),
    spec!(quasi_static_force_tolerance, "-", POSITIVE,
        "The rock is at rest while every net polygon force, times the criticality (largest strain over \
         threshold, at least 0.1), is below this fraction of the load scale (pressure or stress x mean polygon \
         size x h)"),
    spec!(quasi_static_quiet_steps, "steps", Domain::Integer { min: 0, max: i64::MAX as u64 }, "Steps without a break before the fluid clock may speed up"),
    spec!(quasi_static_sync_every, "s", POSITIVE,
        "The quasi-static clock lands on every multiple of this fluid time (and on t_end) and never steps past \
         one; records asked at other times are taken at the first step at or after them, so the outputs never \
         change the result"),
    spec!(quasi_static_local_lag, "-", Domain::Flag,
        "Weigh each polygon's imbalance by the criticality of its own and its neighbours' beams instead of \
         the rock's largest: a polygon lagging far from any beam near its threshold does not hold the clock \
         (docs/MODEL.md)"),
    spec!(quasi_static_damping_factor, "-", FRACTION,
        "The polygons' damping while the quasi-static clock finds the rock near rest (no break for \
         quasi_static_quiet_steps, the lag within 3x quasi_static_force_tolerance), as a fraction of damping: \
         there it only sets how fast the rock creeps to equilibrium (dynamic relaxation), while breaks and the \
         ringing after them keep damping (docs/MODEL.md); 1 = damping throughout"),
];

/// The schema entry of `name`.
pub fn param_spec(name: &str) -> Option<&'static ParamSpec> {
    PARAM_SPEC.iter().find(|s| s.name == name)
}

impl Domain {
    /// The allowed values in words, for error messages.
    pub fn describe(&self) -> String {
        match *self {
            Domain::Real { min, min_inclusive, max, max_inclusive } => {
                let lower = if min.is_finite() { Some(format!("{} {min}", if min_inclusive { ">=" } else { ">" })) } else { None };
                let upper = if max.is_finite() { Some(format!("{} {max}", if max_inclusive { "<=" } else { "<" })) } else { None };
                match (lower, upper) {
                    (Some(l), Some(u)) => format!("a finite number {l} and {u}"),
                    (Some(b), None) | (None, Some(b)) => format!("a finite number {b}"),
                    (None, None) => "a finite number".into(),
                }
            }
            Domain::Integer { min, max } => format!("an integer in {min}..={max}"),
            Domain::Flag => "true or false".into(),
            Domain::Choice(names) => format!("one of {}", names.join(", ")),
            Domain::Point => "a point [x, y] of finite numbers".into(),
        }
    }

    fn allows(&self, v: &Value) -> bool {
        match (*self, v) {
            (Domain::Real { min, min_inclusive, max, max_inclusive }, Value::Float(x)) => {
                let x = *x;
                x.is_finite() && (x > min || (min_inclusive && x == min)) && (x < max || (max_inclusive && x == max))
            }
            (Domain::Integer { min, max }, Value::Int(i)) => *i >= 0 && (min..=max).contains(&(*i as u64)),
            (Domain::Flag, Value::Bool(_)) => true,
            (Domain::Choice(names), Value::Str(s)) => names.contains(&s.as_str()),
            (Domain::Point, Value::Point([x, y])) => x.is_finite() && y.is_finite(),
            _ => false,
        }
    }
}

impl ParamSpec {
    /// Checks one value; "none" (null, or +inf for a limit) passes when the parameter is optional.
    pub fn check(&self, v: &Value) -> Result<()> {
        let none = matches!(v, Value::Null) || matches!(v, Value::Float(x) if *x == f64::INFINITY);
        if (self.optional && none) || self.domain.allows(v) {
            return Ok(());
        }
        let shown = match v {
            Value::Float(x) => x.to_string(),
            Value::Int(i) => i.to_string(),
            Value::Bool(b) => b.to_string(),
            Value::Str(s) => format!("{s:?}"),
            Value::Point([x, y]) => format!("[{x}, {y}]"),
            Value::Null => "none".into(),
        };
        let none_too = if self.optional { " (or none)" } else { "" };
        Err(DemError::param(self.name, format!("must be {}{none_too}, got {shown}", self.domain.describe())))
    }
}

impl Params {
    /// Checks every parameter against the schema ([`PARAM_SPEC`]).
    pub fn validate(&self) -> Result<()> {
        for (name, value) in self.values() {
            let spec = param_spec(name).ok_or_else(|| DemError::param(name, "missing from the parameter schema"))?;
            spec.check(&value)?;
        }
        // The quasi-static clock lands on whole steps of dt (pipeline/loading.rs rounds the
        // interval to the nearest number of steps); below one step it would land on every step,
        // which is dynamic loading in disguise.
        if self.loading == super::Loading::QuasiStatic && self.quasi_static_sync_every < self.dt * (1.0 - 1e-9) {
            return Err(DemError::param(
                "quasi_static_sync_every",
                format!("must be at least dt ({} s) in quasi-static loading, got {}", self.dt, self.quasi_static_sync_every),
            ));
        }
        if self.column_pump_rate > 0.0 && self.fluid_model != super::FluidModel::Column {
            return Err(DemError::param(
                "column_pump_rate",
                format!(
                    "pumps the column law only: must be 0 with fluid_model = {}, got {} (set column_pump_rate = 0)",
                    self.fluid_model.name(),
                    self.column_pump_rate
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_schema_and_the_name_table_list_the_same_parameters_once() {
        let names: Vec<&str> = Params::default().values().into_iter().map(|(n, _)| n).collect();
        let mut spec: Vec<&str> = PARAM_SPEC.iter().map(|s| s.name).collect();
        let mut sorted = names.clone();
        sorted.sort_unstable();
        spec.sort_unstable();
        assert_eq!(sorted, spec);
        spec.dedup();
        assert_eq!(spec.len(), PARAM_SPEC.len());
    }

    #[test]
    fn every_choice_is_accepted_by_the_name_table_and_others_are_not() {
        for s in PARAM_SPEC {
            if let Domain::Choice(names) = s.domain {
                for &n in names {
                    let mut p = Params::default();
                    p.set(s.name, &Value::Str(n.into())).unwrap_or_else(|e| panic!("{}: {n}: {e}", s.name));
                    p.validate().unwrap();
                }
                assert!(Params::default().set(s.name, &Value::Str("bogus".into())).is_err(), "{}", s.name);
            }
        }
    }

    #[test]
    fn defaults_pass_and_values_just_outside_each_range_name_the_field() {
        Params::default().validate().unwrap();
        for s in PARAM_SPEC {
            let outside = match s.domain {
                Domain::Real { min, min_inclusive, max, max_inclusive } => {
                    let mut v = vec![f64::NAN];
                    if min.is_finite() {
                        v.push(if min_inclusive { min.next_down() } else { min });
                    }
                    if max.is_finite() {
                        v.push(if max_inclusive { max.next_up() } else { max });
                    }
                    v.into_iter().map(Value::Float).collect::<Vec<_>>()
                }
                Domain::Integer { min, max } => {
                    let mut v = vec![];
                    if min > 0 {
                        v.push(Value::Int(min as i64 - 1));
                    }
                    if max < i64::MAX as u64 {
                        v.push(Value::Int(max as i64 + 1));
                    }
                    v
                }
                _ => vec![],
            };
            for v in outside {
                let mut p = Params::default();
                // Out-of-range values are refused either by the name table or by validate.
                let err = p.set(s.name, &v).and_then(|_| p.validate()).expect_err(&format!("{} = {v:?} accepted", s.name));
                assert!(err.to_string().starts_with(&format!("{}:", s.name)), "{err}");
            }
        }
    }
}

//! Every physical and numerical parameter of a run, with the defaults of the paper's Table I.
//! Field names are the config names (python/hydrofrac/config.py) so that errors can name them.

use crate::error::{DemError, Result};

/// How the fluid pressure evolves (Sec. III and V).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FluidModel {
    /// No hole, no fluid: the rock alone.
    None,
    /// Constant pressure `p0` (for checks such as Sneddon's crack).
    Constant,
    /// Hydraulic column, Eq. (9): `p = p0 - rho_f g V / S`.
    Column,
    /// Constant-rate injection, Eq. (14): `p = rho_f g (q t - V - V_lost) / S`.
    Injection,
}

impl FluidModel {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "none" => Ok(FluidModel::None),
            "constant" => Ok(FluidModel::Constant),
            "column" => Ok(FluidModel::Column),
            "injection" => Ok(FluidModel::Injection),
            other => Err(DemError::param(
                "fluid_model",
                format!("must be one of none, constant, column, injection; got {other:?}"),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            FluidModel::None => "none",
            FluidModel::Constant => "constant",
            FluidModel::Column => "column",
            FluidModel::Injection => "injection",
        }
    }
}

/// Magnitude law of the overlap repulsion (see `physics::contact`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactLaw {
    /// Eq. (5) as written: `Y h A / L_c`.
    Paper,
    /// Feng & Owen's energy-conserving form `Y h A L_chord / L_c^2` (the same for face contacts).
    EnergyConserving,
}

impl ContactLaw {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "paper" => Ok(ContactLaw::Paper),
            "energy_conserving" => Ok(ContactLaw::EnergyConserving),
            other => Err(DemError::param("contact_law", format!("must be paper or energy_conserving; got {other:?}"))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ContactLaw::Paper => "paper",
            ContactLaw::EnergyConserving => "energy_conserving",
        }
    }
}

pub use crate::geometry::clip::ChordRule;
pub use crate::fluid::region::FluidOutline;

impl FluidOutline {
    /// The outline named by the config key `fluid_outline`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "side_starts" => Ok(FluidOutline::SideStarts),
            "whole_sides" => Ok(FluidOutline::WholeSides),
            other => Err(DemError::param("fluid_outline", format!("must be side_starts or whole_sides; got {other:?}"))),
        }
    }
    /// The config name of the outline (what [`FluidOutline::parse`] reads).
    pub fn name(self) -> &'static str {
        match self {
            FluidOutline::SideStarts => "side_starts",
            FluidOutline::WholeSides => "whole_sides",
        }
    }
}

impl ChordRule {
    /// The rule named by the config key `contact_chord`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "farthest_pair" => Ok(ChordRule::FarthestPair),
            "area_gradient" => Ok(ChordRule::AreaGradient),
            other => Err(DemError::param("contact_chord", format!("must be farthest_pair or area_gradient; got {other:?}"))),
        }
    }
    /// The config name of the rule (what [`ChordRule::parse`] reads).
    pub fn name(self) -> &'static str {
        match self {
            ChordRule::FarthestPair => "farthest_pair",
            ChordRule::AreaGradient => "area_gradient",
        }
    }
}

/// When the beams take their rest state (docs/MODEL.md §2a).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BondRestState {
    /// Stress-free in the tessellation as built (the paper): beams carry the tectonic load too.
    Tessellation,
    /// Cemented in the settled, confined packing: beams act from t = 0 and carry only what the
    /// fluid adds; the tectonic load is locked in the contacts.
    Settled,
    /// Cemented in the packing settled under the mean stress `(sigma_x + sigma_y) / 2` on every
    /// stressed side (a packing without bonds holds an isotropic stress, not a deviatoric one);
    /// then the deviator ramps up on the bonded rock, which settles again before t = 0. The
    /// beams carry the deviator and what the fluid adds (docs/MODEL.md §2a).
    MeanStress,
}

impl BondRestState {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "tessellation" => Ok(BondRestState::Tessellation),
            "settled" => Ok(BondRestState::Settled),
            "mean_stress" => Ok(BondRestState::MeanStress),
            other => Err(DemError::param(
                "bond_rest_state",
                format!("must be tessellation, settled or mean_stress; got {other:?}"),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            BondRestState::Tessellation => "tessellation",
            BondRestState::Settled => "settled",
            BondRestState::MeanStress => "mean_stress",
        }
    }
}

/// What closes the domain (docs/MODEL.md §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Boundary {
    /// Border elements only where a stress acts; the other sides are free surfaces.
    Free,
    /// A closed box: the sides without stress get a border element held in place (the far-field
    /// rock), so the fluid and the rock stay inside the 120 m box of the paper's border elements.
    Walls,
    /// Every side gets a border element held by a spring that stands for the unbounded rock
    /// outside the domain (Lamé's plane with a hole of the domain's area, docs/MODEL.md §6); a
    /// side with stress carries it as well. Between free (no far field) and walls (a rigid one).
    Elastic,
}

impl Boundary {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "free" => Ok(Boundary::Free),
            "walls" => Ok(Boundary::Walls),
            "elastic" => Ok(Boundary::Elastic),
            other => Err(DemError::param("boundary", format!("must be free, walls or elastic; got {other:?}"))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Free => "free",
            Boundary::Walls => "walls",
            Boundary::Elastic => "elastic",
        }
    }
}

/// Whether the well's own wall leaks (docs/MODEL.md §9, "The well's wall").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WellWall {
    /// The hole's wall is rock like the fracture faces and leaks by Eq. (13) (the paper).
    Open,
    /// The hole's wall does not leak (a cased and cemented, or a mud-caked, well): only the faces
    /// that breaking opened lose fluid.
    Sealed,
}

impl WellWall {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "open" => Ok(WellWall::Open),
            "sealed" => Ok(WellWall::Sealed),
            other => Err(DemError::param("well_wall", format!("must be open or sealed; got {other:?}"))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            WellWall::Open => "open",
            WellWall::Sealed => "sealed",
        }
    }
}

/// How the fluid clock advances against the mechanical step (docs/MODEL.md §11).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loading {
    /// One step of `dt` advances the fluid time by `dt` (the paper).
    Dynamic,
    /// While the rock is at rest, one step advances the fluid time by up to
    /// `quasi_static_max_speedup * dt`; any break, or an imbalance (weighted by how near the
    /// most strained beam is to its threshold) above the tolerance, drops it back to `dt`.
    QuasiStatic,
}

impl Loading {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "dynamic" => Ok(Loading::Dynamic),
            "quasi_static" => Ok(Loading::QuasiStatic),
            other => Err(DemError::param("loading", format!("must be dynamic or quasi_static; got {other:?}"))),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Loading::Dynamic => "dynamic",
            Loading::QuasiStatic => "quasi_static",
        }
    }
}

/// Distribution of the per-beam factor on the breaking thresholds (docs/MODEL.md §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ThresholdDistribution {
    /// Every beam has the nominal thresholds (the paper).
    Uniform,
    /// Factor with density `(r + 1) f^r` on (0, 1] (Tzschichholz & Herrmann), r = `threshold_exponent`.
    PowerLaw,
    /// Weibull factor with scale 1 and modulus `threshold_weibull_modulus`.
    Weibull,
}

impl ThresholdDistribution {
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "uniform" => Ok(ThresholdDistribution::Uniform),
            "power_law" => Ok(ThresholdDistribution::PowerLaw),
            "weibull" => Ok(ThresholdDistribution::Weibull),
            other => Err(DemError::param(
                "threshold_distribution",
                format!("must be one of uniform, power_law, weibull; got {other:?}"),
            )),
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            ThresholdDistribution::Uniform => "uniform",
            ThresholdDistribution::PowerLaw => "power_law",
            ThresholdDistribution::Weibull => "weibull",
        }
    }
}

/// Parameters of one simulation (SI units throughout).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    // rock (Table I)
    /// Slab thickness h (m).
    pub thickness: f64,
    /// Rock density (kg/m^3).
    pub density: f64,
    /// Tensile Young modulus E of the beams (Pa).
    pub young_modulus: f64,
    /// Shear modulus G of the beams (Pa).
    pub shear_modulus: f64,
    /// Granular modulus Y of the overlap repulsion, Eq. (5) (Pa).
    pub granular_modulus: f64,
    /// Magnitude law of the overlap repulsion.
    pub contact_law: ContactLaw,
    /// The chord of an overlap whose boundaries cross more than twice (docs/MODEL.md §4).
    pub contact_chord: ChordRule,
    /// The vertices of the wet sides that make the fluid's measured outline (docs/MODEL.md §9).
    pub fluid_outline: FluidOutline,
    /// Coulomb friction coefficient mu of the polygon contacts (docs/MODEL.md §13): 0 is
    /// frictionless, the paper.
    pub contact_friction: f64,
    /// Tangential over normal stiffness of a face contact, `k_t = ratio Y h L_ref / L_c`.
    pub contact_shear_ratio: f64,
    /// Viscous damping C of Eq. (6) (N s/m).
    pub damping: f64,
    /// Breaking thresholds of Eq. (4): tensile strain, shear strain, end rotation (rad).
    pub threshold_tensile: f64,
    pub threshold_shear: f64,
    pub threshold_angle: f64,
    /// Per-beam factor on the three thresholds, drawn once per beam from `threshold_seed`.
    pub threshold_distribution: ThresholdDistribution,
    /// Exponent r of the power law (r > -1).
    pub threshold_exponent: f64,
    /// Weibull modulus m (> 0).
    pub threshold_weibull_modulus: f64,
    /// Static fatigue (subcritical crack growth, docs/MODEL.md §3a): time to failure (s) of a
    /// beam held just below its threshold; a beam held at criticality c >= `fatigue_onset`
    /// breaks after `fatigue_time * c^-fatigue_exponent` of fluid time. 0 = no fatigue (Eq. 4 only).
    pub fatigue_time: f64,
    /// Stress-corrosion index n of the fatigue law (rocks: ~20-60).
    pub fatigue_exponent: f64,
    /// Criticality below which a beam accumulates no fatigue damage.
    pub fatigue_onset: f64,
    /// Seed of the per-beam threshold factors.
    pub threshold_seed: u64,
    /// When the beams take their rest state.
    pub bond_rest_state: BondRestState,
    // tectonic stress
    /// Stresses pushing the border elements normal to x and to y (Pa, compressive positive).
    pub sigma_x: f64,
    pub sigma_y: f64,
    /// Border elements' width (m); their length is the domain side (Sec. II: 120 m x 6 m).
    pub border_width: f64,
    /// What closes the sides without stress.
    pub boundary: Boundary,
    /// Time over which the border stress ramps from zero (s).
    pub stress_ramp_time: f64,
    /// Settling ends when kinetic energy < settle_tolerance * elastic energy (after the ramp).
    pub settle_tolerance: f64,
    /// Settling ends at the latest after this long (s).
    pub settle_max_time: f64,
    /// While settling, the polygons' centres follow the border elements' motion affinely along
    /// each axis (LAMMPS `fix deform ... remap x`): the rock compresses as a whole with its sides,
    /// not by diffusion from them against the damping (whose time grows as the window squared).
    pub settle_remap: bool,
    // fluid
    pub fluid_model: FluidModel,
    /// Initial (column) or constant pressure (Pa).
    pub p0: f64,
    /// Injection rate q (m^3/s).
    pub injection_rate: f64,
    /// Column law: the rate (m^3/s) at which the column is pumped up when the rock comes to rest
    /// before its breakdown (V >= h A0, or breakthrough), until it (docs/MODEL.md §9a).
    /// 0 = never pumped: Eq. (9) as the paper writes it.
    pub column_pump_rate: f64,
    /// Pipe cross-section S of Eqs. (9) and (14) (m^2).
    pub column_section: f64,
    /// Fracturing fluid density (kg/m^3).
    pub fluid_density: f64,
    /// Gravity (m/s^2).
    pub gravity: f64,
    /// Point nearest to which the polygon removed at t = 0 lies; None = domain centre.
    pub hole: Option<[f64; 2]>,
    // leak-off
    pub leakoff: bool,
    /// Permeability k (m^2).
    pub permeability: f64,
    /// Fluid viscosity mu (Pa s).
    pub viscosity: f64,
    /// Pore pressure on the domain edge (Pa).
    pub reservoir_pressure: f64,
    /// Node spacing of the finite-difference grid (m).
    pub leakoff_spacing: f64,
    /// Steps between re-rasterizations of the fluid region for the leak-off grid.
    pub leakoff_every: u64,
    /// Pore storage coefficient phi c_t (1/Pa): porosity x total compressibility of pore fluid
    /// and rock. 0 = incompressible, the steady Laplace Eq. (12) of the paper; > 0 = the
    /// transient form of Eq. (10) (docs/MODEL.md §9).
    pub pore_storage: f64,
    /// Fluid-time step of the transient pore-pressure solve (s), backward Euler.
    pub pore_time_step: f64,
    /// Whether the hole's wall leaks or only the faces opened by breaking.
    pub well_wall: WellWall,
    // numerics and stopping
    /// Time step (s).
    pub dt: f64,
    /// Accept a dt above the critical estimate.
    pub force_dt: bool,
    /// Neighbour-list skin (m); None = 5% of the mean cell size.
    pub neighbor_skin: Option<f64>,
    /// Shear modulus of the rock outside the domain for `boundary = "elastic"` (Pa); `None`: that
    /// of this lattice, `FAR_FIELD_SHEAR_PER_E` x E (docs/MODEL.md §6).
    pub far_field_shear_modulus: Option<f64>,
    /// End time of the fluid phase (s); infinity for none.
    pub t_end: f64,
    pub stop_at_equilibrium: bool,
    /// Window (s) over which pressure and broken-beam count must stay steady.
    pub equilibrium_window: f64,
    /// Relative pressure change allowed over the window.
    pub equilibrium_tolerance: f64,
    /// Stop when the fracture volume V reaches this (m^3); infinity for none.
    pub target_volume: f64,
    /// Stop when the fluid reaches the domain edge.
    pub stop_at_breakthrough: bool,
    // loading
    pub loading: Loading,
    /// Largest fluid-time step, in units of dt, of the quasi-static loading.
    pub quasi_static_max_speedup: u64,
    /// The rock counts as at rest while every polygon's net force is below this fraction of the
    /// load scale (pressure or stress times a mean side times h).
    pub quasi_static_force_tolerance: f64,
    /// Steps without a break before the fluid clock may speed up again.
    pub quasi_static_quiet_steps: u64,
    /// Fluid-time interval (s) on whose multiples the quasi-static clock lands: it never steps
    /// past one, nor past `t_end`, and nothing else (records, snapshots, checkpoints, the end of
    /// a `run` call) cuts a step, so the outputs asked for cannot change the result.
    pub quasi_static_sync_every: f64,
    /// Weigh each polygon's imbalance by the criticality of the beams it and its neighbours
    /// hold, instead of the rock's largest (docs/MODEL.md §11).
    pub quasi_static_local_lag: bool,
    /// The polygons' damping while the quasi-static clock finds the rock near rest (no break for
    /// the quiet steps, a lag within a few tolerances), as a fraction of `damping`: there it
    /// only sets how fast the rock creeps to its equilibrium (dynamic relaxation, docs/MODEL.md
    /// §11); 1 = `damping` throughout.
    pub quasi_static_damping_factor: f64,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            thickness: 0.3,
            density: 3000.0,
            young_modulus: 34.5e9,
            shear_modulus: 13.8e9,
            granular_modulus: 69e9,
            contact_law: ContactLaw::EnergyConserving,
            contact_chord: ChordRule::FarthestPair,
            fluid_outline: FluidOutline::SideStarts,
            contact_friction: 0.0,
            contact_shear_ratio: 0.5,
            damping: 1.622e5,
            threshold_tensile: 0.02,
            threshold_shear: 0.02,
            threshold_angle: 0.02,
            threshold_distribution: ThresholdDistribution::Uniform,
            threshold_exponent: -0.7,
            threshold_weibull_modulus: 3.0,
            fatigue_time: 0.0,
            fatigue_exponent: 30.0,
            fatigue_onset: 0.5,
            threshold_seed: 1,
            bond_rest_state: BondRestState::Tessellation,
            sigma_x: 0.0,
            sigma_y: 0.0,
            border_width: 6.0,
            boundary: Boundary::Free,
            stress_ramp_time: 0.5,
            settle_tolerance: 1e-6,
            settle_max_time: 5.0,
            settle_remap: false,
            fluid_model: FluidModel::None,
            p0: 47e6,
            injection_rate: 0.0069,
            column_pump_rate: 0.0,
            column_section: 5.55e-3,
            fluid_density: 1000.0,
            gravity: 9.81,
            hole: None,
            leakoff: false,
            permeability: 4.934e-15,
            viscosity: 1e-3,
            reservoir_pressure: 6.9e6,
            leakoff_spacing: 1.0,
            leakoff_every: 100,
            pore_storage: 0.0,
            well_wall: WellWall::Open,
            pore_time_step: 1.0,
            dt: 1e-4,
            force_dt: false,
            neighbor_skin: None,
            far_field_shear_modulus: None,
            t_end: f64::INFINITY,
            stop_at_equilibrium: false,
            equilibrium_window: 60.0,
            equilibrium_tolerance: 1e-3,
            target_volume: f64::INFINITY,
            stop_at_breakthrough: true,
            loading: Loading::Dynamic,
            quasi_static_max_speedup: 1000,
            quasi_static_force_tolerance: 5e-3,
            quasi_static_quiet_steps: 200,
            quasi_static_sync_every: 1.0,
            quasi_static_local_lag: false,
            quasi_static_damping_factor: 1.0,
        }
    }
}

impl Params {
    /// The loaded set-up the benchmarks and the clip's reference test share: the paper's Sec. IV
    /// stresses (sigma_x = 69, sigma_y = 34.5 MPa), a 50 MPa column, a short ramp and settling so
    /// that ~1100 steps reach the fluid phase.
    pub fn tectonic_benchmark() -> Params {
        Params {
            sigma_x: 69e6,
            sigma_y: 34.5e6,
            fluid_model: FluidModel::Column,
            p0: 50e6,
            stress_ramp_time: 0.05,
            settle_max_time: 0.05,
            ..Params::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_the_field() {
        Params::default().validate().unwrap();
        let p = Params { young_modulus: -1.0, ..Params::default() };
        let e = p.validate().unwrap_err().to_string();
        assert!(e.starts_with("young_modulus:"), "{e}");
        let p = Params { dt: f64::NAN, ..Params::default() };
        assert!(p.validate().unwrap_err().to_string().starts_with("dt:"));
        assert!(FluidModel::parse("water").unwrap_err().to_string().contains("none, constant"));
        let p = Params { loading: Loading::QuasiStatic, quasi_static_sync_every: 0.5e-4, ..Params::default() };
        assert!(p.validate().unwrap_err().to_string().starts_with("quasi_static_sync_every: must be at least dt"));
        Params { loading: Loading::Dynamic, ..p }.validate().unwrap();
    }
}

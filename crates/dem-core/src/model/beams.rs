//! The cohesive beams as plain arrays: one per pair of polygons sharing a side (Sec. II).

use super::bodies::Bodies;
use super::params::{Params, ThresholdDistribution};
use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::rng::SplitMix64;
use crate::geometry::Vec2;

/// How a beam broke (Eq. (4)).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BreakMode {
    Tension = 0,
    Shear = 1,
    Bending = 2,
}

impl BreakMode {
    pub fn name(self) -> &'static str {
        match self {
            BreakMode::Tension => "tension",
            BreakMode::Shear => "shear",
            BreakMode::Bending => "bending",
        }
    }
    pub fn from_index(i: u8) -> BreakMode {
        match i {
            0 => BreakMode::Tension,
            1 => BreakMode::Shear,
            _ => BreakMode::Bending,
        }
    }
}

/// Stiffness of a 2D Timoshenko frame element (Eq. (2) with the paper's alpha, beta, delta).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamStiffness {
    /// alpha = EA / l (N/m).
    pub axial: f64,
    /// EI (4 + Phi) / (l (1 + Phi)) = delta l^2: moment at an end per unit rotation of that end (N m).
    pub bending_near: f64,
    /// EI (2 - Phi) / (l (1 + Phi)): moment at an end per unit rotation of the other end (N m).
    pub bending_far: f64,
    /// beta = 12 EI / (l^3 (1 + Phi)) (N/m): transverse stiffness, for the time-step estimate.
    pub transverse: f64,
    /// G A (N), to turn the shear force into the shear strain of Eq. (4).
    pub shear_rigidity: f64,
}

impl BeamStiffness {
    /// The element of rest length `l` and side length `side` in a slab of thickness `h`:
    /// `A = side h`, `I = A^3 / (24 h^2)` (the paper's Eq. (3) result).
    pub fn new(params: &Params, rest_length: f64, side: f64) -> BeamStiffness {
        let (e, g, h) = (params.young_modulus, params.shear_modulus, params.thickness);
        let l = rest_length;
        let a = side * h;
        let i = a * a * a / (24.0 * h * h);
        let phi = 12.0 * e * i / (g * a * l * l);
        BeamStiffness {
            axial: e * a / l,
            bending_near: e * i * (4.0 + phi) / (l * (1.0 + phi)),
            bending_far: e * i * (2.0 - phi) / (l * (1.0 + phi)),
            transverse: 12.0 * e * i / (l * l * l * (1.0 + phi)),
            shear_rigidity: g * a,
        }
    }
}

/// Every beam. Index `b` addresses the same beam in every array.
#[derive(Clone, Debug, Default)]
pub struct Beams {
    /// The two polygons (i < j).
    pub body_i: Vec<usize>,
    pub body_j: Vec<usize>,
    /// Which side of each polygon the beam sits on (vertex index k: side k -> k+1).
    pub side_i: Vec<usize>,
    pub side_j: Vec<usize>,
    /// Rest length l0 = centroid distance at creation (m).
    pub rest_length: Vec<f64>,
    /// Rest direction of the line of centres, i -> j (unit).
    pub rest_direction: Vec<Vec2>,
    /// Body angles at creation (the beam is stress-free there).
    pub rest_angle_i: Vec<f64>,
    pub rest_angle_j: Vec<f64>,
    /// Length of the shared side (m).
    pub side_length: Vec<f64>,
    pub stiffness: Vec<BeamStiffness>,
    /// Factor on the three breaking thresholds (1 for every beam with the uniform distribution).
    pub threshold_factor: Vec<f64>,
    /// False once broken (or removed with the hole); broken beams never heal.
    pub intact: Vec<bool>,
    /// Removed with the hole polygon at t = 0 (not counted as broken).
    pub removed: Vec<bool>,
    /// Strains of the last force evaluation: (l - l0)/l0, |V|/(G A), max(|theta_i|, |theta_j|).
    pub strain_tensile: Vec<f64>,
    pub strain_shear: Vec<f64>,
    pub end_rotation: Vec<f64>,
    /// Strain energy of the last force evaluation (J).
    pub energy: Vec<f64>,
    /// Static-fatigue damage (0 .. 1: breaks at 1; docs/MODEL.md §3a); 0 without fatigue.
    pub fatigue_damage: Vec<f64>,
}

impl Beams {
    pub fn len(&self) -> usize {
        self.body_i.len()
    }

    pub fn is_empty(&self) -> bool {
        self.body_i.is_empty()
    }

    /// Adds a stress-free beam between polygons `i` and `j` over side `side_i` of `i`
    /// (and `side_j` of `j`), shared side length `side`.
    pub fn push(&mut self, bodies: &Bodies, params: &Params, pair: (usize, usize), sides: (usize, usize), side: f64) {
        let (i, j) = pair;
        let d = bodies.position[j] - bodies.position[i];
        let l0 = d.norm();
        self.body_i.push(i);
        self.body_j.push(j);
        self.side_i.push(sides.0);
        self.side_j.push(sides.1);
        self.rest_length.push(l0);
        self.rest_direction.push(d * (1.0 / l0));
        self.rest_angle_i.push(bodies.angle[i]);
        self.rest_angle_j.push(bodies.angle[j]);
        self.side_length.push(side);
        self.stiffness.push(BeamStiffness::new(params, l0, side));
        self.threshold_factor.push(1.0);
        self.intact.push(true);
        self.removed.push(false);
        self.strain_tensile.push(0.0);
        self.strain_shear.push(0.0);
        self.end_rotation.push(0.0);
        self.energy.push(0.0);
        self.fatigue_damage.push(0.0);
    }

    /// Draws every beam's threshold factor from `params.threshold_distribution`, in beam order
    /// from one SplitMix64 stream of `threshold_seed`: the same factors on every platform.
    pub fn draw_threshold_factors(&mut self, params: &Params) {
        // A distinct stream from the tessellation's, which uses the plain seed.
        let mut rng = SplitMix64::new(params.threshold_seed ^ 0x7468_7265_7368_6f6c);
        for f in &mut self.threshold_factor {
            // u in (0, 1]: never exactly zero, so a factor is never 0 or infinite.
            let u = 1.0 - rng.next_f64();
            *f = match params.threshold_distribution {
                ThresholdDistribution::Uniform => 1.0,
                // Inverse of the CDF f^(r+1) on (0, 1].
                ThresholdDistribution::PowerLaw => u.powf(1.0 / (params.threshold_exponent + 1.0)),
                // Inverse of the CDF 1 - exp(-f^m).
                ThresholdDistribution::Weibull => (-u.ln()).powf(1.0 / params.threshold_weibull_modulus),
            };
        }
    }

    /// Makes every beam stress-free in the current configuration: rest length, direction and
    /// angles taken from the polygons as they are now (bonds cemented in the settled packing).
    pub fn set_rest_state_to_current(&mut self, bodies: &Bodies, params: &Params) {
        for b in 0..self.len() {
            let (i, j) = (self.body_i[b], self.body_j[b]);
            let d = bodies.position[j] - bodies.position[i];
            let l0 = d.norm();
            self.rest_length[b] = l0;
            self.rest_direction[b] = d * (1.0 / l0);
            self.rest_angle_i[b] = bodies.angle[i];
            self.rest_angle_j[b] = bodies.angle[j];
            self.stiffness[b] = BeamStiffness::new(params, l0, self.side_length[b]);
            self.strain_tensile[b] = 0.0;
            self.strain_shear[b] = 0.0;
            self.end_rotation[b] = 0.0;
            self.energy[b] = 0.0;
        }
    }

    pub fn n_broken(&self) -> usize {
        self.intact.iter().zip(&self.removed).filter(|&(&ok, &removed)| !ok && !removed).count()
    }
}

/// Checkpoint section of the beams: which are intact, their last strains, and their rest
/// state (it differs from the tessellation's when the bonds formed in the settled packing).
impl Beams {
    pub(crate) const SECTION: &'static [u8; 8] = b"beams\0\0\0";
    pub(crate) const SECTION_VERSION: u64 = 1;

    pub(crate) fn write_state(&self, w: &mut Writer) {
        w.bools(&self.intact);
        w.bools(&self.removed);
        w.f64s(&self.strain_tensile);
        w.f64s(&self.strain_shear);
        w.f64s(&self.end_rotation);
        w.f64s(&self.energy);
    }

    pub(crate) fn read_state(&mut self, r: &mut Reader) -> Result<()> {
        let n = self.len();
        self.intact = r.exactly(n, "beam intact flags", Reader::bools)?;
        self.removed = r.exactly(n, "beam removed flags", Reader::bools)?;
        self.strain_tensile = r.exactly(n, "beam tensile strains", Reader::f64s)?;
        self.strain_shear = r.exactly(n, "beam shear strains", Reader::f64s)?;
        self.end_rotation = r.exactly(n, "beam end rotations", Reader::f64s)?;
        self.energy = r.exactly(n, "beam energies", Reader::f64s)?;
        Ok(())
    }

    pub(crate) fn write_rest_state(&self, w: &mut Writer) {
        w.f64s(&self.rest_length);
        w.vec2s(&self.rest_direction);
        w.f64s(&self.rest_angle_i);
        w.f64s(&self.rest_angle_j);
    }

    /// Reads the rest state and recomputes the stiffness from it.
    pub(crate) fn read_rest_state(&mut self, r: &mut Reader, params: &Params) -> Result<()> {
        let n = self.len();
        let rest_length = r.exactly(n, "beam rest lengths", Reader::f64s)?;
        let rest_direction = r.exactly(n, "beam rest directions", Reader::vec2s)?;
        let rest_angle_i = r.exactly(n, "beam rest angles", Reader::f64s)?;
        let rest_angle_j = r.exactly(n, "beam rest angles", Reader::f64s)?;
        if rest_length.iter().any(|&l| !(l.is_finite() && l > 0.0))
            || rest_direction.iter().any(|d| !(d.is_finite() && (d.norm() - 1.0).abs() < 1e-9))
            || rest_angle_i.iter().chain(&rest_angle_j).any(|a| !a.is_finite())
        {
            return Err(corrupt("beam rest state does not match the beams"));
        }
        for b in 0..n {
            self.stiffness[b] = BeamStiffness::new(params, rest_length[b], self.side_length[b]);
        }
        (self.rest_length, self.rest_direction, self.rest_angle_i, self.rest_angle_j) =
            (rest_length, rest_direction, rest_angle_i, rest_angle_j);
        Ok(())
    }
}

impl BreakMode {
    /// The mode of a stored code; unknown codes are refused.
    pub(crate) fn from_code(code: u64) -> Result<BreakMode> {
        Ok(match code {
            0 => BreakMode::Tension,
            1 => BreakMode::Shear,
            2 => BreakMode::Bending,
            _ => return Err(corrupt(format!("unknown break mode {code}"))),
        })
    }
}

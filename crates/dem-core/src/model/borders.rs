//! The four border elements that carry the tectonic stress (Sec. II): rectangles of the domain
//! side's length and `border_width`, each translating only along its inward normal.

use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::voronoi::Side;
use crate::geometry::Vec2;
use crate::model::params::{Boundary, Params};

/// Shear modulus of this lattice over the beams' E, for the far field of `boundary =
/// "elastic"`: measured on Lamé's problem (a pressurised disc in the unbreakable stress-free
/// rock, `bench/calibration/far_field.py`; docs/MODEL.md §6). The lattice is linear in its
/// moduli, so the ratio holds for any E with Table I's E : G : Y.
pub const FAR_FIELD_SHEAR_PER_E: f64 = 0.48;

/// Sides in array order.
pub const SIDES: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

/// State of the border elements (index = `Side as usize`).
#[derive(Clone, Debug, PartialEq)]
pub struct Borders {
    /// Domain rectangle `[x0, y0, x1, y1]` at rest.
    pub domain: [f64; 4],
    pub width: f64,
    /// Whether each element exists (it does when its stress is > 0).
    pub active: [bool; 4],
    /// Inward displacement of the inner face from the domain edge (m).
    pub displacement: [f64; 4],
    /// Inward velocity (m/s).
    pub velocity: [f64; 4],
    /// Net inward force of the current positions: applied load minus contact reaction (N).
    pub force: [f64; 4],
    pub mass: [f64; 4],
    /// Viscous damping of each element (N s/m): critical for the element on the rock, whose
    /// stiffness against it is about `E h length / span` (the paper says nothing on it).
    pub damping: [f64; 4],
    /// Full target stress sigma (Pa); the load ramps up to sigma * length * h.
    pub stress: [f64; 4],
    /// Length of each element (the domain side it lies along) (m).
    pub length: [f64; 4],
    /// Held in place: a wall with no stress of a closed box (`boundary = "walls"`).
    pub fixed: [bool; 4],
    /// Stiffness of the far-field spring of each element (N/m; 0 unless `boundary =
    /// "elastic"`): the rock outside pushes back by `far_field * (rest - displacement)`.
    pub far_field: [f64; 4],
    /// Displacement at which the far-field springs are at rest: where the elements stood when
    /// the fluid started (t = 0), after the tectonic stress settled.
    pub far_field_rest: [f64; 4],
    /// The springs act from t = 0 on (while settling, the far field carries only sigma).
    pub far_field_engaged: bool,
}

impl Borders {
    /// Border elements around `domain` for the stresses and boundary of `params`: sigma_x on
    /// left/right, sigma_y on bottom/top. `walls` puts a fixed element on the sides without
    /// stress (a closed box), `elastic` an element on a far-field spring on every side, `free`
    /// none there.
    pub fn new(domain: [f64; 4], params: &Params) -> Self {
        let (w, h) = (domain[2] - domain[0], domain[3] - domain[1]);
        let length = [h, h, w, w];
        let span = [w, w, h, h];
        let stress = [params.sigma_x, params.sigma_x, params.sigma_y, params.sigma_y];
        let (density, thickness, young_modulus) = (params.density, params.thickness, params.young_modulus);
        let width = params.border_width;
        let mass = length.map(|l| density * l * width * thickness);
        let damping = [0, 1, 2, 3].map(|s| 2.0 * (young_modulus * thickness * length[s] / span[s] * mass[s]).sqrt());
        let walls = params.boundary == Boundary::Walls;
        let elastic = params.boundary == Boundary::Elastic;
        let far_field = if elastic {
            let shear_modulus = params.far_field_shear_modulus.unwrap_or(FAR_FIELD_SHEAR_PER_E * young_modulus);
            length.map(|l| far_field_stiffness(shear_modulus, thickness, l, w * h))
        } else {
            [0.0; 4]
        };
        Borders {
            domain,
            width,
            active: stress.map(|s| s > 0.0 || walls || elastic),
            displacement: [0.0; 4],
            velocity: [0.0; 4],
            force: [0.0; 4],
            mass,
            damping,
            stress,
            length,
            fixed: stress.map(|s| walls && s == 0.0),
            far_field,
            far_field_rest: [0.0; 4],
            far_field_engaged: false,
        }
    }

    /// t = 0: the far-field springs take the elements' settled places as their rest.
    pub fn engage_far_field(&mut self) {
        self.far_field_rest = self.displacement;
        self.far_field_engaged = true;
    }

    /// The far field's push on element `side` (N, inward) and the energy in its spring (J).
    pub fn far_field_force(&self, side: usize) -> (f64, f64) {
        if !self.far_field_engaged || self.far_field[side] == 0.0 {
            return (0.0, 0.0);
        }
        let stretch = self.far_field_rest[side] - self.displacement[side];
        (self.far_field[side] * stretch, 0.5 * self.far_field[side] * stretch * stretch)
    }

    pub fn any_active(&self) -> bool {
        self.active.iter().any(|&a| a)
    }

    /// Whether any element carries a stress (then the rock settles before t = 0).
    pub fn any_loaded(&self) -> bool {
        (0..4).any(|s| self.active[s] && !self.fixed[s] && self.stress[s] > 0.0)
    }

    /// The inner faces' coordinates: left and right x, bottom and top y.
    pub fn faces(&self) -> [f64; 4] {
        [0, 1, 2, 3].map(|s| self.face_coordinate(s))
    }

    /// Unit normal pointing into the domain.
    pub fn inward_normal(side: usize) -> Vec2 {
        match side {
            0 => Vec2::new(1.0, 0.0),
            1 => Vec2::new(-1.0, 0.0),
            2 => Vec2::new(0.0, 1.0),
            _ => Vec2::new(0.0, -1.0),
        }
    }

    /// Coordinate of the inner face along its axis (x for left/right, y for bottom/top).
    pub fn face_coordinate(&self, side: usize) -> f64 {
        let d = &self.domain;
        let u = self.displacement[side];
        match side {
            0 => d[0] + u,
            1 => d[2] - u,
            2 => d[1] + u,
            _ => d[3] - u,
        }
    }

    /// Signed distance of point `p` from the inner face, positive inside the domain.
    pub fn distance_inside(&self, side: usize, p: Vec2) -> f64 {
        let f = self.face_coordinate(side);
        match side {
            0 => p.x - f,
            1 => f - p.x,
            2 => p.y - f,
            _ => f - p.y,
        }
    }

    /// The element as a counter-clockwise rectangle.
    pub fn polygon(&self, side: usize) -> [Vec2; 4] {
        let d = &self.domain;
        let f = self.face_coordinate(side);
        let w = self.width;
        let (x0, y0, x1, y1) = match side {
            0 => (f - w, d[1], f, d[3]),
            1 => (f, d[1], f + w, d[3]),
            2 => (d[0], f - w, d[2], f),
            _ => (d[0], f, d[2], f + w),
        };
        [Vec2::new(x0, y0), Vec2::new(x1, y0), Vec2::new(x1, y1), Vec2::new(x0, y1)]
    }

    /// The pushing load of element `side` at a ramp fraction in [0, 1] (N).
    pub fn load(&self, side: usize, ramp: f64, thickness: f64) -> f64 {
        self.stress[side] * self.length[side] * thickness * ramp
    }
}

/// Checkpoint section of the border elements' motion.
impl Borders {
    pub(crate) const SECTION: &'static [u8; 8] = b"borders\0";
    /// 2: the far-field springs' rest and whether they act (version 1 had no far field).
    pub(crate) const SECTION_VERSION: u64 = 2;

    pub(crate) fn write_state(&self, w: &mut Writer) {
        for s in 0..4 {
            w.f64(self.displacement[s]);
            w.f64(self.velocity[s]);
            w.f64(self.force[s]);
        }
        for s in 0..4 {
            w.f64(self.far_field_rest[s]);
        }
        w.bool(self.far_field_engaged);
    }

    /// Reads a section of `version` (1 or 2).
    pub(crate) fn read_state(&mut self, r: &mut Reader, version: u64) -> Result<()> {
        for s in 0..4 {
            self.displacement[s] = r.f64()?;
            self.velocity[s] = r.f64()?;
            self.force[s] = r.f64()?;
        }
        if version >= 2 {
            for s in 0..4 {
                self.far_field_rest[s] = r.f64()?;
            }
            self.far_field_engaged = r.bool()?;
        }
        let motion = self.displacement.iter().chain(&self.velocity).chain(&self.force).chain(&self.far_field_rest);
        if !motion.into_iter().all(|x| x.is_finite()) {
            return Err(corrupt("border element state not finite"));
        }
        Ok(())
    }
}

/// Stiffness of the unbounded rock outside a domain of `domain_area` against one side of
/// `side_length` moving normally: Lamé's plane with a circular hole of the same area (radius
/// `R = sqrt(area / pi)`), whose wall moves by `u = dp R / (2 G)` under a pressure change dp,
/// so a side carrying `dp side_length h` stiffens by `2 G h side_length / R` (N/m). Plane strain
/// and plane stress give the same exterior displacement.
pub fn far_field_stiffness(shear_modulus: f64, thickness: f64, side_length: f64, domain_area: f64) -> f64 {
    let radius = (domain_area / std::f64::consts::PI).sqrt();
    2.0 * shear_modulus * thickness * side_length / radius
}

#[cfg(test)]
mod tests {
    use super::*;

    fn elastic_box() -> Borders {
        let params = Params { boundary: Boundary::Elastic, sigma_y: 1e6, ..Params::default() };
        Borders::new([0.0, 0.0, 120.0, 60.0], &params)
    }

    #[test]
    fn the_far_field_is_lames_spring_and_acts_from_t0_on() {
        let mut borders = elastic_box();
        let params = Params::default();
        // Every side has an element, none held in place; only the stressed ones load the rock.
        assert_eq!(borders.active, [true; 4]);
        assert_eq!(borders.fixed, [false; 4]);
        assert!(borders.any_loaded());
        // k = 2 G h L / R, R the radius of the disc of the domain's area.
        let radius = (120.0f64 * 60.0 / std::f64::consts::PI).sqrt();
        let shear = FAR_FIELD_SHEAR_PER_E * params.young_modulus;
        for (side, length) in [60.0, 60.0, 120.0, 120.0].into_iter().enumerate() {
            let k = 2.0 * shear * params.thickness * length / radius;
            assert!((borders.far_field[side] - k).abs() <= 1e-12 * k);
        }
        // Before t = 0 the springs do nothing, wherever the elements are.
        borders.displacement = [-0.01, 0.02, 0.0, -0.03];
        assert_eq!(borders.far_field_force(0), (0.0, 0.0));
        // From t = 0 on, a move outward by u from the settled place is pushed back by k u.
        borders.engage_far_field();
        borders.displacement[0] -= 0.004;
        let (force, energy) = borders.far_field_force(0);
        let k = borders.far_field[0];
        assert!((force - k * 0.004).abs() <= 1e-9 * force);
        assert!((energy - 0.5 * k * 0.004 * 0.004).abs() <= 1e-9 * energy);
        assert_eq!(borders.far_field_force(1), (0.0, 0.0));
    }

    #[test]
    fn free_sides_and_walls_have_no_far_field() {
        for boundary in [Boundary::Free, Boundary::Walls] {
            let params = Params { boundary, sigma_y: 1e6, ..Params::default() };
            let mut borders = Borders::new([0.0, 0.0, 120.0, 60.0], &params);
            borders.engage_far_field();
            borders.displacement = [-0.01; 4];
            assert_eq!(borders.far_field, [0.0; 4]);
            assert!((0..4).all(|s| borders.far_field_force(s) == (0.0, 0.0)));
        }
    }

    #[test]
    fn the_far_field_state_round_trips_and_version_1_has_none() {
        let mut borders = elastic_box();
        borders.displacement = [-0.01, 0.02, 0.005, -0.03];
        borders.engage_far_field();
        borders.displacement[2] = 0.007;
        let mut w = Writer::default();
        borders.write_state(&mut w);
        let bytes = w.0;
        let mut back = elastic_box();
        back.read_state(&mut Reader::new(&bytes, 0), Borders::SECTION_VERSION).unwrap();
        assert_eq!(back, borders);
        // A version-1 section (before the far field) holds the motion only: the springs stay off.
        let mut old = Writer::default();
        for s in 0..4 {
            old.f64(borders.displacement[s]);
            old.f64(borders.velocity[s]);
            old.f64(borders.force[s]);
        }
        let bytes = old.0;
        let mut back = elastic_box();
        back.read_state(&mut Reader::new(&bytes, 0), 1).unwrap();
        assert_eq!(back.displacement, borders.displacement);
        assert!(!back.far_field_engaged);
    }
}

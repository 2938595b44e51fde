//! The four border elements that carry the tectonic stress (Sec. II): rectangles of the domain
//! side's length and `border_width`, each translating only along its inward normal.

use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::voronoi::Side;
use crate::geometry::Vec2;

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
}

impl Borders {
    /// Border elements around `domain` for stresses sigma_x (left/right) and sigma_y (bottom/top).
    /// With `walls`, the sides without stress get a fixed element too (a closed box); without,
    /// they are free boundaries.
    pub fn new(
        domain: [f64; 4],
        width: f64,
        stress_xy: [f64; 2],
        density: f64,
        thickness: f64,
        young_modulus: f64,
        walls: bool,
    ) -> Self {
        let (w, h) = (domain[2] - domain[0], domain[3] - domain[1]);
        let length = [h, h, w, w];
        let span = [w, w, h, h];
        let [sigma_x, sigma_y] = stress_xy;
        let stress = [sigma_x, sigma_x, sigma_y, sigma_y];
        let mass = length.map(|l| density * l * width * thickness);
        let damping = [0, 1, 2, 3].map(|s| 2.0 * (young_modulus * thickness * length[s] / span[s] * mass[s]).sqrt());
        Borders {
            domain,
            width,
            active: stress.map(|s| s > 0.0 || walls),
            displacement: [0.0; 4],
            velocity: [0.0; 4],
            force: [0.0; 4],
            mass,
            damping,
            stress,
            length,
            fixed: stress.map(|s| walls && s == 0.0),
        }
    }

    pub fn any_active(&self) -> bool {
        self.active.iter().any(|&a| a)
    }

    /// Whether any element carries a stress (then the rock settles before t = 0).
    pub fn any_loaded(&self) -> bool {
        (0..4).any(|s| self.active[s] && !self.fixed[s])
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
    pub(crate) const SECTION_VERSION: u64 = 1;

    pub(crate) fn write_state(&self, w: &mut Writer) {
        for s in 0..4 {
            w.f64(self.displacement[s]);
            w.f64(self.velocity[s]);
            w.f64(self.force[s]);
        }
    }

    pub(crate) fn read_state(&mut self, r: &mut Reader) -> Result<()> {
        for s in 0..4 {
            self.displacement[s] = r.f64()?;
            self.velocity[s] = r.f64()?;
            self.force[s] = r.f64()?;
        }
        let motion = self.displacement.iter().chain(&self.velocity).chain(&self.force);
        if !motion.into_iter().all(|x| x.is_finite()) {
            return Err(corrupt("border element state not finite"));
        }
        Ok(())
    }
}

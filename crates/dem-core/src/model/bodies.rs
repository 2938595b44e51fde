//! The polygons as plain arrays (structure of arrays): kinematics, mass, shape.

use crate::geometry::polygon::{equal_area_radius, mass_properties};
use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::Vec2;

/// Every polygon of the rock. Index `i` addresses the same polygon in every array.
#[derive(Clone, Debug, Default)]
pub struct Bodies {
    /// Centroid positions (m).
    pub position: Vec<Vec2>,
    /// Rotation from the initial orientation (rad, not wrapped).
    pub angle: Vec<f64>,
    /// Centroid velocities (m/s), at the same time as the positions.
    pub velocity: Vec<Vec2>,
    /// Angular velocities (rad/s).
    pub angular_velocity: Vec<f64>,
    /// Force and torque of the current positions (kept between steps for the velocity Verlet).
    pub force: Vec<Vec2>,
    pub torque: Vec<f64>,
    /// Constant external load (N, N m) added every step (tests, user loads).
    pub external_force: Vec<Vec2>,
    pub external_torque: Vec<f64>,
    /// rho * area * h (kg).
    pub mass: Vec<f64>,
    /// rho * h * J about the centroid (kg m^2).
    pub inertia: Vec<f64>,
    /// Polygon area (m^2).
    pub area: Vec<f64>,
    /// Radius of the circle of equal area, the r_i of Eq. (5) (m).
    pub equal_radius: Vec<f64>,
    /// Largest centroid-to-vertex distance (m), for the neighbour search.
    pub bounding_radius: Vec<f64>,
    /// False for the polygon removed as the hole.
    pub active: Vec<bool>,
    /// Clamped polygons do not move.
    pub fixed: Vec<bool>,
    /// Start of each polygon's vertices in `local_vertices` (CSR; len = n + 1).
    pub vertex_start: Vec<usize>,
    /// Vertices relative to the centroid in the initial orientation.
    pub local_vertices: Vec<Vec2>,
    /// Current world vertices (derived from position/angle each step; scratch, not state).
    pub world_vertices: Vec<Vec2>,
}

impl Bodies {
    /// Polygons with the given counter-clockwise vertices, density and thickness.
    pub fn from_polygons(polygons: &[Vec<Vec2>], density: f64, thickness: f64) -> Bodies {
        let mut b = Bodies::default();
        b.vertex_start.push(0);
        for poly in polygons {
            let mp = mass_properties(poly);
            b.position.push(mp.centroid);
            b.angle.push(0.0);
            b.velocity.push(Vec2::ZERO);
            b.angular_velocity.push(0.0);
            b.force.push(Vec2::ZERO);
            b.torque.push(0.0);
            b.external_force.push(Vec2::ZERO);
            b.external_torque.push(0.0);
            b.mass.push(density * mp.area * thickness);
            b.inertia.push(density * thickness * mp.polar_moment);
            b.area.push(mp.area);
            b.equal_radius.push(equal_area_radius(mp.area));
            let mut r_max: f64 = 0.0;
            for &v in poly {
                let local = v - mp.centroid;
                r_max = r_max.max(local.norm());
                b.local_vertices.push(local);
                b.world_vertices.push(v);
            }
            b.bounding_radius.push(r_max);
            b.active.push(true);
            b.fixed.push(false);
            b.vertex_start.push(b.local_vertices.len());
        }
        b
    }

    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Current vertices of polygon `i` (valid after [`Bodies::update_world_vertices`]).
    #[inline]
    pub fn vertices(&self, i: usize) -> &[Vec2] {
        &self.world_vertices[self.vertex_start[i]..self.vertex_start[i + 1]]
    }

    /// Vertex `k` of polygon `i` in world coordinates.
    #[inline]
    pub fn vertex(&self, i: usize, k: usize) -> Vec2 {
        self.world_vertices[self.vertex_start[i] + k]
    }

    pub fn n_vertices(&self, i: usize) -> usize {
        self.vertex_start[i + 1] - self.vertex_start[i]
    }

    /// Recomputes the world vertices from positions and angles (in parallel over blocks of
    /// polygons: every vertex is written by exactly one task, the same values at any thread count).
    pub fn update_world_vertices(&mut self) {
        let Bodies { position, angle, vertex_start, local_vertices, world_vertices, .. } = self;
        let n = position.len();
        let geometry = WorldGeometry { position, angle, vertex_start, local_vertices };
        geometry.update(0, n, &mut world_vertices[..]);
    }

    /// Kinetic energy of the active polygons (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .filter(|&i| self.active[i])
            .map(|i| {
                0.5 * self.mass[i] * self.velocity[i].norm2()
                    + 0.5 * self.inertia[i] * self.angular_velocity[i] * self.angular_velocity[i]
            })
            .sum()
    }
}

/// Polygons per task of the parallel world-vertex update.
const VERTEX_UPDATE_CHUNK: usize = 256;

/// The read-only inputs of [`Bodies::update_world_vertices`].
struct WorldGeometry<'a> {
    position: &'a [Vec2],
    angle: &'a [f64],
    vertex_start: &'a [usize],
    local_vertices: &'a [Vec2],
}

impl WorldGeometry<'_> {
    /// World vertices of polygons `lo..hi` into `out` (= their slice of `world_vertices`).
    fn update(&self, lo: usize, hi: usize, out: &mut [Vec2]) {
        if hi - lo <= VERTEX_UPDATE_CHUNK {
            let base = self.vertex_start[lo];
            for i in lo..hi {
                let (s, c) = self.angle[i].sin_cos();
                let p = self.position[i];
                for k in self.vertex_start[i]..self.vertex_start[i + 1] {
                    out[k - base] = p + self.local_vertices[k].rotated_sc(s, c);
                }
            }
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let (left, right) = out.split_at_mut(self.vertex_start[mid] - self.vertex_start[lo]);
        rayon::join(|| self.update(lo, mid, left), || self.update(mid, hi, right));
    }
}

/// Checkpoint section of the polygons' dynamic state (the shapes are rebuilt from the
/// tessellation).
impl Bodies {
    pub(crate) const SECTION: &'static [u8; 8] = b"bodies\0\0";
    pub(crate) const SECTION_VERSION: u64 = 1;

    pub(crate) fn write_state(&self, w: &mut Writer) {
        w.vec2s(&self.position);
        w.f64s(&self.angle);
        w.vec2s(&self.velocity);
        w.f64s(&self.angular_velocity);
        w.vec2s(&self.force);
        w.f64s(&self.torque);
        w.vec2s(&self.external_force);
        w.f64s(&self.external_torque);
        w.bools(&self.active);
        w.bools(&self.fixed);
    }

    /// Reads what [`Bodies::write_state`] wrote, for as many polygons as these; positions must
    /// be finite and within ten diagonals of the domain `[x0, y0, x1, y1]`.
    pub(crate) fn read_state(&mut self, r: &mut Reader, domain: [f64; 4]) -> Result<()> {
        let n = self.len();
        self.position = r.exactly(n, "polygon positions", Reader::vec2s)?;
        self.angle = r.exactly(n, "polygon angles", Reader::f64s)?;
        self.velocity = r.exactly(n, "polygon velocities", Reader::vec2s)?;
        self.angular_velocity = r.exactly(n, "polygon angular velocities", Reader::f64s)?;
        self.force = r.exactly(n, "polygon forces", Reader::vec2s)?;
        self.torque = r.exactly(n, "polygon torques", Reader::f64s)?;
        self.external_force = r.exactly(n, "external forces", Reader::vec2s)?;
        self.external_torque = r.exactly(n, "external torques", Reader::f64s)?;
        self.active = r.exactly(n, "present flags", Reader::bools)?;
        self.fixed = r.exactly(n, "fixed flags", Reader::bools)?;
        let [x0, y0, x1, y1] = domain;
        let (centre, reach) = (Vec2::new(0.5 * (x0 + x1), 0.5 * (y0 + y1)), 10.0 * (x1 - x0).hypot(y1 - y0));
        let near = |p: &Vec2| p.is_finite() && (*p - centre).norm() <= reach;
        if !(self.position.iter().all(near)
            && self.velocity.iter().all(|v| v.is_finite())
            && self.angle.iter().chain(&self.angular_velocity).all(|x| x.is_finite()))
        {
            return Err(corrupt("polygon position or velocity not finite or far outside the domain"));
        }
        self.update_world_vertices();
        Ok(())
    }
}

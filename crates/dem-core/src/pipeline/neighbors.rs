//! Neighbour search with a skin (Verlet list over a uniform cell grid): O(N) to rebuild, and
//! rebuilt only when some polygon (or border element) has moved more than half the skin.

use rayon::prelude::*;

use crate::geometry::Vec2;
use crate::model::{Bodies, Borders, Topology};
use crate::physics::contact::characteristic_length;

/// Polygons per task of the parallel rebuild check.
const MIN_PARALLEL_CHECK: usize = 2048;

/// Candidate pairs (sorted) and the polygons near each border element.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    pub skin: f64,
    /// Which build of the list this is: unique over the process (0 = never built), so a force
    /// stage re-declares its items only when the pairs changed.
    pub generation: u64,
    /// Candidate pairs (i < j), sorted.
    pub pairs: Vec<(usize, usize)>,
    /// Reference chord length of each pair for the energy-conserving overlap law: the shared
    /// side of neighbours, `L_c` otherwise.
    pub pair_reference_length: Vec<f64>,
    /// `1/r_i + 1/r_j` of each pair (equal-area radii): the contact stiffness without two
    /// divisions per pair and step.
    pub pair_inverse_radius_sum: Vec<f64>,
    /// Polygons near each border element's inner face, ascending, with their reference chord
    /// length (their side on that domain edge, `L_c` otherwise).
    pub border_candidates: [Vec<(usize, f64)>; 4],
    reference_position: Vec<Vec2>,
    reference_angle: Vec<f64>,
    reference_border: [f64; 4],
}

impl NeighborList {
    pub fn new(skin: f64) -> Self {
        NeighborList { skin, ..Default::default() }
    }

    /// True when a polygon or border element moved more than half the skin since the rebuild.
    pub fn needs_rebuild(&self, bodies: &Bodies, borders: &Borders) -> bool {
        if self.reference_position.len() != bodies.len() {
            return true;
        }
        let half = 0.5 * self.skin;
        // In parallel (a yes/no answer: the same at any thread count).
        let moved_body = (0..bodies.len()).into_par_iter().with_min_len(MIN_PARALLEL_CHECK).any(|i| {
            bodies.active[i]
                && (bodies.position[i] - self.reference_position[i]).norm()
                    + (bodies.angle[i] - self.reference_angle[i]).abs() * bodies.bounding_radius[i]
                    > half
        });
        moved_body || (0..4).any(|s| (borders.displacement[s] - self.reference_border[s]).abs() > half)
    }

    /// Rebuilds the candidate pairs from the current positions.
    pub fn rebuild(&mut self, bodies: &Bodies, borders: &Borders, topology: &Topology) {
        let n = bodies.len();
        self.reference_position.clone_from(&bodies.position);
        self.reference_angle.clone_from(&bodies.angle);
        self.reference_border = borders.displacement;
        static BUILDS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        self.generation = BUILDS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.pairs.clear();
        let active: Vec<usize> = (0..n).filter(|&i| bodies.active[i]).collect();
        if !active.is_empty() {
            let r_max = active.iter().map(|&i| bodies.bounding_radius[i]).fold(0.0, f64::max);
            let cell = 2.0 * r_max + self.skin;
            let (mut lo, mut hi) = (bodies.position[active[0]], bodies.position[active[0]]);
            for &i in &active {
                let p = bodies.position[i];
                lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
                hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
            }
            let gx = ((hi.x - lo.x) / cell).floor() as usize + 1;
            let gy = ((hi.y - lo.y) / cell).floor() as usize + 1;
            let bin_of = |p: Vec2| {
                let ix = (((p.x - lo.x) / cell).floor() as usize).min(gx - 1);
                let iy = (((p.y - lo.y) / cell).floor() as usize).min(gy - 1);
                (ix, iy)
            };
            // Counting sort of the polygons into bins (CSR), in ascending polygon order.
            let mut bin_start = vec![0usize; gx * gy + 1];
            for &i in &active {
                let (ix, iy) = bin_of(bodies.position[i]);
                bin_start[iy * gx + ix + 1] += 1;
            }
            for b in 0..gx * gy {
                bin_start[b + 1] += bin_start[b];
            }
            let mut fill = bin_start.clone();
            let mut binned = vec![0usize; active.len()];
            for &i in &active {
                let (ix, iy) = bin_of(bodies.position[i]);
                binned[fill[iy * gx + ix]] = i;
                fill[iy * gx + ix] += 1;
            }
            for &i in &active {
                let (ix, iy) = bin_of(bodies.position[i]);
                for jy in iy.saturating_sub(1)..(iy + 2).min(gy) {
                    for jx in ix.saturating_sub(1)..(ix + 2).min(gx) {
                        let b = jy * gx + jx;
                        for &j in &binned[bin_start[b]..bin_start[b + 1]] {
                            if j <= i {
                                continue;
                            }
                            let reach = bodies.bounding_radius[i] + bodies.bounding_radius[j] + self.skin;
                            if (bodies.position[j] - bodies.position[i]).norm2() <= reach * reach {
                                self.pairs.push((i, j));
                            }
                        }
                    }
                }
            }
            self.pairs.sort_unstable();
        }
        self.pair_reference_length.clear();
        self.pair_inverse_radius_sum.clear();
        for &(i, j) in &self.pairs {
            let (ri, rj) = (bodies.equal_radius[i], bodies.equal_radius[j]);
            let lc = characteristic_length(ri, rj);
            self.pair_reference_length.push(topology.shared_side_length(bodies, i, j).unwrap_or(lc));
            self.pair_inverse_radius_sum.push(1.0 / ri + 1.0 / rj);
        }
        for s in 0..4 {
            self.border_candidates[s].clear();
            if !borders.active[s] {
                continue;
            }
            for &i in &active {
                if borders.distance_inside(s, bodies.position[i]) <= bodies.bounding_radius[i] + self.skin {
                    let lc = characteristic_length(bodies.equal_radius[i], f64::INFINITY);
                    let reference = topology.border_side_length(bodies, i, s).unwrap_or(lc);
                    self.border_candidates[s].push((i, reference));
                }
            }
        }
    }
}

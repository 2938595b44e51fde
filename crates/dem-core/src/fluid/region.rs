//! The fluid region (Sec. III): the hole left by the polygon removed at t = 0 plus every broken
//! crack connected to it, and the closed walk of its boundary over the wet sides.
//!
//! A side is wet when the fluid touches it. The hole's sides are wet from the start; a side whose
//! beam is broken becomes wet when one of its end vertices is an end of a wet side (repeated
//! until nothing changes). Intact beams stop the fluid. Boundary half-edges are the wet
//! half-edges of polygons still present; each has the rock on its left and the fluid on its
//! right, so the fluid loops run clockwise around the fluid and counter-clockwise around
//! fragments floating in it. The fluid area is the area the loops wind around as fluid, which
//! is minus the summed signed areas as long as no two faces cross (rock polygons overlapping
//! across a crack make them cross; see [`fluid_area`]).

use crate::codec::{corrupt, Reader, Writer};
use crate::error::Result;
use crate::geometry::Vec2;
use crate::model::{Beams, Bodies, Topology};

/// Which vertices of the wet sides make the measured outline of the fluid (docs/MODEL.md §9).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FluidOutline {
    /// Each wet side's start vertex, joined to the next side's start: the end is skipped.
    #[default]
    SideStarts,
    /// Both ends of every wet side (the end only where it is not the next side's start): the
    /// faces as they are, joined by the short jumps between neighbours' corners, so the area
    /// does not depend on the walk's orientation (mirror-symmetric).
    WholeSides,
}

/// Which sides are wet, and the walk of the region's boundary.
///
/// The loop structure (which half-edges follow which) depends only on the wet flags and on
/// which polygons are present, so it is rebuilt only when a side gets wet; a step in which
/// nothing broke costs time proportional to the boundary length (the geometry of the loops).
#[derive(Clone, Debug, Default)]
pub struct FluidRegion {
    /// Per half-edge (twins agree).
    pub wet: Vec<bool>,
    /// The polygon removed at t = 0.
    pub hole: Option<usize>,
    /// Fluid area at t = 0, A(0).
    pub initial_area: f64,
    /// Fluid touches the domain edge.
    pub breakthrough: bool,
    /// Boundary half-edges of each loop, in walk order (rebuilt when a side gets wet).
    pub loops: Vec<Vec<usize>>,
    /// Area and perimeter of the last walk.
    pub area: f64,
    pub perimeter: f64,
    /// Walks that did not come back to their start (broken topology; 0 in a valid model).
    pub open_loops: usize,
    /// The vertices that make the outline (set from the parameters).
    pub outline: FluidOutline,
    /// Per tessellation vertex: an end of a wet side.
    wet_vertex: Vec<bool>,
    /// Wet half-edges of present polygons, ascending.
    boundary: Vec<usize>,
}

impl FluidRegion {
    /// Removes polygon `hole` (the caller deactivates it) and wets its sides.
    pub fn start(topology: &Topology, bodies: &Bodies, hole: usize, outline: FluidOutline) -> FluidRegion {
        let mut region = FluidRegion {
            wet: vec![false; topology.owner.len()],
            hole: Some(hole),
            outline,
            wet_vertex: vec![false; topology.vertex_on_border.len()],
            ..FluidRegion::default()
        };
        for h in bodies.vertex_start[hole]..bodies.vertex_start[hole + 1] {
            region.wet_side(topology, bodies, h);
        }
        region.rebuild(topology, bodies);
        region
    }

    pub(crate) const SECTION: &'static [u8; 8] = b"fluidreg";
    pub(crate) const SECTION_VERSION: u64 = 1;

    /// Checkpoint section: the wet flags, the hole, A(0) and breakthrough (the loops are walked
    /// again on restore).
    pub(crate) fn write_checkpoint(&self, w: &mut Writer) {
        w.bools(&self.wet);
        w.u64(self.hole.map_or(u64::MAX, |h| h as u64));
        w.f64(self.initial_area);
        w.bool(self.breakthrough);
    }

    /// Reads what [`FluidRegion::write_checkpoint`] wrote, for these polygons. Before t = 0
    /// (settling, or no fluid) the region is empty: no hole, nothing wet; after it the hole is a
    /// polygon no longer present and every half-edge has a flag.
    pub(crate) fn read_checkpoint(r: &mut Reader, topology: &Topology, bodies: &Bodies, outline: FluidOutline) -> Result<FluidRegion> {
        let wet = r.bools()?;
        let hole = r.u64()?;
        let initial_area = r.f64()?;
        let breakthrough = r.bool()?;
        let n_half = topology.owner.len();
        let valid = if hole == u64::MAX {
            wet.iter().all(|&w| !w) && (wet.is_empty() || wet.len() == n_half)
        } else {
            wet.len() == n_half && hole < bodies.len() as u64 && !bodies.active[hole as usize]
        };
        if !valid || !initial_area.is_finite() {
            return Err(corrupt("fluid region does not match the polygons"));
        }
        if hole == u64::MAX {
            return Ok(FluidRegion { outline, ..FluidRegion::default() });
        }
        let mut region = FluidRegion {
            wet: vec![false; n_half],
            hole: Some(hole as usize),
            outline,
            wet_vertex: vec![false; topology.vertex_on_border.len()],
            ..FluidRegion::default()
        };
        for (h, &w) in wet.iter().enumerate() {
            if w {
                region.wet_side(topology, bodies, h);
            }
        }
        region.rebuild(topology, bodies);
        region.initial_area = initial_area;
        region.breakthrough = breakthrough;
        region.walk(topology, bodies);
        Ok(region)
    }

    fn wet_side(&mut self, topology: &Topology, bodies: &Bodies, h: usize) {
        self.wet[h] = true;
        if let Some(g) = topology.twin[h] {
            self.wet[g] = true;
        }
        for v in [topology.start_vertex[h], topology.end_vertex(bodies, h)] {
            self.wet_vertex[v] = true;
            if topology.vertex_on_border[v] {
                self.breakthrough = true;
            }
        }
    }

    /// Wets every broken side connected to the fluid; returns whether any side became wet.
    pub fn spread(&mut self, topology: &Topology, bodies: &Bodies, beams: &Beams) -> bool {
        let mut changed_any = false;
        loop {
            let mut changed = false;
            for h in 0..self.wet.len() {
                if self.wet[h] {
                    continue;
                }
                let Some(b) = topology.beam[h] else { continue };
                if beams.intact[b] {
                    continue;
                }
                if self.wet_vertex[topology.start_vertex[h]] || self.wet_vertex[topology.end_vertex(bodies, h)] {
                    self.wet_side(topology, bodies, h);
                    changed = true;
                }
            }
            if !changed {
                if changed_any {
                    self.rebuild(topology, bodies);
                }
                return changed_any;
            }
            changed_any = true;
        }
    }

    /// The boundary half-edge that follows `h` around the fluid: turn around the end vertex
    /// through intact sides until a wet one is found. A side with no neighbour (the domain
    /// edge, after breakthrough) is treated like a crack tip: the walk comes back along the
    /// other face of `h`.
    fn successor(&self, topology: &Topology, bodies: &Bodies, h: usize) -> Option<usize> {
        let mut candidate = topology.next(bodies, h);
        // A vertex is shared by few sides; the bound only guards against broken topology.
        for _ in 0..64 {
            if self.wet[candidate] {
                return Some(candidate);
            }
            candidate = match topology.twin[candidate] {
                Some(twin) => topology.next(bodies, twin),
                None => return topology.twin[h],
            };
        }
        None
    }

    /// Rebuilds the boundary list and the loop structure from the wet flags (O(sides)).
    fn rebuild(&mut self, topology: &Topology, bodies: &Bodies) {
        self.boundary = (0..self.wet.len()).filter(|&h| self.wet[h] && bodies.active[topology.owner[h]]).collect();
        self.loops.clear();
        self.open_loops = 0;
        let mut visited = vec![false; self.wet.len()];
        for &start in &self.boundary {
            if visited[start] {
                continue;
            }
            let mut walk = Vec::new();
            let mut h = start;
            let closed = loop {
                visited[h] = true;
                walk.push(h);
                match self.successor(topology, bodies, h) {
                    Some(next) if next == start => break true,
                    Some(next) if !visited[next] && bodies.active[topology.owner[next]] => h = next,
                    _ => break false,
                }
            };
            if !closed {
                self.open_loops += 1;
            }
            self.loops.push(walk);
        }
    }

    /// Measures the loops on the polygons' current vertices: updates `area` and `perimeter`.
    ///
    /// The area is that of the points the loops wind around as fluid (positive fluid winding
    /// number), not the plain sum of the shoelace areas: where rock polygons on two sides of
    /// a crack, or a fragment and the wall, overlap, the faces cross and the shoelace sum would
    /// count the overlap as negative fluid (docs/MODEL.md, Sec. 9).
    /// The column's breakdown criterion (docs/MODEL.md §9a): the fracture holds as much fluid as
    /// the hole (A >= 2 A0, i.e. V >= h A0), or the fluid has reached the domain's edge.
    pub fn broken_down(&self) -> bool {
        self.area >= 2.0 * self.initial_area || self.breakthrough
    }

    pub fn walk(&mut self, topology: &Topology, bodies: &Bodies) {
        let loops = self.loop_points(topology, bodies);
        self.perimeter = loops.iter().map(|l| closed_length(l)).sum();
        self.area = fluid_area(&loops);
    }

    /// The loops as point lists (current vertex positions).
    pub fn loop_points(&self, topology: &Topology, bodies: &Bodies) -> Vec<Vec<Vec2>> {
        self.loops
            .iter()
            .map(|walk| match self.outline {
                FluidOutline::SideStarts => walk.iter().map(|&h| half_edge_start(topology, bodies, h)).collect(),
                FluidOutline::WholeSides => {
                    let mut points = Vec::with_capacity(2 * walk.len());
                    let Some(&first) = walk.first() else { return points };
                    let first_start = half_edge_start(topology, bodies, first);
                    let mut start = first_start;
                    for (k, &h) in walk.iter().enumerate() {
                        // Each start is taken once: it is this side's and the previous side's next.
                        let next_start = walk.get(k + 1).map_or(first_start, |&n| half_edge_start(topology, bodies, n));
                        let end = half_edge_end(topology, bodies, h);
                        points.push(start);
                        // A shared corner (the same polygon's next side) is one point, not two.
                        if end != next_start {
                            points.push(end);
                        }
                        start = next_start;
                    }
                    points
                }
            })
            .collect()
    }

    /// Wet half-edges of present polygons (where the pressure acts), ascending.
    pub fn boundary_half_edges<'a>(&'a self, topology: &'a Topology, bodies: &'a Bodies) -> impl Iterator<Item = usize> + 'a {
        let _ = (topology, bodies);
        self.boundary.iter().copied()
    }
}

/// Area of the points around which `loops` wind as fluid: the fluid lies on the right of each
/// loop segment, so it is where the ordinary (counter-clockwise positive) winding number is
/// negative. Exact for any set of closed polylines, crossing or not: vertical slabs between
/// consecutive segment end and crossing abscissae, in each of which the segments keep their
/// vertical order, so the area between neighbours is the slab width times their gap at mid-slab.
pub fn fluid_area(loops: &[Vec<Vec2>]) -> f64 {
    // Non-vertical segments as (x_left, y_left, x_right, y_right, winding change upward).
    let mut segs: Vec<[f64; 5]> = Vec::new();
    for l in loops {
        let n = l.len();
        for k in 0..n {
            let (a, b) = (l[k], l[(k + 1) % n]);
            if a.x < b.x {
                segs.push([a.x, a.y, b.x, b.y, 1.0]);
            } else if a.x > b.x {
                segs.push([b.x, b.y, a.x, a.y, -1.0]);
            }
        }
    }
    if segs.is_empty() {
        return 0.0;
    }
    segs.sort_by(|s, t| s[0].total_cmp(&t[0]));
    let mut xs: Vec<f64> = segs.iter().flat_map(|s| [s[0], s[2]]).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let y_at = |s: &[f64; 5], x: f64| s[1] + (s[3] - s[1]) * ((x - s[0]) / (s[2] - s[0]));
    let mut active: Vec<usize> = Vec::new();
    let mut next = 0;
    let mut area = 0.0;
    let mut order: Vec<(f64, f64, usize)> = Vec::new();
    let mut at_mid: Vec<(f64, f64)> = Vec::new();
    let mut cuts: Vec<f64> = Vec::new();
    for w in xs.windows(2) {
        let (x0, x1) = (w[0], w[1]);
        while next < segs.len() && segs[next][0] <= x0 {
            active.push(next);
            next += 1;
        }
        active.retain(|&i| segs[i][2] > x0);
        if active.len() < 2 {
            continue;
        }
        // Order at the left edge; crossings inside the slab (the order at the right edge
        // differs) split it further. Without crossings (the usual case) this costs a sort.
        order.clear();
        order.extend(active.iter().map(|&i| (y_at(&segs[i], x0), y_at(&segs[i], x1), i)));
        order.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
        if order.windows(2).all(|w| w[1].1 >= w[0].1) {
            // No crossing: the left order holds across the slab.
            let mid = 0.5 * (x0 + x1);
            let mut winding = 0.0;
            for k in 0..order.len() - 1 {
                winding += segs[order[k].2][4];
                if winding < -0.5 {
                    area += (x1 - x0) * (y_at(&segs[order[k + 1].2], mid) - y_at(&segs[order[k].2], mid));
                }
            }
            continue;
        }
        cuts.clear();
        cuts.push(x0);
        {
            for (p, u) in order.iter().enumerate() {
                for v in &order[p + 1..] {
                    let (d0, d1) = (u.0 - v.0, u.1 - v.1);
                    if d0 * d1 < 0.0 {
                        let x = x0 + (x1 - x0) * (d0 / (d0 - d1));
                        if x > x0 && x < x1 {
                            cuts.push(x);
                        }
                    }
                }
            }
            cuts.sort_by(f64::total_cmp);
        }
        cuts.push(x1);
        for c in cuts.windows(2) {
            let (a, b) = (c[0], c[1]);
            if b <= a {
                continue;
            }
            let mid = 0.5 * (a + b);
            at_mid.clear();
            at_mid.extend(active.iter().map(|&i| (y_at(&segs[i], mid), segs[i][4])));
            at_mid.sort_by(|p, q| p.0.total_cmp(&q.0));
            let mut winding = 0.0;
            for k in 0..at_mid.len() - 1 {
                winding += at_mid[k].1;
                if winding < -0.5 {
                    area += (b - a) * (at_mid[k + 1].0 - at_mid[k].0);
                }
            }
        }
    }
    area
}

/// Current position of the start vertex of half-edge `h`.
#[inline]
pub fn half_edge_start(topology: &Topology, bodies: &Bodies, h: usize) -> Vec2 {
    let _ = topology;
    bodies.world_vertices[h]
}

/// Current position of the end vertex of half-edge `h`.
#[inline]
pub fn half_edge_end(topology: &Topology, bodies: &Bodies, h: usize) -> Vec2 {
    bodies.world_vertices[topology.next(bodies, h)]
}

fn closed_length(points: &[Vec2]) -> f64 {
    let n = points.len();
    (0..n).map(|k| (points[(k + 1) % n] - points[k]).norm()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rect(x0: f64, y0: f64, x1: f64, y1: f64, fluid_inside: bool) -> Vec<Vec2> {
        let ccw = vec![Vec2::new(x0, y0), Vec2::new(x1, y0), Vec2::new(x1, y1), Vec2::new(x0, y1)];
        if fluid_inside {
            ccw.into_iter().rev().collect() // clockwise around the fluid
        } else {
            ccw // counter-clockwise around a fragment
        }
    }

    #[test]
    fn simple_loops_give_the_shoelace_area() {
        assert!((fluid_area(&[rect(0.0, 0.0, 10.0, 10.0, true)]) - 100.0).abs() < 1e-12);
        let with_fragment = [rect(0.0, 0.0, 10.0, 10.0, true), rect(2.0, 3.0, 5.0, 4.0, false)];
        assert!((fluid_area(&with_fragment) - 97.0).abs() < 1e-12);
        // A rock polygon on its own (no fluid around it) holds no fluid.
        assert_eq!(fluid_area(&[rect(0.0, 0.0, 1.0, 1.0, false)]), 0.0);
        // A zero-width crack (out and back along the same segment) holds none either.
        let crack = vec![Vec2::new(0.0, 0.0), Vec2::new(3.0, 1.0)];
        assert_eq!(fluid_area(&[crack]), 0.0);
    }

    #[test]
    fn overlaps_count_once_not_as_negative_fluid() {
        // Fragment pushed half into the wall: only its part inside the fluid displaces fluid.
        let pushed = [rect(0.0, 0.0, 10.0, 10.0, true), rect(8.0, 4.0, 12.0, 6.0, false)];
        assert!((fluid_area(&pushed) - 96.0).abs() < 1e-12, "{}", fluid_area(&pushed));
        // Two fragments overlapping each other: the union (9 + 9 - 1) displaces fluid.
        let two = [rect(0.0, 0.0, 10.0, 10.0, true), rect(2.0, 2.0, 5.0, 5.0, false), rect(4.0, 4.0, 7.0, 7.0, false)];
        assert!((fluid_area(&two) - 83.0).abs() < 1e-12, "{}", fluid_area(&two));
        // A crack whose two faces cross (the rock on both sides overlaps): a bow-tie with one
        // lobe of fluid (clockwise, area 1) and one of overlap (area 1) holds 1, not 0.
        let bow = vec![Vec2::new(0.0, 0.0), Vec2::new(2.0, 2.0), Vec2::new(2.0, 0.0), Vec2::new(0.0, 2.0)];
        let lobes = fluid_area(&[bow.clone()]) + fluid_area(&[bow.into_iter().rev().collect()]);
        assert!((lobes - 2.0).abs() < 1e-12, "{lobes}");
    }
}

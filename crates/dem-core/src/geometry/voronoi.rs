//! Voronoi tessellation of a jittered square lattice, clipped to the domain rectangle,
//! and the adjacency (shared sides) that the beams and the fluid walk are built on.
//!
//! Guarantees (the rest of the core relies on them):
//! - `tessellate(nx, ny, cell, jitter, seed)`: domain = [0, nx*cell] x [0, ny*cell]; the site of
//!   lattice cell (ix, iy) is `(ix + 0.5 + jitter*(u - 0.5)) * cell`, same for y, with u drawn from
//!   `SplitMix64::new(seed)` in the order ix fastest, x before y. Site index = iy*nx + ix.
//! - every cell counter-clockwise, convex, clipped to the domain; areas sum to the domain area;
//! - a vertex shared by several cells has ONE id in `vertices` and bitwise the same coordinates
//!   in every cell that uses it (shared sides match exactly, so the rock starts stress-free);
//! - `edge_labels[c][k]` labels the side from vertex k to k+1 of cell c.

use std::collections::HashMap;

use super::clip::MAX_VERTICES;
use super::rng::SplitMix64;
use super::{polygon, Vec2};
use crate::error::{DemError, Result};
use crate::model::spec::{SCALE_MAX, SCALE_MIN};

/// The four sides of the domain rectangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Left = 0,
    Right = 1,
    Bottom = 2,
    Top = 3,
}

/// What lies across one side of a cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum SideLabel {
    /// Shared with this other cell.
    Cell(usize),
    /// On this side of the domain rectangle.
    Border(Side),
    /// Neither shared nor on the domain edge (user geometry with gaps).
    Free,
}

/// A tessellation: cells with shared vertex ids and labelled sides.
#[derive(Clone, Debug)]
pub struct Tessellation {
    /// Domain rectangle `[x0, y0, x1, y1]`.
    pub domain: [f64; 4],
    /// Voronoi sites (for user polygons: their centroids).
    pub sites: Vec<Vec2>,
    /// Distinct vertices of the tessellation.
    pub vertices: Vec<Vec2>,
    /// For each cell, its vertex ids into `vertices`, counter-clockwise.
    pub cell_vertices: Vec<Vec<usize>>,
    /// For each cell, the label of each side (side k joins vertex k and k+1).
    pub edge_labels: Vec<Vec<SideLabel>>,
}

impl Tessellation {
    pub fn n_cells(&self) -> usize {
        self.cell_vertices.len()
    }
    /// Vertex coordinates of cell `c`, counter-clockwise.
    pub fn cell_polygon(&self, c: usize) -> Vec<Vec2> {
        self.cell_vertices[c].iter().map(|&v| self.vertices[v]).collect()
    }
}

/// Relative distance (in cells) below which two Voronoi vertices are one vertex: a side that
/// short only appears through (near-)cocircular sites and is collapsed.
const MERGE_REL_TOL: f64 = 1e-9;

/// A small multiplicative hasher (FxHash): the maps here are keyed by integers we made, lookups
/// only (never iterated), so neither DoS resistance nor iteration order matter.
#[derive(Default, Clone, Copy)]
struct Fx(u64);

impl std::hash::Hasher for Fx {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
    }
    fn write_usize(&mut self, x: usize) {
        self.write_u64(x as u64);
    }
}

type FxMap<K, V> = HashMap<K, V, std::hash::BuildHasherDefault<Fx>>;

/// Voronoi cells of a jittered `nx x ny` lattice of square cells of side `cell`.
///
/// Each cell is the domain rectangle clipped by the bisector half-planes of the sites in the
/// lattice cells within +-2 (widened until every site closer than twice the largest
/// site-to-vertex distance has been used). A vertex is named by the sorted triple of generators
/// (sites or domain sides) of the two sides meeting at it and its coordinates are computed once
/// from that triple; vertices closer than 1e-9 `cell` are then merged (4-fold vertices of the
/// plain lattice, near-cocircular sites) and the collapsed sides dropped from both cells.
pub fn tessellate(nx: usize, ny: usize, cell: f64, jitter: f64, seed: u64) -> Result<Tessellation> {
    if nx < 1 {
        return Err(DemError::param("nx", format!("must be >= 1, got {nx}")));
    }
    if ny < 1 {
        return Err(DemError::param("ny", format!("must be >= 1, got {ny}")));
    }
    if nx.checked_mul(ny).is_none_or(|n| n > (u32::MAX as usize) / 2) {
        return Err(DemError::param("nx", format!("nx*ny too large ({nx} x {ny})")));
    }
    if !(cell.is_finite() && cell > 0.0) {
        return Err(DemError::param("cell", format!("must be finite and > 0, got {cell}")));
    }
    // The same plausibility range as the other scales (model::spec::SCALE).
    if !(SCALE_MIN..=SCALE_MAX).contains(&cell) {
        return Err(DemError::param("cell", format!("must be within {SCALE_MIN:e} and {SCALE_MAX:e} m, got {cell:e}")));
    }
    if !(0.0..=1.0).contains(&jitter) {
        return Err(DemError::param("jitter", format!("must be in [0, 1], got {jitter}")));
    }
    let (x1, y1) = (nx as f64 * cell, ny as f64 * cell);
    if !(x1 <= SCALE_MAX && y1 <= SCALE_MAX) {
        return Err(DemError::param("cell", format!("domain {nx} x {ny} x {cell:e} m is wider than {SCALE_MAX:e} m")));
    }
    let domain = [0.0, 0.0, x1, y1];
    let n = nx * ny;

    let mut rng = SplitMix64::new(seed);
    let mut sites = Vec::with_capacity(n);
    for iy in 0..ny {
        for ix in 0..nx {
            let ux = rng.next_f64();
            let uy = rng.next_f64();
            sites.push(Vec2::new(
                (ix as f64 + 0.5 + jitter * (ux - 0.5)) * cell,
                (iy as f64 + 0.5 + jitter * (uy - 0.5)) * cell,
            ));
        }
    }

    // Generators: sites 0..n, then the domain sides n + Side as usize.
    let side_gen = |s: Side| n + s as usize;
    let mut cand_key: FxMap<[usize; 3], usize> = FxMap::default();
    cand_key.reserve(2 * n + 8);
    let mut cand_pos: Vec<Vec2> = Vec::with_capacity(2 * n + 8);
    let mut cells_raw: Vec<Vec<(usize, usize)>> = Vec::with_capacity(n); // (candidate, label)
    let mut poly: Vec<(Vec2, usize)> = Vec::with_capacity(32);
    let mut tmp: Vec<(Vec2, usize)> = Vec::with_capacity(32);
    let mut nbrs: Vec<(f64, usize)> = Vec::with_capacity(64);
    let max_r = nx.max(ny);
    let mut offsets = lattice_offsets(2);
    for iy in 0..ny {
        for ix in 0..nx {
            let i = iy * nx + ix;
            let si = sites[i];
            let mut r = 2usize;
            loop {
                // start from the domain rectangle, local to the site
                poly.clear();
                let (a0, a1) = (Vec2::new(domain[0], domain[1]) - si, Vec2::new(x1, y1) - si);
                poly.push((Vec2::new(a0.x, a0.y), side_gen(Side::Bottom)));
                poly.push((Vec2::new(a1.x, a0.y), side_gen(Side::Right)));
                poly.push((Vec2::new(a1.x, a1.y), side_gen(Side::Top)));
                poly.push((Vec2::new(a0.x, a1.y), side_gen(Side::Left)));
                nbrs.clear();
                // lattice offsets nearest first (the bisectors that cut most come first)
                if offsets.len() != (2 * r + 1) * (2 * r + 1) - 1 {
                    offsets = lattice_offsets(r);
                }
                for &(dx, dy) in &offsets {
                    let (jx, jy) = (ix as isize + dx, iy as isize + dy);
                    if jx < 0 || jy < 0 || jx >= nx as isize || jy >= ny as isize {
                        continue;
                    }
                    let j = jy as usize * nx + jx as usize;
                    nbrs.push(((sites[j] - si).norm2(), j));
                }
                let mut rmax2 = poly.iter().map(|p| p.0.norm2()).fold(0.0, f64::max);
                for &(d2, j) in &nbrs {
                    // the bisector lies at distance |w|/2: it cannot cut a cell within rmax
                    if 0.25 * d2 > rmax2 * (1.0 + 1e-9) {
                        continue;
                    }
                    let w = sites[j] - si;
                    if clip_bisector(&poly, &mut tmp, w, j) {
                        std::mem::swap(&mut poly, &mut tmp);
                        if poly.len() < 3 {
                            return Err(DemError::Geometry(format!(
                                "Voronoi cell {i} degenerated (sites {i} and {j} coincide?)"
                            )));
                        }
                        rmax2 = poly.iter().map(|p| p.0.norm2()).fold(0.0, f64::max);
                    }
                }
                // security radius: sites outside the window are at least r*cell away
                let safe = 2.0 * rmax2.sqrt() * (1.0 + 1e-9) <= r as f64 * cell;
                if safe || r >= max_r {
                    break;
                }
                r += 1;
            }
            let m = poly.len();
            let mut raw = Vec::with_capacity(m);
            for k in 0..m {
                let lab_in = poly[(k + m - 1) % m].1;
                let lab_out = poly[k].1;
                let mut key = [i, lab_in, lab_out];
                if lab_in == lab_out {
                    // degenerate (a side cut into two pieces by rounding): keep it unique; the
                    // proximity merge below takes care of it
                    key = [i, lab_in, usize::MAX - k];
                }
                key.sort_unstable();
                let clipped = si + poly[k].0;
                let cid = *cand_key.entry(key).or_insert_with(|| {
                    let p = match canonical_vertex(&key, &sites, n, &domain) {
                        Some(q) if (q - clipped).norm() <= 1e-6 * cell => q,
                        _ => clipped,
                    };
                    cand_pos.push(p);
                    cand_pos.len() - 1
                });
                raw.push((cid, lab_out));
            }
            cells_raw.push(raw);
        }
    }

    // Merge candidates closer than the tolerance (deterministic: union by smallest id).
    let tol = MERGE_REL_TOL * cell;
    let rep = merge_close(&cand_pos, tol);
    let mut final_id = vec![usize::MAX; cand_pos.len()];
    let mut vertices = Vec::with_capacity(cand_pos.len());
    for c in 0..cand_pos.len() {
        let r = rep[c];
        if final_id[r] == usize::MAX {
            final_id[r] = vertices.len();
            vertices.push(cand_pos[r]);
        }
        final_id[c] = final_id[r];
    }

    let mut cell_vertices = Vec::with_capacity(n);
    let mut clip_labels = Vec::with_capacity(n);
    for (i, raw) in cells_raw.iter().enumerate() {
        let mut ids: Vec<(usize, usize)> = raw.iter().map(|&(c, l)| (final_id[c], l)).collect();
        collapse_repeats(&mut ids);
        if ids.len() < 3 {
            return Err(DemError::Geometry(format!("Voronoi cell {i} collapsed after merging")));
        }
        cell_vertices.push(ids.iter().map(|p| p.0).collect::<Vec<_>>());
        clip_labels.push(ids.iter().map(|p| p.1).collect::<Vec<_>>());
    }

    // Labels from the shared vertex ids, checked against what the clipping said.
    let twins = directed_edges(&cell_vertices)?;
    let mut edge_labels = Vec::with_capacity(n);
    for (c, vs) in cell_vertices.iter().enumerate() {
        let m = vs.len();
        let mut labs = Vec::with_capacity(m);
        for k in 0..m {
            let (u, v) = (vs[k], vs[(k + 1) % m]);
            let clip = clip_labels[c][k];
            let lab = match twins.get(&(v, u)) {
                Some(&(d, _)) => {
                    if clip != d {
                        return Err(DemError::Geometry(format!(
                            "Voronoi cells {c} and {d}: inconsistent shared side (clip said {clip})"
                        )));
                    }
                    SideLabel::Cell(d)
                }
                None => {
                    if clip < n {
                        return Err(DemError::Geometry(format!(
                            "Voronoi cell {c}: side towards cell {clip} has no twin"
                        )));
                    }
                    SideLabel::Border(SIDES[clip - n])
                }
            };
            labs.push(lab);
        }
        edge_labels.push(labs);
    }
    Ok(Tessellation { domain, sites, vertices, cell_vertices, edge_labels })
}

/// Lattice offsets within +-r except (0, 0), ordered by distance (ties: dy, then dx).
fn lattice_offsets(r: usize) -> Vec<(isize, isize)> {
    let r = r as isize;
    let mut v: Vec<(isize, isize)> =
        (-r..=r).flat_map(|dy| (-r..=r).map(move |dx| (dx, dy))).filter(|&o| o != (0, 0)).collect();
    v.sort_by_key(|&(dx, dy)| (dx * dx + dy * dy, dy, dx));
    v
}

const SIDES: [Side; 4] = [Side::Left, Side::Right, Side::Bottom, Side::Top];

/// Clip `poly` (site at the origin) by the half-plane closer to the origin than to `w`; the new
/// side gets label `j`. Same rules as the overlap clip: no epsilon, a vertex exactly on the
/// bisector is kept once. Returns false (and leaves `out` alone) when nothing is cut.
fn clip_bisector(poly: &[(Vec2, usize)], out: &mut Vec<(Vec2, usize)>, w: Vec2, j: usize) -> bool {
    let m = 0.5 * w;
    let mut s = [0.0f64; 64];
    let n = poly.len();
    if n > s.len() {
        return false;
    }
    let mut any_out = false;
    for (k, p) in poly.iter().enumerate() {
        s[k] = -(p.0 - m).dot(w);
        any_out |= s[k] < 0.0;
    }
    if !any_out {
        return false;
    }
    out.clear();
    for i in 0..n {
        let jn = if i + 1 == n { 0 } else { i + 1 };
        let (sp, sq) = (s[i], s[jn]);
        let (p, lab) = poly[i];
        let q = poly[jn].0;
        let cross = || {
            let t = (sp / (sp - sq)).clamp(0.0, 1.0);
            p + t * (q - p)
        };
        if sp >= 0.0 {
            if sq >= 0.0 {
                out.push((p, lab));
            } else if sp > 0.0 {
                out.push((p, lab));
                out.push((cross(), j));
            } else {
                out.push((p, j));
            }
        } else if sq > 0.0 {
            out.push((cross(), lab));
        }
    }
    true
}

/// Coordinates of the vertex generated by a sorted triple: circumcentre of three sites,
/// bisector of two sites on a domain line, or a domain corner.
fn canonical_vertex(key: &[usize; 3], sites: &[Vec2], n: usize, domain: &[f64; 4]) -> Option<Vec2> {
    let n_sites = key.iter().filter(|&&g| g < n).count();
    match n_sites {
        3 => {
            let p = sites[key[0]];
            let b = sites[key[1]] - p;
            let c = sites[key[2]] - p;
            let d = 2.0 * b.cross(c);
            if d == 0.0 {
                return None;
            }
            let (b2, c2) = (b.norm2(), c.norm2());
            let u = Vec2::new((c.y * b2 - b.y * c2) / d, (b.x * c2 - c.x * b2) / d);
            let q = p + u;
            q.is_finite().then_some(q)
        }
        2 => {
            let (p, q) = (sites[key[0]], sites[key[1]]);
            let side = SIDES.get(key[2].checked_sub(n)?)?;
            let m = 0.5 * (p + q);
            let w = q - p;
            // bisector: (x - m) . w = 0
            let v = match side {
                Side::Left | Side::Right => {
                    let x = if *side == Side::Left { domain[0] } else { domain[2] };
                    Vec2::new(x, m.y - (x - m.x) * w.x / w.y)
                }
                Side::Bottom | Side::Top => {
                    let y = if *side == Side::Bottom { domain[1] } else { domain[3] };
                    Vec2::new(m.x - (y - m.y) * w.y / w.x, y)
                }
            };
            v.is_finite().then_some(v)
        }
        1 => {
            let s1 = SIDES.get(key[1].checked_sub(n)?)?;
            let s2 = SIDES.get(key[2].checked_sub(n)?)?;
            let x = match (s1, s2) {
                (Side::Left, _) | (_, Side::Left) => domain[0],
                (Side::Right, _) | (_, Side::Right) => domain[2],
                _ => return None,
            };
            let y = match (s1, s2) {
                (Side::Bottom, _) | (_, Side::Bottom) => domain[1],
                (Side::Top, _) | (_, Side::Top) => domain[3],
                _ => return None,
            };
            Some(Vec2::new(x, y))
        }
        _ => None,
    }
}

/// For each point, the smallest index of the group of points chained by distances <= `tol`
/// (exact equality when `tol` is 0). Deterministic; O(n) with a bucket grid.
fn merge_close(pts: &[Vec2], tol: f64) -> Vec<usize> {
    fn find(parent: &mut [usize], mut x: usize) -> usize {
        while parent[x] != x {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        x
    }
    let mut parent: Vec<usize> = (0..pts.len()).collect();
    if tol > 0.0 {
        // sweep in x: only pairs whose x differ by at most tol are compared
        let mut order: Vec<usize> = (0..pts.len()).collect();
        order.sort_unstable_by(|&a, &b| pts[a].x.total_cmp(&pts[b].x).then(a.cmp(&b)));
        for (k, &i) in order.iter().enumerate() {
            for &j in &order[k + 1..] {
                if pts[j].x - pts[i].x > tol {
                    break;
                }
                if (pts[j] - pts[i]).norm() <= tol {
                    let (ri, rj) = (find(&mut parent, i), find(&mut parent, j));
                    let (lo, hi) = (ri.min(rj), ri.max(rj));
                    parent[hi] = lo;
                }
            }
        }
    } else {
        let mut seen: FxMap<(u64, u64), usize> = FxMap::default();
        for (i, &p) in pts.iter().enumerate() {
            // + 0.0 maps -0.0 to 0.0
            let k = ((p.x + 0.0).to_bits(), (p.y + 0.0).to_bits());
            match seen.get(&k) {
                Some(&j) => parent[i] = j,
                None => {
                    seen.insert(k, i);
                }
            }
        }
    }
    (0..pts.len()).map(|i| find(&mut parent, i)).collect()
}

/// Drop consecutive repeated vertex ids (sides collapsed by merging), cyclically.
fn collapse_repeats<L: Copy>(ids: &mut Vec<(usize, L)>) {
    loop {
        let m = ids.len();
        if m < 2 {
            return;
        }
        match (0..m).find(|&k| ids[k].0 == ids[(k + 1) % m].0) {
            // side k -> k+1 collapsed: the vertex survives as k+1 with its own outgoing side
            Some(k) => {
                ids.remove(k);
            }
            None => return,
        }
    }
}

/// Map from directed side (u, v) to (cell, k); error when two cells run the same side the
/// same way (overlapping cells).
fn directed_edges(cells: &[Vec<usize>]) -> Result<FxMap<(usize, usize), (usize, usize)>> {
    let mut map = FxMap::default();
    map.reserve(cells.iter().map(|c| c.len()).sum());
    for (c, vs) in cells.iter().enumerate() {
        let m = vs.len();
        for k in 0..m {
            if let Some((d, _)) = map.insert((vs[k], vs[(k + 1) % m]), (c, k)) {
                return Err(DemError::Geometry(format!(
                    "polygons {d} and {c} run the same side in the same direction (overlap?)"
                )));
            }
        }
    }
    Ok(map)
}

/// A tessellation from arbitrary convex counter-clockwise polygons. Vertices closer than
/// `tolerance` are merged; two cells sharing two consecutive merged vertices share a side;
/// sides on the bounding box of all polygons are `Border`, other unshared sides `Free`.
pub fn from_polygons(polygons: &[Vec<Vec2>], tolerance: f64) -> Result<Tessellation> {
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        return Err(DemError::param("tolerance", format!("must be finite and >= 0, got {tolerance}")));
    }
    if polygons.is_empty() {
        return Err(DemError::param("polygons", "need at least one polygon"));
    }
    let mut pts = Vec::new();
    for (i, p) in polygons.iter().enumerate() {
        if !(3..=MAX_VERTICES).contains(&p.len()) {
            return Err(DemError::Geometry(format!(
                "polygon {i}: needs 3..={MAX_VERTICES} vertices, has {}",
                p.len()
            )));
        }
        if !p.iter().all(|v| v.is_finite()) {
            return Err(DemError::Geometry(format!("polygon {i}: non-finite vertex")));
        }
        if !polygon::is_convex_ccw(p) {
            return Err(DemError::Geometry(format!("polygon {i}: not convex counter-clockwise")));
        }
        pts.extend_from_slice(p);
    }
    let rep = merge_close(&pts, tolerance);
    let mut final_id = vec![usize::MAX; pts.len()];
    let mut vertices = Vec::new();
    for c in 0..pts.len() {
        let r = rep[c];
        if final_id[r] == usize::MAX {
            final_id[r] = vertices.len();
            vertices.push(pts[r]);
        }
        final_id[c] = final_id[r];
    }
    let mut cell_vertices = Vec::with_capacity(polygons.len());
    let mut sites = Vec::with_capacity(polygons.len());
    let mut base = 0;
    for (i, p) in polygons.iter().enumerate() {
        let mut ids: Vec<(usize, ())> = (0..p.len()).map(|k| (final_id[base + k], ())).collect();
        base += p.len();
        collapse_repeats(&mut ids);
        let ids: Vec<usize> = ids.into_iter().map(|x| x.0).collect();
        if ids.len() < 3 {
            return Err(DemError::Geometry(format!(
                "polygon {i}: fewer than 3 vertices left after merging within {tolerance}"
            )));
        }
        let merged: Vec<Vec2> = ids.iter().map(|&v| vertices[v]).collect();
        if polygon::signed_area(&merged) <= 0.0 {
            return Err(DemError::Geometry(format!("polygon {i}: degenerate after merging")));
        }
        sites.push(polygon::mass_properties(&merged).centroid);
        cell_vertices.push(ids);
    }
    let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    for v in &vertices {
        x0 = x0.min(v.x);
        y0 = y0.min(v.y);
        x1 = x1.max(v.x);
        y1 = y1.max(v.y);
    }
    let twins = directed_edges(&cell_vertices)?;
    let on = |a: f64, b: f64, line: f64| (a - line).abs() <= tolerance && (b - line).abs() <= tolerance;
    let edge_labels = cell_vertices
        .iter()
        .map(|vs| {
            let m = vs.len();
            (0..m)
                .map(|k| {
                    let (u, v) = (vs[k], vs[(k + 1) % m]);
                    if let Some(&(d, _)) = twins.get(&(v, u)) {
                        return SideLabel::Cell(d);
                    }
                    let (p, q) = (vertices[u], vertices[v]);
                    if on(p.x, q.x, x0) {
                        SideLabel::Border(Side::Left)
                    } else if on(p.x, q.x, x1) {
                        SideLabel::Border(Side::Right)
                    } else if on(p.y, q.y, y0) {
                        SideLabel::Border(Side::Bottom)
                    } else if on(p.y, q.y, y1) {
                        SideLabel::Border(Side::Top)
                    } else {
                        SideLabel::Free
                    }
                })
                .collect()
        })
        .collect();
    Ok(Tessellation { domain: [x0, y0, x1, y1], sites, vertices, cell_vertices, edge_labels })
}

mod section;
#[cfg(test)]
mod tests;

//! The clip as it was before the cost work (zero-filled buffers, no early-out, passes in the
//! order of b's sides), kept to check the optimised [`super::overlap`] against it.
#![allow(dead_code)]
use super::{bbox, ChordRule, Overlap, MAX_VERTICES};
use crate::geometry::Vec2;

/// Capacity of the clip buffers: a convex clip has at most `n_a + n_b` vertices.
const CAP: usize = 2 * MAX_VERTICES + 4;

/// A polygon under clipping: vertices (local coordinates) and, for edge k -> k+1, whether it
/// lies on the boundary of `b` (true) or of `a` (false).
struct Buf {
    p: [Vec2; CAP],
    on_b: [bool; CAP],
    n: usize,
}

impl Buf {
    #[inline]
    fn new() -> Self {
        Buf { p: [Vec2::ZERO; CAP], on_b: [false; CAP], n: 0 }
    }
    #[inline]
    fn push(&mut self, p: Vec2, on_b: bool) {
        // A convex clip never exceeds CAP; the guard only keeps broken input from panicking.
        if self.n < CAP {
            self.p[self.n] = p;
            self.on_b[self.n] = on_b;
            self.n += 1;
        }
    }
}

/// Point where segment p -> q crosses the line, from the signed distances `sp`, `sq` of
/// opposite signs. Interpolated from the endpoint nearer to the line.
#[inline]
fn crossing(p: Vec2, q: Vec2, sp: f64, sq: f64) -> Vec2 {
    let t = (sp / (sp - sq)).clamp(0.0, 1.0);
    if t <= 0.5 {
        p + t * (q - p)
    } else {
        let u = (sq / (sq - sp)).clamp(0.0, 1.0);
        q + u * (p - q)
    }
}

/// Clip `cur` (in local coordinates) by the left half-plane of the line p0 -> p0 + e into `out`.
/// Returns false when nothing was cut (then `out` is untouched and `cur` stays valid).
#[inline]
fn clip_half_plane(cur: &Buf, out: &mut Buf, s: &mut [f64; CAP], p0: Vec2, e: Vec2) -> bool {
    let n = cur.n;
    let mut any_out = false;
    for (si, &p) in s.iter_mut().zip(&cur.p[..n]) {
        *si = e.cross(p - p0);
        // NaN counts as outside.
        any_out |= *si < 0.0 || si.is_nan();
    }
    if !any_out {
        return false;
    }
    out.n = 0;
    for i in 0..n {
        let j = if i + 1 == n { 0 } else { i + 1 };
        let (sp, sq) = (s[i], s[j]);
        let (p, q) = (cur.p[i], cur.p[j]);
        let lab = cur.on_b[i];
        if sp >= 0.0 {
            if sq >= 0.0 {
                out.push(p, lab);
            } else if sp > 0.0 {
                // Leaving: keep p, then the crossing, after which we run along the clip line.
                out.push(p, lab);
                out.push(crossing(p, q, sp, sq), true);
            } else {
                // p exactly on the line and q outside: p is the exit point itself.
                out.push(p, true);
            }
        } else if sq > 0.0 {
            // Entering strictly; when q is exactly on the line it is emitted as a start vertex.
            out.push(crossing(p, q, sp, sq), lab);
        }
    }
    true
}

/// Intersection of two convex counter-clockwise polygons with centroids `centroid_a`,
/// `centroid_b`; `None` when they do not overlap (area exactly zero).
///
/// Polygons with fewer than 3 or more than [`MAX_VERTICES`] vertices give `None`.
pub fn overlap_reference(a: &[Vec2], centroid_a: Vec2, b: &[Vec2], centroid_b: Vec2, rule: ChordRule) -> Option<Overlap> {
    let (na, nb) = (a.len(), b.len());
    if !(3..=MAX_VERTICES).contains(&na) || !(3..=MAX_VERTICES).contains(&nb) {
        return None;
    }
    let (alo, ahi) = bbox(a);
    let (blo, bhi) = bbox(b);
    if ahi.x <= blo.x || bhi.x <= alo.x || ahi.y <= blo.y || bhi.y <= alo.y {
        return None;
    }

    let o = a[0];
    let mut bufs = [Buf::new(), Buf::new()];
    for &p in a {
        bufs[0].push(p - o, false);
    }
    let mut lb = [Vec2::ZERO; MAX_VERTICES];
    for (k, &p) in b.iter().enumerate() {
        lb[k] = p - o;
    }
    let mut cur = 0usize;
    let mut s = [0.0f64; CAP];
    for k in 0..nb {
        let p0 = lb[k];
        let e = lb[if k + 1 == nb { 0 } else { k + 1 }] - p0;
        let (first, second) = bufs.split_at_mut(1);
        let (src, dst) = if cur == 0 { (&first[0], &mut second[0]) } else { (&second[0], &mut first[0]) };
        if clip_half_plane(src, dst, &mut s, p0, e) {
            cur = 1 - cur;
            if bufs[cur].n < 3 {
                return None;
            }
        }
    }
    let poly = &bufs[cur];
    let n = poly.n;

    // Shoelace area and centroid, relative to the first clipped vertex (still local).
    let q0 = poly.p[0];
    let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 1..n - 1 {
        let p = poly.p[i] - q0;
        let q = poly.p[i + 1] - q0;
        let c = p.cross(q);
        a2 += c;
        cx += (p.x + q.x) * c;
        cy += (p.y + q.y) * c;
    }
    let area = 0.5 * a2;
    if area.is_nan() || area <= 0.0 || !area.is_finite() {
        return None;
    }
    let centroid = o + q0 + Vec2::new(cx / (3.0 * a2), cy / (3.0 * a2));

    // Boundary crossing points: vertices where an a-edge meets a b-edge.
    let mut cross = [Vec2::ZERO; CAP];
    let mut nc = 0usize;
    for i in 0..n {
        let prev = if i == 0 { n - 1 } else { i - 1 };
        if poly.on_b[prev] != poly.on_b[i] {
            let p = poly.p[i];
            if !cross[..nc].contains(&p) {
                cross[nc] = p;
                nc += 1;
            }
        }
    }
    let b_edges = || super::BoundaryOnB::of(&poly.p[..n], |i| poly.on_b[i]);
    super::finish_overlap(o, area, centroid, &cross[..nc], centroid_b - centroid_a, rule, b_edges)
}
